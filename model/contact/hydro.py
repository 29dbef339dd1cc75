"""The hydrodynamics as a closure sees it: k coefficients, normal load and squeeze.

One :class:`Hydro` per parameter set evaluates, at a gap ξ (s = 2 + ξ), everything the
stage solves need.  The mobility functions come from a *provider*: any object with
``mobility_functions(lam, s)`` (returning the seventeen functions of eqs. 2.2–2.5 as
attributes) and ``near_contact_constants(lam, gamma)`` (with attribute ``L1``); the
default is :mod:`sedtrack.model.hydrodynamics`.  Tests inject others.

Radial force balance (eqs. 2.18–2.19, 2.31–2.32).  With f_r the contact force on
sphere 2 along e_r, the relative radial velocity is −(1−λ²γ)L cosθ + G f_r, and the
gap moves as (1+λ)/2 · dξ/dT.  On a pivot ξ = ξL − β²/(κλ), so dξ/dT = −2β(ω̂1 − ω̂)/(κλ)
and

    f_r + q (ω̂1 − ω̂) = load · cosθ,   load = (1−λ²γ)L/G,   q = (1+λ)β/(κ_q λ G).

At leading order (L = L1ξ, G = (1+λ)³ξ/(2λ²)) load = C = 2λ²(1−λ²γ)L1/(1+λ)³ and
q = 2λβ/(κ_q(1+λ)²ξ): eq. (2.32) for κ_q = 1, the squeeze "as printed".  With the
``profile`` squeeze κ_q = κ.  Without contact f_r = 0 and d ln ξ/dT =
−2 (1−λ²γ)(L/ξ) cosθ/(1+λ) (eq. 2.12).

Hot loops need the functions at a new gap on every right-hand-side call; with the
default provider they come from its fast path
(:func:`~sedtrack.model.hydrodynamics.fast.fast_mobility`, per-λ interpolants of the
reference, within the bound of tests/hydrodynamics/test_fast.py), with any other provider
from its ``mobility_functions`` directly.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .coefficients import MOBILITY_FIELDS, Coefficients, k_coefficients
from .params import ContactParams

#: Evaluations kept per Hydro (gaps on the fixed-gap stages repeat exactly).
CACHE_SIZE = 4096
#: The seventeen functions at one gap, by name (what the fast path's values are read as).
_Mobility = namedtuple("_Mobility", MOBILITY_FIELDS)


@dataclass(frozen=True)
class Local:
    """What the stage solves need at one gap.

    Attributes
    ----------
    coef : Coefficients
        k1…k9 (ω̂ with the contact or the no-contact centre distance).
    load : float
        Normal load per cosθ at fixed gap, (1−λ²γ)L/G (C of eq. 2.32 at leading order).
    squeeze : float
        q/β: squeeze coefficient per unit pivot angle.
    approach : float
        (1−λ²γ)L/ξ, so that d ln ξ/dT = −2·approach·cosθ/(1+λ) without contact.
    """

    coef: Coefficients
    load: float
    squeeze: float
    approach: float


@lru_cache(maxsize=64)
def _leading_l1(provider: object, lam: float, gamma: float) -> float:
    """L1 of eq. (2.16) from the provider (costly; the same pair recurs in sweeps).

    The default provider's is also kept on disk, as its fast path's tables are
    (:mod:`sedtrack.model.hydrodynamics.table_cache`: keyed by λ, γ and the theory's
    sources, the value bit for bit), so that each process need not compute it again.
    """
    from .. import hydrodynamics
    from ..hydrodynamics.table_cache import cached_table, table_key
    from ..hydrodynamics.twin_multipole import DEFAULT_TERMS

    def build() -> np.ndarray:
        return np.array([float(provider.near_contact_constants(lam, gamma).L1)])

    if provider is not hydrodynamics:
        return float(build()[0])
    layout = ("near_contact_constants L1", float(gamma).hex())
    return float(cached_table(table_key(lam, DEFAULT_TERMS, layout), (1,), build)[0])


class Hydro:
    """Closure-dependent hydrodynamics of one parameter set, cached by gap.

    Parameters
    ----------
    params : ContactParams
    provider : object, optional
        Supplies ``mobility_functions`` and ``near_contact_constants``; default
        :mod:`sedtrack.model.hydrodynamics` with its fast path.
    """

    def __init__(self, params: ContactParams, provider: object | None = None) -> None:
        lam, gamma = params.lam, params.gamma
        if provider is None:
            from .. import hydrodynamics as provider
            from ..hydrodynamics.fast import fast_mobility

            fast = fast_mobility(lam)
            self.values = lambda xi: fast.scalar(2.0 + xi)
            self.mobility = lambda xi: _Mobility._make(self.values(xi))
        else:
            self.mobility = lambda xi: provider.mobility_functions(lam, 2.0 + xi)
            self.values = lambda xi: np.array(
                [getattr(self.mobility(xi), k) for k in MOBILITY_FIELDS], dtype=float
            )
        self.params = params
        self.leading = params.order == "leading"
        self.L1 = _leading_l1(provider, lam, gamma) if self.leading else None
        self.kappa_q = params.kappa if params.squeeze == "profile" else 1.0
        self._cache: dict[tuple[float, bool], Local] = {}

    def r_hat(self, xi: float, contact: bool = True) -> float:
        """Centre distance over a1 in ω̂ = (û1θ − û2θ)/r̂: 1 + λ in contact at leading order
        (eq. 2.29), else the exact (1 + λ)(1 + ξ/2) of (2.15)."""
        lam = self.params.lam
        return 1.0 + lam if (contact and self.leading) else (1.0 + lam) * (1.0 + xi / 2.0)

    def closure_terms(
        self, xi: float, drive: float, resistance: float
    ) -> tuple[float, float, float]:
        """(load, squeeze, approach) of :class:`Local` at gap ξ from (1−λ²γ)L and G.

        ``drive`` and ``resistance`` are those of the x-functions
        (:func:`sedtrack.model.contact.coefficients.radial_coefficients`); at leading order they
        are replaced by (1−λ²γ)L1ξ and the Reynolds resistance (1+λ)³ξ/(2λ²).
        """
        lam = self.params.lam
        if self.leading:
            approach = (1.0 - lam**2 * self.params.gamma) * self.L1
            resistance = (1.0 + lam) ** 3 * xi / (2.0 * lam**2)
            load = approach * xi / resistance
        else:
            approach = drive / xi
            load = drive / resistance
        return load, (1.0 + lam) / (self.kappa_q * lam * resistance), approach

    def at(self, xi: float, contact: bool = True) -> Local:
        """Evaluate at gap ``xi``; ``contact`` selects the centre distance used in ω̂."""
        key = (float(xi), bool(contact))
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        p = self.params
        lam = p.lam
        coef = k_coefficients(self.mobility(xi), lam, p.gamma, self.r_hat(xi, contact))
        load, squeeze, approach = self.closure_terms(xi, coef.drive, coef.resistance)
        local = Local(coef=coef, load=load, squeeze=squeeze, approach=approach)
        if len(self._cache) >= CACHE_SIZE:
            self._cache.clear()
        self._cache[key] = local
        return local
