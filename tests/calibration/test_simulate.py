"""``sedtrack simulate`` draws a calibration folder when the scene has a [calibration] table.

Without the table nothing changes: the same scene with it writes byte-identical videos and
truth, and an experiment.toml that differs only by naming the camera file (and leaving out
the calibrated cameras' pinhole_distance_m, the calibration being their camera model).
End to end (slow): simulate → ``sedtrack calibrate FOLDER/calibration`` → ``sedtrack
track``: positions.csv against the truth.
"""

import copy

import numpy as np
import pandas as pd
import pytest
import tomli_w

from sedtrack.cli import main
from sedtrack.files.calibration import read_calibration_setup
from sedtrack.files.columns import read_table
from sedtrack.files.experiment import read_experiment
from sedtrack.files.names import CALIBRATION_FOLDER, CAMERAS_FILE, POSITIONS_TABLE
from sedtrack.scenes.scene import scene_from_dict
from sedtrack.scenes.simulate import simulate
from tests.scenes.conftest import BASE, A

PITCH = 2.5e-3
CORNERS = (7, 5)


def pinhole(scene: dict, resolution=(96, 64), scale=3000.0) -> dict:
    d = copy.deepcopy(scene)
    for c in d["cameras"].values():
        c.update(resolution=list(resolution), scale_px_per_m=scale, pinhole_distance_m=0.2)
    return d


def with_views(scene: dict, views: int = 4, nearer_m=()) -> dict:
    """``scene`` with a [calibration] table: the target centred on the cameras' centre_m,
    in the plane y = 0 for the side camera and z = 0 for the top one, and moved by each of
    ``nearer_m`` towards the camera for further world views."""
    d = copy.deepcopy(scene)
    hu, hv = ((n - 1) * PITCH / 2 for n in CORNERS)
    x0 = d["cameras"]["side"]["centre_m"][0] - hu
    more = {"nearer_m": list(nearer_m)} if nearer_m else {}
    d["calibration"] = {
        "views": views,
        "target": {"kind": "chessboard", "size": list(CORNERS), "pitch_m": PITCH},
        "cameras": {
            "side": {"origin_m": [x0, 0.0, hv], **more},
            "top": {"origin_m": [x0, hv, 0.0], **more},
        },
    }
    return d


def contents(folder) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_views_only_when_asked_and_the_rest_byte_identical(tmp_path):
    """PNG frames (video = 'png'), as FFV1 in Matroska carries a random segment id."""
    base = pinhole(BASE) | {"video": "png"}
    plain = simulate(scene_from_dict(base), tmp_path / "plain")
    asked = simulate(scene_from_dict(with_views(base)), tmp_path / "asked")
    assert not (plain / CALIBRATION_FOLDER).exists()
    calib = asked / CALIBRATION_FOLDER
    setup = read_calibration_setup(calib)
    assert [c.name for c in setup.cameras] == ["side", "top"]
    for name in ("side", "top"):
        assert len(list((calib / name).glob("intrinsics_*.png"))) == 4
        assert (calib / name / "world.png").is_file()
    assert contents(asked).keys() - contents(plain).keys() == {
        f"{CALIBRATION_FOLDER}/{p.relative_to(calib)}" for p in calib.rglob("*") if p.is_file()
    }
    theirs = contents(asked)
    for name, data in contents(plain).items():
        assert name == "experiment.toml" or theirs[name] == data, name
    a, b = read_experiment(plain), read_experiment(asked)
    assert a.calibration is None and b.calibration == f"{CALIBRATION_FOLDER}/{CAMERAS_FILE}"
    assert [c.pinhole_distance_m for c in a.cameras] == [0.2, 0.2]
    assert [c.pinhole_distance_m for c in b.cameras] == [None, None]
    assert b.cameras[0].scale_px_per_m == a.cameras[0].scale_px_per_m


def test_further_world_views_only_when_asked(tmp_path):
    """nearer_m: one more view of the target in the vessel per distance, the target moved
    towards the camera (the top camera looks down: up), named in calibration.toml."""
    base = pinhole(BASE) | {"video": "png"}
    asked = simulate(scene_from_dict(with_views(base, nearer_m=(4e-3, -2e-3))), tmp_path / "a")
    setup = read_calibration_setup(asked / CALIBRATION_FOLDER)
    top = setup.camera("top")
    assert [v.image for v in top.world_views] == ["top/world_01.png", "top/world_02.png"]
    for view, dz in zip(top.world_views, (4e-3, -2e-3), strict=True):
        assert (asked / CALIBRATION_FOLDER / view.image).is_file()
        assert np.allclose(np.subtract(view.origin_m, top.world_origin_m), [0, 0, dz])
    side = setup.camera("side")
    assert np.allclose(
        np.subtract(side.world_views[0].origin_m, side.world_origin_m), [0, -4e-3, 0]
    )


def test_views_of_a_camera_the_scene_lacks_are_refused():
    d = with_views(pinhole(BASE))
    del d["cameras"]["top"]
    with pytest.raises(ValueError, match=r"calibration.cameras.top: the scene has no camera"):
        scene_from_dict(d)


def test_views_need_a_pinhole_camera():
    d = with_views(BASE)
    with pytest.raises(ValueError, match=r"cameras.side.pinhole_distance_m"):
        scene_from_dict(d)


def test_an_unknown_key_in_the_table_is_named():
    d = with_views(pinhole(BASE))
    d["calibration"]["veiws"] = 3
    with pytest.raises(ValueError, match="veiws"):
        scene_from_dict(d)


@pytest.fixture(scope="module")
def tracked(tmp_path_factory):
    """The pair at 10 000 px/m (320 × 240, pinhole cameras 0.2 m away), spheres apart in
    both views, 12 views per camera in air and three in the vessel (the target's plane
    through the spheres, and 4 mm nearer and farther): simulated, calibrated and tracked
    by the commands."""
    d = with_views(pinhole(BASE, (320, 240), 1e4), views=12, nearer_m=(4e-3, -4e-3))
    d["motion"]["light_m"] = [[0.6 * A, 0.0, 0.0], [0.6 * A, 0.0, -0.1 * A]]
    root = tmp_path_factory.mktemp("e2e")
    (root / "scene.toml").write_text(tomli_w.dumps(d))
    assert main(["simulate", str(root / "scene.toml"), "-o", str(root / "pair")]) == 0
    assert main(["calibrate", str(root / "pair" / CALIBRATION_FOLDER)]) == 0
    assert main(["track", str(root / "pair"), "-o", str(root / "out")]) == 0
    pos = pd.read_csv(root / "out" / "pair" / POSITIONS_TABLE)
    truth = read_table(root / "pair" / "truth.csv").set_index("t")
    both = pos[pos.views == 2]
    # tracking writes t to 1 ms; the side's instants are truth rows
    true = truth.reindex(both.t_s.to_numpy(), method="nearest", tolerance=1e-3)
    err = np.column_stack(
        [
            both[f"{ax}_m"].to_numpy()
            - true[[f"{ax}{s}" for s in both.sphere]].to_numpy().diagonal()
            for ax in "xyz"
        ]
    )
    return both, err


@pytest.mark.slow
def test_end_to_end_heights_from_the_simulated_calibration(tracked):
    """z, which the side camera measures: within 5 µm (0.05 px at 10 000 px/m, tracking's
    centres being within 0.03 px) of the truth."""
    both, err = tracked
    assert len(both) >= 10 and set(both.sphere) == {1, 2}
    print("RMS x y z (m):", np.sqrt(np.mean(err**2, axis=0)))
    assert np.sqrt(np.mean(err[:, 2] ** 2)) < 5e-6


@pytest.mark.slow
def test_end_to_end_positions_within_5_um(tracked):
    """All three coordinates: the top camera placed from views of the target at three
    depths, refined with its intrinsics (sedtrack.calibration.world); each centre within
    3σ of its reported 1σ per coordinate."""
    both, err = tracked
    assert np.sqrt(np.mean(np.sum(err**2, axis=1))) < 5e-6
    sigma = both[["x_sigma_m", "y_sigma_m", "z_sigma_m"]].to_numpy()
    print("largest |error| / sigma per coordinate:", np.max(np.abs(err) / sigma, axis=0))
    assert np.all(np.abs(err) < 3 * sigma)
