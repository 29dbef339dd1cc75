"""Fast path of the (5.1) ensemble: many interactions integrated together, in θ.

Three facts of the contact model (:mod:`sedtrack.model.contact`) make it possible.

1. *Homogeneity.*  Every stage solve (:func:`sedtrack.model.contact.stages.solve`) is
   A z = sinθ c_s + cosθ c_c, with A, c_s, c_c fixed by the contact angles and the gap
   alone, so z = (ω̂1, ω̂2, ω̂, f_t, b, f_n) = sinθ U(x) + cosθ V(x) (eqs. 2.27–2.29 with
   2.32/2.34 or 2.48), where x is the one number that fixes a segment's gap and contact
   angles: the pivot angle (L), the large bump's angle (CSL), bump A's angle (C2L), ln ξ
   (NC); CS has none.  The rigid two-contact f_n is the root of f_n² − P cosθ f_n −
   f_t b = 0 in these (equal mobilisation, stages.py).
2. *θ is monotone* (ω̂ > 0), so θ serves as the independent variable:
   dβ/dθ = (ω̂1 − ω̂)/ω̂ (eq. 2.1) and, without contact, d ln ξ/dθ =
   −2(1−λ²γ)(L/ξ) cosθ/((1+λ)ω̂) (eq. 2.12).  ξ(θ) is all eq. (5.1) needs.  An
   interaction whose step meets ω̂ ≤ 0 (e.g. a slipping pivot stepped past lift-off,
   where its stage solve turns singular) leaves the batch (:meth:`Batch._advance`);
   the ensemble computes it by the reference path
   (:func:`sedtrack.model.encounter.ensemble.fast_block`).
3. *Tabulation.*  U and V are tabulated once per parameter set on a uniform grid in x
   (:data:`N_NODES`, linear interpolation), built from the reference stage solve, each
   node when an interpolation first needs it (:class:`Tables`).

All interactions then advance together: classical RK4 steps in θ of at most
:data:`STEP`, vectorised over the interactions that share a segment and exit list;
exits are the guards of :func:`sedtrack.model.contact.events.guards` (same kinds, directions,
scales and arming shift), evaluated on arrays and located by regula falsi on the step's
cubic Hermite interpolant.  At the start (:func:`sedtrack.model.contact.simulate._initial`) and
at every exit the reference takes over: :func:`sedtrack.model.contact.events.transition` on the
reference stage solve says where the exit leads, and the next segment's guards are
armed on exact values, so the stage logic and its knife-edge mode choices (a step of
1e-9 rad past a roll/slip threshold) are the reference's; the tables only carry the
smooth motion between exits.
The reference path (one ``solve_ivp`` run per interaction) stays the oracle:
tests/encounter/test_fast_ensemble.py compares ⟨ξ⟩ and stage sequences.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..contact.dynamics import BETA, LOGXI, THETA, Dynamics, Segment
from ..contact.events import TOL, transition
from ..contact.hydro import Hydro
from ..contact.params import ContactParams
from ..contact.simulate import MAX_INSTANT, _initial
from ..contact.stages import MODES, Solution

#: Table nodes per segment kind (linear interpolation; see the accuracy test).
N_NODES = 1001
#: Tasks an ensemble is split into (θ0 rows, run in parallel on the workers given; each
#: task builds its own tables, so more tasks cost more builds).
BLOCKS = 2
#: Largest RK4 step in θ (rad).
STEP = 0.02
#: Exits are located to this bracket in θ (rad), in at most MAX_ROOT_ITER iterations.
ROOT_TOL = 1e-12
MAX_ROOT_ITER = 60
#: Most exits a segment has (events.guards: cone ×2, lift, apex, floor ×2, neighbour ×2).
MAX_EXITS = 8
#: Columns of a table row: z at θ = π/2 (U), z at θ = 0 (V), normal-load scale, approach.
W1, W2, W, FT, B, FN = range(6)
LOAD, APPROACH = 12, 13


def _key(seg: Segment) -> tuple[str, str, int]:
    return seg.stage, seg.mode, seg.sigma


class Tables:
    """U(x), V(x), the load scale and the approach rate per (stage, mode, σ), built lazily.

    Each table's grid is fixed when the segment kind is first met, and a node's row is
    computed the first time an interpolation needs it (each row depends on its node
    alone, so a table filled in any order holds the same numbers as one filled at once).

    Parameters
    ----------
    params : ContactParams
        Must have large and small bumps.
    n_nodes : int
        Grid size per table.
    """

    def __init__(self, params: ContactParams, n_nodes: int = N_NODES) -> None:
        if not (params.has_large and params.has_small):
            raise ValueError(f"params = {params!r}: the fast path needs large and small bumps")
        self.params = params
        self.exact = Dynamics(params, Hydro(params))
        self.n_nodes = n_nodes
        self._tables: dict[tuple[str, str, int], _Table] = {}

    def span(self, stage: str) -> tuple[float, float]:
        """Range of x tabulated for a stage (wider than reachable: trial RK states)."""
        p = self.params
        if stage == "NC":
            return math.log(0.5 * p.xi_S), math.log(p.xi_L) + 0.05
        if stage == "C2L":
            return -1.05 * p.phi_L, 0.05 * p.phi_L
        return -0.55 * p.phi_L, 0.55 * p.phi_L

    def _table(self, key: tuple[str, str, int]) -> _Table:
        """One segment kind's grid and its rows so far."""
        hit = self._tables.get(key)
        if hit is not None:
            return hit
        stage, mode, sigma = key
        lo, hi = self.span(stage)
        n = 2 if stage == "CS" else self.n_nodes
        xs = np.linspace(lo, hi, n)
        bumps = {"L": (0,), "CSL": (0,), "C2L": (0, 1)}.get(stage, ())
        out = _Table(
            Segment(stage, mode, sigma, bumps),
            float(lo),
            float(xs[1] - xs[0]),
            xs,
            np.empty((n, 14)),
            np.zeros(n, dtype=bool),
        )
        self._tables[key] = out
        return out

    def _fill(self, table: _Table, nodes) -> None:
        """Compute the rows of the nodes ``nodes`` (indices not yet filled)."""
        seg, rows = table.seg, table.rows
        stage = seg.stage
        for i in nodes:  # (split_normal divides by β_L = 0 at one CSL node)
            y = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
            y[LOGXI if stage == "NC" else BETA] = table.xs[i]
            for half, theta in ((0, math.pi / 2), (6, 0.0)):
                y[THETA] = theta
                with np.errstate(divide="ignore", invalid="ignore"):
                    s = self.exact.solution(seg, y)
                rows[i, half : half + 6] = (s.omega1, s.omega2, s.omega, s.f_t, s.b, s.f_n)
            gap = self.exact.gap(seg, y)
            rows[i, LOAD] = self.exact.hydro.at(gap, contact=True).load
            rows[i, APPROACH] = self.exact.hydro.at(gap, contact=False).approach
            if stage in ("CSL", "C2L") and seg.mode == MODES[stage][0]:
                rows[i, FN], rows[i, 6 + FN] = 0.0, rows[i, LOAD]  # the linear row f_n = P cosθ
            table.filled[i] = True

    def rows(self, key, x):
        """Interpolated table rows at x (array → (M, 14); float → (14,))."""
        table = self._table(key)
        x0, dx, rows, filled = table.x0, table.dx, table.rows, table.filled
        if isinstance(x, float):
            t = min(max((x - x0) / dx, 0.0), rows.shape[0] - 1.0)
            i = min(int(t), rows.shape[0] - 2)
            if not (filled[i] and filled[i + 1]):
                self._fill(table, [j for j in (i, i + 1) if not filled[j]])
            return rows[i] + (t - i) * (rows[i + 1] - rows[i])
        t = np.clip((np.asarray(x, dtype=float) - x0) / dx, 0.0, rows.shape[0] - 1.0)
        i = np.minimum(t.astype(int), rows.shape[0] - 2)
        need = np.concatenate([i.ravel(), i.ravel() + 1])
        missing = need[~filled[need]]
        if missing.size:
            self._fill(table, np.unique(missing))
        w = (t - i)[..., None]
        return rows[i] * (1.0 - w) + rows[i + 1] * w


@dataclass
class _Table:
    """One segment kind's table: its segment, grid (x0, dx, the nodes xs), the rows and
    which of them are computed."""

    seg: Segment
    x0: float
    dx: float
    xs: np.ndarray
    rows: np.ndarray
    filled: np.ndarray


def coordinate(seg: Segment, phi_L: float, beta, logxi):
    """The table coordinate x of a segment at (β, ln ξ) (module docstring, item 1)."""
    if seg.stage == "NC":
        return logxi
    if seg.stage == "CS":
        return 0.0 * beta
    return beta + seg.bumps[0] * phi_L


def derived(seg: Segment, params: ContactParams, x, row, theta) -> dict:
    """Rates and forces from table rows at θ (floats or arrays alike; stages.py).

    Returns ``omega1, omega2, omega, f_t, b, f_n, f_a, f_b, slip, approach``: f_a, f_b
    are the normal forces of the two contacts of CSL/C2L (split_normal), else f_n.
    """
    s, c = np.sin(theta), np.cos(theta)
    z = [row[..., k] * s + row[..., 6 + k] * c for k in range(6)]
    w1, w2, w, ft, b, fn = z
    lam = params.lam
    f_a = f_b = fn
    if seg.stage in ("CSL", "C2L"):
        if seg.stick:  # equal mobilisation, the larger root (stages.solve)
            fn = 0.5 * (fn + np.sqrt(np.maximum(fn * fn + 4.0 * ft * b, 0.0)))
        beta_b = 0.0 if seg.stage == "CSL" else x + params.phi_L
        f_a = (lam * b - beta_b * fn) / (x - beta_b)
        f_b = fn - f_a
    return {
        "omega1": w1,
        "omega2": w2,
        "omega": w,
        "f_t": ft,
        "b": b,
        "f_n": fn,
        "f_a": f_a,
        "f_b": f_b,
        "slip": (1.0 + lam) * w - w1 - lam * w2,
        "approach": row[..., APPROACH],
    }


def gap(seg: Segment, params: ContactParams, x):
    """ξ of a segment from its coordinate (Dynamics.gap)."""
    if seg.stage == "NC":
        return np.exp(x)
    if seg.stage in ("L", "C2L"):
        return np.maximum(params.profile(x), max(0.5 * params.floor, 1e-9))
    return params.xi_S + 0.0 * x


@dataclass(frozen=True)
class Exit:
    """One guard of :func:`sedtrack.model.contact.events.guards` in array form.

    ``kind, bump, sign`` are what :func:`sedtrack.model.contact.events.transition` reads;
    ``quantity`` names the guarded function (a key of :func:`derived`, ``"cone"``:
    μf f_n + factor·f_t, ``"angle"``: angle of bump ``at`` plus ``offset``, ``"logxi"``:
    ln ξ + offset, ``"touch"``: ξ − profile of bump ``at``; else factor·quantity).
    ``scale`` is the guard's scale for the arming shift (0: the normal load at the
    start, as in events.guards).  Each interaction's arming offset is kept beside it
    (:meth:`Batch._enter`).
    """

    kind: str
    quantity: str
    direction: float
    factor: float = 1.0
    offset: float = 0.0
    at: int = 0
    bump: int | None = None
    sign: int = 0
    scale: float = 1.0


def signature(dyn: Dynamics, seg: Segment, y0: np.ndarray) -> tuple:
    """What the exit list of ``seg`` depends on at its start y0 besides ``seg``."""
    if seg.stage == "L":
        pivot0 = dyn.bump_angle(seg.bumps[0], y0[BETA])
        apex = math.copysign(1.0, pivot0) if abs(pivot0) > TOL else 0.0
        return apex, tuple(sorted(dyn.passed(y0[BETA], dyn.gap(seg, y0))))
    if seg.stage == "CS":
        return tuple(dyn.bump_angle(j, y0[BETA]) > 0 for j in seg.watch)
    return ()


def exits_of(params: ContactParams, seg: Segment, sig: tuple) -> tuple[Exit, ...]:
    """The exits of ``seg`` (events.guards; θ_end is handled by the stepping)."""
    p = params
    out: list[Exit] = []
    if seg.stage != "NC":
        if seg.stick:
            out += [Exit("slip", "cone", -1.0, factor=-s, sign=s, scale=0.0) for s in (1, -1)]
        else:
            out.append(Exit("stick", "slip", -1.0, factor=seg.sigma))
    if seg.stage == "NC":
        out.append(Exit("small", "logxi", -1.0, offset=-math.log(p.xi_S)))
        out += [Exit("touch", "touch", -1.0, at=j, bump=j, scale=p.xi_L) for j in seg.watch]
    elif seg.stage == "L":
        j = seg.bumps[0]
        apex, passed = sig
        out.append(Exit("lift", "f_n", -1.0, scale=0.0))
        if apex:
            out.append(Exit("apex", "angle", -apex, at=j, bump=j))
        out += [
            Exit("floor", "angle", d, offset=-d * p.beta_gap, at=j, bump=j) for d in (-1.0, 1.0)
        ]
        for d, other in ((-1.0, j + 1), (1.0, j - 1)):
            if other not in passed:
                out.append(Exit("neighbour", "angle", d, offset=-d * p.phi_L / 2, at=j, bump=other))
    elif seg.stage == "CS":
        for j, ahead in zip(seg.watch, sig, strict=True):
            side = 1.0 if ahead else -1.0
            out.append(Exit("reach", "angle", -side, offset=-side * p.beta_gap, at=j, bump=j))
    else:
        names = (
            ("release_large", "release_small") if seg.stage == "CSL" else ("release_a", "release_b")
        )
        out += [
            Exit(name, q, -1.0, scale=0.0) for name, q in zip(names, ("f_a", "f_b"), strict=True)
        ]
    return tuple(out)


def exit_value(ex: Exit, params: ContactParams, q: dict, beta, logxi):
    """The guard's value (floats or arrays)."""
    if ex.quantity == "cone":
        value = params.mu_f * q["f_n"] + ex.factor * q["f_t"]
    elif ex.quantity == "angle":
        value = beta + ex.at * params.phi_L + ex.offset
    elif ex.quantity == "logxi":
        value = logxi + ex.offset
    elif ex.quantity == "touch":
        angle = beta + ex.at * params.phi_L
        value = np.exp(logxi) - params.profile(angle)
    else:
        value = ex.factor * q[ex.quantity]
    return value


class Batch:
    """The state of every interaction of one ensemble block, advanced together."""

    def __init__(
        self, tables: Tables, theta0: np.ndarray, beta0: np.ndarray, theta: np.ndarray
    ) -> None:
        self.tables = tables
        self.params = tables.params
        self.dyn = tables.exact
        self.theta = np.sort(np.asarray(theta, dtype=float))
        n = theta0.size
        self.th = np.array(theta0, dtype=float)
        self.beta = np.array(beta0, dtype=float)
        self.logxi = np.zeros(n)
        self.xi = np.full((n, self.theta.size), math.nan)
        self.next = np.searchsorted(self.theta, self.th, side="left")
        self.labels: list[list[str]] = [["IC"] for _ in range(n)]
        self.groups: dict[tuple, int] = {}
        self.kinds: list[tuple[Segment, tuple[Exit, ...]]] = []
        self.gid = np.zeros(n, dtype=int)
        self.shift = np.zeros((n, MAX_EXITS))
        self.failed = np.zeros(n, dtype=bool)
        for i in range(n):
            seg, y = _initial(self.dyn, float(theta0[i]), float(beta0[i]), None)
            self.logxi[i] = y[LOGXI]
            self._enter(i, seg, y)

    def _state(self, i: int) -> np.ndarray:
        return np.array([self.th[i], self.beta[i], self.logxi[i], 0.0, 0.0])

    def _enter(self, i: int, seg: Segment, y: np.ndarray) -> None:
        """Arm ``seg``'s exits at y; take exits already violated (events.violated).

        The guards are evaluated on the reference stage solve there and each keeps the
        offset of its tabulated value from the exact one, so the tabulated guards start
        where the exact ones do: a roll/slip threshold is then located where the
        reference solve (which decides the mode past it, 1e-9 rad ahead in
        events.mode_ahead, far below table error) has it, and a guard that starts at
        zero is not crossed again by table error.  A guard
        within TOL of its scale of zero is shifted as in
        :func:`sedtrack.model.contact.events.guards`.
        """
        for _ in range(MAX_INSTANT + 1):
            x = float(coordinate(seg, self.params.phi_L, y[BETA], y[LOGXI]))
            table = derived(seg, self.params, x, self.tables.rows(_key(seg), x), float(y[THETA]))
            exact_q = _exact(self.dyn.solution(seg, y))
            memo = (seg, signature(self.dyn, seg, y))
            gid = self.groups.get(memo)
            if gid is None:
                gid = self.groups[memo] = len(self.kinds)
                self.kinds.append((seg, exits_of(self.params, seg, memo[1])))
            exits = self.kinds[gid][1]
            force = self.dyn.hydro.at(self.dyn.gap(seg, y), contact=True).load
            shifts, now = [], None
            for ex in exits:
                scale = ex.scale or force
                value = float(exit_value(ex, self.params, exact_q, y[BETA], y[LOGXI]))
                shift = float(exit_value(ex, self.params, table, y[BETA], y[LOGXI])) - value
                if abs(value) <= TOL * scale:
                    shift += ex.direction * TOL * scale
                    value -= ex.direction * TOL * scale
                if now is None and ex.direction * value > 0.0:
                    now = ex
                shifts.append(shift)
            if now is None:
                self.gid[i] = gid
                self.shift[i] = 0.0
                self.shift[i, : len(shifts)] = shifts
                self.th[i], self.beta[i], self.logxi[i] = y[THETA], y[BETA], y[LOGXI]
                return
            label, nxt, y = transition(self.dyn, seg, now, y)
            if label:
                self.labels[i].append(label)
            seg = nxt
        raise RuntimeError(f"Zeno loop at theta = {y[THETA]:g} in {seg}")

    def _slope(self, seg: Segment, th, beta, logxi):
        """dβ/dθ, d ln ξ/dθ and whether ω̂ > 0 (module docstring, item 2)."""
        x = coordinate(seg, self.params.phi_L, beta, logxi)
        q = derived(seg, self.params, x, self.tables.rows(_key(seg), x), th)
        dbeta = (q["omega1"] - q["omega"]) / q["omega"]
        if seg.stage == "NC":
            dlog = -2.0 * q["approach"] * np.cos(th) / ((1.0 + self.params.lam) * q["omega"])
        else:
            dlog = 0.0 * dbeta
        return dbeta, dlog, q["omega"] > 0.0

    def _values(self, idx, seg, exits, th, beta, logxi) -> np.ndarray:
        """direction · guard of every exit at the elements ``idx``, shape (M, n_exits)."""
        x = coordinate(seg, self.params.phi_L, beta, logxi)
        q = derived(seg, self.params, x, self.tables.rows(_key(seg), x), th)
        values = (
            np.stack([exit_value(ex, self.params, q, beta, logxi) for ex in exits], axis=-1)
            - self.shift[idx, : len(exits)]
        )
        return values * np.array([ex.direction for ex in exits])

    def _record(self, idx: np.ndarray, seg: Segment) -> None:
        """ξ at the elements that have just reached their next output θ."""
        nxt = self.next[idx]
        ok = nxt < self.theta.size
        idx, nxt = idx[ok], nxt[ok]
        hit = self.th[idx] == self.theta[nxt]
        idx, nxt = idx[hit], nxt[hit]
        x = coordinate(seg, self.params.phi_L, self.beta[idx], self.logxi[idx])
        self.xi[idx, nxt] = gap(seg, self.params, x)
        self.next[idx] = nxt + 1

    def run(self) -> None:
        """Advance every interaction to the last output θ."""
        for i in range(self.th.size):  # outputs at θ0 itself
            self._record(np.array([i]), self.kinds[self.gid[i]][0])
        while True:
            active = np.flatnonzero(self.next < self.theta.size)
            if active.size == 0:
                return
            for g in np.unique(self.gid[active]):
                self._advance(active[self.gid[active] == g], *self.kinds[g])

    def _advance(self, idx: np.ndarray, seg: Segment, exits: tuple[Exit, ...]) -> None:
        """One RK4 step in θ for the elements ``idx`` sharing a segment and exits.

        An element with ω̂ ≤ 0 at a trial state of its step (or at the end of a step
        that crosses an exit) leaves the batch as failed (:attr:`failed`; its ξ stays
        NaN): θ is not monotone along its step, so it cannot be the independent
        variable; the others take the step without it.
        """
        th, beta, lx = self.th[idx], self.beta[idx], self.logxi[idx]
        target = self.theta[self.next[idx]]
        h = np.minimum(np.minimum(STEP, 0.5 * th), target - th)
        k1 = self._slope(seg, th, beta, lx)
        k2 = self._slope(seg, th + h / 2, beta + h / 2 * k1[0], lx + h / 2 * k1[1])
        k3 = self._slope(seg, th + h / 2, beta + h / 2 * k2[0], lx + h / 2 * k2[1])
        k4 = self._slope(seg, th + h, beta + h * k3[0], lx + h * k3[1])
        ends = [
            y + h / 6 * (a + 2 * b + 2 * c + d)
            for y, a, b, c, d in zip((beta, lx), k1[:2], k2[:2], k3[:2], k4[:2], strict=True)
        ]
        th_end = np.where(h == target - th, target, th + h)
        g1 = self._values(idx, seg, exits, th_end, *ends)
        crossed = np.any(g1 > 0.0, axis=1)
        bad = ~(k1[2] & k2[2] & k3[2] & k4[2])
        if np.any(crossed):
            f_end = self._slope(seg, th_end[crossed], ends[0][crossed], ends[1][crossed])
            bad[crossed] |= ~f_end[2]
        if np.any(bad):
            self.failed[idx[bad]] = True
            self.xi[idx[bad]] = math.nan
            self.next[idx[bad]] = self.theta.size
            if not np.all(bad):
                self._advance(idx[~bad], seg, exits)
            return
        go = ~crossed
        self.th[idx[go]], self.beta[idx[go]], self.logxi[idx[go]] = (
            th_end[go],
            ends[0][go],
            ends[1][go],
        )
        self._record(idx[go], seg)
        if np.any(crossed):
            c = crossed
            start = [(y[c], k[c]) for y, k in zip((beta, lx), k1[:2], strict=True)]
            stop = [(y[c], k) for y, k in zip(ends, f_end[:2], strict=True)]
            g0 = self._values(idx[c], seg, exits, th[c], beta[c], lx[c])
            self._locate(idx[c], seg, exits, th[c], h[c], start, stop, g0, g1[c])

    def _locate(self, idx, seg, exits, th, h, start, stop, g0, g1) -> None:
        """Locate each element's first exit on the step's Hermite interpolant; take it.

        Every crossed guard (g0 ≤ 0 < g1, direction included) is bracketed on t ∈ [0, 1]
        and refined by the Illinois variant of regula falsi, all guards of all elements
        at once, until the brackets are below :data:`ROOT_TOL` rad; the exit is the
        earliest, taken at the bracket's far side (just past the crossing, where the
        guard's sign has changed, as a located ``solve_ivp`` event).
        """
        m, e = g1.shape
        rep = np.repeat(np.arange(m), e)
        col = np.tile(np.arange(e), m)
        crossed = g1 > 0.0
        lo, hi = np.zeros((m, e)), np.ones((m, e))
        g_lo, g_hi = np.where(crossed, np.minimum(g0, 0.0), -1.0), np.where(crossed, g1, 1.0)
        side = np.zeros((m, e))
        for _ in range(MAX_ROOT_ITER):
            if np.max(np.where(crossed, (hi - lo) * h[:, None], 0.0)) < ROOT_TOL:
                break
            t = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
            t = np.where((t > lo) & (t < hi), t, 0.5 * (lo + hi))
            beta, lx = _hermite(t.ravel(), h[rep], start, stop, rep)
            g = self._values(idx[rep], seg, exits, th[rep] + t.ravel() * h[rep], beta, lx)[
                np.arange(m * e), col
            ].reshape(m, e)
            past = g > 0.0
            hi, g_hi = np.where(past, t, hi), np.where(past, g, g_hi)
            lo, g_lo = np.where(past, lo, t), np.where(past, g_lo, g)
            g_lo = np.where(past & (side > 0), 0.5 * g_lo, g_lo)  # Illinois
            g_hi = np.where(~past & (side < 0), 0.5 * g_hi, g_hi)
            side = np.where(past, 1.0, -1.0)
        else:
            raise RuntimeError("exit location did not converge")
        when = np.where(crossed, hi, np.inf)
        first = np.argmin(when, axis=1)
        t = when[np.arange(m), first]
        beta, lx = _hermite(t, h, start, stop, np.arange(m))
        for k, i in enumerate(idx):
            y = np.array([th[k] + t[k] * h[k], beta[k], lx[k], 0.0, 0.0])
            label, nxt, y = transition(self.dyn, seg, exits[first[k]], y)
            if label:
                self.labels[i].append(label)
            self._enter(i, nxt, y)


def _hermite(t, h, start, stop, rows) -> list[np.ndarray]:
    """Cubic Hermite interpolant of a step at fractions t (rows pick each t's element)."""
    h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t
    h01, h11 = -2 * t**3 + 3 * t**2, t**3 - t**2
    return [
        h00 * ya[rows] + h10 * h * fa[rows] + h01 * yb[rows] + h11 * h * fb[rows]
        for (ya, fa), (yb, fb) in zip(start, stop, strict=True)
    ]


@lru_cache(maxsize=8)
def tables_for(params: ContactParams) -> Tables:
    """The tables of one parameter set, shared by the tasks a process runs."""
    return Tables(params)


def _exact(sol: Solution) -> dict:
    """A reference stage solve in the form of :func:`derived`."""
    each = sol.f_n_each if len(sol.f_n_each) == 2 else (sol.f_n, sol.f_n)
    return {
        "omega1": sol.omega1,
        "omega2": sol.omega2,
        "omega": sol.omega,
        "f_t": sol.f_t,
        "b": sol.b,
        "f_n": sol.f_n,
        "f_a": each[0],
        "f_b": each[1],
        "slip": sol.slip,
    }


def fast_rows(
    params: ContactParams, theta0: np.ndarray, betas: np.ndarray, theta: np.ndarray
) -> tuple[np.ndarray, list[list[str]]]:
    """ξ(θ; β0, θ0) for every θ0 × β0 pair, shape (len(theta0), len(betas), len(theta)).

    Also the stage sequences (event labels without S, R; like
    :meth:`sedtrack.model.contact.Interaction.stage_sequence`), in the same (θ0, β0) order.
    NaN for θ < θ0.  An interaction along which θ cannot be the independent variable
    (:meth:`Batch._advance`) has NaN for every θ and the sequence None; the ensemble
    computes those by the reference path (:func:`sedtrack.model.encounter.ensemble.fast_block`).
    """
    theta = np.asarray(theta, dtype=float)
    order = np.argsort(theta)
    t0 = np.repeat(np.asarray(theta0, dtype=float), len(betas))
    b0 = np.tile(np.asarray(betas, dtype=float), len(theta0))
    batch = Batch(tables_for(params), t0, b0, theta)
    batch.run()
    xi = np.empty_like(batch.xi)
    xi[:, order] = batch.xi
    seqs = [
        None if failed else [lab for lab in labels if lab not in ("S", "R")] + ["END"]
        for labels, failed in zip(batch.labels, batch.failed, strict=True)
    ]
    return xi.reshape(len(theta0), len(betas), theta.size), seqs
