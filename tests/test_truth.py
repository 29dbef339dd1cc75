"""Truth beside the fit, in the same fold (sedtrack/reporting/truth.py)."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from sedtrack.files.columns import read_table
from sedtrack.fits.engine import Estimate, FitResult, FitSettings
from sedtrack.reporting.pair import write_pair_report
from sedtrack.reporting.truth import fold_text, truth_beside_fit
from tests.conftest import REPO

TRUTH = {"beta0_deg": 0.0, "mu_f": 0.15, "xi_L": 0.06, "xi_S": 0.012, "phi_L_deg": 45.0}


def fit(beta0_deg, half_deg=0.3, mu_f=(0.15, 0.01), xi_L=(0.061, 0.002)) -> FitResult:
    """A converged fit (b) with these values and symmetric intervals (β0 in radians)."""
    b, h = math.radians(beta0_deg), math.radians(half_deg)

    def est(name, v, d):
        return Estimate(name, v, d, v - d, v + d, False, "covariance")

    return FitResult(
        estimates=(est("beta0", b, h), est("mu_f", *mu_f), est("xi_L", *xi_L)),
        correlations=pd.DataFrame(),
        converged=True,
        message="",
        chisqr=1.0,
        redchi=1.0,
        ndata=100,
        nvarys=3,
        nfev=10,
        settings=FitSettings(),
    )


def rows(table):
    return {r["quantity"]: r for r in table.to_dict("records")}


def test_beta0_zero_found_one_period_away_is_inside():
    # the case: truth 0°, the fit reads −44.99°, the same start one ΦL away
    t = rows(truth_beside_fit(fit(-44.99), TRUTH, {"phi_L": 45.0, "xi_S": 0.012}))
    assert t["β0"]["truth"] == 0.0 and t["β0"]["fit"] == pytest.approx(-44.99)
    assert t["β0"]["truth inside"] == "yes"
    assert t["μf"]["truth inside"] == "yes" and t["ξL"]["truth inside"] == "yes"
    assert t["ΦL (held: fit settings)"]["truth inside"] == "same"


def test_beta0_plus_12_is_shown_folded_and_judged_there():
    truth = {**TRUTH, "beta0_deg": 12.0}  # a scene may give any β0: it is 12° − 45° = −33°
    t = rows(truth_beside_fit(fit(-33.1), truth, {"phi_L": 45.0}))["β0"]
    assert t["truth"] == pytest.approx(-33.0) and t["truth inside"] == "yes"
    assert t["lower"] == pytest.approx(-33.4) and t["upper"] == pytest.approx(-32.8)
    wrong = rows(truth_beside_fit(fit(-20.0), truth, {"phi_L": 45.0}))["β0"]
    assert wrong["truth inside"] == "no"  # the check can fail
    # a fit reported outside the fold (+12.2°, as an unfolded fit might) is folded too
    same = rows(truth_beside_fit(fit(12.2), truth, {"phi_L": 45.0}))["β0"]
    assert same["fit"] == pytest.approx(-32.8) and same["truth inside"] == "yes"


def test_the_fold_is_explained_in_words():
    text = fold_text(45.0)
    assert "(−ΦL, 0] = (−45°, 0°]" in text and "figure 3" in text and "same start" in text


def test_a_truth_that_knows_none_of_the_quantities_adds_nothing():
    assert truth_beside_fit(fit(-10), {"xi0": 0.02}) is None


@pytest.mark.parametrize("beta0_deg", [0.0, 12.0])
def test_the_pair_report_shows_truth_and_fit_side_by_side(tmp_path, beta0_deg):
    pair = read_table(REPO / "data_samples" / "pair_contact" / "truth.csv")
    truth = {**TRUTH, "beta0_deg": beta0_deg}
    folded = -33.0 if beta0_deg else 0.0
    summary = write_pair_report(
        tmp_path / "report.html",
        "Pair",
        pair,
        3.18e-3,
        fits=[("fit (b)", fit(folded - 0.05))],
        truth_values=truth,
        held={"phi_L": 45.0, "xi_S": 0.012},
    )
    page = (tmp_path / "report.html").read_text()
    assert "truth (the scene" in page and "beside the fit" in page
    assert "(−ΦL, 0] = (−45°, 0°]" in page
    assert summary["beta0 truth (deg)"] == pytest.approx(folded)
    assert summary["beta0 truth inside"] == "yes"


@pytest.mark.slow
def test_the_demo_report_of_pair_contact_has_its_truth_beside_fit_b(demo_output):
    page = (demo_output / "pair_contact" / "report.html").read_text()
    assert "beside the fit" in page and "(−ΦL, 0] = (−45°, 0°]" in page
    summary = pd.read_json(demo_output / "pair_contact" / "summary.json", typ="series")
    assert summary["beta0 truth (deg)"] == 0.0
    assert summary["beta0 truth inside"] in ("yes", "no")  # judged (its value: the fits' job)


@pytest.mark.slow
def test_a_scene_with_beta0_plus_12_reports_its_truth_folded(tmp_path):
    from sedtrack.cli import main

    scene = tmp_path / "b12.toml"
    text = (REPO / "data_samples" / "pair_contact.toml").read_text()
    scene.write_text(text.replace("beta0_deg = 0.0", "beta0_deg = 12.0"))
    root = tmp_path / "root"
    assert main(["simulate", str(scene), "-o", str(root / "pair_contact")]) == 0
    # the samples' fit settings without fit (c), which needs inverted pairs this root lacks
    fit = (REPO / "data_samples" / "fit.toml").read_text()
    (root / "fit.toml").write_text(fit[: fit.index("[separations]")])
    assert main(["run", str(root), "-o", str(tmp_path / "out")]) == 0
    summary = pd.read_json(tmp_path / "out" / "pair_contact" / "summary.json", typ="series")
    assert summary["beta0 truth (deg)"] == pytest.approx(-33.0)
    page = (tmp_path / "out" / "pair_contact" / "report.html").read_text()
    assert "(−ΦL, 0] = (−45°, 0°]" in page


def test_truth_json_holds_the_scene_values_and_the_samples_are_current():
    import json

    from sedtrack.scenes.scene import read_scene
    from sedtrack.scenes.simulate import truth_values

    v = truth_values(read_scene(REPO / "data_samples" / "pair_contact.toml"))
    # the scene file's own numbers: ξL = δL/a = 1.908e-4/3.18e-3, ΦL = spacing_deg
    assert v["beta0_deg"] == 0.0 and v["mu_f"] == 0.15 and v["phi_L_deg"] == pytest.approx(45.0)
    assert v["xi_L"] == pytest.approx(1.908e-4 / 3.18e-3, rel=1e-12)
    for toml in sorted((REPO / "data_samples").glob("*.toml")):
        if toml.name == "fit.toml":
            continue
        committed = json.loads((toml.with_suffix("") / "truth.json").read_text())
        assert committed == pytest.approx(truth_values(read_scene(toml))), toml.name
