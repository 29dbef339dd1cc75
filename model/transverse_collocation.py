"""Transverse two-sphere problems solved by bispherical collocation (test oracle).

An exact, deliberately slow solution of the cos φ Stokes problems of two rigid spheres
(translation perpendicular to the line of centres, rotation about an axis perpendicular
to it), used as an oracle for the Y^A, Y^B, Y^C resistance functions of Jeffrey & Onishi
(1984) where the twin-multipole series are hard to converge (1e-4 ≤ ξ = s − 2 ≤ 0.1).  It
shares nothing with the series or with any recurrence between bispherical coefficients:
every condition is imposed pointwise and the forces and torques are surface integrals of
the traction.  These are the functions entering the paper's k1…k9 and (2.21)–(2.24).

Geometry.  Sphere 1 (radius 1) is the surface τ = τ1 > 0, sphere 2 (radius λ) τ = −τ2 of
the bispherical coordinates z = c sinh τ/(cosh τ − cos η), ρ = c sin η/(cosh τ − cos η),
with c = sinh τ1 = λ sinh τ2 and the centres at z1 = cosh τ1, z2 = −λ cosh τ2; d, the unit
vector from sphere 1 to sphere 2, is −e_z.  c is formed from ξ without cancellation.

Representation.  v = ½ x P + u with P and u harmonic solves the Stokes equations with
pressure μP (∇²v = ∇P); ∇·v = ½(3P + x·∇P) + ∇·u is then harmonic and decays, so it
vanishes in the fluid when it vanishes on both spheres.  For the cos φ mode
P = Q cos φ, u = (U0 + U2 cos 2φ, U2 sin 2φ, W cos φ), with Q, W of azimuthal order 1, U0
of order 0 and U2 of order 2, each a sum of the separable harmonics
(cosh τ − μ)^½ g_n(τ) P_n^m(μ), μ = cos η, with g_n = sinh(k(τ + τ2))/sinh(kT) (the family
of sphere 1: 1 on sphere 1, 0 on sphere 2) or sinh(k(τ1 − τ))/sinh(kT) (sphere 2),
k = n + ½, T = τ1 + τ2.  On each sphere, with A = ¼ρQ + U0, B = ¼ρQ + U2, C = ½zQ + W,

    v = (A + B cos 2φ, B sin 2φ, C cos φ) = U e_x + Ω e_y × (x − x_α)
      ⇔ A = U + Ω(z − z_α),  B = 0,  C = −Ωρ,
    ∇·v = [½(3Q + ρ∂ρQ + z∂zQ) + ∂ρU0 + ∂ρU2 + 2U2/ρ + ∂zW] cos φ = 0,

imposed at Gauss–Legendre nodes in μ on each sphere (square collocation, as many nodes
per condition as terms per harmonic family).  Derivatives in ρ and z come from the
analytic τ, η derivatives of each basis function through the inverse Jacobian of the
coordinate map at the node; P_n^m(cos η) and ∂η P_n^m are evaluated pointwise.

Forces and torques.  F_α = −∫ σ·n dS, L_α = −∫ (x − x_α) × σ·n dS (what the sphere exerts
on the fluid, J&O eqs. 1.6–1.8), σ = −pI + μ(∇v + ∇vᵀ), integrated with Gauss–Legendre
nodes in μ (dS = c²/(cosh τ − μ)² dμ dφ; the nodes cluster at μ = ±1, where the far cap
and the gap sit; weights computed in extended precision, :func:`gauss_legendre_eta`) and
the trapezoidal rule in φ (exact for the trigonometric degree of the integrand).
Normalised as F = 3π(a_α + a_β) Y^A U, L = π(a_α + a_β)² Y^B (U × d),
F = π(a_α + a_β)² Y^B_βα (d × Ω), L = π(a_α + a_β)³ Y^C Ω.

Cost and accuracy.  One dense LU of 4(N1 + N2) unknowns, N_α ∝ 1/τ_α ∝ (λξ)^(−½) for the
larger sphere, so the cost grows steeply towards contact; at ξ = 1e-4 the terms are capped
by memory.  The accuracy per (λ, ξ) is the ``accuracy`` column of
tests/hydrodynamics/data/transverse_oracle.csv (a convergence study in terms and
quadrature nodes, written by tests/benchmarks/transverse_oracle_table.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.linalg
import scipy.special

#: Terms of the harmonic families of sphere α: ceil(TERMS_PER_INVERSE_TAU/τ_α).  The rigid
#: data on sphere α have bispherical coefficients decaying like exp(−n τ_α); with fewer
#: terms the functions change geometrically, and the default sits at the round-off floor
#: (reports/numerics/choices.md, "Collocation oracle: terms").
TERMS_PER_INVERSE_TAU = 24.0
#: Minimum number of terms per family.
MIN_TERMS = 12
#: Gauss–Legendre nodes in μ for the traction integrals, per term of the sphere's family.
QUADRATURE_RATIO = 1.5
#: Trapezoidal nodes in φ: the force and torque integrands are trigonometric polynomials
#: of degree ≤ 5 in φ (stress ≤ 3, normal 1, lever arm 1), integrated exactly by 8 nodes
#: (exact up to degree 7).
PHI_NODES = 8
#: Azimuthal order of each harmonic family (P = Q cos φ, u = (U0 + U2 cos 2φ, U2 sin 2φ,
#: W cos φ)).
ORDERS = {"Q": 1, "U0": 0, "U2": 2, "W": 1}
#: The ten canonical functions (Y21C = Y12C by reciprocity is reported apart).
NAMES = ("Y11A", "Y12A", "Y22A", "Y11B", "Y12B", "Y21B", "Y22B", "Y11C", "Y12C", "Y22C")


def _check(name: str, value, lower: float) -> float:
    """``value`` as a float if finite and > ``lower``, else ValueError naming it."""
    v = float(value)
    if not (math.isfinite(v) and v > lower):
        raise ValueError(f"{name} must be finite and > {lower:g}, got {value!r}")
    return v


@dataclass(frozen=True)
class TwoSphereGeometry:
    """Bispherical description of the pair (a1 = 1, a2 = λ, r = (1 + λ)(1 + ξ/2)).

    Parameters
    ----------
    lam : float
        Size ratio a2/a1 > 0.
    xi : float
        Gap ξ = s − 2 > 0.
    """

    lam: float
    xi: float

    def __post_init__(self):
        object.__setattr__(self, "lam", _check("lam", self.lam, 0.0))
        object.__setattr__(self, "xi", _check("xi", self.xi, 0.0))

    @property
    def c(self) -> float:
        """Focal distance, c² = (r² − (1+λ)²)(r² − (1−λ)²)/(4r²), r² − (1+λ)² = (1+λ)²ξ(1+ξ/4)."""
        p = 1.0 + self.lam
        r = p * (1.0 + 0.5 * self.xi)
        return math.sqrt(
            p * p * self.xi * (1.0 + 0.25 * self.xi) * (r * r - (1.0 - self.lam) ** 2)
        ) / (2.0 * r)

    @property
    def taus(self) -> tuple[float, float]:
        """(τ1, τ2): sphere 1 is τ = τ1, sphere 2 is τ = −τ2."""
        return math.asinh(self.c), math.asinh(self.c / self.lam)

    @property
    def centres(self) -> tuple[float, float]:
        """z of the centres, cosh τ1 and −λ cosh τ2."""
        t1, t2 = self.taus
        return math.cosh(t1), -self.lam * math.cosh(t2)


def default_terms(geom: TwoSphereGeometry, scale: float = 1.0) -> tuple[int, int]:
    """Terms per family of each sphere, scale · TERMS_PER_INVERSE_TAU/τ_α (≥ MIN_TERMS)."""
    return tuple(max(MIN_TERMS, math.ceil(scale * TERMS_PER_INVERSE_TAU / t)) for t in geom.taus)


def legendre_table(eta: np.ndarray, n_max: int, m_max: int = 3) -> np.ndarray:
    """P_n^m(cos η) for 0 ≤ m ≤ m_max, 0 ≤ n ≤ n_max: array (m_max+1, len(eta), n_max+1).

    No Condon–Shortley phase: P_n^m = sin^m η d^m P_n/dμ^m, P_m^m = (2m−1)!! sin^m η, then
    the three-term recurrence in degree at fixed order (used for pointwise values only).
    """
    mu, sn = np.cos(eta), np.sin(eta)
    out = np.zeros((m_max + 1, eta.size, n_max + 1))
    for m in range(min(m_max, n_max) + 1):
        t = out[m]
        t[:, m] = math.prod(range(1, 2 * m, 2)) * sn**m
        if m + 1 <= n_max:
            t[:, m + 1] = (2 * m + 1) * mu * t[:, m]
        for deg in range(m + 1, n_max):
            t[:, deg + 1] = ((2 * deg + 1) * mu * t[:, deg] - (deg + m) * t[:, deg - 1]) / (
                deg - m + 1
            )
    return out


def legendre_columns(table: np.ndarray, m: int, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """P_n^m(cos η) and ∂η P_n^m(cos η) from :func:`legendre_table` (needs m + 1 ≤ m_max).

    ∂η P_n^m = ½[(n+m)(n−m+1) P_n^(m−1) − P_n^(m+1)] for m ≥ 1 and ∂η P_n = −P_n^1 (no
    division by sin η near the poles).
    """
    if m == 0:
        return table[0][:, n], -table[1][:, n]
    return table[m][:, n], 0.5 * ((n + m) * (n - m + 1) * table[m - 1][:, n] - table[m + 1][:, n])


def _norm(m: int, n: np.ndarray) -> np.ndarray:
    """sqrt((2n+1)/2 · (n−m)!/(n+m)!), which scales P_n^m to O(1) (a column scaling)."""
    out = np.sqrt(n + 0.5)
    for k in range(-m + 1, m + 1):
        out = out / np.sqrt(n + k)
    return out


@dataclass(frozen=True)
class _Surface:
    """Gauss–Legendre nodes in μ on the sphere τ = ``tau`` and the coordinate map there."""

    tau: float
    eta: np.ndarray
    weight: np.ndarray
    rho: np.ndarray
    z: np.ndarray
    jacobian: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # ρ_τ, ρ_η, z_τ, z_η
    denom: np.ndarray  # cosh τ − cos η
    legendre: np.ndarray


@lru_cache(maxsize=32)
def gauss_legendre_eta(nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre rule in μ = cos η, returned as (η_j, w_j), accurate to round-off.

    The library rules (``scipy.special.roots_legendre``, ``numpy.polynomial.legendre.
    leggauss``) lose relative accuracy in their weights near μ = ±1 at thousands of nodes
    (reports/numerics/choices.md, "Gauss–Legendre weights"), which limits the traction
    integrals, whose integrand peaks at μ → 1 like (cosh τ − μ)⁻².  Here their nodes are
    refined by Newton steps on P_n in extended precision (``np.longdouble``), the weights
    are 2/((1 − μ²) P_n'(μ)²) there, and η = arccos μ is formed before rounding to double
    (full relative precision of η, hence of 1 − μ = 2 sin²(η/2), near the poles).
    """
    x = scipy.special.roots_legendre(nodes)[0].astype(np.longdouble)

    def legendre_and_derivative(t):
        p_prev, p = np.ones_like(t), t.copy()
        for k in range(1, nodes):
            p_prev, p = p, ((2 * k + 1) * t * p - k * p_prev) / (k + 1)
        return p, nodes * (t * p - p_prev) / (t * t - 1)

    for _ in range(2):
        p, dp = legendre_and_derivative(x)
        x = x - p / dp
    dp = legendre_and_derivative(x)[1]
    weight = 2 / ((1 - x) * (1 + x) * dp * dp)
    return np.arccos(x).astype(float), weight.astype(float)


def _surface(c: float, tau: float, nodes: int, n_max: int) -> _Surface:
    eta, w = gauss_legendre_eta(nodes)
    mu = np.cos(eta)
    sh2, s2 = 2.0 * math.sinh(0.5 * tau) ** 2, 2.0 * np.sin(0.5 * eta) ** 2
    denom = sh2 + s2  # cosh τ − cos η, free of cancellation
    d2 = denom * denom
    z_tau = c * (s2 - sh2 * mu) / d2  # 1 − cosh τ cos η = 2 sin²(η/2) − 2 sinh²(τ/2) cos η
    z_eta = -c * math.sinh(tau) * np.sin(eta) / d2
    return _Surface(
        tau,
        eta,
        w,
        c * np.sin(eta) / denom,
        c * math.sinh(tau) / denom,
        (z_eta, -z_tau, z_tau, z_eta),
        denom,
        legendre_table(eta, n_max),
    )


def _radial(total: float, owner: int, own: bool, k: np.ndarray):
    """g_n and dg_n/dτ of the family of sphere ``owner`` on its own or on the other sphere.

    g = sinh(k(τ + τ2))/sinh(kT) (owner 1) or sinh(k(τ1 − τ))/sinh(kT) (owner 2), T = τ1 + τ2.
    """
    e = -np.expm1(-2.0 * k * total)
    slope = k * (1.0 + np.exp(-2.0 * k * total)) / e if own else k * 2.0 * np.exp(-k * total) / e
    sign = 1.0 if owner == 1 else -1.0
    return (np.ones_like(k) if own else np.zeros_like(k)), sign * slope


def _basis(surf: _Surface, total: float, own: bool, m: int, owner: int, n_terms: int):
    """Value, ∂ρ and ∂z of one family's harmonics (cosh τ − μ)^½ g_n P_n^m at the nodes."""
    n = np.arange(m, m + n_terms)
    p, p_eta = legendre_columns(surf.legendre, m, n)
    scale = _norm(m, n)
    p, p_eta = p * scale, p_eta * scale
    g, g_tau = _radial(total, owner, own, n + 0.5)
    root = np.sqrt(surf.denom)[:, None]
    root_tau = (math.sinh(surf.tau) / 2.0) / root
    root_eta = (np.sin(surf.eta)[:, None] / 2.0) / root
    f_tau = (root_tau * g + root * g_tau) * p
    f_eta = (root * p_eta + root_eta * p) * g
    rho_tau, rho_eta, z_tau, z_eta = (a[:, None] for a in surf.jacobian)
    det = z_tau * rho_eta - z_eta * rho_tau  # = −c²/(cosh τ − cos η)²
    return (
        root * g * p,
        (z_tau * f_eta - z_eta * f_tau) / det,
        (f_tau * rho_eta - f_eta * rho_tau) / det,
    )


def _layout(n_terms: tuple[int, int]) -> list[tuple[str, int, slice]]:
    """(family, owner, columns) of every unknown block."""
    out, start = [], 0
    for owner in (1, 2):
        for fam in ORDERS:
            out.append((fam, owner, slice(start, start + n_terms[owner - 1])))
            start += n_terms[owner - 1]
    return out


def _blocks(surf: _Surface, geom: TwoSphereGeometry, sphere: int, n_terms):
    """Yield (family, columns, (value, ∂ρ, ∂z)) of every family on sphere ``sphere``.

    One family at a time, so that only one block of basis values is held in memory.
    """
    total = sum(geom.taus)
    for fam, owner, cols in _layout(n_terms):
        yield (
            fam,
            cols,
            _basis(surf, total, owner == sphere, ORDERS[fam], owner, n_terms[owner - 1]),
        )


def _collocation_rows(
    surf: _Surface, geom: TwoSphereGeometry, sphere: int, n_terms, out: np.ndarray
) -> None:
    """Write the conditions A, B, C and ∇·v (cos φ part) on one sphere into ``out``.

    ``out`` (4·nodes × unknowns, zeroed) holds the four conditions one after the other.
    Each row is scaled to O(1) near the poles (A by (cosh τ − μ)^(−½), B by that and
    sin⁻²η, C by that and sin⁻¹η, ∇·v by min(c, 1) sin⁻¹η: near contact derivatives on
    the length scale c of the coordinates, whose metric is c/(cosh τ − μ), so that the
    systems at λ and 1/λ are mirror images up to a column scaling, to which partial
    pivoting is blind; far apart on the radius a1).  For a square system row scaling
    changes only the rounding: the scaled ∇·v rows lower the round-off floor near
    contact.
    """
    rho, z = surf.rho[:, None], surf.z[:, None]
    nodes = surf.eta.size
    scale = _row_scale(surf)[:, :, None]
    scale[3] *= min(geom.c, 1.0)  # ∇·v on the coordinates' length scale (see above)
    rows = [slice(k * nodes, (k + 1) * nodes) for k in range(4)]
    for fam, cols, (val, d_rho, d_z) in _blocks(surf, geom, sphere, n_terms):
        if fam == "Q":
            out[rows[0], cols] = scale[0] * 0.25 * rho * val
            out[rows[1], cols] = scale[1] * 0.25 * rho * val
            out[rows[2], cols] = scale[2] * 0.5 * z * val
            out[rows[3], cols] = scale[3] * 0.5 * (3.0 * val + rho * d_rho + z * d_z)
        elif fam == "U0":
            out[rows[0], cols] = scale[0] * val
            out[rows[3], cols] = scale[3] * d_rho
        elif fam == "U2":
            out[rows[1], cols] = scale[1] * val
            out[rows[3], cols] = scale[3] * (d_rho + 2.0 * val / rho)
        else:  # W
            out[rows[2], cols] = scale[2] * val
            out[rows[3], cols] = scale[3] * d_z


def _sphere_surface(geom: TwoSphereGeometry, sphere: int, nodes: int, n_terms) -> _Surface:
    tau = geom.taus[0] if sphere == 1 else -geom.taus[1]
    return _surface(geom.c, tau, nodes, max(n_terms) + 3)


def _conditions(geom: TwoSphereGeometry, n_terms, nodes: tuple[int, int]):
    """The collocation matrix (Fortran order, filled in place) and the data of the four
    unit motions, with ``nodes`` Gauss nodes per condition on each sphere."""
    unknowns = 4 * sum(n_terms)
    matrix = np.zeros((4 * sum(nodes), unknowns), order="F")
    data = np.zeros((4 * sum(nodes), 4))
    start = 0
    for sphere in (1, 2):
        surf = _sphere_surface(geom, sphere, nodes[sphere - 1], n_terms)
        stop = start + 4 * nodes[sphere - 1]
        _collocation_rows(surf, geom, sphere, n_terms, matrix[start:stop])
        for col in range(4):  # unit motions U1, Ω1, U2, Ω2
            u, om = np.eye(4)[col, 2 * sphere - 2 : 2 * sphere]
            data[start:stop, col] = _rigid_data(surf, geom.centres[sphere - 1], u, om)
        start = stop
    return matrix, data


def _row_scale(surf: _Surface) -> np.ndarray:
    root, sn = np.sqrt(surf.denom), np.sin(surf.eta)
    return np.stack([1.0 / root, 1.0 / (sn * sn * root), 1.0 / (sn * root), 1.0 / sn])


def _rigid_data(surf: _Surface, centre: float, u: float, omega: float) -> np.ndarray:
    """A = U + Ω(z − z_α), B = 0, C = −Ωρ, ∇·v = 0, scaled as the rows."""
    zero = np.zeros_like(surf.z)
    data = np.stack([u + omega * (surf.z - centre), zero, -omega * surf.rho, zero])
    return (data * _row_scale(surf)).ravel()


@dataclass(frozen=True)
class TransverseResistance:
    """The normalised 4×4 transverse resistance matrix of the pair.

    ``matrix`` rows: F1x, L1y, F2x, L2y (exerted on the fluid); columns: U1x, Ω1y, U2x,
    Ω2y; each entry divided by its J&O prefactor, so that with d = −e_z it reads

        [[Y11A, Y11B, Y12A, Y21B],
         [Y11B, Y11C, Y12B, Y12C],
         [Y21A, Y12B, Y22A, Y22B],
         [Y21B, Y21C, Y22B, Y22C]]

    where the force entries in the rotation columns carry Y^B_βα (F_α = B_βαᵀ Ω_β) and
    every pair of entries equal by reciprocity is computed independently.
    """

    lam: float
    s: float
    n_terms: tuple[int, int]
    n_quad: tuple[int, int]
    matrix: np.ndarray

    @property
    def values(self) -> dict[str, float]:
        """The ten functions: Y^A from forces, Y^B from torques due to translation, Y^C."""
        m = self.matrix
        return {
            "Y11A": m[0, 0],
            "Y12A": m[0, 2],
            "Y22A": m[2, 2],
            "Y11B": m[1, 0],
            "Y12B": m[1, 2],
            "Y21B": m[3, 0],
            "Y22B": m[3, 2],
            "Y11C": m[1, 1],
            "Y12C": m[1, 3],
            "Y22C": m[3, 3],
        }

    @property
    def y21c(self) -> float:
        """Y21C from the torque on sphere 2 due to rotation of sphere 1."""
        return float(self.matrix[3, 1])

    @property
    def reciprocity(self) -> dict[str, float]:
        """Differences of entries equal by reciprocity (each vanishes for the exact solution)."""
        m = self.matrix
        return {
            "Y12C-Y21C": m[1, 3] - m[3, 1],
            "Y12A-Y21A": m[0, 2] - m[2, 0],
            "Y11B force-torque": m[0, 1] - m[1, 0],
            "Y12B force-torque": m[2, 1] - m[1, 2],
            "Y21B force-torque": m[0, 3] - m[3, 0],
            "Y22B force-torque": m[2, 3] - m[3, 2],
        }


@dataclass(frozen=True)
class TransverseSolution:
    """Harmonic coefficients of the four unit motions U1x, Ω1y, U2x, Ω2y (columns)."""

    geom: TwoSphereGeometry
    n_terms: tuple[int, int]
    coefficients: np.ndarray

    def resistance(self, n_quad: tuple[int, int] | None = None) -> TransverseResistance:
        """Integrate the tractions with ``n_quad`` Gauss nodes in μ on each sphere.

        Default: QUADRATURE_RATIO times the terms of each sphere's families.
        """
        if n_quad is None:
            n_quad = tuple(math.ceil(QUADRATURE_RATIO * n) for n in self.n_terms)
        n_quad = _check_pair("n_quad", n_quad)
        geom = self.geom
        radii = (1.0, geom.lam)
        out = np.zeros((4, 4))
        for sphere in (1, 2):
            surf = _sphere_surface(geom, sphere, n_quad[sphere - 1], self.n_terms)
            fields = _fields(surf, geom, sphere, self.n_terms, self.coefficients)
            force, torque = _traction_moments(
                geom.c, surf, fields, geom.centres[sphere - 1], radii[sphere - 1]
            )
            out[2 * sphere - 2] = force
            out[2 * sphere - 1] = torque
        for i in range(4):
            for j in range(4):
                a_sum = radii[i // 2] + radii[j // 2]
                power = 1 + (i % 2) + (j % 2)  # A: (a+a), B: (a+a)², C: (a+a)³
                out[i, j] /= (3.0 if power == 1 else 1.0) * math.pi * a_sum**power
        return TransverseResistance(geom.lam, geom.xi + 2.0, self.n_terms, n_quad, out)

    def boundary_residual(self, nodes: tuple[int, int]) -> float:
        """Largest scaled residual of A, B, C and ∇·v at ``nodes`` other Gauss nodes per sphere.

        Rows scaled as in the collocation; the rigid data are O(1), so this is the error
        of the boundary conditions between the collocation nodes, relative to the data.
        """
        matrix, data = _conditions(self.geom, self.n_terms, _check_pair("nodes", nodes))
        return float(np.max(np.abs(matrix @ self.coefficients - data)))


def _check_pair(name: str, value) -> tuple[int, int]:
    pair = tuple(int(v) for v in value)
    if len(pair) != 2 or min(pair) < 4:
        raise ValueError(f"{name} must be two integers >= 4, got {value!r}")
    return pair


def _fields(
    surf: _Surface, geom: TwoSphereGeometry, sphere: int, n_terms, coefficients: np.ndarray
) -> dict[str, list[np.ndarray]]:
    """family → [value, ∂ρ, ∂z] at the nodes of one sphere, shape (nodes, 4 motions)."""
    out = {fam: [0.0, 0.0, 0.0] for fam in ORDERS}
    for fam, cols, mats in _blocks(surf, geom, sphere, n_terms):
        for i, mat in enumerate(mats):
            out[fam][i] = out[fam][i] + mat @ coefficients[cols]
    return out


def _traction_moments(c: float, surf: _Surface, fields, centre: float, radius: float):
    """F_x and L_y exerted on the fluid, −∫σ·n dS and −∫(x − x_α)×σ·n dS, per motion.

    v = (A + B cos 2φ, B sin 2φ, C cos φ), p = Q cos φ; ∂x = cos φ ∂ρ − sin φ ρ⁻¹∂φ,
    ∂y = sin φ ∂ρ + cos φ ρ⁻¹∂φ; the outward normal is (x − x_α)/a_α.
    """
    q, q_r, q_z = fields["Q"]
    rho, z = surf.rho[:, None], surf.z[:, None]
    quarter = [0.25 * rho * q, 0.25 * (q + rho * q_r), 0.25 * rho * q_z]  # ¼ρQ, ∂ρ, ∂z
    a = [quarter[i] + fields["U0"][i] for i in range(3)]
    b = [quarter[i] + fields["U2"][i] for i in range(3)]
    cc = [
        0.5 * z * q + fields["W"][0],
        0.5 * z * q_r + fields["W"][1],
        0.5 * (q + z * q_z) + fields["W"][2],
    ]
    phi = 2.0 * math.pi * np.arange(PHI_NODES) / PHI_NODES
    cp, sp, c2, s2 = (
        x[None, None, :] for x in (np.cos(phi), np.sin(phi), np.cos(2 * phi), np.sin(2 * phi))
    )
    a, b, cc = ([x[:, :, None] for x in y] for y in (a, b, cc))
    d_rho = [a[1] + b[1] * c2, b[1] * s2, cc[1] * cp]
    d_phi = [-2.0 * b[0] * s2, 2.0 * b[0] * c2, -cc[0] * sp]
    d_z = [a[2] + b[2] * c2, b[2] * s2, cc[2] * cp]
    inv_rho = 1.0 / rho[:, :, None]
    grad = [
        [cp * d_rho[j] - sp * inv_rho * d_phi[j] for j in range(3)],
        [sp * d_rho[j] + cp * inv_rho * d_phi[j] for j in range(3)],
        d_z,
    ]  # grad[i][j] = ∂_i v_j
    pressure = q[:, :, None] * cp
    rel = [rho[:, :, None] * cp, rho[:, :, None] * sp, (z - centre)[:, :, None] + 0.0 * cp]
    traction = [
        -pressure * rel[i] / radius
        + sum((grad[i][j] + grad[j][i]) * rel[j] for j in range(3)) / radius
        for i in range(3)
    ]
    ds = (c * c * surf.weight / surf.denom**2)[:, None, None] * (2.0 * math.pi / PHI_NODES)
    force = -np.sum(traction[0] * ds, axis=(0, 2))
    torque = -np.sum((rel[2] * traction[0] - rel[0] * traction[2]) * ds, axis=(0, 2))
    return force, torque


def solve_transverse(
    lam: float, s: float, n_terms: tuple[int, int] | None = None
) -> TransverseSolution:
    """Collocate the four unit motions U1x, Ω1y, U2x, Ω2y of the pair (one LU solve).

    Parameters
    ----------
    lam : float
        Size ratio a2/a1 > 0.
    s : float
        Scaled centre distance 2r/(a1 + a2) > 2.
    n_terms : (int, int), optional
        Harmonics per family of sphere 1 and of sphere 2 (default :func:`default_terms`);
        the nodes per condition on sphere α equal the terms of its families.
    """
    geom = TwoSphereGeometry(lam, _check("s", s, 2.0) - 2.0)
    n_terms = default_terms(geom) if n_terms is None else _check_pair("n_terms", n_terms)
    matrix, data = _conditions(geom, n_terms, n_terms)
    lu = scipy.linalg.lu_factor(matrix, overwrite_a=True, check_finite=False)
    coefficients = scipy.linalg.lu_solve(lu, data, check_finite=False)
    return TransverseSolution(geom, n_terms, coefficients)


def transverse_resistance(
    lam: float,
    s: float,
    n_terms: tuple[int, int] | None = None,
    n_quad: tuple[int, int] | None = None,
) -> TransverseResistance:
    """The transverse resistance functions at (λ, s): :func:`solve_transverse`, then the
    traction integrals (:meth:`TransverseSolution.resistance`)."""
    return solve_transverse(lam, s, n_terms).resistance(n_quad)
