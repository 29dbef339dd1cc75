"""The theory of Zhao & Davis (paper §2, §4, §5), dimensionless, on numpy and scipy.

Installed as :mod:`sedtrack.model` (the folder ``model/`` of the repository).  Lengths are
scaled by a1, velocities by the isolated Stokes velocity u1⁰ of the heavy sphere, forces by
6πμa1u1⁰; angles are radians (docs/model.md).  This package imports nothing of the
experiment side of sedtrack and reads or writes no files.

The public theory, loaded on first use (``import sedtrack.model`` itself is cheap):

- two-sphere hydrodynamics, eqs. (2.2)–(2.17): :func:`mobility_functions`,
  :func:`relative_mobility`, :func:`near_contact_constants`, :func:`fast_mobility`;
- the contact model, §2: :class:`ContactParams`, :func:`simulate` (one interaction from
  first contact), :data:`CLOSURES`;
- whole encounters, figure 13: :func:`encounter`;
- ensemble averages, eq. (5.1), figure 15: :func:`sample_separations`,
  :func:`average_separation`;
- the contact model in three dimensions (docs/contact3d.md): :class:`PairParams`,
  :class:`Topography` and its generators (:func:`ring`, :func:`poisson`,
  :func:`hard_core`, :func:`count_for_spacing`, :func:`effective_layer_height`; heights
  :class:`LogNormal`, :class:`Constant`, :class:`Empirical`, :func:`heights_from_csv`),
  :func:`simulate3d` (one encounter), :func:`ensemble3d` (eq. 5.1 over orientations,
  azimuths and surfaces), :func:`simulate_axisymmetric`
  (its reduction to the plane).
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "hydrodynamics": [
            "MobilityFunctions",
            "NearContactConstants",
            "mobility_functions",
            "near_contact_constants",
            "relative_mobility",
        ],
        "hydrodynamics.fast": ["FastMobility", "fast_mobility"],
        "contact": ["CLOSURES", "ContactParams", "Interaction", "RangeError", "simulate"],
        "encounter": [
            "Encounter",
            "Ensemble",
            "average_separation",
            "encounter",
            "sample_separations",
        ],
        "contact3d": [
            "Constant",
            "Empirical",
            "Encounter3D",
            "Ensemble3D",
            "LogNormal",
            "PairParams",
            "Topography",
            "count_for_spacing",
            "effective_layer_height",
            "ensemble3d",
            "hard_core",
            "heights_from_csv",
            "poisson",
            "ring",
            "simulate3d",
            "simulate_axisymmetric",
        ],
    },
)
