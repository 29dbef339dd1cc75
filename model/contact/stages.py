"""Every stage and mode of §2 as one small linear solve.

Unknowns z = (ω̂1, ω̂2, ω̂, f_t, b, f_n): the rotation rates, the total tangential
contact force, the lever b = Σ β_i f_n,i/λ and the total normal load.  Three rows
are always the mobility rows (eqs. 2.27–2.29),

    ω̂1 = k1 sinθ + k2 f_t + k3 b,  ω̂2 = k4 sinθ + k5 f_t + k6 b,  ω̂ = k7 sinθ + k8 f_t + k9 b,

and the contact set and mode add three more:

=================  ====================================  ==============================
contact set        rows                                   mode rows
=================  ====================================  ==============================
none (NC)          f_t = 0, b = 0, f_n = 0                 —
one, at β (L, CS)  b = β f_n/λ; normal balance (2.32):     rolling (2.34):
                   f_n − β f_t/λ + q(ω̂1 − ω̂) = P cosθ      (1+λ)ω̂ = ω̂1 + λω̂2;
                                                           slipping: f_t = μf σ f_n
two, held          ω̂1 = ω̂ (no pivot); normal balance       rigid: ω̂2 = ω̂;
(CSL, C2L)         (2.48): f_n − Σβ_i f_t,i/λ = P cosθ      sliding: f_t = μf σ f_n
=================  ====================================  ==============================

with P the normal load per cosθ and q = (squeeze per β)·β (see :mod:`.hydro`; CS is
the one-contact set at β = 0, so q = 0 and b = 0 there).  σ = ±1 is the sign of the
slip velocity v̂ = (1+λ)ω̂ − ω̂1 − λω̂2 (velocity of sphere 1's contact point relative to
sphere 2's along e_θ, over a1), which friction opposes.

Held contacts leave the split of friction between the two contacts open in rigid
motion.  Our closure is equal mobilisation, f_t,i/f_n,i = f_t/f_n for every contact
(docs/model.md): it is exact for one contact and for sliding (f_t,i = μf σ f_n,i), so in
every case Σβ_i f_t,i/λ = f_t b/f_n.  In sliding that is μf σ b (linear).  In rigid
motion f_n appears in the normal row alone, so the system is solved with that row at
f_n = P cosθ and f_n is then the larger root of f_n² − P cosθ f_n − f_t b = 0: the one
that tends to P cosθ as b → 0 while P cosθ > 0, and the one continuous in θ where
P cosθ changes sign at π/2 (past π/2 the load pulls, and the releases end the hold).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .hydro import Local

W1, W2, W, FT, B, FN = range(6)

#: Stages and the modes each can be in (the first is the no-slip one).
MODES = {
    "NC": ("none",),
    "L": ("rolling", "slipping"),
    "CS": ("rolling", "slipping"),
    "CSL": ("rigid", "sliding"),
    "C2L": ("rigid", "sliding"),
}


@dataclass(frozen=True)
class Solution:
    """Rates and contact forces of one stage solve (scaled as in the paper).

    ``f_n_each`` holds the normal force at each contact in the order the angles were
    given (CSL: large bump, then small bumps); ``slip`` is v̂.
    """

    omega1: float
    omega2: float
    omega: float
    f_t: float
    b: float
    f_n: float
    f_n_each: tuple[float, ...]
    slip: float


def solve(
    local: Local,
    lam: float,
    mu_f: float,
    theta: float,
    betas: tuple[float, ...],
    stick: bool = True,
    sigma: int = 0,
) -> Solution:
    """Solve one stage/mode at angle ``theta``.

    Parameters
    ----------
    local : Local
        Hydrodynamics at the current gap.
    lam, mu_f : float
        λ and μf.
    theta : float
        Angle of the line of centres from gravity (rad).
    betas : tuple of float
        Angles (on sphere 1, from the line of centres) of the contacts: ``()`` no
        contact, ``(β,)`` one contact (``(0.0,)`` the small bumps), two angles for
        held contact on two bumps (CSL: ``(β_L, 0.0)``; C2L: ``(β_A, β_B)``).
    stick : bool
        Rolling (one contact) or rigid (two) when true; else slipping/sliding.
    sigma : {-1, 1}
        Sign of the slip velocity when slipping.
    """
    k = local.coef.k
    sin_t, cos_t = math.sin(theta), math.cos(theta)
    a = np.zeros((6, 6))
    c = np.zeros(6)
    for i in range(3):  # mobility rows, eqs. (2.27)-(2.29)
        a[i, i] = 1.0
        a[i, FT] = -k[i, 1]
        a[i, B] = -k[i, 2]
        c[i] = k[i, 0] * sin_t
    n = len(betas)
    load = local.load * cos_t
    friction = mu_f * sigma
    if n == 0:
        a[3, FT] = a[4, B] = a[5, FN] = 1.0
    elif n == 1:
        beta = betas[0]
        q = local.squeeze * beta
        a[3, B], a[3, FN] = 1.0, -beta / lam  # lever of one contact
        a[4, FN], a[4, FT], a[4, W1], a[4, W] = 1.0, -beta / lam, q, -q  # (2.32)
        c[4] = load
        if stick:  # rolling, eq. (2.34)
            a[5, W], a[5, W1], a[5, W2] = 1.0 + lam, -1.0, -lam
        else:
            a[5, FT], a[5, FN] = 1.0, -friction
    elif n == 2:
        a[3, W1], a[3, W] = 1.0, -1.0  # held: no pivot, beta1 frozen
        a[4, FN] = 1.0  # (2.48)
        c[4] = load
        if stick:
            a[5, W2], a[5, W] = 1.0, -1.0
        else:
            a[4, B] = -friction
            a[5, FT], a[5, FN] = 1.0, -friction
    else:
        raise ValueError(f"betas = {betas!r}: at most two simultaneous contacts")
    w1, w2, w, f_t, b, f_n = np.linalg.solve(a, c).tolist()
    if n == 2 and stick:  # equal mobilisation: f_n^2 - load f_n - f_t b = 0
        f_n = 0.5 * (load + math.sqrt(max(load * load + 4.0 * f_t * b, 0.0)))
    return Solution(
        omega1=w1,
        omega2=w2,
        omega=w,
        f_t=f_t,
        b=b,
        f_n=f_n,
        f_n_each=split_normal(f_n, b, betas, lam),
        slip=(1.0 + lam) * w - w1 - lam * w2,
    )


def split_normal(f_n: float, b: float, betas: tuple[float, ...], lam: float) -> tuple[float, ...]:
    """Normal force at each contact from the total f_n and the lever b = Σβ_i f_n,i/λ.

    For two contacts f_n,A + f_n,B = f_n and (β_A f_n,A + β_B f_n,B)/λ = b; for the
    large bump of CSL (β_B = 0) this is f_n^L = λ b/β_L (eq. 2.49 solved for b, which
    stays finite as β_L → 0 while f_n^L ∝ sinθ/β_L).
    """
    if len(betas) < 2:
        return (f_n,) if betas else ()
    beta_a, beta_b = betas
    f_a = (lam * b - beta_b * f_n) / (beta_a - beta_b)
    return (f_a, f_n - f_a)
