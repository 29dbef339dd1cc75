"""The real steps on the committed sample folders: the chain composes, units and times agree.

These are integration tests of tracking + estimators + reports through the batch
runner; the accuracy of each part is tested in its own room.  Here the numbers only
check that the pieces are joined correctly (a wrong scale, time offset or frame would
be off by far more than the tolerances).
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sedtrack.files.columns import read_table
from sedtrack.files.names import EXPERIMENT_REPORT, PAIR_TABLE
from sedtrack.files.schema import PAIR
from sedtrack.pipeline.batch import run_batch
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
    return float(read_table(SAMPLES / name / "truth.csv")["xi"].iloc[0])


def test_plane_step_recovers_the_sample_roughness(tmp_path):
    member, outdir = run_one("plane_fall", tmp_path)
    PAIR.validate(read_table(outdir / PAIR_TABLE))
    estimates = json.loads((outdir / "roughness.json").read_text())["estimates"]
    assert {e["method"] for e in estimates} >= {"eq. (3.1) crossing times"}
    # truth.csv's xi is gap/a for a plane fall: δ0/a at rest.  The exact whole-track
    # estimator recovers δ0 within 2% on clean falls (issue 7's acceptance)
    exact = member.summary["delta0_over_a exact"]
    assert exact == pytest.approx(truth_xi0("plane_fall"), rel=0.02)


#: Why the inverted-pair sample has no usable ξ row now that the estimators honour the flags.
@pytest.mark.slow
def test_inverted_pair_step_recovers_the_sample_separation(tmp_path):
    member, outdir = run_one("inverted_pair", tmp_path)
    assert (outdir / "separation.json").exists()
    assert member.summary["xi0 exact"] == pytest.approx(truth_xi0("inverted_pair"), rel=0.02)


def test_pair_step_tracks_and_reports_the_clean_sample(tmp_path):
    member, outdir = run_one("pair_clean", tmp_path)
    pair = PAIR.validate(read_table(outdir / PAIR_TABLE))
    assert len(pair) == member.summary["rows"] > 100
    # against the synthetic truth: a time or frame mix-up would give degrees and ~0.01
    assert member.summary["rms theta (deg)"] < 0.1  # degrees
    assert member.summary["rms xi"] < 1e-3


def test_trajectory_fits_read_a_pair_table_in_metres():
    from sedtrack.fits.records import Skipped
    from sedtrack.pipeline.steps import trajectory_fits
    from tests.fitting.trajectory_scenes import FIGURE13

    dx, dz, xi, theta = FIGURE13.data(seed=1)
    a1 = 3.18e-3
    n = dx.size
    zeros = np.zeros(n)
    pair = PAIR.validate(
        pd.DataFrame(
            {
                "t": np.arange(n) / 30.0,
                "x1": dx * a1,
                "y1": zeros,
                "z1": dz * a1,
                "x2": zeros,
                "y2": zeros,
                "z2": zeros,
                "theta": theta,
                "gap": xi * a1,
                "xi": xi,
                "phi1": zeros,
                "phi2": zeros,
                "quality": np.full(n, 8, dtype=np.int64),
            }
        )
    )  # CONTACT: usable
    (_, off), (_, sep) = trajectory_fits(pair, FIGURE13.params.lam, FIGURE13.params.gamma)
    assert abs(off["offset"].value - FIGURE13.offset) < 0.01
    _, xi90 = FIGURE13.truth()
    assert math.exp(sep["ln_xi90"].value) == pytest.approx(xi90, rel=0.02)
    # no upstream points: skipped with the reason and what to record, not an exception
    # and not a failure (this record does not reach there)
    (_, skipped), _ = trajectory_fits(pair[pair.theta > 1.0], 1.0, 0.02)
    assert isinstance(skipped, Skipped)
    assert skipped.reason.startswith("only 0 upstream points")
    assert "record the approach from farther above" in skipped.reason


def pair_encounter_fits():
    from sedtrack.files.experiment import known_values
    from sedtrack.pipeline.steps import trajectory_fits

    folder = SAMPLES / "pair_encounter"
    known = known_values(folder)
    truth = PAIR.validate(read_table(folder / "truth.csv"))  # the pipeline's conventions
    return truth, known, trajectory_fits(truth, known.lam, known.gamma)


def test_trajectory_fits_recover_the_offset_of_a_plane_of_motion_off_the_side_view():
    from sedtrack.fits.trajectory import relative_position

    truth, known, ((_, off), (_, sep)) = pair_encounter_fits()
    # the sample's scene: Δŷ0 = 0.5, plane of motion at azimuth ψ = 20°, the model's x along
    # -e (motion.EncounterPath).  The measured Δx̂ is the model's, checked against the world
    # centres independently of θ: r1 - r2 = -Δx̂ e (a1 + a2)/2, to rounding
    half = (known.radius1_m + known.radius2_m) / 2
    psi = math.radians(20.0)
    dx, dz = relative_position(truth)
    np.testing.assert_allclose(truth.x1 - truth.x2, -math.cos(psi) * dx * half, atol=1e-12)
    np.testing.assert_allclose(truth.y1 - truth.y2, -math.sin(psi) * dx * half, atol=1e-12)
    np.testing.assert_allclose(truth.z1 - truth.z2, dz * half, atol=1e-12)
    assert off.converged, off.warnings
    assert abs(off["offset"].value - 0.5) < 0.01  # issue 8: Δŷ0 within 0.01
    # the truth has no noise: the free separation fits it to far below a pixel (1/3000 m
    # = 0.1 mean radius); the residue is the model's interpolation and tolerances
    assert sep.converged, sep.warnings
    assert math.sqrt(sep.chisqr / sep.ndata) * 1e-3 < 1e-3  # rms of Δx̂ (σ = 1e-3)


def test_a_fit_on_a_bound_is_not_put_into_the_summary_as_converged():
    from sedtrack.pipeline.steps import fit_status, trajectory_fits

    truth, known, ((_, off), _) = pair_encounter_fits()
    assert fit_status(off) == "converged"
    # mirrored (the old sign error): no Δŷ0 ≥ 0 fits the approach, the offset ends on its
    # lower bound; pair_step copies only "converged" values into the summary
    mirrored = truth.assign(theta=-truth.theta)
    (_, bad), _ = trajectory_fits(mirrored, known.lam, known.gamma)
    assert not isinstance(bad, str)
    assert bad.at_bound == ("offset",) and not bad.converged
    assert fit_status(bad) == "at bound: offset"
    assert fit_status("only 0 upstream points") == "failed: only 0 upstream points"


def test_roughness_command_and_step_agree_on_the_same_folder(tmp_path, capsys):
    # review D3: `sedtrack run` and `sedtrack roughness` run one workflow
    # (sedtrack.estimators.workflow): same methods, same defaults, the same numbers
    from sedtrack.cli import main

    member, outdir = run_one("plane_fall", tmp_path / "run")
    assert (
        main(
            [
                "roughness",
                str(SAMPLES / "plane_fall"),
                "--pair",
                str(outdir / PAIR_TABLE),
                "-o",
                str(tmp_path / "cli"),
            ]
        )
        == 0
    )
    written = capsys.readouterr().out.strip().splitlines()[-1]
    assert written.startswith("written ")
    cli = json.loads(Path(written.removeprefix("written ")).read_text())
    step = json.loads((outdir / "roughness.json").read_text())
    # every method runs on this folder, and each gives the step's number exactly
    methods = {e["method_name"]: e for e in cli["estimates"]}
    assert set(methods) == {"paper", "lubrication", "exact"}
    for method, e in methods.items():
        assert member.summary[f"{e['quantity']} {method}"] == e["value"]
    assert cli["estimates"] == step["estimates"]
    # the same inputs and defaults (ξ1, ξ2, noise, t0, σ_t0, rows dropped), bar the path
    assert {k: v for k, v in cli["inputs"].items() if k != "pair_table"} == step["inputs"]
    assert member.summary["rows dropped"] == cli["inputs"]["rows_dropped"]


def test_separation_command_and_step_agree_on_a_synthetic_pair_table(tmp_path, capsys, monkeypatch):
    # D3 for the inverted pair: the step on a pair table already in place (tracking
    # replaced by a no-op), with a MISSING row and a FIT-flagged wild row that both paths
    # must drop
    from sedtrack.cli import main
    from sedtrack.estimators import falls
    from sedtrack.files.experiment import ExperimentSphere, write_experiment
    from sedtrack.files.quality import Quality
    from sedtrack.pipeline import steps
    from tests.estimators.conftest import (
        GAMMA,
        PX_M,
        RADIUS_M,
        RHO_HEAVY,
        RHO_LIGHT,
        U0_M_S,
        pair_track,
    )
    from tests.estimators.test_commands import _experiment

    folder, outdir = tmp_path / "inverted-01", tmp_path / "out"
    write_experiment(
        folder,
        _experiment(
            "inverted-pair",
            (ExperimentSphere(1, RADIUS_M, RHO_HEAVY), ExperimentSphere(2, RADIUS_M, RHO_LIGHT)),
            5.0,
        ),
    )
    t, xi = pair_track(
        0.0057,
        falls.pair_exact(1.0, GAMMA),
        falls.pair_rate(1.0, GAMMA, U0_M_S, RADIUS_M),
        noise=0.05 * PX_M / RADIUS_M,
        seed=5,
    )
    table = falls.inverted_pair_table(t, xi, RADIUS_M, RADIUS_M)
    table.loc[80, ["xi", "quality"]] = [math.nan, int(Quality.MISSING)]
    table.loc[90, ["xi", "quality"]] = [0.9, int(Quality.FIT)]
    outdir.mkdir()
    table.to_csv(outdir / PAIR_TABLE, index=False)
    monkeypatch.setattr(steps, "track_into", lambda folder, outdir, settings: {"warnings": []})
    summary = steps.inverted_pair_step(folder, outdir, {})
    assert (
        main(
            [
                "separation",
                str(folder),
                "--pair",
                str(outdir / PAIR_TABLE),
                "-o",
                str(tmp_path / "cli"),
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out.strip().splitlines()
    written = printed[-1]
    cli = json.loads(Path(written.removeprefix("written ")).read_text())
    step = json.loads((outdir / "separation.json").read_text())
    assert {e["method_name"] for e in cli["estimates"]} == {"paper", "leading", "exact"}
    for e in cli["estimates"]:
        assert summary[f"xi0 {e['method_name']}"] == e["value"]
    assert cli["estimates"] == step["estimates"]
    assert {k: v for k, v in cli["inputs"].items() if k != "pair_table"} == step["inputs"]
    assert summary["rows dropped"] == cli["inputs"]["rows_dropped"] == 2
    # the command prints, and the step's report warns, the same line about those rows
    rows = f"{cli['inputs']['rows_used']} rows used, 2 dropped (unusable quality flags or no value)"
    assert rows in printed
    assert html.escape(rows) in (outdir / EXPERIMENT_REPORT).read_text()
    # the exact law on an exact fall: ξ0 within 2% (issue 7's acceptance)
    assert summary["xi0 exact"] == pytest.approx(0.0057, rel=0.02)


def test_inverted_pair_step_measures_theta_at_inversion_on_a_rolled_sample(tmp_path):
    # inverted_theta38: figure 4's pair rolled to 38° (cameras turning with the vessel),
    # ξ0 = 0.033385; tracked at 3400 px/m (0.29 mm/px, a radius of 10.8 px)
    member, outdir = run_one("inverted_theta38", tmp_path)
    # θ from the tracked centres (the acute angle: identities do not matter); x and z
    # swapped would give 52°, not 38° ± 0.2° (centres good to ~0.05 px over the 22 px
    # between them: 0.13° a frame, ~0.06° for the median of five)
    assert member.summary["theta at inversion (deg)"] == pytest.approx(38.0, abs=0.2)
    # the exact whole-track fit at this resolution: within 2% (issue 7's acceptance)
    assert member.summary["xi0 exact"] == pytest.approx(truth_xi0("inverted_theta38"), rel=0.02)
