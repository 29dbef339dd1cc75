"""Calibration targets in a scene: their patterns, the views a lab would take, the folder.

:func:`write_calibration_folder` draws a calibration folder (``calibration.toml`` in the
format of :mod:`sedtrack.files.calibration`, and per camera ``NAME/intrinsics_KK.png`` and
``NAME/world.png``) through the same cameras as a scene's spheres
(:mod:`sedtrack.scenes.traced`): ``views`` images of the target held in air at random
tilts up to ``tilt_deg`` (the vessel not in the way), and one of it lying in the vessel
where :class:`WorldTarget` says, seen through the vessel (``NAME/world.png``), and one
more for each of its ``nearer_m`` (``NAME/world_01.png`` …).  The medium written to
``calibration.toml`` is the camera's, exactly, as a lab would measure it.

Patterns (target coordinates u, v in metres, :class:`sedtrack.files.calibration.Target`):
a chessboard with its first inner corner at the origin; a ChArUco board as
``cv2.aruco.CharucoBoard.generateImage`` draws it, its outer corner at the origin; a grid
of dark dots, the first at the origin; all on a white board with the target's margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from sedtrack.files.calibration import (
    CalibrationCamera,
    CalibrationSetup,
    Medium,
    Target,
    WorldView,
    write_calibration_setup,
)
from sedtrack.files.experiment import CAMERA_BASES, SCHEMA_VERSION
from sedtrack.scenes.optics import FlatWall, FreeSurface, GlassCylinder, Optics, rotation_xyz
from sedtrack.scenes.render import Camera
from sedtrack.scenes.target_views import CalibrationViews, WorldTarget
from sedtrack.scenes.traced import TracedCamera, paint_plane, plane_coordinates

#: Grey levels of the board's white and of its dark marks.
WHITE, DARK = 225.0, 25.0


# --------------------------------------------------------------------------- patterns


@dataclass(frozen=True)
class Look:
    """How a target looks, for :func:`sedtrack.scenes.traced.paint_plane`: ``grey(u, v)``,
    grey levels at target coordinates (m), NaN off the board; ``label(u, v)``, integers that
    change wherever the grey level may; ``curved``, whether its edges are curved."""

    grey: object
    label: object
    curved: bool


def look(target: Target) -> Look:
    """The target's :class:`Look` (patterns: module doc)."""
    p, margin = target.pitch_m, target.margin
    nu, nv = target.size
    lo = {"chessboard": -p, "dots": -0.5 * p, "charuco": 0.0}[target.kind] - margin
    hi_u = {"chessboard": nu * p, "dots": (nu - 0.5) * p, "charuco": nu * p}[target.kind] + margin
    hi_v = {"chessboard": nv * p, "dots": (nv - 0.5) * p, "charuco": nv * p}[target.kind] + margin

    def on_board(u, v):
        with np.errstate(invalid="ignore"):
            return (u >= lo) & (u <= hi_u) & (v >= lo) & (v <= hi_v)

    if target.kind == "chessboard":

        def cells(u, v):
            i = np.clip(np.floor(np.nan_to_num(u) / p), -2, nu)
            j = np.clip(np.floor(np.nan_to_num(v) / p), -2, nv)
            return i, j

        def dark(u, v):
            i, j = cells(u, v)
            return (i >= -1) & (i <= nu - 1) & (j >= -1) & (j <= nv - 1) & ((i + j) % 2 == 0)

        def label(u, v):
            i, j = cells(u, v)
            return np.where(on_board(u, v), (i + 3) * 1000 + (j + 3), -1).astype(np.int64)

    elif target.kind == "dots":
        r2 = (0.5 * target.dot_diameter_m) ** 2

        def dark(u, v):
            u, v = np.nan_to_num(u), np.nan_to_num(v)
            i, j = np.clip(np.rint(u / p), 0, nu - 1), np.clip(np.rint(v / p), 0, nv - 1)
            return (u - i * p) ** 2 + (v - j * p) ** 2 <= r2

    else:
        image, per_square = charuco_image(target)

        def dark(u, v):
            col = np.floor(np.nan_to_num(u) / p * per_square).astype(np.int64)
            row = np.floor(np.nan_to_num(v) / p * per_square).astype(np.int64)
            ok = (col >= 0) & (col < image.shape[1]) & (row >= 0) & (row < image.shape[0])
            out = np.zeros(np.shape(u), bool)
            out[ok] = image[row[ok], col[ok]] < 128
            return out

    def grey(u, v):
        return np.where(on_board(u, v), np.where(dark(u, v), DARK, WHITE), np.nan)

    if target.kind != "chessboard":

        def label(u, v):
            return np.where(on_board(u, v), 1 + dark(u, v), 0).astype(np.int64)

    return Look(grey, label, curved=target.kind != "chessboard")


def charuco_image(target: Target, per_square: int = 120):
    """The ChArUco board as cv2.aruco draws it, ``per_square`` pixels a square (no
    margin), and that number; square edges fall on pixel edges, so corners are exact."""
    board = target.charuco_board()
    nu, nv = target.size
    image = board.generateImage((nu * per_square, nv * per_square), marginSize=0, borderBits=1)
    return image, per_square


def pattern_extent(target: Target) -> np.ndarray:
    """Corners (4, 3) of the pattern's outline in target coordinates (m), margin excluded."""
    p = target.pitch_m
    nu, nv = target.size
    lo, hi = {
        "chessboard": ((-p, -p), (nu * p, nv * p)),
        "dots": ((-0.5 * p, -0.5 * p), ((nu - 0.5) * p, (nv - 0.5) * p)),
        "charuco": ((0.0, 0.0), (nu * p, nv * p)),
    }[target.kind]
    return np.array([[lo[0], lo[1], 0], [hi[0], lo[1], 0], [hi[0], hi[1], 0], [lo[0], hi[1], 0]])


# --------------------------------------------------------------------------- views


def air_poses(spec: CalibrationViews, optics: Optics, shape, rng) -> list[tuple]:
    """``spec.views`` poses (R, t) of the target in the camera frame (x = column, y = row,
    z = view axis, m), tilted up to ``tilt_deg`` in turn about every direction, the pattern
    spanning about ``fill`` of the frame and wholly inside it."""
    rows, cols = shape
    ext = pattern_extent(spec.target)
    centre = ext.mean(axis=0)
    span = np.ptp(ext[:, :2], axis=0).max()
    f = optics.K[0, 0]
    distance = f * span / (spec.fill * min(rows, cols))
    tilt = math.radians(spec.tilt_deg)
    poses = []
    for k in range(spec.views):
        phase = 2 * math.pi * k / spec.views
        amp = tilt * (0.5 + 0.5 * ((k * 0.618) % 1.0))
        rot = rotation_xyz(amp * math.cos(phase), amp * math.sin(phase), rng.uniform(-0.3, 0.3))
        for _ in range(500):
            shift = np.array(
                [rng.uniform(-0.25, 0.25) * cols, rng.uniform(-0.25, 0.25) * rows, 0.0]
            )
            z = distance * rng.uniform(0.9, 1.15)
            t = np.array([shift[0] * z / f, shift[1] * z / f, z]) - rot @ centre
            img, _ = cv2.projectPoints(ext, cv2.Rodrigues(rot)[0], t, optics.K, optics.dist)
            img = img[:, 0, :]
            m = 0.04 * min(rows, cols)
            if (img[:, 0] > m).all() and (img[:, 0] < cols - m).all():
                if (img[:, 1] > m).all() and (img[:, 1] < rows - m).all():
                    poses.append((rot, t))
                    break
        else:
            raise ValueError(
                f"calibration: cannot place view {k} of the target inside the frame; lower "
                "calibration.fill or calibration.tilt_deg"
            )
    return poses


def _world_axes(world: WorldTarget):
    col, row, _ = CAMERA_BASES[world.name]
    x = np.asarray(world.x_axis if world.x_axis is not None else col, float)
    y = np.asarray(world.y_axis if world.y_axis is not None else row, float)
    x /= np.linalg.norm(x)
    y = y - (y @ x) * x
    return x, y / np.linalg.norm(y)


def medium_of(optics: Optics) -> Medium:
    """The camera's medium as ``calibration.toml`` states it, in world coordinates."""
    m = optics.medium
    a = optics.axis
    target = optics.target
    if m is None:
        return Medium()
    if isinstance(m, FlatWall):
        point = target - (m.inner_face_m + m.thickness_m) * a
        return Medium(
            "flat",
            tuple(map(float, point)),
            tuple(map(float, a)),
            m.thickness_m,
            glass_index=m.glass_index,
            liquid_index=m.liquid_index,
        )
    if isinstance(m, FreeSurface):
        point = target - m.surface_m * a
        return Medium(
            "flat", tuple(map(float, point)), tuple(map(float, a)), 0.0, liquid_index=m.liquid_index
        )
    if isinstance(m, GlassCylinder):
        return Medium(
            "cylinder",
            (float(m.axis_m[0]), float(m.axis_m[1]), float(target[2])),
            (0.0, 0.0, 1.0),
            m.wall_m,
            m.inner_radius_m,
            m.glass_index,
            m.liquid_index,
        )
    raise TypeError(f"unknown medium {m!r}")


def write_calibration_folder(
    spec: CalibrationViews, cameras, folder: Path, seed: int = 0, background: float = 20.0
) -> Path:
    """Draw ``spec``'s views through ``cameras`` (:class:`sedtrack.scenes.scene.CameraSpec`
    with their effects, by name) into ``folder`` (made here) with its
    ``calibration.toml``; return the folder."""
    folder = Path(folder)
    folder.mkdir()
    cams = []
    seen = look(spec.target)
    for world in spec.cameras:
        camera = cameras[world.name]
        optics = Optics(camera)
        shape = camera.resolution[::-1]
        (folder / world.name).mkdir()
        lens = Camera(shape, camera.effects, seed, f"{world.name}-calibration")
        rng = np.random.default_rng(np.random.SeedSequence([seed, *world.name.encode(), 7]))
        air = TracedCamera(optics, shape, through_medium=False)
        for k, (rot, t) in enumerate(air_poses(spec, optics, shape, rng)):
            origin = optics.centre + optics.basis @ t
            ex, ey = optics.basis @ rot[:, 0], optics.basis @ rot[:, 1]
            frame = paint_plane(plane_coordinates(air, origin, ex, ey), seen, background)
            _write(
                folder / world.name / f"intrinsics_{k:02d}.png",
                lens.frame([[]] * lens.n_fields, frame),
            )
        inside = TracedCamera(optics, shape)
        ex, ey = _world_axes(world)
        toward = np.asarray(CAMERA_BASES[world.name][2], float)
        origins = [np.asarray(world.origin_m, float) + d * toward for d in (0.0, *world.nearer_m)]
        names = [
            f"{world.name}/world{'' if k == 0 else f'_{k:02d}'}.png" for k in range(len(origins))
        ]
        for name, origin in zip(names, origins, strict=True):
            frame = paint_plane(plane_coordinates(inside, origin, ex, ey), seen, background)
            _write(folder / name, lens.frame([[]] * lens.n_fields, frame))
        cams.append(
            CalibrationCamera(
                world.name,
                f"{world.name}/intrinsics_*.png",
                names[0],
                tuple(map(float, world.origin_m)),
                tuple(map(float, ex)),
                tuple(map(float, ey)),
                medium=medium_of(optics),
                world_views=tuple(
                    WorldView(n, tuple(map(float, o)))
                    for n, o in zip(names[1:], origins[1:], strict=True)
                ),
            )
        )
    write_calibration_setup(
        folder, CalibrationSetup(SCHEMA_VERSION, spec.target, tuple(cams), spec.max_rms_px)
    )
    return folder


def _write(path: Path, frame: np.ndarray) -> None:
    if not cv2.imwrite(str(path), frame):
        raise RuntimeError(f"could not write {path}")
