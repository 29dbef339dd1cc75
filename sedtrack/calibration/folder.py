"""``sedtrack calibrate FOLDER``: a calibration folder → its camera file.

Per camera of ``calibration.toml`` (:mod:`sedtrack.files.calibration`): the target is found
in every view in air (:mod:`sedtrack.calibration.targets`; a view where it is not is an
error naming the image and the corners seen), the intrinsics and distortion are fitted
(:mod:`sedtrack.calibration.intrinsics`), the camera is placed in the world from the views
of the target in the vessel, refined jointly with the intrinsics
(:mod:`sedtrack.calibration.world`), and the cameras are
written to ``FOLDER/cameras.toml`` (:data:`sedtrack.files.names.CAMERAS_FILE`).  A
reprojection RMS above ``max_rms_px`` (in air or in the vessel) is an error, and no file
is written.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sedtrack.calibration import intrinsics, targets, world
from sedtrack.calibration.camera import Camera
from sedtrack.files.calibration import read_calibration_setup, write_cameras
from sedtrack.files.names import CAMERAS_FILE


@dataclass(frozen=True)
class Calibrated:
    """One camera's calibration: the intrinsics (refined with the vessel views), the placed
    camera, the vessel views' RMS, the views in air."""

    intrinsics: intrinsics.Intrinsics
    camera: Camera
    world_rms_px: float
    detections: tuple


def calibrate_camera(folder: Path, setup, cam) -> Calibrated:
    """Calibrate one camera of ``setup`` (module doc)."""
    views = targets.read_images(folder, cam.intrinsics, cam.video_step)
    dets = [targets.detect(image, setup.target, name) for name, image in views]
    shape = {image.shape for _, image in views}
    if len(shape) != 1:
        raise ValueError(
            f"cameras.{cam.name}.intrinsics: the views differ in size: {sorted(shape)}"
        )
    h, w = shape.pop()
    intr = intrinsics.calibrate(dets, (w, h), cam.distortion)
    if not intr.rms_px <= setup.max_rms_px:
        raise ValueError(
            f"cameras.{cam.name}: reprojection RMS {intr.rms_px:.3f} px in air exceeds "
            f"max_rms_px = {setup.max_rms_px} px (worst view "
            f"{intr.sources[int(intr.view_rms_px.argmax())]}, {intr.view_rms_px.max():.3f} px)"
        )
    vessel = []
    for spec, origin, ex, ey in cam.placements():
        [(name, image)] = targets.read_images(folder, spec)
        if image.shape != (h, w):
            raise ValueError(f"{name}: {image.shape[1]} × {image.shape[0]} px, the views {w} × {h}")
        det = targets.detect(image, setup.target, name)
        vessel.append((det, world.world_points(det, origin, ex, ey)))
    placed, intr, rms = world.locate(dets, intr, vessel, cam)
    if not rms <= setup.max_rms_px:
        raise ValueError(
            f"cameras.{cam.name}: reprojection RMS {rms:.3f} px in the vessel exceeds "
            f"max_rms_px = {setup.max_rms_px} px (check the medium and the target's places "
            "in calibration.toml)"
        )
    return Calibrated(intr, placed, rms, tuple(dets))


def calibrate_folder(folder: str | Path) -> tuple[Path, dict[str, Calibrated]]:
    """Calibrate every camera of ``folder`` and write its camera file; (its path, results)."""
    folder = Path(folder)
    setup = read_calibration_setup(folder)
    done = {cam.name: calibrate_camera(folder, setup, cam) for cam in setup.cameras}
    records = [
        c.camera.record(c.intrinsics.model, c.intrinsics.rms_px, c.world_rms_px, len(c.detections))
        for c in done.values()
    ]
    return write_cameras(folder / CAMERAS_FILE, records), done
