"""The real steps on the committed sample folders: the chain composes, units and times agree.

These are integration tests of tracking + estimators + reports through the batch
runner; the accuracy of each part is tested in its own room.  Here the numbers only
check that the pieces are joined correctly (a wrong scale, time offset or frame would
be off by far more than the tolerances).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sedtrack.batch import PAIR_TABLE, run_batch
from sedtrack.report import EXPERIMENT_REPORT
from sedtrack.schema import PAIR
from tests.test_report import parse

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"


def run_one(name: str, out: Path):
    res = run_batch(SAMPLES / name, out, jobs=1)
    (member,) = res.members
    assert member.status == "ran", member.reason
    page = (Path(member.outdir) / EXPERIMENT_REPORT).read_text()
    checker = parse(page)
    assert any(v.startswith("data:image/png;base64,") for k, v in checker.attrs if k == "src")
    return member, Path(member.outdir)


def truth_xi0(name: str) -> float:
    return float(pd.read_csv(SAMPLES / name / "truth.csv")["xi"].iloc[0])


def test_plane_step_recovers_the_sample_roughness(tmp_path):
    member, outdir = run_one("plane_fall", tmp_path)
    PAIR.validate(pd.read_csv(outdir / PAIR_TABLE))
    estimates = json.loads((outdir / "roughness.json").read_text())["estimates"]
    assert {e["method"] for e in estimates} >= {"eq. (3.1) crossing times"}
    # truth.csv's xi is gap/a for a plane fall: δ0/a at rest.  The exact whole-track
    # estimator recovers δ0 within 2% on clean falls (issue 7's acceptance)
    exact = member.summary["delta0_over_a exact fit"]
    assert exact == pytest.approx(truth_xi0("plane_fall"), rel=0.02)


def test_inverted_pair_step_recovers_the_sample_separation(tmp_path):
    member, outdir = run_one("inverted_pair", tmp_path)
    assert (outdir / "separation.json").exists()
    assert member.summary["xi0 exact fit"] == pytest.approx(truth_xi0("inverted_pair"), rel=0.02)


def test_pair_step_tracks_and_reports_the_clean_sample(tmp_path):
    member, outdir = run_one("pair_clean", tmp_path)
    pair = PAIR.validate(pd.read_csv(outdir / PAIR_TABLE))
    assert len(pair) == member.summary["rows"] > 100
    # against the synthetic truth: a time or frame mix-up would give degrees and ~0.01
    assert member.summary["rms theta (deg)"] < 0.1  # degrees
    assert member.summary["rms xi"] < 1e-3


def test_trajectory_fits_read_a_pair_table_in_metres():
    from sedtrack.steps import trajectory_fits
    from tests.fitting.trajectory_scenes import FIGURE13

    dx, dz, xi, theta = FIGURE13.data(seed=1)
    a1 = a2 = 3.18e-3
    n = dx.size
    zeros = np.zeros(n)
    pair = PAIR.validate(pd.DataFrame({
        "t": np.arange(n) / 30.0, "x1": dx * a1, "y1": zeros, "z1": dz * a1, "x2": zeros,
        "y2": zeros, "z2": zeros, "theta": theta, "gap": xi * a1, "xi": xi, "phi1": zeros,
        "phi2": zeros, "quality": np.full(n, 8, dtype=np.int64)}))  # CONTACT: usable
    (_, off), (_, sep) = trajectory_fits(pair, a1, a2, FIGURE13.params.lam,
                                         FIGURE13.params.gamma)
    assert abs(off["offset"].value - FIGURE13.offset) < 0.01
    _, xi90 = FIGURE13.truth()
    assert math.exp(sep["ln_xi90"].value) == pytest.approx(xi90, rel=0.02)
    # no upstream points: the reason, not an exception
    (_, reason), _ = trajectory_fits(pair[pair.theta > 1.0], a1, a2, 1.0, 0.02)
    assert reason.startswith("only 0 upstream points")
