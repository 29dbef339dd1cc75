"""Property-based checks of the TOML readers and ContactParams (issue 16): whatever value a
key is given, reading either succeeds with values inside the documented ranges, on which
the arithmetic downstream stays finite, or raises a ValueError naming the file and the
key; no other exception, no overflow."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sedtrack.files.experiment import known_values, read_experiment
from sedtrack.fits.settings import read_fit_settings
from sedtrack.model.contact.params import LAM_RANGE, XI_MAX, ContactParams

REPO = Path(__file__).resolve().parents[1]
EXPERIMENT = tomllib.loads((REPO / "data_samples" / "pair_clean" / "experiment.toml").read_text())
FIT = tomllib.loads((REPO / "data_samples" / "fit.toml").read_text())

#: Values a person (or a corrupted file) might give a key: every float TOML can hold
#: (nan, ±inf, the largest and the subnormal), integers, booleans, strings, arrays.
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e308, -1e308, 5e-324, 0.0, -0.0, 1e-300, 1e300]),
    st.integers(-(2**63), 2**63 - 1),
    st.booleans(),
    st.text(max_size=4),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4),
)
FAST = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def leaves(table, path=()):
    """The paths of the scalar (or scalar-array) values of a TOML table."""
    if isinstance(table, dict):
        for k, v in table.items():
            yield from leaves(v, (*path, k))
    elif isinstance(table, list) and table and isinstance(table[0], dict):
        for i, v in enumerate(table):
            yield from leaves(v, (*path, i))
    else:
        yield path


def replaced(table, path, value):
    """A deep copy of ``table`` with the leaf at ``path`` set to ``value``."""
    if not path:
        return value
    head, rest = path[0], path[1:]
    if isinstance(table, dict):
        return {k: replaced(v, rest, value) if k == head else v for k, v in table.items()}
    return [replaced(v, rest, value) if i == head else v for i, v in enumerate(table)]


def name_of(path) -> str:
    return str(path[-1]) if not isinstance(path[-1], int) else str(path[-2])


@FAST
@given(st.sampled_from(list(leaves(EXPERIMENT))), VALUES)
def test_experiment_toml_reads_in_range_or_names_file_and_key(tmp_path_factory, path, value):
    folder = tmp_path_factory.mktemp("exp")
    (folder / "experiment.toml").write_text(tomli_w.dumps(replaced(EXPERIMENT, path, value)))
    try:
        exp = read_experiment(folder)
    except ValueError as err:
        assert str(folder / "experiment.toml") in str(err)
        assert name_of(path) in str(err) or "cameras" in str(err) or "spheres" in str(err)
        return
    scales = exp.pair_scales()  # what the fits and estimators compute from it
    known = known_values(folder)
    for v in (scales.lam, scales.gamma, scales.u10_m_s, scales.time_scale_s, known.sigma_t0_s):
        assert math.isfinite(v)
    assert scales.u10_m_s > 0 and scales.time_scale_s > 0
    for cam in exp.cameras:
        for sp in exp.spheres:
            r_px = sp.radius_m * cam.scale_px_per_m[0]
            assert math.isfinite(r_px) and r_px <= max(cam.resolution)


@FAST
@given(st.sampled_from(list(leaves(FIT))), VALUES)
def test_fit_toml_reads_in_range_or_names_file_and_key(tmp_path_factory, path, value):
    fit = tmp_path_factory.mktemp("fit") / "fit.toml"
    fit.write_text(tomli_w.dumps(replaced(FIT, path, value)))
    try:
        settings_ = read_fit_settings(fit)
    except ValueError as err:
        assert str(fit) in str(err) and name_of(path) in str(err)
        return
    sep = settings_.separations
    assert len(sep.edges_deg) <= 901  # bins ≥ 0.1°: bounded in memory and time
    assert sep.n_theta0 * sep.n_beta0 <= 1024**2
    contact = settings_.contact
    assert 0 < contact.xi_S < XI_MAX and 0 < contact.phi_L_deg <= 90


NUMBERS = st.one_of(
    st.none(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.01, 0.1, 1.0, 10.0, 100.0, 0.036, 0.008, 0.5, -1e308, 1e308]),
    st.integers(-5, 5),
    st.text(max_size=3),
)


@settings(max_examples=400, deadline=None)
@given(
    NUMBERS,
    NUMBERS,
    NUMBERS,
    NUMBERS,
    NUMBERS,
    NUMBERS,
    st.sampled_from(["paper", "consistent", "other"]),
)
def test_contact_params_are_in_their_ranges_or_refused(
    xi_L, xi_S, phi_L, gamma, lam, mu_f, closure
):
    try:
        p = ContactParams(
            xi_L=xi_L, xi_S=xi_S, phi_L=phi_L, gamma=gamma, lam=lam, mu_f=mu_f, closure=closure
        )
    except ValueError:  # RangeError among them: a bad value never gets another exception
        return
    assert LAM_RANGE[0] <= p.lam <= LAM_RANGE[1] and math.isfinite(p.gamma)
    assert p.lam**2 * p.gamma < 1 and 0 <= p.mu_f <= 100 and 0 < p.kappa <= 10
    if p.has_large:
        assert 0 < p.xi_L <= XI_MAX and 0 < p.phi_L <= math.pi / 2
        assert 0 <= p.beta_gap and math.isfinite(p.phi_L_min)
    if p.has_small:
        assert 0 < p.xi_S <= XI_MAX and (not p.has_large or p.xi_S < p.xi_L)
    assert p.with_() == p  # validated again, unchanged
