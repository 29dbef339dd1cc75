"""``python -m tests.batch.killable ROOT OUT LOG HOLD``: a batch for the kill test to kill.

It runs :func:`tests.batch.steps.echo_step` on one worker, one folder at a time, with
the settings the test restarts with, so the restart can find the finished folders'
stamps current.
"""

import sys

from sedtrack.pipeline.batch import run_batch
from tests.batch.steps import echo_step

if __name__ == "__main__":
    root, out, log, hold = sys.argv[1:]
    result = run_batch(
        root, out, steps={"pair": echo_step}, settings={"log": log, "hold": hold}, jobs=1
    )
    sys.exit(1 if result.failed else 0)
