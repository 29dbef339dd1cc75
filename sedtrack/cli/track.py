"""``sedtrack track DIR``: side and top video in, tracks and pair tables out.

Options: ``-o OUT``, ``--overlay``, ``--force``, ``--scale-from-radius``,
``--allow-outside``.  DIR is an experiment folder (``experiment.toml`` beside ``side.*``
and ``top.*``) or a folder holding such folders at any depth, found as ``sedtrack run``
finds them and each tracked in turn; one folder's failure is reported and does not stop
the others (the exit status is then 1): its reason is written to its ``track.json``
(``failed``, ``stage``, ``reason``) and listed again at the end.  Outputs go to
``DIR/sedtrack/`` or, with ``-o OUT``, to ``OUT/<folder relative to DIR>/``
(``OUT/<folder name>/`` for DIR itself): ``tracks.csv``, ``pair.csv``, ``track.json``
and, with ``--overlay``, ``overlay_side.mp4`` and ``overlay_top.mp4``.  An OUT that
would write among an experiment's inputs is refused, as ``sedtrack run`` refuses it;
only files sedtrack wrote are replaced, and one writer at a time holds each output
folder.  A folder whose outputs are current is skipped.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from sedtrack.cli.options import add_accuracy, add_force, add_output, examples
from sedtrack.files.accuracy import describe

EXAMPLES = examples(
    "track",
    "sedtrack track data_samples/pair_clean -o tracked",
    "sedtrack track data_samples -o tracked --overlay   # every folder, annotated videos",
)


def experiment_folders(root: Path) -> list[Path]:
    """The experiment folders under ``root``
    (:func:`sedtrack.pipeline.folders.find_experiments`)."""
    from sedtrack.pipeline.folders import find_experiments

    found = find_experiments(root)
    if not found:
        raise ValueError(
            f"{root}: neither an experiment folder nor a folder of them (no experiment.toml)"
        )
    return found


def run(args) -> int:
    """Track every experiment folder under ``args.dir``; a closing summary of what failed."""
    from sedtrack.calibration.positions import FolderCalibration
    from sedtrack.files import accuracy, outputs
    from sedtrack.files.names import POSITIONS_TABLE
    from sedtrack.files.progress import Progress, closing_summary
    from sedtrack.pipeline.folders import plan_outputs
    from sedtrack.tracking.run import track_folder

    root = Path(args.dir).resolve()
    out = Path(args.output).resolve() if args.output else None
    plan = plan_outputs(experiment_folders(root), root, out)
    outcomes = []
    calibration = FolderCalibration()
    with Progress(len(plan), "sedtrack track", "folder") as progress:
        for folder, dest in plan.items():
            start = time.perf_counter()
            try:
                summary = track_folder(
                    folder,
                    overlay=args.overlay,
                    # one folder: its frames' progress; several: the folders'
                    progress=True if len(plan) == 1 else None,
                    force=args.force,
                    scale_from_radius=args.scale_from_radius,
                    allow_outside=args.allow_outside,
                    dest=dest,
                    pair_hook=calibration,
                    background=accuracy.tracking_background(args.accuracy),
                )
                with outputs.folder_lock(dest):  # replacing only a positions.csv of sedtrack's
                    outputs.write_owned(
                        dest,
                        POSITIONS_TABLE,
                        lambda path, f=folder, d=dest: calibration.write_positions(f, d, path),
                    )
            except (OSError, ValueError) as err:  # bad input, a file, a failed tracking
                outcomes.append((str(folder), "failed", str(err)))
                progress.done(str(folder), "failed", str(err), time.perf_counter() - start)
                continue
            except Exception as err:  # no exception from one folder ends the others
                why = f"internal error ({type(err).__name__}: {err}); please report it"
                outcomes.append((str(folder), "failed", why))
                progress.done(str(folder), "failed", why, time.perf_counter() - start)
                continue
            for warning in summary["warnings"]:
                print(f"sedtrack track: warning: {folder}: {warning}", file=sys.stderr)
            if summary.get("kept"):
                kept = ", ".join(summary["kept"])
                print(
                    f"sedtrack track: note: {dest}: left alone (changed): {kept}", file=sys.stderr
                )
            state = "skipped" if summary.get("skipped") else "tracked"
            flags = ", ".join(f"{k} {v}" for k, v in summary.get("flags", {}).items()) or "none"
            outcomes.append((str(folder), state, ""))
            progress.done(
                str(folder),
                state,
                ("outputs current; " if state == "skipped" else "")
                + f"-> {dest}; flagged rows: {flags}",
                time.perf_counter() - start,
            )
    report = closing_summary("sedtrack track", outcomes)
    failed = any(s == "failed" for _, s, _ in outcomes)
    print(report, file=sys.stderr if failed else sys.stdout)
    return 1 if failed else 0


def register(subparsers) -> None:
    """Add the ``track`` subcommand."""
    p = subparsers.add_parser(
        "track",
        help="track both spheres in side and top video",
        description=__doc__,
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("dir", help="experiment folder, or a folder of experiment folders")
    add_output(p, "write to OUT/<folder relative to DIR>/ instead of <folder>/sedtrack/")
    p.add_argument(
        "--overlay",
        action="store_true",
        help="also write annotated videos (fitted circles, identities, flags)",
    )
    add_force(p, "redo folders whose outputs are current")
    p.add_argument(
        "--allow-outside",
        action="store_true",
        help="let cameras.*.file name a video outside its experiment folder",
    )
    p.add_argument(
        "--scale-from-radius",
        action="store_true",
        help="calibrate each camera's scale from the fitted and the known radii "
        "instead of experiment.toml's scale_px_per_m",
    )
    add_accuracy(p, describe("tracking"))
    p.set_defaults(func=run)
