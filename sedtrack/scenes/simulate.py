"""A synthetic experiment folder with its truth (``sedtrack simulate SCENE.toml -o DIR``).

The folder is what a real experiment would have (docs/architecture.md, "Folders"):
``experiment.toml`` with only what a lab knows (:func:`sedtrack.scenes.scene.experiment_from_scene`)
and one video per camera, lossless unless the camera names the ``lossy_codec`` effect
(FFV1 in ``NAME.mkv``, or PNG frames in ``NAME/000000.png`` … with ``video = "png"``),
and, when the scene has a ``[calibration]`` table, the calibration folder ``calibration/``
of its target views (:func:`sedtrack.scenes.targets.write_calibration_folder`;
``experiment.toml`` then names ``calibration/cameras.toml``, which ``sedtrack calibrate``
writes from them), plus ``truth.csv``: the pair table (:data:`sedtrack.files.schema.PAIR`)
at every instant a camera captured (both fields of interlaced frames, dropped frames
included), exact,
and ``truth_frames.csv``: for each camera, frame of the written video (``frame``, or −1
for a dropped one) and field (0, or 0 and 1 when interlaced), the true instant ``t``.

For kind ``plane`` the light sphere's columns and θ are NaN, ``gap`` is the distance
δ from the sphere's nominal surface to the plane and ``xi`` = δ/a1 (eq. 3.1).  θ is
signed: atan2(Δ·e, −Δz) with Δ = centre 2 − centre 1 and e the horizontal direction of
the plane of motion.

The folder appears whole or not at all: it is built beside the target and renamed.
An existing folder is refused unless ``--force``.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from sedtrack.files import io
from sedtrack.files.columns import to_disk
from sedtrack.files.experiment import write_experiment
from sedtrack.files.names import (
    CALIBRATION_FOLDER,
    EXPERIMENT_FILE,
    TRUTH_FILE,
    TRUTH_FRAMES_FILE,
    TRUTH_VALUES_FILE,
)
from sedtrack.files.progress import iterate
from sedtrack.files.schema import PAIR, TRUTH_FRAMES
from sedtrack.scenes.motion import ContactPath, EncounterPath, InvertedPairFall
from sedtrack.scenes.render import Camera, scene_background, scene_discs
from sedtrack.scenes.scene import (
    LossyCodec,
    Scene,
    experiment_from_scene,
    video_name,
)
from sedtrack.scenes.targets import write_calibration_folder


def truth_table(scene: Scene, t: np.ndarray) -> pd.DataFrame:
    """The exact pair table of ``scene`` at times ``t`` (s)."""
    traj = scene.trajectory(t)
    a1 = scene.heavy.radius_m
    h, li = traj.heavy, traj.light
    if scene.light is None:
        gap = scene.motion.plane_z_m - (h[:, 2] + a1)
        xi = gap / a1
        theta = np.full(len(t), np.nan)
    else:
        a2 = scene.light.radius_m
        d = li - h
        gap = np.linalg.norm(d, axis=1) - (a1 + a2)
        xi = scene.pair_scales.to_xi(gap)
        e = np.array([math.cos(traj.azimuth), math.sin(traj.azimuth), 0.0])
        theta = np.arctan2(d @ e, -d[:, 2])
    df = pd.DataFrame(
        {
            "t": t,
            "x1": h[:, 0],
            "y1": h[:, 1],
            "z1": h[:, 2],
            "x2": li[:, 0],
            "y2": li[:, 1],
            "z2": li[:, 2],
            "theta": theta,
            "gap": gap,
            "xi": xi,
            "phi1": traj.phi1,
            "phi2": traj.phi2,
            "quality": np.zeros(len(t), dtype=np.int64),
        }
    )
    return PAIR.validate(df)


class _Sink:
    """Where one camera's frames go: a cv2.VideoWriter or a folder of PNG files."""

    def __init__(
        self,
        path: Path,
        fourcc: str | None,
        fps: float,
        size: tuple[int, int],
        bitrate_kbps: float | None = None,
    ):
        self.path, self.count = path, 0
        self.writer = None
        if fourcc is None:
            path.mkdir()
        elif bitrate_kbps is None:
            self.writer = cv2.VideoWriter(
                str(path), cv2.VideoWriter_fourcc(*fourcc), fps, size, isColor=False
            )
        else:  # the FFmpeg backend takes a target bit rate (bit/s)
            params = [
                cv2.VIDEOWRITER_PROP_IS_COLOR,
                0,
                cv2.VIDEOWRITER_PROP_BITRATE,
                int(round(1000 * bitrate_kbps)),
            ]
            self.writer = cv2.VideoWriter(
                str(path), cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*fourcc), fps, size, params
            )
            if not self.writer.isOpened():
                raise RuntimeError(f"OpenCV cannot write {fourcc} to {path.name}")

    def write(self, frame: np.ndarray) -> None:
        if self.writer is not None:
            self.writer.write(frame)
        elif not cv2.imwrite(str(self.path / f"{self.count:06d}.png"), frame):
            raise RuntimeError(f"could not write frame {self.count} to {self.path}")
        self.count += 1

    def close(self) -> None:
        if self.writer is not None:
            self.writer.release()


def render_camera(scene: Scene, name: str, folder: Path, progress: bool = False) -> pd.DataFrame:
    """Render camera ``name`` of ``scene`` into ``folder``; return its frames' true times.

    The table has columns ``camera, frame, field, t``: ``frame`` is the index in the
    written video (−1 for a dropped frame), ``field`` 0 or 1, ``t`` the scene time (s).
    """
    spec = scene.camera(name)
    times = spec.field_times(scene.duration_s)
    traj = scene.trajectory(times.ravel())
    cam = Camera(spec.resolution[::-1], spec.effects, scene.seed, spec.name)
    background = scene_background(scene, spec)
    lossy = spec.effect(LossyCodec)
    fourcc = lossy.codec if lossy else ("FFV1" if scene.video == "ffv1" else None)
    sink = _Sink(
        folder / video_name(scene, spec),
        fourcc,
        spec.frame_rate_hz,
        spec.resolution,
        lossy.bitrate_kbps if lossy else None,
    )
    dropped = cam.dropped(len(times))
    n_f = times.shape[1]
    try:
        for k in iterate(range(len(times)), len(times), f"render {name}", "frame", show=progress):
            frame = cam.frame(
                [scene_discs(scene, spec, traj, k * n_f + j) for j in range(n_f)], background
            )
            if not dropped[k]:
                sink.write(frame)
    finally:
        sink.close()
    written = np.where(dropped, -1, np.cumsum(~dropped) - 1)
    table = {
        "camera": name,
        "frame": np.repeat(written, n_f),
        "field": np.tile(np.arange(n_f), len(times)),
        "t": times.ravel(),
    }
    if cam.shake is not None:  # the image's shift in each frame, for the truth in pixels
        shifts = np.repeat(np.asarray(cam.shifts, float).reshape(-1, 2), n_f, axis=0)
        table |= {"shake_dx_px": shifts[:, 0], "shake_dy_px": shifts[:, 1]}
    return pd.DataFrame(table)


def _publishable(folder: Path) -> None:
    """Give the folder and its files the permissions the umask allows (temporary files
    are created private)."""
    umask = os.umask(0)
    os.umask(umask)
    for p in [folder, *folder.rglob("*")]:
        p.chmod((0o777 if p.is_dir() else 0o666) & ~umask)


def is_simulated_folder(path: Path) -> bool:
    """True for a folder holding what :func:`simulate` writes (so --force may replace it)."""
    return path.is_dir() and (path / TRUTH_FILE).is_file() and (path / EXPERIMENT_FILE).is_file()


def truth_values(scene: Scene) -> dict:
    """What a fit of this scene's experiment should find, as the scene sets it: λ, γ and,
    for the contact model's motions, μf, ξL, ξS (2δ/(a1 + a2)), ΦL, θ0 and β0 in degrees
    (β0 as the scene gives it; reports fold it as the fits do), the closure; for an
    inverted pair ξ0 = 2·gap0/(a1 + a2).  Written to ``truth.json``."""
    motion = scene.motion
    out: dict = {"motion": type(motion).__name__}
    if scene.light is not None:
        out["lambda"], out["gamma"] = scene.pair_scales.lam, scene.pair_scales.gamma
    if isinstance(motion, (ContactPath, EncounterPath)):
        params = scene.contact_params()
        out.update(
            mu_f=params.mu_f,
            xi_L=params.xi_L,
            xi_S=params.xi_S,
            phi_L_deg=None if params.phi_L is None else math.degrees(params.phi_L),
            beta0_deg=motion.beta0_deg,
            closure=motion.closure,
        )
        if isinstance(motion, ContactPath):
            out["theta0_deg"] = motion.theta0_deg
    if isinstance(motion, InvertedPairFall):
        out["xi0"] = scene.pair_scales.to_xi(motion.gap0_m)
    return out


def simulate(scene: Scene, out: str | Path, force: bool = False, progress: bool = False) -> Path:
    """Write the experiment folder of ``scene`` to ``out``; return its path."""
    out = Path(out)
    if out.exists() and not force:
        raise ValueError(f"{out} exists; choose another -o or pass --force to replace it")
    if out.exists() and not is_simulated_folder(out):
        raise ValueError(
            f"{out} is not a folder `sedtrack simulate` wrote (no truth.csv and "
            "experiment.toml in it); --force replaces only such folders"
        )
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        frames = pd.concat(
            [render_camera(scene, c.name, tmp, progress) for c in scene.cameras], ignore_index=True
        )
        truth = truth_table(scene, np.unique(frames.t.to_numpy()))
        io.write_csv(tmp / TRUTH_FILE, to_disk(truth))
        io.write_csv(tmp / TRUTH_FRAMES_FILE, to_disk(TRUTH_FRAMES.validate(frames)))
        io.write_json(tmp / TRUTH_VALUES_FILE, truth_values(scene))
        if scene.calibration is not None:
            cameras = {c.name: c for c in scene.cameras}
            write_calibration_folder(
                scene.calibration, cameras, tmp / CALIBRATION_FOLDER, scene.seed
            )
        write_experiment(tmp, experiment_from_scene(scene))
        _publishable(tmp)
        if out.exists():
            old = out.with_name(f".{out.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            out.rename(old)
            tmp.rename(out)
            shutil.rmtree(old)
        else:
            tmp.rename(out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out
