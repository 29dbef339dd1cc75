"""The fast path of tracking against slower, independent ways to the same numbers.

* The analytic Jacobian of :func:`edgefit.model` (built row by row for speed) against
  central finite differences of the model itself, for apart, touching and
  overlapping discs.
* A re-fit that stops after a step below :data:`locate.REFINE_TOL` against the same
  tracking run converged to 1e-5 px: Gauss-Newton's remaining error is a small
  fraction of the last step, far below the 0.02 px accuracy the issue asks for.
"""

import importlib

import numpy as np
import pytest

from sedtrack.tracking import edgefit
from sedtrack.tracking.pipeline import ViewSettings, track_view
from sedtrack.tracking.video import Frame

locate_module = importlib.import_module("sedtrack.tracking.locate")


@pytest.mark.parametrize("distance", [75.0, 60.3, 45.0])  # apart, touching, overlapping
def test_model_jacobian_matches_finite_differences(rng, distance):
    p = np.array([[50.3, 40.7, 20.2, 190.0], [50.3 + distance, 41.9, 19.6, 150.0]])
    xs, ys = np.meshgrid(np.arange(0.0, 140.0), np.arange(10.0, 75.0))
    px, py = xs.ravel(), ys.ravel()
    bg = 40.0
    normals = edgefit.edge_normals(px, py, p)  # held, as in the fit: the model's input
    _, jac = edgefit.model(px, py, p, bg, (0, 1), jacobian=True, normals=normals)
    h = 1e-5
    for c in range(9):
        lo, hi = p.copy(), p.copy()
        if c < 8:
            lo.flat[c] -= h
            hi.flat[c] += h
        dbg = h if c == 8 else 0.0
        num = (
            edgefit.model(px, py, hi, bg + dbg, (0, 1), normals=normals)
            - edgefit.model(px, py, lo, bg - dbg, (0, 1), normals=normals)
        ) / (2 * h)
        # the coverage is piecewise quadratic in the distance, so a central difference
        # is exact but at the few pixels whose interval straddles a kink of the
        # density: there it is off by O(h) times the density's jump (~1 / px);
        # 1e-6 of the largest derivative (grey levels per px) is far above rounding
        # (1e-16 * 200 / 1e-5 ~ 1e-9) and far below any real error in a derivative
        err = np.abs(num - jac[:, c])
        scale = np.abs(jac[:, c]).max()
        assert np.quantile(err, 0.99) < 1e-6 * scale, c
        assert err.max() < 1e-3 * scale, c


def test_refit_stopping_step_costs_no_accuracy(rolling_pair, monkeypatch):
    frames, _ = rolling_pair
    stream = [Frame(i, i / 30.0, f) for i, f in enumerate(frames)]
    fast = track_view(stream, ViewSettings(radius_px=30.0))
    monkeypatch.setattr(locate_module, "REFINE_TOL", 1e-5)
    tight = track_view(stream, ViewSettings(radius_px=30.0))
    cols = ["x_px", "y_px", "r_px"]
    diff = (fast[cols] - tight[cols]).to_numpy()
    assert (fast.track == tight.track).all()
    # measured on 120 frames at noise 5: largest 0.0036 px, RMS 0.0003 px; the bounds
    # are a quarter and a twentieth of the 0.02 px centre accuracy of the issue
    assert np.abs(diff).max() < 0.005
    assert np.sqrt(np.mean(diff**2)) < 0.001
