"""Figure 15's fit recovers ξL and μf from binned separations made by the (5.1) model."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from sedtrack.fits.engine import FitSettings
from sedtrack.fits.separations import SeparationModel, fit_separations
from sedtrack.model.encounter import sample_separations
from tests.fitting.separation_scenes import FIGURE15, START

#: A 4 × 4 ensemble: enough for checks that do not measure accuracy.
TINY = replace(FIGURE15.model, n_theta0=4, n_beta0=4)


@pytest.mark.slow
def test_binned_separations_give_xi_L_and_mu_f_within_the_acceptance():
    # generator and fit share the 8 × 8 ensemble (separation_scenes), so this measures
    # the fit.  Acceptance of issue 8: ξL within 5%, μf within 0.02; at SE 2e-4 the
    # fit's own standard errors are ~1e-4 (ξL) and ~0.005 (μf), so both bounds are
    # several standard errors wide (reports/fitting/separations.md has the repeats)
    sc = FIGURE15
    res = fit_separations(sc.table(seed=0), sc.model, {**sc.truth, **START})
    assert res.converged, res.warnings
    assert not res.warnings
    assert res["xi_L"].value == pytest.approx(sc.truth["xi_L"], rel=0.05)
    assert abs(res["mu_f"].value - sc.truth["mu_f"]) < 0.02
    # the errors are known (scale_covar=False): the truth lies within 4 standard errors
    # (a 6e-5 chance for a correct Gaussian error), and χ²_ν is of order one
    for k in ("xi_L", "mu_f"):
        assert abs(res[k].value - sc.truth[k]) < 4 * res[k].stderr
    assert 0.2 < res.redchi < 3.0
    assert res.fixed == ["xi_S", "phi_L"]
    assert res.notes[0] == (
        "fixed: xi_S = 0.0057, phi_L = 29°, gamma = 0.02, lam = 1, closure 'paper'"
    )


def test_distribution_mean_is_the_ensemble_average():
    # two routes to eq. (5.1): the Ensemble's node-weighted mean, and the weighted
    # samples plus the point mass at ξS; they must agree to round-off
    theta = np.radians([25.0, 40.0, 88.0])  # above the first θ0 node, 20.7°
    dists = TINY.distributions(FIGURE15.truth, theta)
    ens = sample_separations(
        TINY.params(**FIGURE15.truth), theta, n_theta0=4, n_beta0=4, method="fast"
    )
    np.testing.assert_allclose([d.mean for d in dists], ens.mean, rtol=1e-12)
    for d in dists:
        assert d.weights.sum() + d.p_S == pytest.approx(1.0, abs=1e-12)
        assert d.sd >= 0
        assert np.all(d.samples >= d.xi_S * (1 - 1e-9))  # nothing below the small bumps


def test_a_fit_stopped_early_says_it_did_not_converge():
    sc = FIGURE15
    table = sc.table(seed=0, model=TINY)
    res = fit_separations(
        table, TINY, {**sc.truth, **START}, settings=FitSettings(scale_covar=False, max_nfev=1)
    )
    assert not res.converged
    assert "did not converge" in res.warnings[0]


def test_separation_fit_refuses_bad_input():
    sc = FIGURE15
    values = {**sc.truth, **START}
    table = pd.DataFrame(
        {
            "theta_mid": [30.0, 50.0, 70.0],
            "runs": [10, 10, 10],
            "mean_xi": [0.01, 0.02, 0.03],
            "sd_xi": [0.005] * 3,
        }
    )
    with pytest.raises(ValueError, match="table: must be a DataFrame"):
        fit_separations(table.drop(columns="sd_xi"), TINY, values)
    with pytest.raises(ValueError, match="theta_mid"):
        fit_separations(table.assign(theta_mid=[30.0, 50.0, 95.0]), TINY, values)
    with pytest.raises(ValueError, match="free"):
        fit_separations(table, TINY, values, free=("xi_L", "beta0"))
    with pytest.raises(ValueError, match="values: missing phi_L"):
        fit_separations(table, TINY, {k: v for k, v in values.items() if k != "phi_L"})
    with pytest.raises(ValueError, match=r"values\['mu_f'\]"):
        fit_separations(table, TINY, {**values, "mu_f": -0.1})
    # one run in a bin has no spread: two usable bins cannot fit two parameters
    with pytest.raises(ValueError, match="table: 2 usable bins"):
        fit_separations(table.assign(runs=[10, 1, 10]), TINY, values)
    with pytest.raises(ValueError, match="first contact angle"):  # 4 nodes: first at 20.7°
        fit_separations(table.assign(theta_mid=[10.0, 50.0, 70.0]), TINY, values)
    with pytest.raises(ValueError, match="n_theta0"):
        SeparationModel(gamma=0.02, lam=1.0, n_theta0=1)
    with pytest.raises(ValueError, match="lam"):
        SeparationModel(gamma=0.02, lam=-1.0)
    assert math.isfinite(TINY.means(sc.truth, [math.pi / 2])[0])


@pytest.mark.slow
def test_xi_S_alone_is_recovered_from_nearly_noise_free_bins():
    # ξS free, ξL, μf and ΦL fixed (the other assignment the issue allows); data with a
    # 1e-7 standard error from the same 4 × 4 ensemble, so only the optimiser's
    # tolerances remain: 1e-4 of ξS is far above them and far below any use of ξS
    sc = replace(FIGURE15, model=TINY, se=1e-7)
    res = fit_separations(sc.table(seed=0), TINY, {**sc.truth, "xi_S": 0.004}, free=("xi_S",))
    assert res.converged, res.warnings
    assert res["xi_S"].value == pytest.approx(sc.truth["xi_S"], rel=1e-4)
    assert res.fixed == ["xi_L", "mu_f", "phi_L"]
    assert res.notes[0].startswith("fixed: xi_L = 0.036, mu_f = 0.25, phi_L = 29°")
