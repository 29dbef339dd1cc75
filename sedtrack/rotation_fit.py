"""Figure 14's fit: β0, μf and ξL from both spheres' rotation angles during contact.

The contact model (:func:`model.contact.simulate.simulate`, paper §2) gives φ1 and φ2
along the encounter from first contact at θ0 to θ = π/2.  Measured rotations are
compared with it *as functions of θ*, not of time: θ increases monotonically through
an encounter, and using it as the abscissa removes the two time nuisances, the
contact instant t_c and the rate u1⁰/a1 of T = (t − t_c)·u1⁰/a1 (the viscosity, which
moves 18% between 22 and 25 °C), which only stretch and shift the time axis.

Free: β0 (periodic in ΦL, so fitted from several starts, :func:`sedtrack.fitting.
multistart`, and reported in [−ΦL, 0)), μf, ξL, and the two angle offsets c1, c2 (the
tracker zeroes each angle at its first frame, the model at contact).  The contact
angle θ0 should be given (then it is fixed): left free (bounded to the 20° before the
first measured θ) it trades off against β0 and the offsets, and in the figure-4 scene
β0 was then not identified at all (standard error above 2 rad).  Fixed, and stated in
the result: ξS, ΦL, γ, λ, the closure (and θ0 when given).  Angles in radians, as
:mod:`model` uses them; the caller converts degrees at the boundary.

Measured (reports/fitting/rotations.md, 40 seeded repeats, 0.5° angle noise, θ0
given): μf within 0.02 and ξL within 5% in every repeat; β0 within 1° in only 18 of
40, and its covariance interval holds the truth in 25% of repeats against the nominal
68%: use :func:`sedtrack.fitting.profile` with :class:`RotationResidual` for β0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import lmfit
import numpy as np

from model.contact.params import ContactParams
from model.contact.simulate import simulate
from sedtrack.fitting import FitResult, FitSettings, multistart, wrap


@dataclass(frozen=True)
class FixedContact:
    """The contact parameters a rotation fit holds fixed (dimensionless, radians)."""

    xi_S: float
    phi_L: float
    gamma: float
    lam: float
    closure: str = "consistent"

    def params(self, mu_f: float, xi_L: float) -> ContactParams:
        """The full parameter set with the fitted μf and ξL."""
        return ContactParams(xi_L=xi_L, xi_S=self.xi_S, phi_L=self.phi_L, gamma=self.gamma,
                             lam=self.lam, mu_f=mu_f, closure=self.closure)


def model_rotations(fixed: FixedContact, beta0: float, mu_f: float, xi_L: float,
                    theta0: float, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """φ1(θ) and φ2(θ) of the model from contact at ``theta0``, at the angles ``theta``.

    ``beta0`` is wrapped into [−ΦL, 0) first (the bumps repeat every ΦL).
    """
    b = wrap(beta0, fixed.phi_L, -fixed.phi_L)
    path = simulate(fixed.params(mu_f, xi_L), theta0, b).path
    th = path["theta"].to_numpy()
    if np.any(np.diff(th) < 0):
        raise ValueError("the model's θ decreases during the encounter: θ is no abscissa")
    return (np.interp(theta, th, path["phi1"].to_numpy(), right=np.nan),
            np.interp(theta, th, path["phi2"].to_numpy(), right=np.nan))


#: The parameters that need a new simulation (the offsets c1, c2 do not).
MODEL_PARAMS = ("beta0", "mu_f", "xi_L", "theta0")

#: How far before the first measured θ contact may have begun (rad, 20°).
THETA0_WINDOW = math.radians(20.0)


class RotationResidual:
    """The fit's residual ``(params, theta, phi1, phi2, sigma)``: both angles over their noise.

    Also what :func:`sedtrack.fitting.profile` takes to profile a parameter of a
    :func:`fit_rotations` result.  The last simulation is cached, since lmfit's finite
    differences in the offsets c1, c2 repeat it; ``failures`` lists the trial points
    where the contact model raised (their residuals are a finite penalty).
    """

    def __init__(self, fixed: FixedContact):
        self.fixed = fixed
        self._key, self._value = None, None
        self.failures: list[str] = []

    def __call__(self, p, theta, phi1, phi2, sigma):
        key = tuple(float(p[k]) for k in MODEL_PARAMS)
        if key != self._key:
            try:
                value = model_rotations(self.fixed, *key, theta)
            except (ArithmeticError, ValueError) as err:  # the model failed here: say so
                at = ", ".join(f"{k} = {v:.6g}" for k, v in zip(MODEL_PARAMS, key, strict=True))
                self.failures.append(f"{at}: {type(err).__name__}: {err}")
                nan = np.full(theta.shape, np.nan)
                value = (nan, nan)
            self._key, self._value = key, value
        m1, m2 = self._value
        r = np.concatenate([m1 + p["c1"] - phi1, m2 + p["c2"] - phi2]) / sigma
        # past the model's θ = π/2 there is nothing to compare: a large, finite penalty
        return np.where(np.isfinite(r), r, 1e3)


def fit_rotations(
    theta: Sequence[float], phi1: Sequence[float], phi2: Sequence[float], sigma: float,
    fixed: FixedContact, theta0: float | None = None, mu_f: float = 0.1,
    xi_L: float | None = None, beta0_starts: int = 4, settings: FitSettings | None = None,
) -> FitResult:
    """Fit β0, μf, ξL (and θ0, c1, c2) to measured rotations against θ (radians).

    Parameters
    ----------
    theta, phi1, phi2 : arrays
        The contact part of a pair table (θ increasing, below π/2), radians.
    sigma : float
        The angles' noise (rad), for χ²; intervals use it when ``settings.scale_covar``
        is False, and are rescaled by the fit's reduced χ² otherwise.
    fixed : FixedContact
        ξS, ΦL, γ, λ and the closure.
    theta0 : float, optional
        The angle at first contact, when known (then fixed); free otherwise, where it
        trades off against β0 and the offsets (see the module docstring).
    mu_f, xi_L : float
        Starting values (ξL default: 3 ξS).
    beta0_starts : int
        Starts of β0 spread over one period [−ΦL, 0).
    """
    theta, phi1, phi2 = (np.asarray(v, dtype=float) for v in (theta, phi1, phi2))
    if not (theta.shape == phi1.shape == phi2.shape) or theta.size < 8:
        raise ValueError("theta, phi1, phi2: need equal lengths, at least 8 points")
    if np.any(np.diff(theta) <= 0) or theta[-1] >= math.pi / 2:
        raise ValueError("theta: must increase and stay below pi/2 (90 degrees)")
    if not sigma > 0:
        raise ValueError(f"sigma = {sigma!r}: must be > 0 (radians)")
    if beta0_starts < 1:
        raise ValueError(f"beta0_starts = {beta0_starts!r}: must be at least 1")
    p = lmfit.Parameters()
    p.add("beta0", -fixed.phi_L / 2)
    p.add("mu_f", mu_f, min=0.0, max=2.0)
    p.add("xi_L", xi_L if xi_L is not None else 3 * fixed.xi_S, min=fixed.xi_S * 1.05, max=0.5)
    if theta0 is None:  # contact began before the first point, within THETA0_WINDOW of it
        low = max(theta[0] - THETA0_WINDOW, 0.01)
        p.add("theta0", max(theta[0] - 0.02, low), min=low, max=float(theta[0]))
    elif not 0 < theta0 <= theta[0]:
        raise ValueError(f"theta0 = {theta0!r}: must be in (0, theta[0]] (radians)")
    else:
        p.add("theta0", theta0, vary=False)
    p.add("c1", float(phi1[0]))
    p.add("c2", float(phi2[0]))
    starts = -fixed.phi_L + fixed.phi_L * (np.arange(beta0_starts) + 0.5) / beta0_starts
    residual = RotationResidual(fixed)
    res = multistart(residual, p, "beta0", starts, (theta, phi1, phi2, sigma),
                     settings, period=fixed.phi_L, origin=-fixed.phi_L)
    note = (f"fixed: xi_S = {fixed.xi_S:g}, phi_L = {math.degrees(fixed.phi_L):g}°, "
            f"gamma = {fixed.gamma:g}, lam = {fixed.lam:g}, closure {fixed.closure!r}")
    failed = () if not residual.failures else (
        f"the contact model failed at {len(residual.failures)} trial points (penalised), "
        f"first: {residual.failures[0]}",)
    return FitResult(**{**res.__dict__, "warnings": res.warnings + failed, "notes": (note,)})
