"""The two-roughness contact model in three dimensions (docs/contact3d.md).

``simulate3d(PairParams(...), topography, theta0, orientation=...)`` integrates one
encounter with any topography (:mod:`.topography`): bumps anywhere on the heavy sphere
with their own heights, the small-bump layer, the line of centres free to move in
azimuth, both spheres' orientations as quaternions; the contacts found at every event
by one complementarity problem (:mod:`.complementarity`).  ``ensemble3d`` is eq. (5.1)
over orientations, offset azimuths and topography realisations.  With the paper's ring
in the plane of motion it is the axisymmetric model (:mod:`.reduction`).

Installed as :mod:`sedtrack.model.contact3d`; inside the package, relative imports only.
"""

import lazy_loader

# Loaded on first use, like sedtrack.model.contact: building a PairParams or a Topography
# does not load the solver.
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "dynamics": ["SMALL", "Segment3D"],
        "ensemble": ["Ensemble3D", "axisymmetric_samples", "ensemble3d"],
        "params": ["PairParams"],
        "reduction": ["axisymmetric_case", "ring_orientation", "simulate_axisymmetric"],
        "simulate": ["Encounter3D", "simulate3d"],
        "topography": [
            "Constant",
            "Empirical",
            "LogNormal",
            "Topography",
            "count_for_spacing",
            "effective_layer_height",
            "hard_core",
            "heights_from_csv",
            "poisson",
            "random_surface",
            "ring",
        ],
    },
)
