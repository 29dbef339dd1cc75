"""The fast path (per-λ interpolants) against the reference path."""

from __future__ import annotations

import numpy as np
import pytest

from model.hydrodynamics import MOBILITY_NAMES, mobility_functions
from model.hydrodynamics.fast import XI_MIN, fast_mobility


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
    s = np.concatenate([2.0 + 10.0 ** rng.uniform(-12, 0, 400),
                        10.0 ** rng.uniform(np.log10(3.0), 4.0, 200)])
    ref = _reference(lam, s)
    fast = fast_mobility(lam).values(s)
    big = np.abs(ref) >= 1e-6
    assert np.max(np.abs(fast - ref)[big] / np.abs(ref)[big]) <= 1e-8
    assert np.max(np.abs(fast - ref)[~big]) <= 1e-14


def test_fast_panel_edges_and_fallback():
    """Edges of every panel, the switch at ξ = 1e-6 and the fallback below ξ = 1e-12."""
    fm = fast_mobility(1.0)
    xi = np.exp(fm.t_edges)
    s = np.concatenate([2.0 + xi * (1 + 1e-9), 2.0 + xi[1:] * (1 - 1e-9), [3.0, 2.0 / 1e-300],
                        2.0 / fm.x_edges[1:], [2.0 + 0.5 * XI_MIN]])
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
