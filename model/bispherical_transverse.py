"""Exact transverse two-sphere resistance (Y^A, Y^B, Y^C) in bispherical coordinates.

The problems of O'Neill & Majumdar (1970): two spheres translating normal to their line
of centres and rotating about the normal of the plane of motion, solved exactly for any
size ratio and gap as a banded linear system (derived here; verified below).

Coordinates.  z = c sinh τ/(cosh τ − μ), ρ = c sin η/(cosh τ − μ), μ = cos η; sphere 1
(radius 1) is τ = τ1 > 0, sphere 2 (radius λ) is τ = −τ2, c = sinh τ1 = λ sinh τ2, so the
unit vector from sphere 1 to sphere 2 is −e_z.  Write D = cosh τ − μ.

Representation.  For the cos φ mode (translation along x, rotation about y)

    v = ½ r Q̃ + u,   Q̃ = Q cos φ,   u_x = U0 + U2 cos 2φ,   u_y = U2 sin 2φ,   u_z = W cos φ,

with Q, W harmonics of azimuthal order 1, U0 of order 0 and U2 of order 2; then
μ∇²v = ∇p with p = μQ̃, and every such field decaying at infinity is a Stokes flow once
∇·v = 0.  Each harmonic is D^{1/2} Σ_n F_n(τ) P_n^m(μ) (Ferrers P_n^m, no Condon–Shortley
phase) with F_n a combination of e^{±(n+½)τ}; the unknowns are the values of F_n on the
two spheres, from which F_n' follows (F_n = [F_n(τ1) sinh k(τ+τ2) + F_n(−τ2) sinh k(τ1−τ)]
/ sinh kT, k = n + ½, T = τ1 + τ2).

Boundary conditions on each sphere, multiplied by D^{1/2} so that every term is a finite
combination of Legendre functions (banded in n):

* the cos 2φ part of v_x and v_y:  ¼ρQ + U2 = 0;
* the φ-mean of v_x:  ¼ρQ + U0 = U + Ω(z − z_b);
* v_z:  ½zQ + W = −Ωρ;
* continuity.  ∇·v = cos φ [(3/2)Q + ½ r·∇Q + ∂ρU0 + (∂ρ + 2/ρ)U2 + ∂zW] is harmonic and
  decays, so it vanishes everywhere once it vanishes on both spheres; in bispherical
  coordinates r·∇ = −(cosh τ sin η ∂η + sinh τ μ ∂τ), ∂z = −[(cosh τ μ − 1)∂τ +
  sinh τ sin η ∂η]/c, ∂ρ = [(cosh τ μ − 1)∂η − sinh τ sin η ∂τ]/c, and the 1/sin η parts
  of (∂ρ + 2/ρ)U2 cancel to 2 cosh τ D sin η U2/c.

The right-hand sides use D^{−1/2} = √2 Σ e^{−(n+½)|τ|} P_n(μ).

Forces and torques follow from the far field of the part of the flow singular inside
each sphere (the e^{+kτ} parts for sphere 1, e^{−kτ} for sphere 2): at infinity
D^{1/2} e^{±kτ} P_n^m ~ √2 c/r · (2cρ/r²)^m (n+m)!/((n−m)! 2^m m!) (1 ± 2kcz/r²), so the
Stokeslet (force on the fluid) is f = 4πμ √2 c² Σ n(n+1) Q_n^± and the rotlet (torque on
the fluid about the origin) 8πμ · (±√2 c² Σ (2n+1) U0_n^±).  Two identities of the far
field (the Stokeslet's pressure and velocity give the same f; the symmetric O(r⁻²) part
vanishes) hold to round-off and are tested.

Numerics.  Sphere b keeps Legendre orders up to N_b = 30/τ_b + 20 (the small sphere
needs fewer).  Near contact the system is ill-conditioned (~1/T per pair of nearby
boundary conditions); it is assembled in extended precision (x87 long double), ordered
by n (banded), equilibrated, factored in double precision and the solution refined with
long-double residuals (``REFINEMENT_STEPS``; what the refinement buys is in
reports/numerics/choices.md, the convergence per λ and ξ in
reports/accuracy/hydrodynamics.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .bispherical_axisymmetric import check_finite_above

#: The ten independent transverse resistance functions (Y21C = Y12C by reciprocity).
TRANSVERSE_NAMES = ("Y11A", "Y12A", "Y22A", "Y11B", "Y12B", "Y21B", "Y22B", "Y11C", "Y12C", "Y22C")
#: Legendre orders kept on sphere b: N_b = TERMS_FACTOR / τ_b + TERMS_MIN.  Its
#: coefficients fall at least like e^{−nτ_b} (the small sphere's faster: N_2 ≈ λN_1 for
#: λ < 1); the factor lies a little above the smallest at which the matrix agrees with
#: that at twice the orders to round-off (reports/numerics/choices.md,
#: "Legendre orders").
TERMS_FACTOR = 30.0
TERMS_MIN = 20
#: Refinement steps with extended-precision residuals: the first step brings the solution
#: to its round-off floor at the table's hardest gaps, the others are a margin
#: (reports/numerics/choices.md, "refinement steps").
REFINEMENT_STEPS = 3

_FAMILIES = (("q", 1), ("w", 1), ("u0", 0), ("u2", 2))  # (name, azimuthal order)
_LD = np.longdouble


@dataclass(frozen=True)
class TransverseGeometry:
    """Bispherical description of sphere 1 (radius 1) and sphere 2 (radius λ) at gap ξ."""

    c: np.longdouble
    tau1: np.longdouble
    tau2: np.longdouble

    @classmethod
    def of(cls, lam: float, xi: float) -> TransverseGeometry:
        """c from ξ without cancellation: c² = (r² − (1+λ)²)(r² − (1−λ)²)/(4r²)."""
        lam_ld, xi_ld = _LD(lam), _LD(xi)
        p = 1 + lam_ld
        r = p * (1 + xi_ld / 2)
        c = np.sqrt(p * p * xi_ld * (1 + xi_ld / 4) * (r * r - (1 - lam_ld) ** 2)) / (2 * r)
        return cls(c, np.arcsinh(c), np.arcsinh(c / lam_ld))

    def terms(self) -> tuple[int, int]:
        """Legendre orders kept on sphere 1 and on sphere 2 (see TERMS_FACTOR)."""
        return (
            int(TERMS_FACTOR / float(self.tau1)) + TERMS_MIN,
            int(TERMS_FACTOR / float(self.tau2)) + TERMS_MIN,
        )


class _Band:
    """A banded square operator on coefficient vectors: entry (i, i + d) is ``bands[d][i]``.

    Composition, sums and scalar multiples stay banded; the boundary conditions are built
    in this form and turned into one sparse matrix at the end (much cheaper than composing
    scipy sparse matrices, whose per-operation overhead dominated small systems).
    """

    __array_ufunc__ = None  # let numpy scalars defer to __rmul__

    def __init__(self, size: int, bands: dict[int, np.ndarray]):
        self.size = size
        self.bands = bands

    def _combine(self, other: _Band, sign: float) -> _Band:
        out = dict(self.bands)
        for d, v in other.bands.items():
            out[d] = out[d] + sign * v if d in out else sign * v
        return _Band(self.size, out)

    def __add__(self, other: _Band) -> _Band:
        return self._combine(other, 1.0)

    def __sub__(self, other: _Band) -> _Band:
        return self._combine(other, -1.0)

    def __neg__(self) -> _Band:
        return self * -1

    def __mul__(self, scalar) -> _Band:
        return _Band(self.size, {d: scalar * v for d, v in self.bands.items()})

    __rmul__ = __mul__

    def __truediv__(self, scalar) -> _Band:
        return self * (1 / scalar)

    def __matmul__(self, other):
        n = self.size
        if isinstance(other, np.ndarray):  # vector (or stack of vectors along axis 0)
            out = np.zeros_like(other)
            for d, v in self.bands.items():
                lo, hi = max(0, -d), min(n, n - d)
                out[lo:hi] += (
                    v[lo:hi, None] * other[lo + d : hi + d]
                    if other.ndim > 1
                    else v[lo:hi] * other[lo + d : hi + d]
                )
            return out
        out: dict[int, np.ndarray] = {}
        for a, va in self.bands.items():
            for b, vb in other.bands.items():
                shifted = np.zeros_like(vb)
                lo, hi = max(0, -a), min(n, n - a)
                shifted[lo:hi] = vb[lo + a : hi + a]
                term = va * shifted
                out[a + b] = out[a + b] + term if a + b in out else term
        return _Band(n, out)

    def entries(self, rows_from: int, rows_to: int, cols_from: int, cols_to: int):
        """(row, column, value) of the nonzero entries in rows and columns [from, to]."""
        rows, cols, vals = [], [], []
        i = np.arange(self.size)
        for d, v in self.bands.items():
            keep = (
                (i >= rows_from)
                & (i <= rows_to)
                & (i + d >= cols_from)
                & (i + d <= cols_to)
                & (v != 0)
            )
            rows.append(i[keep])
            cols.append(i[keep] + d)
            vals.append(v[keep])
        return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)


class _Legendre:
    """Banded maps between Legendre coefficient vectors f_0 … f_N of f = Σ f_n P_n^m(μ).

    Ferrers functions P_n^m = (1−μ²)^{m/2} dᵐP_n/dμᵐ obey (DLMF 14.10):
    (2n+1) μ P_n^m = (n−m+1) P_{n+1}^m + (n+m) P_{n−1}^m,
    (2n+1) sin η P_n^m = P_{n+1}^{m+1} − P_{n−1}^{m+1}
                       = (n+m)(n+m−1) P_{n−1}^{m−1} − (n−m+1)(n−m+2) P_{n+1}^{m−1},
    (2n+1)(1−μ²) dP_n^m/dμ = (n+1)(n+m) P_{n−1}^m − n(n−m+1) P_{n+1}^m,
    ∂η P_n^m = −m cot η P_n^m + (n+m)(n−m+1) P_n^{m−1}.
    Row k of a map holds the coefficient of P_k in the image (columns: the source n).
    """

    def __init__(self, n_max: int):
        self.size = n_max + 1
        self.k = np.arange(self.size, dtype=_LD)
        self.eye = self.diag(np.ones(self.size, dtype=_LD))

    def _tri(self, below, above) -> _Band:
        """Entries (k, k − 1) = below[k], (k, k + 1) = above[k]."""
        return _Band(self.size, {-1: below, 1: above})

    def mu(self, m: int) -> _Band:
        """Multiplication by μ within order m."""
        k = self.k
        return self._tri((k - m) / (2 * k - 1), (k + m + 1) / (2 * k + 3))

    def sin_up(self) -> _Band:
        """Multiplication by sin η, order m → m + 1 (the same map for every m)."""
        k = self.k
        return self._tri(1 / (2 * k - 1), -1 / (2 * k + 3))

    def sin_down(self, m: int) -> _Band:
        """Multiplication by sin η, order m → m − 1."""
        k = self.k
        return self._tri(-(k - m) * (k - m + 1) / (2 * k - 1), (k + m + 1) * (k + m) / (2 * k + 3))

    def lam(self, m: int) -> _Band:
        """(1 − μ²) d/dμ within order m (= −sin η ∂η)."""
        k = self.k
        return self._tri(-(k - 1) * (k - m) / (2 * k - 1), (k + 2) * (k + m + 1) / (2 * k + 3))

    def diag(self, values) -> _Band:
        return _Band(self.size, {0: np.asarray(values, dtype=_LD)})


def _assemble(geo: TransverseGeometry, terms: tuple[int, int]):
    """The boundary conditions of both spheres as one sparse system (long double).

    Sphere b keeps orders up to ``terms[b]`` (its unknowns and its equations).  Rows and
    columns are numbered in the order of n (rows of order k, unknowns of order n,
    interleaved), which makes the matrix banded.  Returns the matrix, the right-hand
    sides for (U1, Ω1, U2, Ω2) = unit motions (rows in the same order), and for each
    (sphere, family) the positions of its unknowns n = m … N_b.
    """
    n_max = max(terms)
    leg = _Legendre(n_max)
    size = n_max + 1
    c, t1, t2 = geo.c, geo.tau1, geo.tau2
    kk = leg.k + _LD(0.5)
    e2 = np.exp(-2 * kk * (t1 + t2))
    dcoth = leg.diag(kk * (1 + e2) / (1 - e2))  # k coth kT
    dcsch = leg.diag(kk * 2 * np.exp(-kk * (t1 + t2)) / (1 - e2))  # k csch kT
    mu = {m: leg.mu(m) for m in (0, 1, 2)}
    s_up, s10, s21 = leg.sin_up(), leg.sin_down(1), leg.sin_down(2)
    lam1 = leg.lam(1)
    eye = leg.eye
    one_minus_mu2 = eye - mu[1] @ mu[1]
    k21 = leg.diag(np.where(leg.k >= 2, (leg.k + 2) * (leg.k - 1), 0))

    # unknown (sphere b, family) of order n sits at 8n + block (then compressed)
    blocks = [(b, name, m) for b in (0, 1) for name, m in _FAMILIES]
    col_key = {(b, name): (j, m) for j, (b, name, m) in enumerate(blocks)}
    rows, cols, vals, rhs_rows, rhs_vals, row_keys = [], [], [], [], [], []
    group = 0

    def add_rows(entries: dict, b: int, m_row: int, rhs: np.ndarray) -> None:
        nonlocal group
        for key, band in entries.items():
            j, m = col_key[key]
            r, cl, v = band.entries(m_row, terms[b], m, terms[key[0]])
            rows.append(8 * r + group)
            cols.append(8 * cl + j)
            vals.append(v)
        k = np.arange(m_row, terms[b] + 1)
        row_keys.append(8 * k + group)
        rhs_rows.append(8 * k + group)
        rhs_vals.append(rhs[m_row : terms[b] + 1])
        group += 1

    for b in (0, 1):
        tau = t1 if b == 0 else -t2
        ch, sh = np.cosh(tau), np.sinh(tau)
        z_b = c * ch / sh
        g = np.sqrt(_LD(2)) * np.exp(-kk * abs(tau))  # D^{-1/2} = Σ g_n P_n
        d = {m: ch * eye - mu[m] for m in (0, 1, 2)}  # multiplication by D
        # τ-derivative on sphere b from the values on both spheres
        d_self, d_other = (dcoth, -dcsch) if b == 0 else (-dcoth, dcsch)
        other = 1 - b
        j_u, j_w = (0, 1) if b == 0 else (2, 3)
        zero = np.zeros((size, 4), dtype=_LD)
        # cos 2φ part of v_x, v_y:  (c/4) sin η Q + D U2 = 0   (order 2)
        add_rows({(b, "q"): (c / 4) * s_up, (b, "u2"): d[2]}, b, 2, zero)
        # φ-mean of v_x:  (c/4) sin η Q + D U0 = (U − Ω z_b) D^{1/2} + Ω c sinh τ D^{-1/2}
        rhs = zero.copy()
        rhs[:, j_u] = d[0] @ g
        rhs[:, j_w] = -z_b * (d[0] @ g) + c * sh * g
        add_rows({(b, "q"): (c / 4) * s10, (b, "u0"): d[0]}, b, 0, rhs)
        # v_z:  (c/2) sinh τ Q + D W = −Ω c sin η D^{-1/2}   (order 1)
        rhs = zero.copy()
        rhs[:, j_w] = -c * (s_up @ g)
        add_rows({(b, "q"): (c / 2) * sh * eye, (b, "w"): d[1]}, b, 1, rhs)
        # continuity, D^{1/2} ∇·v / cos φ = 0 (order 1): value and τ-derivative parts
        lever = ch * mu[1] - eye  # cosh τ μ − 1
        parts = {
            "q": (
                1.5 * d[1]
                - 0.5 * ch * (0.5 * one_minus_mu2 - d[1] @ lam1)
                - 0.25 * sh * sh * mu[1],
                -0.5 * sh * mu[1] @ d[1],
            ),
            "u0": ((lever @ (0.5 * s_up - d[1]) - 0.5 * sh * sh * s_up) / c, -sh * s_up @ d[0] / c),
            "u2": (
                (lever @ (0.5 * s21 + d[1] @ k21) + 2 * ch * d[1] @ s21 - 0.5 * sh * sh * s21) / c,
                -sh * s21 @ d[2] / c,
            ),
            "w": (
                -(0.5 * sh * lever + sh * (0.5 * one_minus_mu2 - d[1] @ lam1)) / c,
                -(lever @ d[1]) / c,
            ),
        }
        entries = {}
        for name, (value, slope) in parts.items():
            entries[(b, name)] = value + slope @ d_self
            entries[(other, name)] = slope @ d_other
        add_rows(entries, b, 1, zero)
    # number rows and columns consecutively in key order (interleaved by n)
    row_all = np.sort(np.concatenate(row_keys))
    col_all = np.sort(
        np.concatenate([8 * np.arange(m, terms[b] + 1) + j for j, (b, _, m) in enumerate(blocks)])
    )
    row_index = np.full(8 * size, -1)
    row_index[row_all] = np.arange(row_all.size)
    col_index = np.full(8 * size, -1)
    col_index[col_all] = np.arange(col_all.size)
    matrix = sp.coo_matrix(
        (np.concatenate(vals), (row_index[np.concatenate(rows)], col_index[np.concatenate(cols)])),
        shape=(row_all.size, col_all.size),
    ).tocsr()
    rhs = np.zeros((row_all.size, 4), dtype=_LD)
    rhs[row_index[np.concatenate(rhs_rows)]] = np.concatenate(rhs_vals)
    positions = {
        (b, name): col_index[8 * np.arange(m, terms[b] + 1) + j]
        for j, (b, name, m) in enumerate(blocks)
    }
    return matrix, rhs, positions


def _solve(matrix, rhs) -> np.ndarray:
    """Solve the banded system, equilibrated, refining with long-double residuals.

    Rows and columns are scaled to unit largest entry first: the entries span hundreds of
    decades, and without scaling partial pivoting grows the factors without bound at
    large orders (the refinement then diverges).
    """
    a_ld = matrix.copy()
    row_of = np.repeat(np.arange(a_ld.shape[0]), np.diff(a_ld.indptr))
    row_scale = 1 / np.maximum.reduceat(np.abs(a_ld.data), a_ld.indptr[:-1])
    a_ld.data *= row_scale[row_of]
    col_max = np.zeros(a_ld.shape[1], dtype=_LD)
    np.maximum.at(col_max, a_ld.indices, np.abs(a_ld.data))
    col_scale = 1 / col_max
    a_ld.data *= col_scale[a_ld.indices]
    b_ld = rhs * row_scale[:, None]
    lu = spla.splu(a_ld.astype(float).tocsc(), permc_spec="NATURAL", diag_pivot_thresh=1.0)
    x = lu.solve(b_ld.astype(float)).astype(_LD)
    for _ in range(REFINEMENT_STEPS):
        x += lu.solve((b_ld - a_ld @ x).astype(float))
    return x * col_scale[:, None]


@dataclass(frozen=True)
class FarField:
    """Singularity strengths of the flow due to each sphere, for the four unit motions.

    Arrays of shape (2, 4): row b = sphere b + 1, columns U1 = e_x, Ω1 = e_y, U2 = e_x,
    Ω2 = e_y (μ = 1, a1 = 1).  ``stokeslet_p``: force on the fluid from the pressure's
    x/r³ term, 4π√2c² Σ n(n+1) Q_n^±; ``stokeslet_u``: the same from the velocity's 1/r
    term, 8π√2c Σ U0_n^± (equal by continuity); ``rotlet_u0`` and ``rotlet_w``: the torque
    on the fluid about the origin from the z/r³ term of u_x and (with a minus sign) the
    x/r³ term of u_z, which must agree because a Stokes flow has no symmetric O(r⁻²)
    part besides the stresslet.  ``centres``: z of the sphere centres.
    """

    stokeslet_p: np.ndarray
    stokeslet_u: np.ndarray
    rotlet_u0: np.ndarray
    rotlet_w: np.ndarray
    centres: tuple[float, float]


def far_field(lam: float, xi: float, terms: tuple[int, int] | None = None) -> FarField:
    """Solve the four unit problems at (λ, ξ) and read the far field of each sphere.

    ``terms``: Legendre orders kept on spheres 1 and 2 (default
    :meth:`TransverseGeometry.terms`; other values for convergence studies).
    """
    lam = check_finite_above("lam", lam, 0.0)
    xi = check_finite_above("xi", xi, 0.0)
    geo = TransverseGeometry.of(lam, xi)
    terms = geo.terms() if terms is None else (int(terms[0]), int(terms[1]))
    n_max = max(terms)
    matrix, rhs, positions = _assemble(geo, terms)
    sol = _solve(matrix, rhs)
    orders = dict(_FAMILIES)

    def values(b: int, name: str) -> np.ndarray:
        m = orders[name]
        full = np.zeros((n_max + 1, 4), dtype=_LD)
        full[m : terms[b] + 1] = sol[positions[(b, name)]]
        return full

    c, t1, t2 = geo.c, geo.tau1, geo.tau2
    n = np.arange(n_max + 1, dtype=_LD)[:, None]
    kk = n + _LD(0.5)
    gap = np.exp(-kk * (t1 + t2))
    den = 1 - gap * gap

    def singular(b: int, name: str) -> np.ndarray:
        """Coefficients of e^{+kτ} (sphere 1) or e^{−kτ} (sphere 2), scaled to O(1)."""
        own, oth = values(b, name), values(1 - b, name)
        return np.exp(-kk * (t1 if b == 0 else t2)) * (own - oth * gap) / den

    root2c = np.sqrt(_LD(2)) * c
    out = {key: np.empty((2, 4)) for key in ("p", "u", "u0", "w")}
    for b, sign in ((0, 1), (1, -1)):
        out["p"][b] = (
            4 * np.pi * root2c * c * np.sum(n * (n + 1) * singular(b, "q"), axis=0)
        ).astype(float)
        out["u"][b] = (8 * np.pi * root2c * np.sum(singular(b, "u0"), axis=0)).astype(float)
        out["u0"][b] = (
            8 * np.pi * sign * root2c * c * np.sum((2 * n + 1) * singular(b, "u0"), axis=0)
        ).astype(float)
        out["w"][b] = (
            -8 * np.pi * root2c * c * np.sum(n * (n + 1) * singular(b, "w"), axis=0)
        ).astype(float)
    centres = (float(c * np.cosh(t1) / np.sinh(t1)), float(-c * np.cosh(t2) / np.sinh(t2)))
    return FarField(out["p"], out["u"], out["u0"], out["w"], centres)


def transverse_resistance_matrix(
    lam: float, xi: float, terms: tuple[int, int] | None = None
) -> np.ndarray:
    """Forces and torques on the fluid for unit motions of either sphere (μ = 1, a1 = 1).

    Returns a 4×4 array: rows f1_x, L1_y, f2_x, L2_y (torques about each sphere's centre,
    L = L_origin − z_b f), columns U1 = e_x, Ω1 = e_y, U2 = e_x, Ω2 = e_y, with e_z from
    sphere 2 to sphere 1.  Reciprocity makes it symmetric; that is not imposed (a test).
    """
    ff = far_field(lam, xi, terms)
    out = np.empty((4, 4))
    for b in (0, 1):
        out[2 * b] = ff.stokeslet_p[b]
        out[2 * b + 1] = ff.rotlet_u0[b] - ff.centres[b] * ff.stokeslet_p[b]
    return out


def transverse_exact(lam: float, xi) -> dict[str, np.ndarray]:
    """The ten transverse resistance functions (Jeffrey & Onishi 1984 normalisation).

    F_α = μ Σ_β [3π(a_α+a_β) Y^A_αβ U_β + …], L_α = μ Σ_β [π(a_α+a_β)² Y^B_αβ (U_β × d)
    + π(a_α+a_β)³ Y^C_αβ Ω_β] with d from sphere 1 to sphere 2 and F, L exerted on the
    fluid; Y12C is the torque on sphere 1 from rotating sphere 2 (Y21C, its reciprocal,
    agrees to round-off).  ``xi`` = s − 2 (float or array, > 0).
    """
    xi_arr = np.atleast_1d(np.asarray(xi, dtype=float))
    out = {name: np.empty(xi_arr.shape) for name in TRANSVERSE_NAMES}
    p = 1.0 + lam
    for i, x in enumerate(xi_arr):
        m = transverse_resistance_matrix(lam, float(x))
        # U × d = e_x × (−e_z) = e_y: the B entries read directly; columns U1 Ω1 U2 Ω2.
        out["Y11A"][i] = m[0, 0] / (6 * np.pi)
        out["Y12A"][i] = m[0, 2] / (3 * np.pi * p)
        out["Y22A"][i] = m[2, 2] / (6 * np.pi * lam)
        out["Y11B"][i] = m[1, 0] / (4 * np.pi)
        out["Y12B"][i] = m[1, 2] / (np.pi * p**2)
        out["Y21B"][i] = m[3, 0] / (np.pi * p**2)
        out["Y22B"][i] = m[3, 2] / (4 * np.pi * lam**2)
        out["Y11C"][i] = m[1, 1] / (8 * np.pi)
        out["Y12C"][i] = m[1, 3] / (np.pi * p**3)
        out["Y22C"][i] = m[3, 3] / (8 * np.pi * lam**3)
    return out
