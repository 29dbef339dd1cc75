"""Figure 14's fit with frame-to-frame correlated angle errors (AR(1), the default).

Coverage over 40 seeds, before and after: tests/benchmarks/test_rotation_ar1_study.py
(reports/fitting/rotations_ar1.md).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from sedtrack.cli import main
from sedtrack.files.experiment import known_values
from sedtrack.files.schema import load_pair
from sedtrack.fits import contact_fits
from sedtrack.fits.engine import wrap
from sedtrack.fits.records import fit_record
from sedtrack.fits.rotations import fit_rotations
from sedtrack.fits.settings import read_fit_settings
from tests.fitting.rotation_scenes import FIGURE14, FIGURE14_AR1

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"


@pytest.mark.slow
def test_ar1_fit_reports_rho_and_tau_int_of_each_sphere():
    sc = FIGURE14_AR1
    theta, phi1, phi2 = sc.data(seed=0)
    res = fit_rotations(theta, phi1, phi2, sc.noise, sc.fixed, theta0=sc.theta0, beta0_starts=2)
    assert res.converged, res.warnings
    s = res.serial
    assert s.segments == ("phi1", "phi2") and s.n == (60, 60)
    # ρ̂ of 60 points has sampling sd √((1 − ρ²)/n) = 0.092 at ρ = 0.7: within 3 of them
    for rho in s.rho:
        assert rho == pytest.approx(sc.rho, abs=3 * 0.092)
    assert s.tau_int == pytest.approx(tuple((1 + r) / (1 - r) for r in s.rho))
    assert res.notes[-1] == s.describe() and "tau_int = " in res.notes[-1]
    assert res["beta0"].method == "profile"
    # the acceptance of issue 8 holds on this seed as on independent errors
    assert abs(math.degrees(res["beta0"].value - sc.beta0)) < 1.0
    assert abs(res["mu_f"].value - sc.mu_f) < 0.02
    assert res["xi_L"].value == pytest.approx(sc.xi_L, rel=0.05)


def test_the_error_model_is_checked():
    theta, phi1, phi2 = FIGURE14.data(seed=0)
    with pytest.raises(ValueError, match="errors = 'ar2': must be one of ar1, white"):
        fit_rotations(
            theta, phi1, phi2, FIGURE14.noise, FIGURE14.fixed, theta0=FIGURE14.theta0, errors="ar2"
        )


@pytest.fixture(scope="module")
def pair_contact_fit(tmp_path_factory):
    """Fit (b) as `sedtrack run` makes it on data_samples/pair_contact, tracked here."""
    out = tmp_path_factory.mktemp("tracked")
    assert main(["track", str(SAMPLES / "pair_contact"), "-o", str(out)]) == 0
    pair = load_pair(out / "pair_contact" / "pair.csv")
    fit = read_fit_settings(SAMPLES / "fit.toml")
    known = known_values(SAMPLES / "pair_contact")
    res, _, _ = contact_fits.rotation_fit(pair, fit.contact, fit.rotations, known.lam, known.gamma)
    return res


#: pair_contact's truth (data_samples/pair_contact.toml): β0 = 0 (≡ −ΦL = −45°), μf, ξL.
TRUTH = {"beta0": 0.0, "mu_f": 0.15, "xi_L": 0.06}


def half_widths_off(res, name):
    """|estimate − truth| in units of the interval's half-width on the truth's side."""
    e = res[name]
    truth = TRUTH[name]
    if name == "beta0":  # the image of the truth in the period the estimate is reported in
        truth = wrap(truth, math.radians(45), e.value - math.radians(22.5))
    half = (e.upper - e.value) if truth > e.value else (e.value - e.lower)
    return abs(e.value - truth) / half


@pytest.mark.slow
@pytest.mark.parametrize("name", ["beta0", "mu_f", "xi_L"])
def test_pair_contact_estimates_lie_within_three_half_widths_of_the_truth(pair_contact_fit, name):
    # One realisation: a 68 % interval missing the truth is a 1-in-3 event, so the test
    # bounds the miss instead (3 half-widths: a 0.3 % event for a right interval).  With
    # AR(1) errors (ρ = 0.53 for φ1, 0.85 for φ2) the estimates are 0.80 (β0), 2.2 (μf)
    # and 0.35 (ξL) half-widths from the truth; with independent errors assumed 2.1, 8.1
    # and 1.1 (μf fails).  μf's 2.2: the tracked φ2 errors have a longer memory than AR(1)
    # (τ_int 20–35 over lag windows of 20–60 frames against truth.csv; AR(1) reads 12).
    assert pair_contact_fit.converged
    assert half_widths_off(pair_contact_fit, name) <= 3.0
    record = json.loads(json.dumps(fit_record(pair_contact_fit), allow_nan=False))
    seg = record["serial_correlation"]["segments"]
    assert set(seg) == {"phi1", "phi2"} and all(s["tau_int"] > 1.5 for s in seg.values())
