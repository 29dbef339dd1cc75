"""The paper's closed-form estimators, eqs. (3.1) and (3.2), with their uncertainty.

Eq. (3.1), roughness from a sphere–plane fall.  Under the lubrication mobility
U/U0 = δ/(a + δ), the gap obeys a ln(δ/δ0) + (δ − δ0) = U0 t, so the times to fall one
radius and one diameter (centre displacements a and 2a) are exactly

    U0 t_a / a = ln(1 + a/δ0) + 1,      U0 t_d / a = ln(1 + 2a/δ0) + 2.

To leading order in ε = δ0/a (ln(1 + c/ε) ≈ ln(c/ε)) their difference is a(1 + ln 2)/U0,
which eliminates the unknown U0 and gives

    δ0/a = exp(1 − (1 + ln 2) t_a/(t_d − t_a)),

the printed (3.1), δ/a = 2 exp(2 − (1 + ln 2) t_d/(t_d − t_a)), rearranged (docs/model.md).
δ0 < a requires t_a < t_d < (2 + ln 2) t_a.  :func:`lubrication_bias` is the error this
leading-order step makes on exact lubrication falls, computed from the exact times
above: −0.333 % at ε = 1e-3, −2.61 % at 1e-2 (the log error is
−ε(1 + (ln(1/ε) + 1)/(2(1 + ln 2))) + O(ε² ln ε)).

Eq. (3.2), nominal separation from an inverted pair.  Near contact ln ξ = ln ξ0 + c t
(eq. 2.31 integrated with L = L1 ξ), so the times t1, t2 to reach ξ1, ξ2 give

    ξ0 = exp[(t1 ln ξ2 − t2 ln ξ1)/(t1 − t2)]

(the printed form lacks the exponential).  It needs 0 < t1 < t2 and ξ1 < ξ2 < 1, and the
result must satisfy ξ0 < ξ1.

Uncertainty.  Both estimates are positive and their logarithms are smooth in the times,
so errors are propagated to first order in log space.  Tracking noise enters each
crossing time independently; an error Δ in the inversion instant t0 shifts every time
by −Δ together, so it is propagated separately: σ_ln(t0) = (1 + ln 2)σ_t0/(t_d − t_a) for
(3.1) and ln(ξ2/ξ1)σ_t0/(t2 − t1) for (3.2).
"""

from __future__ import annotations

import math
import sys
from dataclasses import asdict, dataclass

#: 1 + ln 2, the dimensionless time between falling one radius and one diameter.
K_31 = 1.0 + math.log(2.0)
#: The logarithm of the smallest positive normal double: an estimate whose logarithm lies
#: below it would be returned as 0 (or a denormal without precision).
LOG_TINY = math.log(sys.float_info.min)


def _finite(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} = {value!r}: must be a finite number")
    return v


#: The level of every σ of an :class:`Estimate` (one standard deviation).
SIGMA_LEVEL = math.erf(1 / math.sqrt(2))


def _exp_resolved(log_value: float, quantity: str, times: str) -> float:
    """``exp(log_value)``, or a ValueError when it is below the smallest positive double:
    the times are too close to each other for the formula to measure anything."""
    if not log_value >= LOG_TINY:
        raise ValueError(
            f"{quantity} = exp({log_value:.6g}) is below the smallest positive number "
            f"(exp({LOG_TINY:.1f})): {times} are too close together, relative to the time "
            "since the inversion, to resolve a gap; check t0 (inversion_s) and the track"
        )
    return math.exp(log_value)


def _check_fall_times(t_a, t_d) -> tuple[float, float]:
    """t_a, t_d as floats, within the domain of eq. (3.1) (see
    :func:`roughness_from_fall_times`)."""
    t_a = _finite("t_a", t_a)
    t_d = _finite("t_d", t_d)
    if t_a <= 0:
        raise ValueError(f"t_a = {t_a!r}: must be > 0 (time from the inversion)")
    if not t_d > t_a:
        raise ValueError(f"t_d = {t_d!r} must exceed t_a = {t_a!r}: a diameter takes longer")
    if not t_d < (1.0 + K_31) * t_a:
        raise ValueError(
            f"t_d = {t_d!r} must be < (2 + ln 2)·t_a = {(1.0 + K_31) * t_a!r}: "
            "beyond it eq. (3.1) gives δ0 ≥ a, outside its validity"
        )
    return t_a, t_d


def _check_crossings(t1, t2, xi1, xi2) -> tuple[float, float, float, float]:
    """t1, t2, ξ1, ξ2 as floats, within the domain of eq. (3.2) (see
    :func:`separation_from_times`)."""
    t1, t2 = _finite("t1", t1), _finite("t2", t2)
    xi1, xi2 = _finite("xi1", xi1), _finite("xi2", xi2)
    if t1 <= 0:
        raise ValueError(f"t1 = {t1!r}: must be > 0 (time from the inversion)")
    if not t1 < t2:
        raise ValueError(f"t1 = {t1!r} must be < t2 = {t2!r}")
    if not 0 < xi1 < xi2:
        raise ValueError(f"need 0 < xi1 < xi2, got xi1 = {xi1!r}, xi2 = {xi2!r}")
    if not xi2 < 1:
        raise ValueError(f"xi2 = {xi2!r}: must be < 1 (the near-contact law ln ξ ∝ t)")
    return t1, t2, xi1, xi2


def _sigmas(noise: float, t0: float, what: str) -> tuple[float, float]:
    """(σ_noise, σ_t0), or a ValueError when either is not a finite number ≥ 0."""
    for name, v in (("sigma_noise", noise), ("sigma_t0", t0)):
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} of {what} = {v!r}: not a finite number ≥ 0")
    return noise, t0


@dataclass(frozen=True)
class Estimate:
    """One estimate with its 1σ uncertainty split by source.

    ``value`` is dimensionless (δ0/a or ξ0); ``sigma_noise`` comes from tracking noise,
    ``sigma_t0`` from the uncertainty of the inversion instant, ``sigma_model`` from the
    estimator's own model where it is not the exact law (the leading-order law behind
    eqs. 3.1 and 3.2: the size of its bias at this estimate, against the exact law);
    ``sigma_scale`` from the camera scale's stated uncertainty (a gap is a small
    difference of a centre distance and the radii);
    ``method`` names the estimator and ``role`` says whether it is the answer or a
    reference shown beside it (a biased estimator is never the answer).  Extra
    information (times, rates, fit statistics) goes in ``details``.
    """

    quantity: str
    value: float
    sigma_noise: float
    sigma_t0: float
    method: str
    details: tuple[tuple[str, float], ...] = ()
    sigma_model: float = 0.0
    role: str = "answer"
    sigma_scale: float = 0.0

    @property
    def sigma(self) -> float:
        """Total 1σ, the sources combined in quadrature (they are independent)."""
        return math.sqrt(
            self.sigma_noise**2 + self.sigma_t0**2 + self.sigma_model**2 + self.sigma_scale**2
        )

    def as_dict(self) -> dict:
        """Plain dict for JSON output (details flattened), with the level of the σ."""
        out = asdict(self)
        out.pop("details")
        out["sigma"] = self.sigma
        out["sigma_level"] = SIGMA_LEVEL
        out.update(dict(self.details))
        return out


def roughness_from_fall_times(t_a: float, t_d: float) -> float:
    """δ0/a from the times to fall one radius (t_a) and one diameter (t_d), eq. (3.1).

    Both times are measured from the inversion instant t0 (s, or any common unit).

    Raises
    ------
    ValueError
        If a time is not finite or not positive, or outside t_a < t_d < (2 + ln 2)·t_a
        (where δ0 ≥ a and the leading-order derivation is void), or when t_d − t_a is so
        small against t_a that δ0/a is below the smallest positive double (it would be
        returned as 0).
    """
    t_a, t_d = _check_fall_times(t_a, t_d)
    return _exp_resolved(1.0 - K_31 * t_a / (t_d - t_a), "δ0/a", "t_a and t_d")


def separation_from_times(t1: float, t2: float, xi1: float, xi2: float) -> float:
    """ξ0 from the times t1 < t2 to reach ξ1 < ξ2 < 1 after inversion, eq. (3.2) corrected.

    Raises
    ------
    ValueError
        If any argument is not finite, t1 ≤ 0, t1 ≥ t2, ξ1 ≤ 0, ξ1 ≥ ξ2, ξ2 ≥ 1, the
        computed ξ0 is not below ξ1 (then the track cannot have started at ξ0), or t2 − t1
        is so small against t1 that ξ0 is below the smallest positive double (it would be
        returned as 0).
    """
    t1, t2, xi1, xi2 = _check_crossings(t1, t2, xi1, xi2)
    log_xi0 = math.log(xi1) - t1 * math.log(xi2 / xi1) / (t2 - t1)
    xi0 = _exp_resolved(log_xi0, "ξ0", "t1 and t2")
    if not xi0 < xi1:
        raise ValueError(
            f"computed xi0 = {xi0:.6g} is not below xi1 = {xi1!r}: the times do not "
            "describe a fall starting below xi1"
        )
    return xi0


def roughness_uncertainty(t_a, t_d, sigma_a, sigma_d, sigma_t0) -> tuple[float, float]:
    """(σ_noise, σ_t0) of ln(δ0/a) by eq. (3.1), for independent crossing-time errors.

    The times must lie in the domain of :func:`roughness_from_fall_times`; a result that
    is not a finite number (an overflow) is a ValueError.
    """
    t_a, t_d = _check_fall_times(t_a, t_d)
    w = (t_d - t_a) ** 2
    noise = K_31 * math.hypot(t_d * sigma_a, t_a * sigma_d) / w
    return _sigmas(noise, K_31 * sigma_t0 / (t_d - t_a), "ln(δ0/a)")


def separation_uncertainty(t1, t2, xi1, xi2, sigma1, sigma2, sigma_t0) -> tuple[float, float]:
    """(σ_noise, σ_t0) of ln ξ0 by eq. (3.2), for independent crossing-time errors.

    The arguments must lie in the domain of :func:`separation_from_times`; a result that
    is not a finite number (an overflow) is a ValueError.
    """
    t1, t2, xi1, xi2 = _check_crossings(t1, t2, xi1, xi2)
    g = math.log(xi2 / xi1)
    w = (t2 - t1) ** 2
    noise = g * math.hypot(t2 * sigma1, t1 * sigma2) / w
    return _sigmas(noise, g * sigma_t0 / (t2 - t1), "ln ξ0")


def lubrication_fall_times(delta0_over_a: float) -> tuple[float, float]:
    """Exact U0 t_a/a and U0 t_d/a under U/U0 = δ/(a + δ) from gap δ0 (see module)."""
    eps = _finite("delta0_over_a", delta0_over_a)
    if eps <= 0:
        raise ValueError(f"delta0_over_a = {eps!r}: must be > 0")
    return math.log1p(1.0 / eps) + 1.0, math.log1p(2.0 / eps) + 2.0


def lubrication_bias(delta0_over_a: float) -> float:
    """Relative error of eq. (3.1) on an exact lubrication fall: (3.1)(t_a, t_d)/δ0 − 1."""
    t_a, t_d = lubrication_fall_times(delta0_over_a)
    return roughness_from_fall_times(t_a, t_d) / delta0_over_a - 1.0


def bias_31(eps: float, law) -> float:
    """Relative error of eq. (3.1) given the exact crossing times of a fall from δ0/a =
    ``eps`` under ``law`` (a :class:`sedtrack.estimators.falls.FallLaw`): the method's own
    bias, free of sampling and noise."""
    import numpy as np

    t_a, t_d = law.elapsed(eps, np.array([1.0 + eps, 2.0 + eps]))
    return roughness_from_fall_times(float(t_a), float(t_d)) / eps - 1.0


def bias_32(xi0: float, law, xi1: float = 0.05, xi2: float = 0.10) -> float:
    """Relative error of eq. (3.2) given the exact times to reach ξ1, ξ2 from ``xi0``
    under ``law`` (a :class:`sedtrack.estimators.falls.FallLaw`)."""
    import numpy as np

    t1, t2 = law.elapsed(xi0, np.array([xi1, xi2]))
    return separation_from_times(float(t1), float(t2), xi1, xi2) / xi0 - 1.0
