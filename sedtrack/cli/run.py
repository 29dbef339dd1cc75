"""``sedtrack run``: every experiment folder under a root, then the batch report."""

from __future__ import annotations

import argparse
import sys
from contextlib import nullcontext
from pathlib import Path

from sedtrack.cli.options import add_accuracy, add_force, add_jobs, add_output, examples
from sedtrack.files.accuracy import describe
from sedtrack.files.names import (
    BATCH_REPORT,
    BATCH_SUMMARY_CSV,
    FIT_FILE,
    LOCK_FILE,
    MANIFEST_FILE,
)

DESCRIPTION = f"""\
Find every experiment folder under ROOT (a folder holding experiment.toml), run the
step its `kind` names, then the batch step, and print a summary table:
  pair           track both spheres; the pair table; figure 13's fits (Δŷ0, ξ at 90°);
                 figure 14's fit (b): β0, μf, ξL from the rotations; the report
  plane          track; roughness δ0/a by eq. (3.1) and whole-track fits
  inverted-pair  track; nominal separation ξ0 by eq. (3.2) and whole-track fits;
                 θ at inversion (the line of centres from the vertical just before t0)
The batch step writes the batch report: every folder, figure 15's fit (c) (ξL, μf from
ξ0 against θ at inversion over the inverted pairs, through eq. (5.1)), ξ against θ over
the pair runs, provenance.

Fits (b) and (c) need what no single run can fit and experiment.toml does not hold:
ξS, ΦL and the closure.  They come from ROOT/{FIT_FILE} (or --fit-settings FILE); without
it, or without a fit's section, that fit is skipped and the reports say why:
  schema_version = 1
  [contact]                # held fixed by fits (b) and (c)
  xi_S = 0.0057            # small bumps, 2 δS/(a1 + a2)
  phi_L_deg = 29.0         # angle between neighbouring large bumps
  closure = "paper"        # or "consistent" (default)
  [rotations]              # fit (b), in each pair folder
  contact_xi = 0.045       # first contact (θ0): first usable row with ξ ≤ this
  sigma_deg = 0.1          # rotation noise; mu_f_start, xi_L_start, beta0_starts, folders,
                           # profile = ["beta0"] (profile-likelihood intervals),
                           # errors = "ar1" (frame-to-frame correlated) or "white"
  [separations]            # fit (c), in the batch step
  free = ["xi_L", "mu_f"]  # of xi_L, xi_S, mu_f, phi_L
  xi_L = 0.036             # starts (free) or values (fixed)
  mu_f = 0.25              # bin_width_deg, n_theta0, n_beta0, estimator = "exact"
Unknown keys are errors.  Unlike the SI of the scene and experiment files, the gaps
here (xi_S, xi_L, xi_L_start, contact_xi) are ξ = 2δ/(a1 + a2), dimensionless, as the
paper reports them (ξL = 0.036, ξS = 0.0057) and as the model's fits use them: convert a
bump height δ in metres with the pair's radii a1, a2.  A changed [separations] reruns
the batch step, a changed [rotations] the pair folders its folders patterns match (and
the batch step), a changed [contact] both; a rerun pair folder is tracked again.

Outputs go to FOLDER/sedtrack/ for each folder, or with -o OUT to OUT/FOLDER/ (the
folder's path relative to ROOT); the batch report and the summary table
({BATCH_REPORT}, {BATCH_SUMMARY_CSV}) go to OUT/, or ROOT/sedtrack/ without -o.
Inputs are never written to: an OUT that is, contains or lies inside an experiment
folder is refused before anything is written.  sedtrack replaces or removes only the
files it wrote there (its manifest, {MANIFEST_FILE}, lists them); anything else it finds
stays and is named on stderr.  Camera files must lie inside their experiment folder
(--allow-outside lets them lie elsewhere) and be regular files or folders of frames.
Links to folders are followed; one folder reached twice is an error.

One run at a time per output folder: each holds a lock ({LOCK_FILE}) naming its pid
and host, and a second run on the same outputs is refused, naming them.

Resumable: each finished step leaves a stamp with the hashes of its inputs, its
settings, the sedtrack version and its outputs; a rerun skips the folders whose stamp
is current and whose outputs are in place, unchanged, and redoes the rest (a changed
video, a new sedtrack, a deleted output).  The batch step is redone whenever any
folder's inputs or results changed.  A run that is stopped (Ctrl-C: exit status 130)
or killed leaves no half-written output and ends its worker processes: rerun the
same command to finish it.

One folder's failure never stops the others.  The exit status is 0 when every folder
and the batch step succeeded, 1 when any failed (the table says which and why).

On a Dask cluster: sedtrack run lab/2026-12 --scheduler tcp://10.0.0.5:8786
"""

EXAMPLES = examples(
    "run",
    "sedtrack run data_samples -o demo          # local process pool, one job per CPU",
    "sedtrack run data_samples -o demo --jobs 2 # a rerun: every current folder skipped",
)


def register(subparsers) -> None:
    """Add ``run`` to the ``sedtrack`` command line."""
    p = subparsers.add_parser(
        "run",
        help="run every experiment folder under ROOT, then the batch report",
        description=DESCRIPTION,
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("root", metavar="ROOT", type=Path, help="folder to search for experiments")
    add_output(p, "output root (default: a sedtrack/ folder inside each experiment)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run on the Dask scheduler at ADDRESS (e.g. tcp://host:8786); "
        "workers must see ROOT and OUT under the same paths; "
        "needs the dask extra",
    )
    add_jobs(p, "worker processes of the local pool (default: one per CPU)")
    p.add_argument(
        "--fit-settings",
        metavar="FILE",
        type=Path,
        default=None,
        help=f"model-fit settings for fits (b) and (c) (default ROOT/{FIT_FILE} when it exists)",
    )
    add_force(p, "redo every step even when its stamp is current")
    p.add_argument(
        "--allow-outside",
        action="store_true",
        help="let cameras.*.file name a video outside its experiment folder (it is hashed "
        "into the stamp like every input)",
    )
    add_accuracy(p, describe("tracking", "fit", "grid") + " (fit c's n_theta0, n_beta0)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the batch; print the summary table; 1 when anything failed."""
    from sedtrack.files.progress import starting

    starting("sedtrack run")  # the pipeline's imports take seconds
    from sedtrack.fits.settings import find_fit_settings
    from sedtrack.pipeline.batch import run_batch, scheduler_executor

    if args.scheduler is not None and args.jobs is not None:
        raise ValueError("--jobs sets the local pool; with --scheduler the cluster decides")
    fit = find_fit_settings(args.root, args.fit_settings)
    where = scheduler_executor(args.scheduler) if args.scheduler else nullcontext(None)
    with where as executor:
        result = run_batch(
            args.root,
            args.output,
            executor=executor,
            jobs=args.jobs,
            force=args.force,
            fit=fit,
            allow_outside=args.allow_outside,
            accuracy=args.accuracy,
        )
    print(result)
    for note in result.notes:
        print(f"sedtrack run: note: {note}", file=sys.stderr)
    for m in result.members:
        for warning in m.summary.get("warnings", ()):
            print(f"sedtrack run: warning: {m.name}: {warning}", file=sys.stderr)
    failed = result.failed
    if failed:
        print(
            f"sedtrack run: {len(failed)} failed: {', '.join(r.name for r in failed)}",
            file=sys.stderr,
        )
    return 1 if failed else 0
