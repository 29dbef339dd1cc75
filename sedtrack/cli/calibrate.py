"""``sedtrack calibrate``: cameras from views of a target (sedtrack.calibration.folder)."""

from __future__ import annotations

import argparse

from sedtrack.cli.options import examples

DESCRIPTION = """\
Calibrate the cameras of a calibration folder: FOLDER/calibration.toml names the target
(chessboard, ChArUco board or dot grid), per camera the views of it held in air and one
of it lying in the vessel, and the vessel between camera and spheres (air, a flat wall or
free surface, or a glass cylinder).  Writes FOLDER/cameras.toml: intrinsics, distortion
(the model chosen by the views unless distortion is given), each camera's pose in the
world frame (z up), and the covariance of all of these; and FOLDER/calibration.html:
per camera its residuals as a map, the distortion field, the world axes on the vessel view.

A target not found, a fit that does not converge or a reprojection RMS above
max_rms_px is an error, and no file is written.
"""

EXAMPLES = examples("calibrate", "sedtrack calibrate lab/calibration-2026-12")


def register(subparsers) -> None:
    """Add ``calibrate`` to the ``sedtrack`` command line."""
    p = subparsers.add_parser(
        "calibrate",
        help="camera intrinsics, distortion and pose from views of a target",
        description=DESCRIPTION,
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("folder", help="the calibration folder (holds calibration.toml)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Calibrate and print each camera's result."""
    from sedtrack.calibration.folder import calibrate_folder
    from sedtrack.files.names import CALIBRATION_REPORT
    from sedtrack.reporting.calibration import write_calibration_report

    path, done = calibrate_folder(args.folder)
    report = write_calibration_report(path.parent / CALIBRATION_REPORT, args.folder, done)
    for name, c in done.items():
        intr = c.intrinsics
        fx, fy, cx, cy = intr.K[0, 0], intr.K[1, 1], intr.K[0, 2], intr.K[1, 2]
        s = intr.sigma
        print(
            f"{name}: {len(c.detections)} views, model {intr.model}, RMS {intr.rms_px:.3f} px "
            f"(vessel view {c.world_rms_px:.3f} px); fx {fx:.2f} ± {s[0]:.2f}, "
            f"fy {fy:.2f} ± {s[1]:.2f}, cx {cx:.2f} ± {s[2]:.2f}, cy {cy:.2f} ± {s[3]:.2f} px; "
            f"k1 {intr.dist[0]:.4f} ± {s[4]:.4f}"
        )
        for text in intr.advice():
            print(f"{name}: warning: {text}")
    print(f"wrote {path} and {report}")
    return 0
