"""sedtrack: measure and model two spheres settling through a viscous liquid.

Dual-camera video in; trajectories, rotations and surface separations out, fitted with the
contact model of Zhao & Davis for spheres with two scales of surface roughness.  The calls
a notebook needs are here, loaded on first use (:mod:`sedtrack.api`)::

    import sedtrack
    folder = sedtrack.simulate("data_samples/plane_fall.toml", "/tmp/fall")
    sedtrack.track(folder)
    print(sedtrack.roughness(folder))          # eq. (3.1), three estimators

:func:`simulate`, :func:`track`, :func:`roughness` (eq. 3.1), :func:`separation`
(eq. 3.2), :func:`fit_trajectory` (figure 13), :func:`fit_rotations` (figure 14),
:func:`fit_separations` (figure 15), :func:`run` (every folder under a root),
:func:`compare`, :func:`load_pair`, :func:`read_scene`.  The theory is
:mod:`sedtrack.model`; the stages are the subpackages (docs/architecture.md).
"""

import lazy_loader

__version__ = "0.1.0"

__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "api": [
            "Tracked",
            "compare",
            "fit_rotations",
            "fit_separations",
            "fit_trajectory",
            "load_pair",
            "read_scene",
            "roughness",
            "run",
            "separation",
            "simulate",
            "track",
        ]
    },
)
