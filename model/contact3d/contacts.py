"""Rates and contact forces of one contact set and friction mode: one linear solve.

docs/contact3d.md, §3.  Tangent vectors are (e_θ, e_φ) pairs: w1, w2 the force-like
rotation rates of the spheres (ωi = J wi), w the rate of the line of centres
(ė_r = −w), f the total friction on sphere 2, F_i the normal force at contact i of
offset β_i (the small-bump layer has β = 0), b = Σ F_i β_i/λ the lever.  The rows are

    mobility   (w1, w2, w) = R · (sinθ e_θ, f, b)                             (2.27)–(2.29)
    normal     Σ F_i − c − q dξ/dT = P cosθ,      q = (1 + λ)/(2G)             (2.31), (2.48)
    contact i  dξ/dT + 2 β_i·(w1 − w)/(κλ) = 0    (held on its cap)             (2.30)
    friction   stick: v = (1 + λ)w − w1 − λw2 = 0                             (2.34)
               slip:  f = μf (Σ F_i) û                                         (2.41)
               none:  f = 0

with c = Σ β_i·f_i/λ the friction's part along e_r: β_1·f/λ for one contact, μf û·b in
slip, and f·b/ΣF with several contacts in stick (equal mobilisation), where every
unknown is affine in c and c is the root of a quadratic (:func:`solve`).

The mobility rows are substituted into the others, leaving (f, dξ/dT, F_1 … F_m): at
most six unknowns, solved by Gaussian elimination with partial pivoting on Python
floats (for systems this small numpy's per-call overhead would dominate the cost).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Friction modes.
MODES = ("none", "stick", "slip")


@dataclass(frozen=True)
class Solution3D:
    """One solve: rates, forces, slip velocity (paper scaling; (e_θ, e_φ) components).

    ``F`` holds the normal force of each contact in the order given; ``v`` the slip
    velocity (1 + λ)w − w1 − λw2; ``xidot`` dξ/dT.
    """

    w1: tuple[float, float]
    w2: tuple[float, float]
    w: tuple[float, float]
    f: tuple[float, float]
    xidot: float
    F: tuple[float, ...]
    v: tuple[float, float]

    @property
    def f_n(self) -> float:
        """Total normal force Σ F_i."""
        return float(sum(self.F))

    @property
    def f_t(self) -> float:
        """|f|."""
        return math.hypot(self.f[0], self.f[1])


def independent(betas, kappa: float, lam: float) -> bool:
    """The contact rows constrain independent motions (else F is indeterminate).

    Each held contact fixes one combination of (dξ/dT, w1 − w); more than three, or
    dependent ones, leave the normal forces statically indeterminate.
    """
    m = len(betas)
    if m <= 1:
        return True
    if m > 3:
        return False
    rows = np.column_stack([np.ones(m), 2.0 * np.asarray(betas, dtype=float) / (kappa * lam)])
    sv = np.linalg.svd(rows, compute_uv=False)
    return bool(sv[-1] > 1e-9 * sv[0])


def _gauss(a: list[list[float]], b: list[list[float]]) -> list[list[float]]:
    """Solve a x = b (two right-hand sides, the columns of b) by elimination; a, b overwritten."""
    n = len(a)
    for col in range(n):
        piv, best = col, abs(a[col][col])
        for r in range(col + 1, n):
            v = abs(a[r][col])
            if v > best:
                piv, best = r, v
        if best == 0.0:
            raise np.linalg.LinAlgError("singular contact system")
        if piv != col:
            a[col], a[piv] = a[piv], a[col]
            b[col], b[piv] = b[piv], b[col]
        ac, bc = a[col], b[col]
        inv = 1.0 / ac[col]
        for r in range(col + 1, n):
            ar = a[r]
            fac = ar[col] * inv
            if fac != 0.0:
                for cc in range(col + 1, n):
                    ar[cc] -= fac * ac[cc]
                br = b[r]
                br[0] -= fac * bc[0]
                br[1] -= fac * bc[1]
    x = [[0.0, 0.0] for _ in range(n)]
    for r in range(n - 1, -1, -1):
        ar = a[r]
        s0, s1 = b[r]
        for cc in range(r + 1, n):
            s0 -= ar[cc] * x[cc][0]
            s1 -= ar[cc] * x[cc][1]
        x[r][0], x[r][1] = s0 / ar[r], s1 / ar[r]
    return x


def solve(
    rates,
    load: float,
    q: float,
    theta: float,
    betas,
    mode: str,
    lam: float,
    mu: float,
    kappa: float,
    alpha: float = 0.0,
) -> Solution3D:
    """Solve one contact set in one friction mode at angle θ (module docstring).

    Parameters
    ----------
    rates : sequence (6, 5)
        :meth:`sedtrack.model.contact3d.mobility.TangentRates.at` at the gap (rows w1, w2, w as
        (θ, φ) pairs; columns sinθ e_θ, f_θ, f_φ, b_θ, b_φ), as nested lists or an array.
    load, q : float
        Normal load per cosθ, P, and the squeeze coefficient (1 + λ)/(2G).
    theta : float
        Polar angle of the line of centres (rad).
    betas : sequence (m, 2)
        Contact offsets (e_θ, e_φ components; rad), the small bumps at (0, 0).
    mode : {"none", "stick", "slip"}
        ``none`` needs m = 0.
    lam, mu, kappa : float
        λ, μf, cap factor κ.
    alpha : float
        Slip direction û = (cos α, sin α) (rad), for ``slip``.
    """
    s, c = math.sin(theta), math.cos(theta)
    r = rates
    # rows of w1, w2, w: constant part A, friction part B (2×2), lever part C (2×2)
    A = [r[i][0] * s for i in range(6)]
    B = [(r[i][1], r[i][2]) for i in range(6)]
    C = [(r[i][3], r[i][4]) for i in range(6)]
    # slip velocity v = (1 + λ)w − w1 − λw2 and relative rate d = w1 − w, per component
    p = 1.0 + lam
    av = [p * A[4 + j] - A[j] - lam * A[2 + j] for j in range(2)]
    bv = [[p * B[4 + j][i] - B[j][i] - lam * B[2 + j][i] for i in range(2)] for j in range(2)]
    cv = [[p * C[4 + j][i] - C[j][i] - lam * C[2 + j][i] for i in range(2)] for j in range(2)]
    ad = [A[j] - A[4 + j] for j in range(2)]
    bd = [[B[j][i] - B[4 + j][i] for i in range(2)] for j in range(2)]
    cd = [[C[j][i] - C[4 + j][i] for i in range(2)] for j in range(2)]
    betas = [(float(bt), float(bp)) for bt, bp in betas]
    m = len(betas)
    ua, ub = math.cos(alpha), math.sin(alpha)
    k = 2.0 / (kappa * lam)
    n = 3 + m  # unknowns fθ, fφ, dξ/dT, F_1 … F_m
    a = [[0.0] * n for _ in range(n)]
    rhs = [[0.0, 0.0] for _ in range(n)]
    # normal balance
    a[0][2] = -q
    rhs[0][0] = load * c
    rhs[0][1] = 1.0  # the c of equal mobilisation (second right-hand side)
    for j, (bt, bp) in enumerate(betas):
        a[0][3 + j] = 1.0 - mu * (ua * bt + ub * bp) / lam if mode == "slip" else 1.0
    if mode == "stick" and m == 1:
        a[0][0], a[0][1] = -betas[0][0] / lam, -betas[0][1] / lam
    # contacts held: dξ/dT + k β_i·(ad + bd f + cd b) = 0
    for i, (bt, bp) in enumerate(betas):
        row = a[1 + i]
        row[0] = k * (bt * bd[0][0] + bp * bd[1][0])
        row[1] = k * (bt * bd[0][1] + bp * bd[1][1])
        row[2] = 1.0
        for j, (ct, cp) in enumerate(betas):
            row[3 + j] = (
                k
                * (bt * (cd[0][0] * ct + cd[0][1] * cp) + bp * (cd[1][0] * ct + cd[1][1] * cp))
                / lam
            )
        rhs[1 + i][0] = -k * (bt * ad[0] + bp * ad[1])
    # friction
    u = (ua, ub)
    for jj in range(2):
        row = a[1 + m + jj]
        if mode == "stick":
            row[0], row[1] = bv[jj][0], bv[jj][1]
            for j, (ct, cp) in enumerate(betas):
                row[3 + j] = (cv[jj][0] * ct + cv[jj][1] * cp) / lam
            rhs[1 + m + jj][0] = -av[jj]
        else:
            row[jj] = 1.0
            if mode == "slip":
                for j in range(m):
                    row[3 + j] = -mu * u[jj]
    x = _gauss(a, rhs)
    if mode == "stick" and m >= 2:
        x0 = [row[0] for row in x]
        x1 = [row[1] for row in x]
        n0, n1 = sum(x0[3:]), sum(x1[3:])
        f0, f1 = x0[:2], x1[:2]
        b0 = [sum(x0[3 + j] * betas[j][i] for j in range(m)) / lam for i in range(2)]
        b1 = [sum(x1[3 + j] * betas[j][i] for j in range(m)) / lam for i in range(2)]
        qa = n1 - (f1[0] * b1[0] + f1[1] * b1[1])
        qb = n0 - (f0[0] * b1[0] + f0[1] * b1[1]) - (f1[0] * b0[0] + f1[1] * b0[1])
        qc = -(f0[0] * b0[0] + f0[1] * b0[1])
        cc = _larger_root(qa, qb, qc, n0, n1)
        z = [x0[i] + cc * x1[i] for i in range(n)]
    else:
        z = [row[0] for row in x]
    f = (z[0], z[1])
    forces = tuple(z[3:])
    b = [sum(forces[j] * betas[j][i] for j in range(m)) / lam for i in range(2)]
    w = [A[i] + B[i][0] * f[0] + B[i][1] * f[1] + C[i][0] * b[0] + C[i][1] * b[1] for i in range(6)]
    v = (p * w[4] - w[0] - lam * w[2], p * w[5] - w[1] - lam * w[3])
    return Solution3D(
        w1=(w[0], w[1]), w2=(w[2], w[3]), w=(w[4], w[5]), f=f, xidot=z[2], F=forces, v=v
    )


def _larger_root(qa: float, qb: float, qc: float, n0: float, n1: float) -> float:
    """Root c of qa c² + qb c + qc = 0 giving the larger ΣF = n0 + c n1.

    In the plane qa = n1 = 1 and this is the root of f_n² − P cosθ f_n − f_t b = 0 that
    ``sedtrack.model.contact.stages.solve`` takes (the discriminant clamped at 0 likewise).
    """
    if abs(qa) <= 1e-14 * max(abs(qb), 1e-300):
        return -qc / qb
    disc = math.sqrt(max(qb * qb - 4.0 * qa * qc, 0.0))
    roots = ((-qb + disc) / (2.0 * qa), (-qb - disc) / (2.0 * qa))
    return max(roots, key=lambda cc: n0 + cc * n1)


def slip_residual(sol: Solution3D, alpha: float) -> tuple[float, float]:
    """(v × û, v·û) for slip direction α: zero and ≥ 0 when the friction opposes the slip."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    return float(sol.v[0] * sa - sol.v[1] * ca), float(sol.v[0] * ca + sol.v[1] * sa)
