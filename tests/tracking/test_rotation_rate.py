"""Rotation angles without scale bias (issue 15): the marker angle's own error, and a
rendered sphere turning at a known rate tracked end to end.

Figure 14's fit saw φ1 read 0.13–0.16 % large and φ2 0.13–0.18 % small on every noise
seed of one scene.  A measured angle is a periodic function of the true one, so a pure
scale error cannot come from one image: over the tens of degrees a sphere turns in a
contact it was the angle error's pattern, repeated wherever a stripe points the same
way (reports/fitting/rotation_bias.md).  Its two causes, each tested here: the hard
inner-disc cut of the moment estimator (0.11–0.24° RMS on exact images) and the
renderer's 3 × 3 samples of a marker's edge (up to 0.4° where the stripe runs along the
pixel grid).
"""

import math

import numpy as np
import pandas as pd
import pytest
import tomli_w

from sedtrack.cli import main
from sedtrack.files.columns import read_table
from sedtrack.scenes.render import Disc, Surface, render_frame
from sedtrack.tracking.rotation import marker_angle, unwrap_angles


def _stripe_frame(alpha, x, y, r, oversample=3):
    """A 100 × 80 frame of one sphere (grey 230 on 25) with a 14° stripe at image angle
    π/2 − α (the side view of a stripe at α from up), blurred 0.8 px."""
    import cv2

    normal = (math.cos(alpha), -math.sin(alpha), 0.0)  # camera basis (col, row, towards)
    surface = Surface(stripes=((normal, math.sin(math.radians(7.0)), 0.35),))
    img = render_frame((80, 100), [Disc(x, y, r, r, 230.0, 0.0, surface)], 25.0, oversample)
    return cv2.GaussianBlur(img.astype(np.float32), (0, 0), 0.8)


@pytest.mark.parametrize("x, y, r", [(50.3, 40.6, 16.0), (50.0, 40.0, 16.0), (50.3, 40.6, 12.7)])
def test_stripe_angle_error_over_all_directions_is_small(x, y, r):
    # noise-free, exact centre: what is left is the estimator's and the renderer's own
    # error.  Measured 0.009–0.014° RMS (r = 16 px) and 0.011° (12.7 px); before the
    # smooth window 0.11–0.13° and 0.13° (hard cut at 0.8 r), with the renderer's 3 × 3
    # marker edges another 0.05°.  0.03° RMS is twice the worst now and a quarter of
    # the old error; the maximum 0.08° keeps a margin over the 0.055° measured.
    alphas = np.radians(np.arange(0.0, 180.0, 2.0))
    got = np.array([marker_angle(_stripe_frame(a, x, y, r), x, y, r, 230.0) for a in alphas])
    err = np.degrees(np.angle(np.exp(2j * (got + alphas - math.pi / 2))) / 2)
    assert np.sqrt(np.mean(err**2)) <= 0.03
    assert np.abs(err).max() <= 0.08


def test_marker_edges_are_rendered_finely():
    # a stripe along the pixel columns whose edge (x = 41.4) passes between pixel 41's
    # last sub-sample (41.33) and its side (41.5): 3 × 3 samples alone paint that pixel
    # fully dark, 0.09 of the marker's contrast off a 45 × 45 rendering (1.7 % of it
    # off the exact 0.9); 15 × 15 at a marker's edge (1/15 px steps) leaves 0.044
    normal = (1.0, 0.0, 0.0)
    surface = Surface(stripes=((normal, 1.4 / 16.0, 0.35),))
    disc = Disc(40.0, 30.0, 16.0, 16.0, 230.0, 0.0, surface)
    fine = render_frame((60, 80), [disc], 25.0, oversample=45)
    got = render_frame((60, 80), [disc], 25.0, oversample=3)
    contrast = 230 * 0.65
    assert np.abs(got - fine).max() <= 0.05 * contrast


SPIN = {
    "schema_version": 1,
    "kind": "pair",
    "seed": 11,
    "duration_s": 30.0,
    "video": "ffv1",
    "fluid": {"density_kg_m3": 1112.0, "viscosity_Pa_s": 40.0},
    "heavy": {
        "radius_m": 3.18e-3,
        "density_kg_m3": 2154.0,
        "grey": 230,
        "markers": [{"kind": "stripe", "angle_deg": 0.0, "width_deg": 14.0, "level": 0.35}],
    },
    "light": {
        "radius_m": 2.544e-3,
        "density_kg_m3": 1164.1,
        "grey": 200,
        "markers": [{"kind": "stripe", "angle_deg": 0.0, "width_deg": 14.0, "level": 0.35}],
    },
    "motion": {
        "t_s": [0.0, 30.0],
        "heavy_m": [[-5.0e-3, 0.0, 4.0e-3], [-5.0e-3, 0.0, -2.0e-3]],
        "light_m": [[4.0e-3, 0.0, -1.0e-3], [4.0e-3, 0.0, -1.0e-3]],
        # 5.2 and 4.3 turns: the angle error's pattern does not average out over whole turns
        "phi1_deg": [0.0, 1873.0],
        "phi2_deg": [0.0, -1555.0],
    },
    "background": {"grey": 25},
    "cameras": {
        "side": {
            "resolution": [200, 160],
            "frame_rate_hz": 5.0,
            "scale_px_per_m": 5000.0,
            "centre_m": [0.0, 0.0, 0.0],
            "effects": [
                {"kind": "shading"},
                {"kind": "blur", "sigma_px": 0.8},
                {"kind": "vignetting", "strength": 0.3},
                {"kind": "noise", "sigma": 3.0},
            ],
        }
    },
}


@pytest.mark.slow
def test_a_sphere_turning_at_a_known_rate_is_recovered_to_1e_4(tmp_path):
    # radii 15.9 and 12.7 px, shading, blur 0.8 px, vignetting, noise σ 3 (issue 15's
    # touching-pair scene, the spheres apart); 151 frames.  The rate is the slope of the
    # tracked angle against the true one.  Its statistical error is ~1e-5 (0.1–0.2°
    # per frame over 1555–1873°), so 1e-4 (the 0.01 %) tests the scale itself
    scene = tmp_path / "spin.toml"
    scene.write_text(tomli_w.dumps(SPIN))
    folder = tmp_path / "spin"
    assert main(["simulate", str(scene), "-o", str(folder)]) == 0
    assert main(["track", str(folder)]) == 0
    pair = read_table(folder / "sedtrack" / "pair.csv")
    truth = read_table(folder / "truth.csv").drop_duplicates("t")
    m = pd.merge_asof(
        pair.sort_values("t"), truth, on="t", suffixes=("", "_true"), direction="nearest"
    )
    assert len(m) == 151
    for col in ("phi1", "phi2"):
        ok = np.isfinite(m[col])
        assert ok.all(), f"{col}: {int((~ok).sum())} frames without an angle"
        true = m[col + "_true"].to_numpy()
        slope = np.polyfit(true, m[col].to_numpy(), 1)[0]
        assert abs(slope - 1.0) <= 1e-4, f"{col}: rate off by {slope - 1:+.2e}"


def test_unwrapped_stripe_follows_many_turns():
    # the frame-to-frame step of the scene above (12.5° and 10.4° a frame) unwraps
    true = np.radians(np.arange(151) * 1873.0 / 150)
    np.testing.assert_allclose(unwrap_angles(true % math.pi), true, atol=1e-12)
