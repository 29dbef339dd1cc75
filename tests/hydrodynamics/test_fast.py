"""The fast path (per-λ interpolants) against the reference path."""

from __future__ import annotations

import numpy as np
import pytest

from sedtrack.model.hydrodynamics import MOBILITY_NAMES, mobility_functions
from sedtrack.model.hydrodynamics.fast import BLOCK, FAR_POWERS, XI_MIN, fast_mobility


def _reference(lam, s):
    ref = mobility_functions(lam, s)
    return np.array([getattr(ref, k) for k in MOBILITY_NAMES])


@pytest.mark.parametrize("lam", (0.1, 1.0, 10.0))
def test_fast_agrees_with_reference(lam):
    """≤ 1e-8 relative wherever |f| ≥ 1e-6, ≤ 1e-14 absolute below (issue: ≤ 1e-8).

    Random points cover every panel: ξ log-uniform in [1e-12, 1] and s log-uniform in
    [3, 1e4].  Measured: ≤ 3.4e-12 relative (near), 1.5e-11 (far).  Values below 1e-6 are the
    far tails of y11b, y22b (~s⁻⁷), which the reference itself knows only to ~1e-17
    absolute, so they are compared absolutely.
    """
    rng = np.random.default_rng(7)
    s = np.concatenate(
        [2.0 + 10.0 ** rng.uniform(-12, 0, 400), 10.0 ** rng.uniform(np.log10(3.0), 4.0, 200)]
    )
    ref = _reference(lam, s)
    fast = fast_mobility(lam).values(s)
    big = np.abs(ref) >= 1e-6
    assert np.max(np.abs(fast - ref)[big] / np.abs(ref)[big]) <= 1e-8
    assert np.max(np.abs(fast - ref)[~big]) <= 1e-14


def test_fast_panel_edges_and_fallback():
    """Edges of every panel, the switch at ξ = 1e-6 and the fallback below ξ = 1e-12."""
    fm = fast_mobility(1.0)
    xi = np.exp(fm.t_edges)
    s = np.concatenate(
        [
            2.0 + xi * (1 + 1e-9),
            2.0 + xi[1:] * (1 - 1e-9),
            [3.0, 2.0 / 1e-300],
            2.0 / fm.x_edges[1:],
            [2.0 + 0.5 * XI_MIN],
        ]
    )
    ref = _reference(1.0, s)
    fast = fm.values(s)
    big = np.abs(ref) >= 1e-6
    assert np.max(np.abs(fast - ref)[big] / np.abs(ref)[big]) <= 1e-8


def test_fast_call_forms_match():
    """Scalar, array and hot-loop scalar forms return the same numbers."""
    fm = fast_mobility(1.0)
    for s in (2.0003, 2.7, 3.5, 40.0):
        one = fm(s)
        assert isinstance(one.x11a, float)
        row = np.array([getattr(one, k) for k in MOBILITY_NAMES])
        assert np.allclose(fm.scalar(s), row, rtol=1e-13, atol=1e-18)
    grid = fm(np.array([[2.1, 2.2], [5.0, 9.0]]))
    assert np.shape(grid.y12c) == (2, 2)


def test_fast_validates_input():
    fm = fast_mobility(1.0)
    with pytest.raises(ValueError, match="s must"):
        fm(2.0)
    with pytest.raises(ValueError, match="lam"):
        fast_mobility(-1.0)


def _vander_form(fm, s):
    """The evaluation as it was before the speed work, one point at a time: panel from the
    edges of its range, z = (2v − lo − hi)/(hi − lo), np.vander(z) @ coeffs, × x^p far."""
    n_t = fm.t_edges.size - 1
    far_power = np.array([FAR_POWERS.get(k, 0) for k in MOBILITY_NAMES], dtype=float)
    rows = []
    for one in s:
        xi = one - 2.0
        v, edges, offset = (np.log(xi), fm.t_edges, 0) if xi < 1.0 else (2.0 / one, fm.x_edges, n_t)
        p = min(max(int(np.searchsorted(edges, v, side="right")) - 1, 0), edges.size - 2)
        z = (2.0 * v - edges[p] - edges[p + 1]) / (edges[p + 1] - edges[p])
        row = np.vander([z], fm.coeffs.shape[1], increasing=True)[0] @ fm.coeffs[p + offset]
        rows.append(row * v**far_power if xi >= 1.0 else row)
    return np.array(rows).T


def _points_on_every_panel(fm, rng, per_panel):
    """s at uniform random z ∈ (−1, 1) on every panel, plus 3·BLOCK on one near panel."""

    def on(edges, count):
        lo, hi = edges[:-1, None], edges[1:, None]
        return (lo + (hi - lo) * rng.uniform(0.0, 1.0, (lo.size, count))).ravel()

    t = np.concatenate([on(fm.t_edges, per_panel), on(fm.t_edges[9:11], 3 * BLOCK)])
    return np.concatenate([2.0 + np.exp(t), 2.0 / on(fm.x_edges, per_panel)])


@pytest.mark.parametrize("lam", (0.1, 1.0))
def test_fast_evaluation_equals_vander_form(lam):
    """Array (shuffled and sorted input) and scalar forms equal vander @ coeffs.

    Both sum the same 19 products per function, in a different order (blocked gemm against
    one vander row; the scalar form takes powers of |z| by pow with mirrored coefficients),
    so they differ by rounding only, ≈ ε Σ_k |c_k z^k|.  Relative to |f| that is ε · cond,
    cond = Σ|c_k z^k| / |f| ≤ 200 on most panels, ≤ 1.5e4 next to a function's sign change
    (measured, λ = 0.1, 1, 10): the issue's 1e-13 relative where |f| ≥ 1e-6, and
    1e-13 · max|f| for each function, hold with that margin.  Measured: ≤ 3.2e-15 relative,
    ≤ 1.1e-15 · max|f|.
    """
    fm = fast_mobility(lam)
    rng = np.random.default_rng(11)
    s = rng.permutation(_points_on_every_panel(fm, rng, 40))
    old = _vander_form(fm, s)
    big = np.abs(old) >= 1e-6
    scale = np.max(np.abs(old), axis=1, keepdims=True)
    rank = np.argsort(np.argsort(s))
    forms = {
        "shuffled": fm.values(s),
        "sorted": fm.values(np.sort(s))[:, rank],
        "scalar": np.array([fm.scalar(one) for one in s]).T,
    }
    for name, new in forms.items():
        diff = np.abs(new - old)
        assert np.max(diff[big] / np.abs(old)[big]) <= 1e-13, name
        assert np.all(diff <= 1e-13 * scale), name
