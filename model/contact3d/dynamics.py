"""State, contact sets and rates of one three-dimensional encounter (docs/contact3d.md, §1–§3).

State y = (e_r (3), ln ξ, q1 (4), q2 (4), Φ1 (3), Φ2 (3)):

    de_r/dT = −w,   d ln ξ/dT = (dξ/dT)/ξ (no contact only; eq. 2.12 in ln ξ),
    dqi/dT = ½ (0, ωi) ⊗ qi,   dΦi/dT = ωi,   ωi = J wi = wi × e_r,

with w, w1, w2 from the solve of the segment's contact set and mode
(:mod:`.contacts`).  In contact ξ is not a state: it is the cap height of a held bump,
or ξS on the small bumps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np
from scipy.optimize import brentq

from ..contact.coefficients import radial_coefficients
from ..contact.hydro import Hydro
from .contacts import Solution3D, independent, slip_residual, solve
from .geometry import frame, quaternion_rate, rotation_matrix
from .mobility import tangent_rates
from .params import PairParams
from .topography import Topography

ER, LOGXI, Q1, Q2, PHI1, PHI2 = (
    slice(0, 3),
    3,
    slice(4, 8),
    slice(8, 12),
    slice(12, 15),
    slice(15, 18),
)
N_STATE = 18
#: Contact id of the small-bump layer (large bumps are 0 … N − 1).
SMALL = -1
#: Evaluations kept per gap cache.
CACHE_SIZE = 4096
#: Secant iterations for the slip direction, and the angle tolerance (rad).
SLIP_ITER, SLIP_TOL = 30, 1e-12
#: Largest turn of sphere 1 that :meth:`Dynamics3D.project` makes (rad): it corrects
#: integration error (of the order of rtol), not geometry.
PROJECT_MAX = 1e-3


def stage_name(contacts: tuple[int, ...]) -> str:
    """The plane's stage names, extended: NC, CS, L, CSL, C2L, then CS2L, C3L, …"""
    n = sum(1 for c in contacts if c != SMALL)
    small = SMALL in contacts
    if n == 0:
        return "CS" if small else "NC"
    if n == 1:
        return "CSL" if small else "L"
    return f"{'CS' if small else 'C'}{n}L"


@dataclass(frozen=True)
class Segment3D:
    """One contact set and friction mode.

    Attributes
    ----------
    contacts : tuple of int
        Held contacts, sorted: :data:`SMALL` for the small bumps, else bump indices.
    mode : {"none", "stick", "slip"}
    alpha : float
        Slip direction at entry (rad, from e_θ towards e_φ); the direction follows the
        state during the segment (:meth:`Dynamics3D.solution`).
    ignore : tuple of int
        Bumps the pair passed through in this segment (met from outside, but neither
        held nor left: possible with the ``paper`` closure only, see
        :func:`sedtrack.model.contact3d.events.transition`); not watched.
    """

    contacts: tuple[int, ...] = ()
    mode: str = "none"
    alpha: float = 0.0
    ignore: tuple[int, ...] = ()

    @property
    def stage(self) -> str:
        return stage_name(self.contacts)

    @property
    def bumps(self) -> tuple[int, ...]:
        return tuple(c for c in self.contacts if c != SMALL)

    @property
    def mode_name(self) -> str:
        """The plane's mode names (rolling/slipping with one contact, rigid/sliding with more)."""
        if self.mode == "none":
            return "none"
        one = len(self.contacts) == 1
        if self.mode == "stick":
            return "rolling" if one else "rigid"
        return "slipping" if one else "sliding"

    def with_mode(self, mode: str, alpha: float = 0.0) -> Segment3D:
        return replace(self, mode=mode, alpha=alpha if mode == "slip" else 0.0, ignore=())


class Geometry:
    """What one state fixes: the frame, every bump's angle ∠(b, e_r) and, on demand, the
    (e_θ, e_φ) components of a bump's offset β (``beta[i]``)."""

    __slots__ = ("theta", "er", "et", "ep", "tangent", "angle", "_proj", "_beta")

    def __init__(self, theta, er, et, ep, angle, proj) -> None:
        self.theta, self.er, self.et, self.ep = theta, er, et, ep
        self.tangent = np.array([et, ep])
        self.angle, self._proj, self._beta = angle, proj, None

    @property
    def beta(self) -> np.ndarray:
        """(N, 2) offsets of every bump (computed once per state)."""
        if self._beta is None:
            bt, bp = self._proj[:, 1], self._proj[:, 2]
            tang = np.hypot(bt, bp)
            with np.errstate(invalid="ignore", divide="ignore"):
                scale = np.where(tang > 0.0, -self.angle / tang, 0.0)
            self._beta = np.column_stack([bt * scale, bp * scale])
        return self._beta


class Dynamics3D:
    """Rates and forces of every contact set for one pair and topography.

    Parameters
    ----------
    pair : PairParams
    topo : Topography
    provider : object, optional
        Mobility functions as for :class:`sedtrack.model.contact.hydro.Hydro`.
    """

    def __init__(self, pair: PairParams, topo: Topography, provider: object | None = None) -> None:
        self.pair = pair
        self.topo = topo
        self.lam, self.mu, self.kappa = pair.lam, pair.mu_f, pair.kappa
        self.hydro = Hydro(pair.axisymmetric(), provider)
        self.tangent = tangent_rates(pair.lam, pair.gamma)
        self.floor = topo.floor
        self.heights = np.asarray(topo.heights)
        self.body = np.asarray(topo.directions)
        self._local: dict[tuple[float, bool], tuple] = {}
        self._geo: tuple[bytes, Geometry] | None = None
        self._memo: tuple[object, Solution3D, float] | None = None
        self._alpha: dict[Segment3D, float] = {}

    # -- geometry ------------------------------------------------------------------
    def geometry(self, y: np.ndarray) -> Geometry:
        """Frame and bump angles at state y (memoised on the last state)."""
        key = y[:8].tobytes()
        if self._geo is not None and self._geo[0] == key:
            return self._geo[1]
        theta, _s, _c, er, et, ep = frame(y[ER])
        if self.body.shape[0]:
            # body → (e_r, e_θ, e_φ) components of every bump in one product
            proj = self.body @ (rotation_matrix(y[Q1]).T @ np.column_stack([er, et, ep]))
            angle = np.arctan2(np.hypot(proj[:, 1], proj[:, 2]), proj[:, 0])
        else:
            proj, angle = np.empty((0, 3)), np.empty(0)
        geo = Geometry(theta, er, et, ep, angle, proj)
        self._geo = (key, geo)
        return geo

    def caps_along(
        self, seg: Segment3D, ys: np.ndarray, free: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(gap, tallest free cap, largest turn of a bump against e_r since the previous
        state) at many states at once (columns of ``ys``).

        The vectorised form of :meth:`gap` and :meth:`caps` that screens a segment's
        dense output for a bump that grazes its cap between output points
        (``sedtrack.model.contact3d.simulate``); ``free`` indexes the bumps watched.
        """
        q = ys[Q1] / np.linalg.norm(ys[Q1], axis=0)
        w, x, yq, z = q
        er = ys[ER] / np.linalg.norm(ys[ER], axis=0)
        # Rᵀ e_r for every state: the line of centres in the body frame
        rt = np.array(
            [
                [1 - 2 * (yq * yq + z * z), 2 * (x * yq + w * z), 2 * (x * z - w * yq)],
                [2 * (x * yq - w * z), 1 - 2 * (x * x + z * z), 2 * (yq * z + w * x)],
                [2 * (x * z + w * yq), 2 * (yq * z - w * x), 1 - 2 * (x * x + yq * yq)],
            ]
        )
        body_er = np.einsum("ijn,jn->in", rt, er)
        c = np.clip(self.body @ body_er, -1.0, 1.0)
        angle = np.arccos(c)
        angle2 = angle**2
        caps = self.heights[:, None] - angle2 / (self.kappa * self.lam)
        if not seg.contacts:
            gap = np.exp(ys[LOGXI])
        elif SMALL in seg.contacts:
            gap = np.full(ys.shape[1], self.floor)
        else:
            gap = np.maximum(caps[list(seg.bumps)].max(axis=0), max(0.5 * self.floor, 1e-9))
        top = caps[free].max(axis=0) if free.size else np.full(ys.shape[1], -np.inf)
        # the line of centres moves in the body frame by |Δ(Rᵀ e_r)|: every bump's angle
        # to it changes by at most that much
        turn = np.concatenate([[0.0], np.linalg.norm(np.diff(body_er, axis=1), axis=0)])
        return gap, top, turn

    def caps(self, geo: Geometry) -> np.ndarray:
        """Cap height h_i = ξ_i − |β_i|²/(κλ) of every bump (eq. 2.30, κ)."""
        return self.heights - geo.angle**2 / (self.kappa * self.lam)

    def contact_offsets(
        self, contacts: tuple[int, ...], geo: Geometry
    ) -> list[tuple[float, float]]:
        """(e_θ, e_φ) offsets of the contacts (the small bumps at 0)."""
        if all(c == SMALL for c in contacts):
            return [(0.0, 0.0)] * len(contacts)
        beta = geo.beta
        return [
            (0.0, 0.0) if c == SMALL else (float(beta[c, 0]), float(beta[c, 1])) for c in contacts
        ]

    def gap(self, seg: Segment3D, y: np.ndarray) -> float:
        """ξ: free (NC), ξS on the small bumps, else the tallest held cap.

        Trial states of a Runge-Kutta step may overshoot the floor (the exit is located
        exactly afterwards); the gap used for the hydrodynamics is kept at ≥ ½ξS there,
        as in the plane (``sedtrack.model.contact.dynamics.Dynamics.gap``).
        """
        if not seg.contacts:
            return math.exp(y[LOGXI])
        if SMALL in seg.contacts:
            return self.floor
        geo = self.geometry(y)
        cap = max(
            self.heights[b] - geo.angle[b] ** 2 / (self.kappa * self.lam) for b in seg.contacts
        )
        return max(cap, 0.5 * self.floor, 1e-9)

    # -- hydrodynamics ---------------------------------------------------------------
    def local(self, xi: float, contact: bool) -> tuple:
        """(P, q, rates) at gap ξ: normal load, squeeze (1 + λ)/(2G), tangent rates.

        P and G are the closure's (:meth:`sedtrack.model.contact.hydro.Hydro.closure_terms`), the
        rates come from the tensors of :mod:`.mobility` at the closure's r̂.
        """
        key = (float(xi), bool(contact))
        hit = self._local.get(key)
        if hit is not None:
            return hit
        values = self.hydro.values(xi)
        x_a = SimpleNamespace(x11a=values[0], x12a=values[1], x22a=values[2])
        drive, resistance = radial_coefficients(x_a, self.lam, self.pair.gamma)
        load, squeeze, _ = self.hydro.closure_terms(xi, drive, resistance)
        rates = self.tangent.at(values, self.hydro.r_hat(xi, contact)).tolist()
        out = (load, squeeze * self.hydro.kappa_q * self.lam / 2.0, rates)
        if len(self._local) >= CACHE_SIZE:
            self._local.clear()
        self._local[key] = out
        return out

    # -- forces and rates -----------------------------------------------------------
    def solve_at(self, seg: Segment3D, y: np.ndarray, alpha: float | None = None) -> Solution3D:
        """The solve of ``seg`` at y with the slip direction α given (or ``seg.alpha``)."""
        geo = self.geometry(y)
        load, q, rates = self.local(self.gap(seg, y), bool(seg.contacts))
        betas = self.contact_offsets(seg.contacts, geo)
        return solve(
            rates,
            load,
            q,
            geo.theta,
            betas,
            seg.mode,
            self.lam,
            self.mu,
            self.kappa,
            seg.alpha if alpha is None else alpha,
        )

    def solution(self, seg: Segment3D, y: np.ndarray) -> Solution3D:
        """Solve at state y (memoised on the last call); in slip the direction is solved.

        The slip direction α is the root of v(α) × û(α) = 0 (:func:`.contacts.slip_residual`)
        found by the secant method from the last root of this segment.
        """
        return self._solved(seg, y)[0]

    def slip_speed(self, seg: Segment3D, y: np.ndarray) -> float:
        """v·û at y, û the slip direction solved there (the stick guard, docs §5)."""
        sol, alpha = self._solved(seg, y)
        return float(sol.v[0] * math.cos(alpha) + sol.v[1] * math.sin(alpha))

    def forget(self, seg: Segment3D) -> None:
        """Drop the slip direction carried for ``seg`` (a new segment starts from its own)."""
        self._alpha.pop(seg, None)

    def restart(self, seg: Segment3D, alpha: float) -> None:
        """Carry the slip direction of ``seg`` from ``alpha`` again: before the dense output
        of a segment is walked through from its start (records, re-checked guards), so
        that the direction is continued along the path, not from where the solver left it."""
        self._alpha[seg] = alpha
        self._memo = None

    def slip_alpha(self, seg: Segment3D, y: np.ndarray) -> float:
        """The slip direction solved at y (``seg.alpha`` when not slipping)."""
        return self._solved(seg, y)[1]

    def _solved(self, seg: Segment3D, y: np.ndarray) -> tuple[Solution3D, float]:
        key = (seg, y.tobytes())
        if self._memo is not None and self._memo[0] == key:
            return self._memo[1], self._memo[2]
        if seg.mode != "slip":
            sol, alpha = self.solve_at(seg, y), seg.alpha
        else:
            start = self._alpha.get(seg, seg.alpha)
            alpha, sol = self.slip_direction(seg, y, start)
            if slip_residual(sol, alpha)[1] < 0.0:
                # the direction continued lies on the branch where friction would feed
                # the slip; the opposite root, if it has v·û ≥ 0, is the consistent one
                other, trial = self.slip_direction(seg, y, alpha + math.pi)
                if slip_residual(trial, other)[1] >= 0.0:
                    alpha, sol = other, trial
            self._alpha[seg] = alpha
        self._memo = (key, sol, alpha)
        return sol, alpha

    def slip_direction(
        self, seg: Segment3D, y: np.ndarray, alpha: float
    ) -> tuple[float, Solution3D]:
        """The root α near ``alpha`` of the slip direction and its solve (secant method)."""
        sol = self.solve_at(seg, y, alpha)
        e0, _ = slip_residual(sol, alpha)
        scale = max(math.hypot(*sol.v), 1e-300)
        if abs(e0) <= SLIP_TOL * scale:  # direction error ≈ e/|v| rad
            return alpha, sol
        a_prev, e_prev = alpha, e0
        a = alpha + 1e-7
        for _ in range(SLIP_ITER):
            sol = self.solve_at(seg, y, a)
            e, _ = slip_residual(sol, a)
            if e == e_prev:
                break
            step = e * (a - a_prev) / (e - e_prev)
            a_prev, e_prev = a, e
            a -= step
            if abs(step) < SLIP_TOL:
                return a, self.solve_at(seg, y, a)
        return self._slip_direction_bracketed(seg, y, alpha)

    def _slip_direction_bracketed(
        self, seg: Segment3D, y: np.ndarray, alpha: float
    ) -> tuple[float, Solution3D]:
        """The slip direction by bracketing when the secant iteration fails: sign changes
        of v × û on 48 directions, refined by ``brentq``; the root nearest ``alpha`` among
        those with v·û ≥ 0 (among all if none has: the stick guard is then past zero)."""
        e = lambda a: slip_residual(self.solve_at(seg, y, a), a)[0]  # noqa: E731
        grid = alpha + 2.0 * math.pi * np.arange(49) / 48
        values = [e(float(a)) for a in grid]
        roots = []
        for a, b, ea, eb in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True):
            if ea == 0.0 or ea * eb < 0.0:
                r = float(a) if ea == 0.0 else brentq(e, float(a), float(b), xtol=1e-15)
                roots.append(r)
        if not roots:
            raise RuntimeError(
                f"slip direction not found in {seg} at theta = {self.geometry(y).theta:g}"
            )
        consistent = [r for r in roots if slip_residual(self.solve_at(seg, y, r), r)[1] >= 0.0]
        best = min(
            consistent or roots,  # none consistent: the stick guard is past zero
            key=lambda r: abs(math.remainder(r - alpha, 2.0 * math.pi)),
        )
        return best, self.solve_at(seg, y, best)

    def rates(self, seg: Segment3D, y: np.ndarray) -> np.ndarray:
        """dy/dT (module docstring)."""
        sol = self.solution(seg, y)
        geo = self.geometry(y)
        (w0, w1), (a0, a1), (b0, b1) = sol.w, sol.w1, sol.w2
        # rows: de_r/dT = −w, ω1 = J w1, ω2 = J w2 (J e_θ = e_φ, J e_φ = −e_θ)
        lab = np.array([[-w0, -w1], [-a1, a0], [-b1, b0]]) @ geo.tangent
        out = np.empty(N_STATE)
        out[ER] = lab[0]
        out[LOGXI] = sol.xidot / math.exp(y[LOGXI]) if not seg.contacts else 0.0
        out[Q1] = quaternion_rate(y[Q1], lab[1])
        out[Q2] = quaternion_rate(y[Q2], lab[2])
        out[PHI1] = lab[1]
        out[PHI2] = lab[2]
        return out

    def gap_rates(
        self, seg: Segment3D, sol: Solution3D, y: np.ndarray, contacts: tuple[int, ...]
    ) -> np.ndarray:
        """dg_j/dT = dξ/dT − dh_j/dT of each contact j under ``seg``'s motion."""
        rel = (sol.w1[0] - sol.w[0], sol.w1[1] - sol.w[1])
        k = 2.0 / (self.kappa * self.lam)
        out = []
        for bt, bp in self.contact_offsets(contacts, self.geometry(y)):
            out.append(sol.xidot + k * (bt * rel[0] + bp * rel[1]))
        return np.array(out)

    def project(self, contacts: tuple[int, ...], y: np.ndarray) -> np.ndarray:
        """y with sphere 1 turned so that the caps of the touching bumps are at the gap.

        The caps of held bumps are not states: integration error (of the order of the
        tolerance) lets a bump held beside the small bumps drift off ξS, or two held
        bumps apart, and a pivot left behind at that gap would start off its cap.  At
        every exit, before the contacts are chosen, the sphere is turned by the least
        rotation J d (d tangent) that puts the touching ones (those held and the one
        just reached) back at the gap: the angle of bump i changes by (β_i/|β_i|)·d, so d
        solves those few linear equations in the least-squares sense (two Newton steps;
        directions they leave free are not turned).  The gap is ξS when the small bumps
        touch, else the tallest touching cap; a lone pivot defines the gap and is left
        alone.
        """
        bumps = tuple(c for c in contacts if c != SMALL)
        if not bumps or len(contacts) < 2:
            return y
        target = self.floor if SMALL in contacts else self.gap(Segment3D(bumps), y)
        y = np.array(y, dtype=float)
        want = np.sqrt(
            np.maximum(self.kappa * self.lam * (self.heights[list(bumps)] - target), 0.0)
        )
        for _ in range(2):
            geo = self.geometry(y)
            angle = geo.angle[list(bumps)]
            if np.max(np.abs(angle - want)) < 1e-15:
                break
            dirs = geo.beta[list(bumps)] / np.maximum(angle, 1e-300)[:, None]
            d = np.linalg.lstsq(dirs, want - angle, rcond=1e-3)[0]  # nearly parallel: one
            if float(np.hypot(*d)) > PROJECT_MAX:
                raise RuntimeError(
                    f"touching contacts {contacts} are {float(np.hypot(*d)):.2g} "
                    "rad off their caps: more than integration error"
                )
            rotvec = d[0] * geo.ep - d[1] * geo.et  # J d
            half = 0.5 * float(np.linalg.norm(rotvec))
            if half == 0.0:
                break
            axis = rotvec / (2.0 * half)
            dq = np.concatenate([[math.cos(half)], math.sin(half) * axis])
            w, x, yy, z = dq
            a, b, c, e = y[Q1]
            y[Q1] = (
                w * a - x * b - yy * c - z * e,
                w * b + x * a + yy * e - z * c,
                w * c - x * e + yy * a + z * b,
                w * e + x * c - yy * b + z * a,
            )
        return y

    def independent(self, contacts: tuple[int, ...], y: np.ndarray) -> bool:
        """Whether the contacts can all be held with determinate forces."""
        return independent(self.contact_offsets(contacts, self.geometry(y)), self.kappa, self.lam)
