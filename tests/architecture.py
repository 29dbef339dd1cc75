"""The import contracts of pyproject.toml (docs/architecture.md), checked by import-linter.

The theory lives in the folder ``model/`` and is installed as ``sedtrack.model``; import-linter
reads packages from the file system, and ``sedtrack/model`` is a link to ``model/``, so plain
``lint-imports`` in the repository sees the installed layout.  ``make lint`` runs it;
tests/test_architecture.py runs the same check on a copy with a planted reverse import, which
must fail.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def installed_layout(repo: Path, dest: Path) -> Path:
    """Copy ``repo``'s ``sedtrack/`` to ``dest/sedtrack``, the link ``sedtrack/model``
    copied as the folder it points to (so a planted import changes only the copy)."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    shutil.copytree(repo / "sedtrack", dest / "sedtrack", ignore=ignore)
    return dest


def lint_imports(tree: Path, config: Path = REPO / "pyproject.toml") -> subprocess.CompletedProcess:
    """Run import-linter's ``lint-imports`` on the package tree ``tree`` with ``config``."""
    exe = Path(sys.executable).with_name("lint-imports")
    env = {**os.environ, "PYTHONPATH": str(tree)}
    return subprocess.run(
        [str(exe), str(config), "--no-cache"],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )


def main() -> int:
    """Check the repository's own code; print import-linter's report; its exit status."""
    result = lint_imports(REPO)
    print(result.stdout, end="")
    print(result.stderr, end="", file=sys.stderr)
    return result.returncode


if __name__ == "__main__":
    sys.exit(main())
