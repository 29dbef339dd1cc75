"""Fixtures shared across the test folders."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def demo_output(tmp_path_factory) -> Path:
    """What ``make demo`` writes: ``sedtrack run data_samples -o OUT`` (once per session;
    several minutes, so only for tests marked slow)."""
    from sedtrack.cli import main

    out = tmp_path_factory.mktemp("demo") / "out"
    assert main(["run", str(REPO / "data_samples"), "-o", str(out)]) == 0
    return out
