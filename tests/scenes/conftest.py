"""Tiny scenes built on the fly (tests never read data_samples/)."""

import copy

import pytest

A = 3.18e-3  # the paper's sphere radius (m)

BASE = {
    "schema_version": 1,
    "kind": "pair",
    "seed": 3,
    "duration_s": 0.2,
    "fluid": {"density_kg_m3": 1112.0, "viscosity_Pa_s": 40.37, "temperature_C": 22.0},
    "heavy": {
        "radius_m": A,
        "density_kg_m3": 2154.0,
        "grey": 230,
        "markers": [{"kind": "stripe", "angle_deg": 0.0, "width_deg": 20.0}],
    },
    "light": {"radius_m": A, "density_kg_m3": 1134.0, "grey": 190},
    "motion": {
        "t_s": [0.0, 0.2],
        "heavy_m": [[-2.2 * A, 0.0, 1.0 * A], [-2.0 * A, 0.0, 0.2 * A]],
        "light_m": [[0.0, 0.0, 0.0], [0.0, 0.0, -0.1 * A]],
        "phi1_deg": [0.0, 10.0],
        "phi2_deg": [0.0, 5.0],
    },
    "background": {"grey": 20},
    "cameras": {
        "side": {
            "resolution": [96, 64],
            "frame_rate_hz": 29.97,
            "scale_px_per_m": 3000.0,
            "centre_m": [-A, 0.0, 0.0],
        },
        "top": {
            "resolution": [96, 64],
            "frame_rate_hz": 29.97,
            "scale_px_per_m": 3000.0,
            "centre_m": [-A, 0.0, 0.0],
            "time_offset_s": 0.01,
        },
    },
}

PLANE = {
    "kind": "plane",
    "duration_s": 2.0,
    "motion": {"gap0_m": 1e-5, "inversion_s": 0.5, "plane_z_m": 0.0},
    "cameras": {
        "side": {
            "resolution": [64, 96],
            "frame_rate_hz": 5.0,
            "scale_px_per_m": 3000.0,
            "centre_m": [0.0, 0.0, -0.01],
        }
    },
}

INVERTED = {
    "kind": "inverted-pair",
    "duration_s": 2.0,
    "motion": {"gap0_m": 6e-5, "inversion_s": 0.3},
    "cameras": {
        "side": {
            "resolution": [64, 96],
            "frame_rate_hz": 5.0,
            "scale_px_per_m": 3000.0,
            "centre_m": [0.0, 0.0, -A],
        }
    },
}


def make(kind="pair", **changes):
    """A scene document of ``kind`` with top-level ``changes`` merged in."""
    doc = copy.deepcopy(BASE)
    if kind == "plane":
        doc.update(copy.deepcopy(PLANE))
        del doc["light"]
    elif kind == "inverted-pair":
        doc.update(copy.deepcopy(INVERTED))
    doc.update(copy.deepcopy(changes))
    return doc


@pytest.fixture
def scene_doc():
    return make
