"""``sedtrack simulate SCENE.toml -o DIR``: a synthetic experiment folder with its truth.

What it writes is :func:`sedtrack.scenes.simulate.simulate`'s: ``experiment.toml``, one
video per camera, ``truth.csv`` and ``truth_frames.csv``.  An existing folder is refused
unless ``--force``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sedtrack.cli.options import add_force, add_output, examples

EXAMPLES = examples(
    "simulate",
    "sedtrack simulate data_samples/pair_contact.toml -o my_pair",
    "sedtrack simulate data_samples/pair_contact.toml -o my_pair --force   # replace it",
)


def register(subparsers) -> None:
    """Add ``sedtrack simulate``."""
    p = subparsers.add_parser(
        "simulate",
        help="render a scene file into an experiment folder with its truth",
        description=__doc__.split("\n\n")[0] + "\n\nThe scene file format is described in "
        "sedtrack.scenes.scene and docs/files.md; data_samples/*.toml are complete examples.",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scene", type=Path, help="scene file (TOML, SI units)")
    add_output(p, "experiment folder to create", required=True, metavar="DIR")
    add_force(p, "replace an existing folder")
    p.set_defaults(func=_run)


def _run(args) -> int:
    import time

    from sedtrack.scenes.scene import read_scene
    from sedtrack.scenes.simulate import simulate

    start = time.perf_counter()
    out = simulate(read_scene(args.scene), args.output, args.force, progress=True)
    print(f"sedtrack simulate: wrote {out} in {time.perf_counter() - start:.1f} s")
    return 0
