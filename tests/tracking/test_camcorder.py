"""A camcorder-like scene (shading, blur, vignetting, noise, interlaced fields, pixel
aspect 0.9, a late and lossy top camera), as data_samples/pair_camcorder.toml, small.

Rendered on the fly by ``sedtrack simulate`` and tracked by ``sedtrack track``.  A
Lambertian-shaded, blurred sphere's rim is darker than its middle, and darker still
away from the lamp: a uniform sharp disc fitted to it is about 13 % small with its
centre about 2 px towards the light.  The tracker sees the shading in the uniform
fit's residual and refits shaded, blurred spheres (edgefit.fit_discs, ``shaded``).
The pair nearly touches (gap 0.4 px), so every row carries CONTACT, which marks a
joint fit, not a doubtful number (sedtrack.tracking: "accurate"); "flagged" below means
any other bit.
"""

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("sedtrack.scenes.scene")
from sedtrack.cli import main  # noqa: E402
from sedtrack.files.columns import read_table
from sedtrack.files.quality import Quality  # noqa: E402

SCENE = """
schema_version = 1
kind = "pair"
seed = 3
duration_s = 0.4
video = "ffv1"

[fluid]
density_kg_m3 = 1112.0
temperature_C = 22.0
viscosity_table = { temperature_C = [22.0, 25.0], viscosity_Pa_s = [40.37, 34.22] }

[heavy]
radius_m = 3.18e-3
density_kg_m3 = 2154.0
grey = 230
markers = [{ kind = "stripe", angle_deg = 0.0, width_deg = 14.0, level = 0.35 }]

[light]
radius_m = 3.18e-3
density_kg_m3 = 1134.0
grey = 200
markers = [{ kind = "stripe", angle_deg = 45.0, width_deg = 14.0, level = 0.35 }]

[motion]
azimuth_deg = 0.0
t_s = [0.0, 0.4]
heavy_m = [[-2.2e-3, 0.0, 6.04e-3], [-2.9e-3, 0.0, 5.7e-3]]
light_m = [[0.0, 0.0, 0.0], [0.0, 0.0, -1.2e-5]]
phi1_deg = [0.0, 2.4]
phi2_deg = [0.0, 3.6]

[background]
grey = 25

[cameras.side]
resolution = [128, 128]
frame_rate_hz = 29.97
scale_px_per_m = 6000.0
centre_m = [-1.5e-3, 0.0, 3.0e-3]
effects = [
  { kind = "shading", light = [0.3, -1.0, 1.0], ambient = 0.35 },
  { kind = "blur", sigma_px = 0.8 },
  { kind = "vignetting", strength = 0.25 },
  { kind = "noise", sigma = 3.0 },
  { kind = "interlacing", field_order = "bottom" },
  { kind = "pixel_aspect", ratio = 0.9 },
  { kind = "lossy_codec", codec = "mp4v" },
]

[cameras.top]
resolution = [128, 96]
frame_rate_hz = 29.97
scale_px_per_m = 6000.0
centre_m = [-1.5e-3, 0.0, 0.0]
time_offset_s = 0.02
effects = [
  { kind = "shading", light = [0.0, 0.3, 1.0], ambient = 0.35 },
  { kind = "blur", sigma_px = 0.8 },
  { kind = "noise", sigma = 3.0 },
  { kind = "lossy_codec", codec = "mp4v" },
]
"""

#: The issue's targets for camcorder video: centres and gap 0.3 px, theta 0.5 degrees.
CENTRE_PX, THETA_DEG = 0.3, 0.5


@pytest.fixture(scope="module")
def errors(tmp_path_factory):
    root = tmp_path_factory.mktemp("camcorder")
    (root / "scene.toml").write_text(SCENE)
    folder = root / "cam"
    assert main(["simulate", str(root / "scene.toml"), "-o", str(folder)]) == 0
    assert main(["track", str(folder)]) == 0
    pair = read_table(folder / "sedtrack" / "pair.csv")
    truth = read_table(folder / "truth.csv").drop_duplicates("t")
    # mkv/mp4 store times to the millisecond: match to the nearest truth instant
    m = pd.merge_asof(
        pair.sort_values("t"),
        truth.sort_values("t"),
        on="t",
        suffixes=("", "_true"),
        direction="nearest",
        tolerance=1e-3,
    )
    scale = 6000.0 * 0.9  # side camera column pixels per metre (pixel aspect 0.9)
    err = pd.DataFrame(
        {c: (m[c] - m[c + "_true"]) * scale for c in ("x1", "z1", "x2", "z2", "gap")}
    )
    err["theta"] = np.degrees(m.theta - m.theta_true)
    err["quality"] = m.quality & ~int(Quality.CONTACT)
    return err


def test_rows_with_wrong_numbers_are_flagged(errors):
    # three times the targets: a row off by more is wrong, and must carry a flag
    geo = errors[["x1", "z1", "x2", "z2", "gap"]].abs().max(axis=1)
    wrong = (geo > 3 * CENTRE_PX) | (errors.theta.abs() > 3 * THETA_DEG) | geo.isna()
    assert len(errors) > 10
    assert not (wrong & (errors.quality == 0)).any()


def test_camcorder_accuracy(errors):
    good = errors[errors.quality == 0]
    assert len(good) >= 0.8 * len(errors)  # most rows measurable and unflagged
    for c in ("x1", "z1", "x2", "z2", "gap"):
        assert np.sqrt(np.mean(good[c] ** 2)) <= CENTRE_PX, c
    assert np.sqrt(np.mean(good.theta**2)) <= THETA_DEG
