"""``python -m tests.batch.command ARGS...``: the ``sedtrack`` command with the ``pair``
step replaced by :func:`tests.batch.steps.env_hold_step`, for the tests that stop it
(Ctrl-C) or run two at once; its exit status is the command's."""

import sys

from sedtrack.cli import main
from sedtrack.pipeline import batch
from tests.batch.steps import env_hold_step

if __name__ == "__main__":
    batch.default_steps = lambda: {"pair": env_hold_step}
    sys.exit(main(sys.argv[1:]))
