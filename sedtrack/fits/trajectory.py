"""Figure 13's fits: the far-field offset Δŷ0 from the approach, ξ at θ = 90° from the separation.

The relative trajectory of the heavy sphere about the light one, in units of
(a1 + a2)/2 (figure 13's Δx̂, Δẑ), is free motion (eqs. 2.12–2.15, :mod:`sedtrack.model.encounter.
free`) away from contact: on the way in it depends only on the far-field offset Δŷ0
(and λ, γ), on the way out only on the separation ξ90 with which the pair leaves
θ = π/2.  Roughness and friction act in between; so each half of the track gives one
number, independently of the contact model:

- :func:`fit_offset`: Δŷ0 from the upstream points (θ < 90°), the model being the
  approach of :func:`sedtrack.model.encounter.encounter` (smooth spheres have the same approach
  until the gap meets the bump envelope, which the points used must stay clear of);
- :func:`fit_separation`: ξ90 from the downstream points (θ > 90°), the model being
  free motion started at θ = π/2 with ξ = ξ90 (fitted as ln ξ90).  ξ90 is the
  separation at π/2 of the free motion the pair follows once contact is over (the
  paper's construction); when contact lasts past π/2 (the pair still pivoting on a
  bump, as :func:`sedtrack.model.encounter.encounter` allows) it is not the gap the pair had
  at π/2 but the one its free departure implies.

Both compare Δx̂ at the measured Δẑ (Δẑ decreases monotonically through an
encounter, so it is a clean abscissa); only points with ξ above ``xi_min`` are used
(default 0.1: well clear of any bump envelope the paper considers, ξL ≤ 0.06), and
below START − 3 (the model's free path starts and ends at s = START).

The measured (Δx̂, Δẑ) are those of the line of centres in the run's plane of motion,
whatever its azimuth ψ: :func:`relative_position` takes them from the pair table's θ
and ξ, which :func:`sedtrack.tracking.fuse.pair_table` builds from the projection of
d = r2 − r1 on the run's horizontal direction h, θ = atan2(d·h, −d_z).  That is the
model's θ (:class:`sedtrack.scenes.motion.EncounterPath` places the model's x along −e, and h
is e), so Δx̂ = s sin θ has the model's sign; the world x1 − x2 is −cos ψ·Δx̂.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import lmfit
import numpy as np
import pandas as pd

from sedtrack.fits.engine import FitResult, FitSettings, fit
from sedtrack.model.contact import ContactParams
from sedtrack.model.encounter import free
from sedtrack.model.encounter.encounter import encounter

#: Centre distance s where free motion starts and ends (as :func:`encounter`'s default).
START = 20.0


def relative_position(pair: pd.DataFrame):
    """(Δx̂, Δẑ): sphere 1 relative to sphere 2 in the plane of motion, in (a1 + a2)/2.

    With s = 2 + ξ the centre distance in mean radii (docs/model.md, "Scales and parameters") and θ
    the pair table's angle of the line of centres from gravity, Δx̂ = s sin θ and Δẑ = s cos θ: the
    model's lab frame of eqs. (2.12)-(2.15) (x towards the side the heavy sphere passes on, z up),
    the same for every azimuth of the plane of motion.
    """
    s = 2.0 + pair["xi"].to_numpy(dtype=float)
    theta = pair["theta"].to_numpy(dtype=float)
    return s * np.sin(theta), s * np.cos(theta)


def _dx_at(dz_model: np.ndarray, dx_model: np.ndarray, dz: np.ndarray) -> np.ndarray:
    """Model Δx̂ at the measured Δẑ (Δẑ decreasing along the model path); NaN outside."""
    order = np.argsort(dz_model)
    return np.interp(dz, dz_model[order], dx_model[order], left=np.nan, right=np.nan)


def approach_dx(lam: float, gamma: float, offset: float, dz: np.ndarray) -> np.ndarray:
    """Δx̂ of the approach with far-field offset ``offset`` at the heights ``dz`` (> 0)."""
    smooth = ContactParams(xi_L=None, xi_S=None, phi_L=None, gamma=gamma, lam=lam, mu_f=0.0)
    path = encounter(smooth, offset, start=START).path
    up = path[(path["stage"] == "approach") & (path["dz"] > 0)]
    return _dx_at(up["dz"].to_numpy(), up["dx"].to_numpy(), dz)


def separation_dx(lam: float, gamma: float, xi90: float, dz: np.ndarray) -> np.ndarray:
    """Δx̂ of free separation from θ = π/2 at ξ = ``xi90``, at the heights ``dz`` (< 0)."""
    y0 = np.array([math.log(xi90), math.pi / 2, 0.0, 0.0, 0.0, 0.0])
    far = free.event(lambda y: y[free.U] - math.log(START - 2.0), 1.0)
    t_max = 1e4 * (1.0 + lam) / (1.0 - lam**2 * gamma)
    _, ys, _ = free.integrate(lam, gamma, y0, 0.0, [far], t_max)
    s = 2.0 + np.exp(ys[:, free.U])
    return _dx_at(s * np.cos(ys[:, free.THETA]), s * np.sin(ys[:, free.THETA]), dz)


class TooFewPoints(ValueError):
    """The record has too few points on the side of θ = 90° a fit needs (what to record
    instead is in the message)."""


#: Points a trajectory fit needs on its side of θ = 90°.
MIN_POINTS = 5


def _points(dx, dz, xi, theta, upstream: bool, xi_min: float):
    dx, dz, xi, theta = (np.asarray(v, dtype=float) for v in (dx, dz, xi, theta))
    side = theta < math.pi / 2 if upstream else theta > math.pi / 2
    # clear of contact, and inside the model's free path (which starts and ends at START)
    keep = side & (xi > xi_min) & (xi < START - 3.0) & np.isfinite(dx) & np.isfinite(dz)
    if keep.sum() < MIN_POINTS:
        what = (
            "record the approach from farther above, while θ < 90° and the gap is still "
            f"open (ξ > {xi_min:g})"
            if upstream
            else f"record on past θ = 90° until the gap has opened beyond ξ = {xi_min:g}"
        )
        raise TooFewPoints(
            f"only {int(keep.sum())} {'upstream' if upstream else 'downstream'} "
            f"points with xi > {xi_min:g} (need at least {MIN_POINTS}): {what}"
        )
    return dx[keep], dz[keep]


def _penalised(model: np.ndarray, dx: np.ndarray, sigma: float) -> np.ndarray:
    r = (model - dx) / sigma
    return np.where(np.isfinite(r), r, 1e3)  # outside the model's path: a finite penalty


def fit_offset(
    dx: Sequence[float],
    dz: Sequence[float],
    xi: Sequence[float],
    theta: Sequence[float],
    lam: float,
    gamma: float,
    sigma: float,
    xi_min: float = 0.1,
    settings: FitSettings | None = None,
) -> FitResult:
    """Δŷ0 (parameter ``offset``) from the upstream part of a relative trajectory.

    ``dx, dz`` in (a1 + a2)/2, ``theta`` in radians, ``sigma`` the noise of Δx̂.
    """
    if not sigma > 0:
        raise ValueError(f"sigma = {sigma!r}: must be > 0")
    x, z = _points(dx, dz, xi, theta, True, xi_min)
    p = lmfit.Parameters()
    guess = float(np.clip(np.abs(x[np.argmax(z)]), 1e-3, 0.5 * START - 1e-3))
    p.add("offset", guess, min=1e-4, max=0.5 * START - 1e-3)

    def residual(params, x, z):
        return _penalised(approach_dx(lam, gamma, float(params["offset"]), z), x, sigma)

    return fit(residual, p, (x, z), settings)


def fit_separation(
    dx: Sequence[float],
    dz: Sequence[float],
    xi: Sequence[float],
    theta: Sequence[float],
    lam: float,
    gamma: float,
    sigma: float,
    xi_min: float = 0.1,
    settings: FitSettings | None = None,
) -> FitResult:
    """ln ξ90 (parameter ``ln_xi90``) from the downstream part of a relative trajectory."""
    if not sigma > 0:
        raise ValueError(f"sigma = {sigma!r}: must be > 0")
    x, z = _points(dx, dz, xi, theta, False, xi_min)
    p = lmfit.Parameters()
    p.add("ln_xi90", math.log(0.02), min=math.log(1e-6), max=math.log(1.0))

    def residual(params, x, z):
        xi90 = math.exp(float(params["ln_xi90"]))
        return _penalised(separation_dx(lam, gamma, xi90, z), x, sigma)

    return fit(residual, p, (x, z), settings)
