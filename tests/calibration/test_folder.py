"""``sedtrack calibrate`` on a rendered folder: the camera file, and where its pixels land.

The check that matters downstream is the pixel-to-world mapping: rays of the calibrated
camera (through the wall it was told of) against the rays that drew the images, met with
the plane through the vessel's centre (y = 0), within 10 µm RMS at 5000 px/m (200 µm a
pixel; measured: docs/calibration.md).  The same views calibrated as if there were no
wall miss by more, which the test states beside it.
"""

import shutil

import numpy as np
import pytest

from sedtrack.calibration.camera import Camera
from sedtrack.calibration.folder import calibrate_folder
from sedtrack.cli import main
from sedtrack.files.calibration import read_calibration_setup, read_cameras, write_calibration_setup
from sedtrack.files.names import CAMERAS_FILE
from sedtrack.scenes.optics import Optics


def grid_error_m(camera, truth: Optics) -> np.ndarray:
    """Distances (m) in the plane y = 0 between calibrated and true rays of a pixel grid."""
    cols, rows = np.meshgrid(np.linspace(100, 700, 13), np.linspace(100, 500, 9))
    o, d = truth.rays(cols, rows)
    p = o + (-o[..., 1] / d[..., 1])[..., None] * d
    x, z = camera.world(cols, rows)
    return np.hypot(x - p[..., 0], z - p[..., 2])


@pytest.fixture(scope="module")
def calibrated(wall_folder, tmp_path_factory):
    folder, camera = wall_folder
    work = tmp_path_factory.mktemp("run") / "wall"
    shutil.copytree(folder, work)
    assert main(["calibrate", str(work)]) == 0
    return work, camera


def test_camera_file_maps_pixels_to_the_world(calibrated):
    work, camera = calibrated
    [record] = read_cameras(work / CAMERAS_FILE).values()
    cam = Camera.from_record(record)
    truth = Optics(camera)
    assert np.linalg.norm(cam.centre - truth.centre) < 1e-3  # m, of 0.2 m
    err = grid_error_m(cam, truth)
    assert np.sqrt(np.mean(err**2)) < 10e-6
    assert record.rms_px < 0.1 and record.world_rms_px < 0.1


def test_the_world_error_is_inside_its_uncertainty(calibrated):
    """The calibration's covariance, carried to the plane y = 0, bounds the grid error:
    the RMS error over the grid is within 3 of the predicted RMS σ."""
    work, camera = calibrated
    [record] = read_cameras(work / CAMERAS_FILE).values()
    cam = Camera.from_record(record)
    cols, rows = np.meshgrid(np.linspace(100, 700, 13), np.linspace(100, 500, 9))
    cov = cam.world_covariance(cols.ravel(), rows.ravel())
    sigma = np.sqrt(np.trace(cov, axis1=1, axis2=2).mean())
    err = grid_error_m(cam, Optics(camera))
    assert np.sqrt(np.mean(err**2)) < 3 * sigma
    assert sigma < 50e-6


def test_without_the_wall_the_mapping_is_off(calibrated, tmp_path):
    """The same views calibrated with the medium left out (air): reported beside."""
    work, camera = calibrated
    shutil.copytree(work, tmp_path / "air")
    setup = read_calibration_setup(tmp_path / "air")
    from dataclasses import replace

    from sedtrack.files.calibration import Medium

    bare = replace(setup, cameras=tuple(replace(c, medium=Medium()) for c in setup.cameras))
    write_calibration_setup(tmp_path / "air", bare)
    _, done = calibrate_folder(tmp_path / "air")
    err = grid_error_m(done["side"].camera, Optics(camera))
    assert np.sqrt(np.mean(err**2)) > 50e-6  # an order of magnitude above the bound


def test_target_not_found_names_the_image(calibrated, tmp_path, capsys):
    work, _ = calibrated
    shutil.copytree(work, tmp_path / "bad")
    blank = tmp_path / "bad" / "side" / "intrinsics_03.png"
    import cv2

    cv2.imwrite(str(blank), np.full((600, 800), 200, np.uint8))
    assert main(["calibrate", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert "side/intrinsics_03.png: chessboard of 9 × 6 inner corners not found: 0 of its 54" in err
    assert not (tmp_path / "bad" / CAMERAS_FILE).exists() or (
        (tmp_path / "bad" / CAMERAS_FILE).stat().st_mtime == (work / CAMERAS_FILE).stat().st_mtime
    )


def test_reprojection_above_the_bound_is_an_error(calibrated, tmp_path, capsys):
    work, _ = calibrated
    shutil.copytree(work, tmp_path / "strict")
    (tmp_path / "strict" / CAMERAS_FILE).unlink()
    from dataclasses import replace

    setup = read_calibration_setup(tmp_path / "strict")
    write_calibration_setup(tmp_path / "strict", replace(setup, max_rms_px=0.001))
    assert main(["calibrate", str(tmp_path / "strict")]) == 2
    assert "exceeds max_rms_px = 0.001 px" in capsys.readouterr().err
    assert not (tmp_path / "strict" / CAMERAS_FILE).exists()


def test_camera_file_round_trip(calibrated, tmp_path):
    work, _ = calibrated
    [record] = read_cameras(work / CAMERAS_FILE).values()
    cam = Camera.from_record(record)
    again = cam.record(record.model, record.rms_px, record.world_rms_px, record.views)
    assert again == record
    text = (work / CAMERAS_FILE).read_text()
    (tmp_path / "c.toml").write_text(text.replace("schema_version = 1", "schema_version = 9"))
    with pytest.raises(ValueError, match="schema_version must be 1"):
        read_cameras(tmp_path / "c.toml")


def test_calibrate_writes_its_report(calibrated):
    work, _ = calibrated
    page = (work / "calibration.html").read_text()
    assert "Camera side" in page and "distortion model" in page
    assert page.count("<img ") == 3  # residual map, distortion field, world axes


def test_further_world_views_are_read_and_checked(calibrated, tmp_path, capsys):
    """[[cameras.side.world_views]]: written and read back; axes not at right angles and a
    missing image are errors that name the entry and the file."""
    from dataclasses import replace

    from sedtrack.files.calibration import WorldView

    work, _ = calibrated
    shutil.copytree(work, tmp_path / "more")
    setup = read_calibration_setup(tmp_path / "more")
    [cam] = setup.cameras
    more = replace(cam, world_views=(WorldView("side/world.png", cam.world_origin_m),))
    write_calibration_setup(tmp_path / "more", replace(setup, cameras=(more,)))
    again = read_calibration_setup(tmp_path / "more").cameras[0]
    assert again.world_views == more.world_views
    assert [p[0] for p in again.placements()] == ["side/world.png", "side/world.png"]
    with pytest.raises(ValueError, match=r"world_views\[0\]: the x axis .* right angles"):
        replace(cam, world_views=(WorldView("a.png", (0, 0, 0), (1, 0, 0), (1, 1, 0)),))
    missing = replace(cam, world_views=(WorldView("side/world_07.png", (0.0, 0.0, 0.0)),))
    write_calibration_setup(tmp_path / "more", replace(setup, cameras=(missing,)))
    (tmp_path / "more" / CAMERAS_FILE).unlink()
    assert main(["calibrate", str(tmp_path / "more")]) == 2
    assert "side/world_07.png: no such image(s)" in capsys.readouterr().err
    assert not (tmp_path / "more" / CAMERAS_FILE).exists()
