"""Twin-multipole power-series coefficients of the two-sphere resistance functions.

Jeffrey & Onishi (1984, *J. Fluid Mech.* 139, 261; "J&O") write every resistance
function of two spheres (radii a1, a2 = λ a1, centres a distance r apart) as a power
series in x = 2/s = (a1 + a2)/r,

    F(s) = Σ_m c_m(λ) x^m,    c_m(λ) = 2^m (1+λ)^(-m) Σ_q P_1(m-q)q λ^q,

where the numbers P_npq, V_npq, Q_npq obey λ-independent recurrences (J&O eqs. 3.9–3.11
for X^A, 4.6–4.11 for Y^A and Y^B, 7.3–7.5 for Y^C, as corrected by Townsend 2018,
arXiv:1802.08226).  Here the recurrences are evaluated for one λ at a time: with
μ = λ/(1+λ) and ν = 1/(1+λ),

    F_nj = Σ_(p+q=j) P_npq μ^q ν^p,     G_nj = Σ_(p+q=j) P_npq μ^p ν^q,

turn each three-index recurrence into a two-index one (a term P_s,(q−s−a),(p−n+b) of the
recurrence for P_npq contributes μ^(s+a) ν^(n−b) G_s,j' to F_nj and ν^(s+a) μ^(n−b) F_s,j'
to G_nj, j' = j − s − n − a + b), every weight C(n+s, n) μ^s ν^n is at most one, and
c_m(λ) = F_1m while G_1m = F_1m(1/λ) gives the 22-functions by the λ ↔ 1/λ exchange.

Rotation about the line of centres (X^C) is derived here rather than taken from J&O:
the flow is u = ∇χ × e_r with χ harmonic; with lengths in units of a1 + a2 the exterior
coefficients A_n of each sphere satisfy (sphere 1 rotating with unit rate, 2 at rest)

    A_n^(1) = ν³ δ_n0 − ν^(2n+3) Σ_m (−1)^m C(m+n+2, m) A_m^(2) x^(m+n+3),
    A_n^(2) = −μ^(2n+3) (−1)^n Σ_m C(m+n+2, m) A_m^(1) x^(m+n+3),

(no-slip on each sphere, u_φ = Ω ρ, plus the axial translation theorem for r^(−n−1) P_n),
and the torques are 8πμ A_0, so X^C_11 = A_0^(1)/ν³ and X^C_21 = 8 A_0^(2).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.special import gammaln

#: Default number of series terms (highest power of x kept).
DEFAULT_TERMS = 450


@dataclass(frozen=True)
class FamilyCoefficients:
    """Series coefficients c_m(λ) and c_m(1/λ), m = 0 … K, of one recurrence output."""

    lam: np.ndarray
    inv: np.ndarray


@dataclass(frozen=True)
class TwinMultipoleCoefficients:
    """All series coefficients for one size ratio λ (read-only arrays, index m = power of x).

    Attributes
    ----------
    xa : P_1(m−q)q of the X^A problem (J&O 3.15): X11A = Σ_even, −(1+λ)/2 X12A = Σ_odd.
    ya : P of the Y^A problem: Y11A = Σ_even, −(1+λ)/2 Y12A = Σ_odd.
    yb : 2 Q of the Y^A problem: Y11B = Σ_odd, −(1+λ)²/4 Y12B = Σ_even.
    yc : λ^(m mod 2) Q of the Y^C problem: Y11C = Σ_even, (1+λ)³/8 Y12C = Σ_odd.
    xc11, xc21 : the derived X^C series: X11C = Σ xc11, X21C = Σ xc21 (all m).
    """

    lam: float
    terms: int
    xa: FamilyCoefficients
    ya: FamilyCoefficients
    yb: FamilyCoefficients
    yc: FamilyCoefficients
    xc11: FamilyCoefficients
    xc21: FamilyCoefficients


def _log_binomial(top: np.ndarray, bottom: np.ndarray) -> np.ndarray:
    return gammaln(top + 1.0) - gammaln(bottom + 1.0) - gammaln(top - bottom + 1.0)


class _Recurrence:
    """Two-index (F, G) form of one J&O family, evaluated for one λ.

    The recurrences are applied in "push" form: once the anti-diagonal column
    H_s,t = G_s,(t−s) of a source is complete (all its entries lie in columns below t),
    one matrix–vector product W·H_:,t gives its contributions to every target entry
    (n, t + n + a − b), which are accumulated until their column is reached.
    """

    def __init__(self, lam: float, terms: int, names: tuple[str, ...]):
        self.k = terms
        self.mu = lam / (1.0 + lam)
        self.nu = 1.0 / (1.0 + lam)
        idx = np.arange(terms + 2, dtype=float)
        self.n = idx[:, None]
        self.s = idx[None, :]
        shape = (terms + 2, terms + 1)
        self.F = {name: np.zeros(shape) for name in names}
        self.G = {name: np.zeros(shape) for name in names}
        # accumulators, with room for targets beyond the last column
        self.acc_f = {name: np.zeros((terms + 2, 2 * terms + 6)) for name in names}
        self.acc_g = {name: np.zeros((terms + 2, 2 * terms + 6)) for name in names}
        self.rows = np.arange(terms + 2)

    def weights(self, coef: np.ndarray, log_binom: np.ndarray, a: int, b: int):
        """W_F = coef C μ^(s+a) ν^(n−b) and W_G = coef C ν^(s+a) μ^(n−b), in logs for range."""
        n, s = self.n, self.s
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            lmu, lnu = np.log(self.mu), np.log(self.nu)
            wf = coef * np.exp(log_binom + (s + a) * lmu + (n - b) * lnu)
            wg = coef * np.exp(log_binom + (s + a) * lnu + (n - b) * lmu)
        valid = (n >= 1) & (s >= 1) & (n - b >= 0)
        wf = np.where(valid & np.isfinite(wf), wf, 0.0)
        wg = np.where(valid & np.isfinite(wg), wg, 0.0)
        return wf, wg, a - b

    def init(self, name: str, value_at_n1: float) -> None:
        self.F[name][1, 0] = value_at_n1
        self.G[name][1, 0] = value_at_n1

    def column(self, t: int, source: str) -> tuple[np.ndarray, np.ndarray]:
        """The anti-diagonal t of ``source``: (G_s,(t−s), F_s,(t−s)) for s = 0 … t."""
        s = np.arange(1, t + 1)
        h_g = np.zeros(t + 1)
        h_f = np.zeros(t + 1)
        h_g[1:] = self.G[source][s, t - s]
        h_f[1:] = self.F[source][s, t - s]
        return h_g, h_f

    def push(self, t: int, target: str, column, term) -> None:
        """Add the contributions of a source's anti-diagonal t (:meth:`column`) to the
        target accumulators."""
        wf, wg, shift = term
        h_g, h_f = column
        # Only entries (n, c) with n + c ≤ K + 1 can reach the outputs F_1m, m ≤ K: every
        # push raises n + c by 2n' + shift ≥ 1.  Targets (n, t + n + shift) qualify for
        # n ≤ (K + 1 − t − shift)/2 (also column ≤ K).
        rows = min((self.k + 1 - t - shift) // 2, self.k + 1) + 1
        if rows <= 1:
            return
        cols = t + self.rows[1:rows] + shift
        self.acc_f[target][self.rows[1:rows], cols] += wf[1:rows, : t + 1] @ h_g
        self.acc_g[target][self.rows[1:rows], cols] += wg[1:rows, : t + 1] @ h_f

    def settle(self, j: int, target: str, base: str | None = None) -> None:
        """Column j of ``target``: its accumulated contributions (plus column j of ``base``)."""
        self.F[target][:, j] = self.acc_f[target][:, j]
        self.G[target][:, j] = self.acc_g[target][:, j]
        if base is not None:
            self.F[target][:, j] += self.F[base][:, j]
            self.G[target][:, j] += self.G[base][:, j]

    def run(self, first: dict, derived: dict) -> None:
        """Fill columns 1 … K: ``first`` targets from lower columns, then ``derived`` ones.

        ``first`` maps target → [(source, term)]; ``derived`` maps target → (base, terms),
        meaning target = base + Σ terms (V_npq = P_npq + … in J&O).
        """
        everything = [(tgt, src, term) for tgt, lst in first.items() for src, term in lst]
        everything += [(tgt, src, term) for tgt, (_, lst) in derived.items() for src, term in lst]
        sources = sorted({source for _, source, _ in everything})
        for j in range(1, self.k + 1):
            columns = {source: self.column(j, source) for source in sources}
            for target, source, term in everything:
                self.push(j, target, columns[source], term)
            for target in first:
                self.settle(j, target)
            for target, (base, _) in derived.items():
                self.settle(j, target, base)


def _xa_family(lam: float, terms: int) -> FamilyCoefficients:
    """X^A: J&O eqs. (3.9)–(3.11), P_n00 = V_n00 = δ_1n."""
    rec = _Recurrence(lam, terms, ("P", "V"))
    n, s = rec.n, rec.s
    with np.errstate(divide="ignore", invalid="ignore"):
        lb = _log_binomial(n + s, n)
        a1 = n * (2 * n + 1) * (2 * n * s - n - s + 2) / (2 * (n + 1) * (2 * s - 1) * (n + s))
        a2 = -n * (2 * n - 1) / (2 * (n + 1)) + 0 * s
        a3 = -n * (4 * n**2 - 1) / (2 * (n + 1) * (2 * s + 1))
        v1 = -2 * n / ((n + 1) * (2 * n + 3)) + 0 * s
    rec.init("P", 1.0)
    rec.init("V", 1.0)
    rec.run(
        {
            "P": [
                ("P", rec.weights(a1, lb, 0, 1)),
                ("P", rec.weights(a2, lb, 0, -1)),
                ("V", rec.weights(a3, lb, 2, 1)),
            ]
        },
        {"V": ("P", [("P", rec.weights(v1, lb, 0, -1))])},
    )
    return FamilyCoefficients(rec.F["P"][1].copy(), rec.G["P"][1].copy())


def _y_family(lam: float, terms: int, translation: bool) -> tuple[np.ndarray, ...]:
    """Y^A/Y^B (translation) or Y^C (rotation): J&O eqs. (4.6)–(4.11), (7.3)–(7.5)."""
    rec = _Recurrence(lam, terms, ("P", "Q", "V"))
    n, s = rec.n, rec.s
    with np.errstate(divide="ignore", invalid="ignore"):
        lb = _log_binomial(n + s, n + 1)
        b1 = (
            (2 * n + 1)
            / (2 * (n + 1))
            * (3 * (n + s) - (n * s + 1) * (2 * n * s - s - n + 2))
            / (s * (n + s) * (2 * s - 1))
        )
        b2 = n * (2 * n - 1) / (2 * (n + 1)) + 0 * s
        b3 = n * (4 * n**2 - 1) / (2 * (n + 1) * (2 * s + 1))
        b4 = -2 * (4 * n**2 - 1) / (3 * (n + 1)) + 0 * s
        q1 = s / (n + 1) + 0 * n
        q2 = -3 / (2 * n * s * (n + 1))
        v1 = 2 * n / ((n + 1) * (2 * n + 3)) + 0 * s
    rec.init("P", 1.0 if translation else 0.0)
    rec.init("V", 1.0 if translation else 0.0)
    rec.init("Q", 0.0 if translation else 1.0)
    rec.run(
        {
            "P": [
                ("P", rec.weights(b1, lb, 0, 1)),
                ("P", rec.weights(b2, lb, 0, -1)),
                ("V", rec.weights(b3, lb, 2, 1)),
                ("Q", rec.weights(b4, lb, 1, 1)),
            ],
            "Q": [("Q", rec.weights(q1, lb, 1, 0)), ("P", rec.weights(q2, lb, 0, 0))],
        },
        {"V": ("P", [("P", rec.weights(v1, lb, 0, -1))])},
    )
    return rec.F["P"][1].copy(), rec.G["P"][1].copy(), rec.F["Q"][1].copy(), rec.G["Q"][1].copy()


def _xc_family(lam: float, terms: int) -> tuple[FamilyCoefficients, FamilyCoefficients]:
    """X^C from the swirl reflection equations of the module docstring."""

    def solve(mu: float, nu: float) -> tuple[np.ndarray, np.ndarray]:
        # A^(i)_m at power c is stored skewed, at [m, c + m + off], so that the sum over m
        # for target (n, j) reads one column, j − 3 − n + off, of the skewed array.
        k = terms
        nmax = k // 3 + 2
        off = nmax + 3
        rows = np.arange(nmax)
        skew_one = np.zeros((nmax, k + 1 + nmax + off))
        skew_two = np.zeros_like(skew_one)
        skew_one[0, off] = nu**3
        n = rows[:, None]
        m = rows[None, :]
        lb = _log_binomial(m + n + 2.0, m.astype(float))
        with np.errstate(over="ignore", invalid="ignore"):
            w_one = -np.exp(lb + (2 * n + 3) * np.log(nu)) * (-1.0) ** m
            w_two = -np.exp(lb + (2 * n + 3) * np.log(mu)) * (-1.0) ** n
        w_one = np.where(np.isfinite(w_one), w_one, 0.0)
        w_two = np.where(np.isfinite(w_two), w_two, 0.0)
        for j in range(1, k + 1):
            cols = j - 3 - rows + off
            col_one = np.einsum("nm,mn->n", w_one, skew_two[:, cols])
            col_two = np.einsum("nm,mn->n", w_two, skew_one[:, cols])
            skew_one[rows, j + rows + off] = col_one
            skew_two[rows, j + rows + off] = col_two
        return skew_one[0, off : off + k + 1] / nu**3, 8.0 * skew_two[0, off : off + k + 1]

    mu, nu = lam / (1.0 + lam), 1.0 / (1.0 + lam)
    x11, x21 = solve(mu, nu)
    x11_inv, x21_inv = solve(nu, mu)
    return FamilyCoefficients(x11, x11_inv), FamilyCoefficients(x21, x21_inv)


def _readonly(family: FamilyCoefficients) -> FamilyCoefficients:
    for arr in (family.lam, family.inv):
        arr.setflags(write=False)
    return family


def twin_multipole_coefficients(
    lam: float, terms: int = DEFAULT_TERMS
) -> TwinMultipoleCoefficients:
    """Series coefficients of all resistance functions for size ratio ``lam``.

    Parameters
    ----------
    lam : float
        Size ratio λ = a2/a1 > 0.
    terms : int
        Highest power K of x = 2/s kept (default 450; the error per K, with and without
        the matched near-contact expansion of :mod:`.series`:
        reports/accuracy/hydrodynamics.md).

    Returns
    -------
    TwinMultipoleCoefficients
        Cached per (λ, K) (however the arguments are passed); the arrays are read-only.
    """
    return _cached_coefficients(float(lam), int(terms))


@lru_cache(maxsize=64)
def _cached_coefficients(lam: float, terms: int) -> TwinMultipoleCoefficients:
    xa = _xa_family(lam, terms)
    pa_f, pa_g, qa_f, qa_g = _y_family(lam, terms, translation=True)
    _, _, qc_f, qc_g = _y_family(lam, terms, translation=False)
    parity = np.arange(terms + 1) % 2
    yc = FamilyCoefficients(qc_f * lam**parity, qc_g * lam ** (-parity))
    xc11, xc21 = _xc_family(lam, terms)
    return TwinMultipoleCoefficients(
        lam=lam,
        terms=terms,
        xa=_readonly(xa),
        ya=_readonly(FamilyCoefficients(pa_f, pa_g)),
        yb=_readonly(FamilyCoefficients(2.0 * qa_f, 2.0 * qa_g)),
        yc=_readonly(yc),
        xc11=_readonly(xc11),
        xc21=_readonly(xc21),
    )


def clear_cache() -> None:
    """Forget every cached coefficient set (for timing studies of a cold build)."""
    _cached_coefficients.cache_clear()
