"""One encounter, from first contact to θ = π/2 (or on): event-driven integration of §2.

:func:`simulate` chains segments (one stage and mode each, :mod:`.dynamics`),
integrating each with ``scipy.integrate.solve_ivp`` until one of its exits
(:mod:`.events`) is located, then taking that exit.  The result is an
:class:`Interaction` with the path and the event table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .dynamics import BETA, LOGXI, THETA, Dynamics, Segment
from .events import GEOMETRIC, guards, pressing, transition, violated
from .hydro import Hydro
from .params import ContactParams, RangeError

PATH_COLUMNS = (
    "T",
    "theta",
    "beta1",
    "xi",
    "omega",
    "omega1",
    "omega2",
    "phi1",
    "phi2",
    "stage",
    "mode",
    "f_n",
    "f_t",
    "f_n_A",
    "f_n_B",
)
#: Columns of the path with ``record=False`` (read off the state alone, no stage solve).
GAP_COLUMNS = ("T", "theta", "xi")
#: Columns of the path with ``record="state"``: every column read off the state alone.
STATE_COLUMNS = ("T", "theta", "beta1", "xi", "phi1", "phi2")
#: The values of ``record``: the columns of the path each gives.
RECORDS = {True: PATH_COLUMNS, False: GAP_COLUMNS, "state": STATE_COLUMNS}
EVENT_COLUMNS = ("label", "T", "theta", "beta1", "xi", "from_stage", "to_stage")
#: Exits taken at one instant before the run is declared a Zeno loop.
MAX_INSTANT = 12
#: Output points per accepted solver step (dense output).
SUBSTEPS = 4
#: Root tolerance of located exits (that of solve_ivp's own event location).
_EPS4 = 4.0 * np.finfo(float).eps


@dataclass(frozen=True)
class Interaction:
    """The result of :func:`simulate`.

    Attributes
    ----------
    params : ContactParams
    theta0, beta0 : float
        Initial angles (rad).
    path : pandas.DataFrame
        Columns ``T, theta, beta1, xi, omega, omega1, omega2, phi1, phi2, stage, mode,
        f_n, f_t`` (radians, paper scaling; f_n, f_t the totals over the contacts) and
        ``f_n_A, f_n_B``, the normal force at each contact (CSL: large bump, small
        bumps; C2L: the two bumps; NaN where there is no second contact).  At every
        transition the instant appears twice, once for each side.  With
        ``record=False`` only ``T, theta, xi``; with ``record="state"``
        :data:`STATE_COLUMNS`.
    events : pandas.DataFrame
        Columns ``label, T, theta, beta1, xi, from_stage, to_stage``; labels IC, S, R,
        LC, CS, CSL, CL, C2L, AL, END (docs/model.md).
    status : str
        ``"separated"`` (END: θ reached ``theta_end``, or the pair is free for good),
        ``"fixed point"`` (θ0 = 0: every gravity rate is ∝ sinθ; exact without a
        lever, i.e. in NC, CS or on a pivot at its apex, see below) or ``"max time"``.

    Notes
    -----
    θ need not be monotone.  On a pivot off its apex the contact terms of (2.29) are ∝
    cosθ, not ∝ sinθ; rolling cancels them at θ = 0, slipping (friction capped at
    μf f_n) does not, so at small θ the line of centres can turn back and even pass
    through θ = 0 (``tests/contact/test_hard_cases.py``).  The run is then the mirror
    image of an encounter, θ < 0, and ends at θ = −θ_end: END is |θ| = θ_end.  (So a
    start at θ0 = 0 on an off-apex pivot is not truly a fixed point when it would slip;
    it is still reported as one, as θ0 = 0 is outside the ensembles' support.)
    """

    params: ContactParams
    theta0: float
    beta0: float
    path: pd.DataFrame
    events: pd.DataFrame
    status: str

    def stage_sequence(self) -> list[str]:
        """Event labels in order, without the mode changes S and R."""
        return [lab for lab in self.events["label"] if lab not in ("S", "R")]


def _initial(
    dyn: Dynamics, theta0: float, beta0: float, xi0: float | None
) -> tuple[Segment, np.ndarray]:
    """The first segment (the IC rule of docs/model.md) and the initial state.

    The tallest candidate bump (two tied: both, C2L, else either alone) is the start
    only if it presses (:func:`sedtrack.model.contact.events.pressing`); if every candidate
    would pull, the pair starts free (NC) at that bump's gap, as when such a bump is
    met from NC (events.py): IC → NC, and no contact row with f_n < 0.
    """
    p = dyn.params
    y = np.array([theta0, beta0, 0.0, 0.0, 0.0])
    candidates = {j: p.profile(dyn.bump_angle(j, beta0)) for j in (0, 1)} if p.has_large else {}
    top = max(candidates.values(), default=-math.inf)
    if xi0 is not None:
        if xi0 < max(top, p.floor):
            raise ValueError(
                f"xi0 = {xi0!r} is inside the roughness; allowed range xi0 >= {max(top, p.floor):g}"
            )
        y[LOGXI] = math.log(xi0)
        return Segment("NC", watch=dyn.bracket(beta0, xi0)), y
    if top > p.floor * (1.0 + 1e-12):  # a bump exactly at the floor is not a pivot
        tied = [j for j, v in candidates.items() if math.isclose(v, top, rel_tol=1e-12)]
        y[LOGXI] = math.log(top)
        options = [Segment("C2L", bumps=(0, 1))] if len(tied) == 2 else []
        for seg in options + [Segment("L", bumps=(j,)) for j in tied]:
            start = pressing(dyn, seg, y)
            if start is not None:
                return start, y
        # every candidate would pull: not a contact (events.pressing), free at that gap
        return Segment("NC", watch=dyn.bracket(beta0, top)), y
    if not p.has_small:
        raise ValueError(
            f"beta0 = {beta0!r} puts no bump in reach without small bumps; "
            "give the initial gap xi0 to start without contact"
        )
    seg = Segment("CS", watch=dyn.bracket(beta0, p.xi_S))
    y[LOGXI] = math.log(p.xi_S)
    return dyn.choose_mode(seg, y), y


class _Recorder:
    """Collects path rows and events, with the paper's β1 reference (re-set at AL).

    ``record`` is :func:`simulate`'s: with False a row is (T, θ, ξ) only, with "state"
    the columns :data:`STATE_COLUMNS`, both read off the state, without the stage solve
    that the forces and rates of a full row need at every output point.
    """

    def __init__(self, dyn: Dynamics, record: bool | str = True) -> None:
        self.dyn = dyn
        self.record = record
        self.columns = RECORDS[record]
        self.ref = 0  # bump that beta1 is measured to
        self.rows: list[tuple] = []
        self.events: list[tuple] = []

    def beta1(self, beta: float) -> float:
        return self.dyn.bump_angle(self.ref, beta) if self.dyn.params.has_large else beta

    def row(self, seg: Segment, t: float, y: np.ndarray) -> None:
        if self.record is False:
            self.rows.append((t, y[THETA], self.dyn.gap(seg, y)))
            return
        if self.record == "state":
            self.rows.append((t, y[THETA], self.beta1(y[BETA]), self.dyn.gap(seg, y), y[3], y[4]))
            return
        sol = self.dyn.solution(seg, y)
        each = sol.f_n_each + (math.nan,) * (2 - len(sol.f_n_each))
        self.rows.append(
            (
                t,
                y[THETA],
                self.beta1(y[BETA]),
                self.dyn.gap(seg, y),
                sol.omega,
                sol.omega1,
                sol.omega2,
                y[3],
                y[4],
                seg.stage,
                seg.mode,
                sol.f_n,
                sol.f_t,
                each[0],
                each[1],
            )
        )

    def event(
        self, label: str, t: float, y: np.ndarray, xi: float, before: str, after: str
    ) -> None:
        self.events.append((label, t, y[THETA], self.beta1(y[BETA]), xi, before, after))


def simulate(
    params: ContactParams,
    theta0: float,
    beta0: float = 0.0,
    *,
    xi0: float | None = None,
    theta_end: float = math.pi / 2,
    record: bool | str = True,
    max_time: float | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-11,
    method: str = "RK45",
    max_events: int = 400,
    provider: object | None = None,
) -> Interaction:
    """Integrate one encounter of two rough spheres from first contact to ``theta_end``.

    Parameters
    ----------
    params : ContactParams
    theta0 : float
        Angle of the line of centres from gravity at the start (rad), 0 ≤ θ0 < π/2.
    beta0 : float
        Angle of the nearest large bump at first contact (rad), −ΦL ≤ β0 ≤ 0; the
        candidates are the bumps at β0 and β0 + ΦL (ignored without large bumps).
    xi0 : float, optional
        Start without contact at this gap instead (needed for smooth spheres).
    theta_end : float
        End (event END) when |θ| reaches this angle, θ0 < theta_end ≤ π (default π/2,
        where the paper stops).  Past π/2 the normal load P cosθ of (2.32) and (2.48)
        pulls the spheres apart and every contact ends by lift-off (LC, also from the
        small bumps) or release; the run then also ends (END) as soon as the pair is
        free past π/2 with the gap at the roughness envelope (ξ ≥ ξL, or ξS without
        large bumps): from there the gap only opens (d ln ξ/dT ∝ −cosθ > 0, eq. 2.12)
        and no bump can reach it, so contact is over for good.  ``theta_end = π``:
        run until contact ends.
    record : bool or "state"
        Build the full path (default).  When false the path has the columns
        ``T, theta, xi`` only, with "state" :data:`STATE_COLUMNS`, at the same output
        points and bit-identical there, and no stage solve is spent on forces and rates
        at the output points.
    max_time : float, optional
        Give up at this T (default 1000(1+λ)/(1−λ²γ), far beyond any encounter).
    rtol, atol, method :
        Passed to ``solve_ivp``.
    max_events : int
        Refuse to continue past this many events (a bounded number is part of being
        physically sensible).
    provider : object, optional
        Source of the mobility functions (default :mod:`sedtrack.model.hydrodynamics`).
    """
    if not 0.0 <= float(theta0) < math.pi / 2:
        raise RangeError(
            "theta0", theta0, 0.0, math.pi / 2, low_open=False, high_open=True, allowed="[0, pi/2)"
        )
    if not float(theta0) < float(theta_end) <= math.pi:
        raise ValueError(
            f"theta_end = {theta_end!r} is outside the allowed range "
            f"(theta0, pi] = ({float(theta0):g}, {math.pi:g}]"
        )
    if params.has_large and not -params.phi_L <= float(beta0) <= 0.0:
        raise RangeError(
            "beta0",
            beta0,
            -params.phi_L,
            0.0,
            low_open=False,
            allowed=f"[-phi_L, 0] = [{-params.phi_L:g}, 0]",
        )
    if xi0 is not None and not 0.0 < float(xi0) <= 1.0:
        raise ValueError(f"xi0 = {xi0!r} is outside the allowed range (0, 1]")
    if xi0 is None and not (params.has_large or params.has_small):
        raise ValueError(
            "smooth spheres never touch: give the initial gap xi0 to start without contact"
        )
    if isinstance(record, str) and record != "state":
        raise ValueError(f"record = {record!r}: must be True, False or 'state'")
    record = record if isinstance(record, str) else bool(record)
    hydro = Hydro(params, provider)
    dyn = Dynamics(params, hydro)
    rec = _Recorder(dyn, record)
    seg, y = _initial(dyn, float(theta0), float(beta0), xi0)
    t = 0.0
    rec.event("IC", t, y, dyn.gap(seg, y), "", seg.stage)
    if theta0 == 0.0:  # θ = 0 is a fixed point: every rate is proportional to sinθ
        rec.row(seg, t, y)
        return _finish(params, theta0, beta0, rec, "fixed point")
    t_end = (
        max_time
        if max_time is not None
        else 1e3 * (1 + params.lam) / (1 - params.lam**2 * params.gamma)
    )
    instant, status = 0, "max time"
    while True:
        exits = guards(dyn, seg, y, float(theta_end))
        now = next((g for g in exits if violated(g, y)), None)
        if now is None:
            sol = solve_ivp(
                lambda _t, yy, s=seg: dyn.rates(s, yy),
                (t, t_end),
                y,
                method=method,
                rtol=rtol,
                atol=atol,
                events=exits,
                dense_output=True,
            )
            if sol.status == -1:
                raise RuntimeError(f"integration failed in stage {seg.stage}: {sol.message}")
            now, t_stop = (None, float(sol.t[-1])) if sol.status == 0 else _first_exit(exits, sol)
            missed = _missed_exit(exits, now, sol, t, t_stop)
            if missed is not None:
                now, t_stop = missed
            _record_segment(rec, seg, sol, t_stop)
            if now is None:
                break
            t, y = t_stop, _state_at(sol, t_stop)
            instant = 0
        else:
            rec.row(seg, t, y)
            instant += 1
            if instant > MAX_INSTANT:
                raise RuntimeError(f"Zeno loop at T = {t:g}, theta = {y[THETA]:g} in {seg}")
        label, nxt, y = transition(dyn, seg, now, y)
        if not label:  # not an exit after all (events.transition): same stage, new guards
            seg = nxt
            continue
        xi = dyn.gap(seg, y)
        if label == "AL":
            rec.ref = seg.bumps[0]
        rec.event(label, t, y, xi, seg.stage, "" if nxt is None else nxt.stage)
        if nxt is None:
            status = "separated"
            break
        if len(rec.events) > max_events:
            raise RuntimeError(f"more than {max_events} events by theta = {y[THETA]:g}")
        seg = nxt
    return _finish(params, theta0, beta0, rec, status)


def _first_exit(exits, sol) -> tuple:
    """The terminal guard that stopped the integration (the first listed on ties)."""
    t_stop = float(sol.t[-1])
    for g, times in zip(exits, sol.t_events, strict=True):
        if len(times) and times[-1] == t_stop:
            return g, t_stop
    raise RuntimeError("solver stopped without a located exit")


def _state_at(sol, t: float) -> np.ndarray:
    """State at T = t: the solver's own last state there, else its dense output."""
    return sol.y[:, -1].copy() if t == sol.t[-1] else sol.sol(t)


def _missed_exit(exits, taken, sol, t0: float, t_stop: float) -> tuple | None:
    """The earliest exit that ``solve_ivp`` stepped over before ``t_stop``, if any.

    ``solve_ivp`` looks for a guard's zero only where the guard's sign differs between
    the ends of a step, so a guard that crosses and crosses back within one long step
    (a pivot dipping below ξS and rising again, at loose tolerances) is not seen; a
    later exit located inside that step then leaves the state past the missed guard,
    every following segment starts with that guard violated, and the stage entered
    there (CSL) is violated at once too: a Zeno loop at a skipped transition.  A guard
    that is past its crossing at ``t_stop`` (though armed on its near side at ``t0``)
    crossed an odd number of times in between: its first crossing is bracketed on the
    dense output (at the solver steps and :data:`SUBSTEPS` points between them) and
    located by ``brentq``.  Returns ``(guard, T)`` of the earliest such crossing, or
    None.  Guards located at ``t_stop`` itself are ties, left to :func:`_first_exit`.

    A guard that crosses twice and back within one step is not past its crossing at
    ``t_stop``.  The geometric guards (:data:`~sedtrack.model.contact.events.GEOMETRIC`: no
    stage solve) are therefore also checked at every point of that grid, except those
    armed at zero (the exit just taken, grazing: a dip of more than their TOL shift right
    after it, e.g. the free gap under the receding bump just after LC, is not a new
    crossing but the threshold's own round-off, as in events.py): otherwise a pivot that
    dips below ξS and rises again within steps skips the CSL episode that tight
    tolerances find (the regression cases of tests/contact/test_hard_cases.py).  A dip
    shorter than the grid spacing stays unseen, as with any step-based event location;
    the solver tolerance bounds how long it lasts.
    """
    y_stop = _state_at(sol, t_stop)
    tied = {
        id(g)
        for g, times in zip(exits, sol.t_events, strict=True)
        if len(times) and times[-1] == t_stop
    }  # located there too: a tie, not missed
    armed = [g for g in exits if g is not taken and id(g) not in tied]
    late = [g for g in armed if g.direction * g.fun(t_stop, y_stop) > 0.0]
    cheap = [
        g for g in armed if g.kind in GEOMETRIC and not g.shifted and all(g is not h for h in late)
    ]
    if not late and not cheap:
        return None
    ts = sol.t[(sol.t > t0) & (sol.t < t_stop)]
    knots = np.concatenate([[t0], ts, [t_stop]])
    grid = _dense_grid(knots)
    ys = sol.sol(grid)
    ys[:, -1] = y_stop
    best = None
    for g in late + cheap:
        past = np.array([g.direction * g.fun(tt, ys[:, i]) > 0.0 for i, tt in enumerate(grid)])
        i = int(np.argmax(past))  # first point past the crossing (armed at t0)
        if i == 0:  # never past it on the grid (a geometric guard that did not dip)
            continue
        lo, hi = float(grid[i - 1]), float(grid[i])
        root = brentq(lambda tt, g=g: g.fun(tt, sol.sol(tt)), lo, hi, xtol=_EPS4, rtol=_EPS4)
        if best is None or root < best[1]:
            best = (g, root)
    return best


def _dense_grid(knots: np.ndarray) -> np.ndarray:
    """The knots and :data:`SUBSTEPS` − 1 evenly spaced points inside each interval."""
    if len(knots) < 2:
        return knots
    fine = np.linspace(0.0, 1.0, SUBSTEPS + 1)[:-1]
    return np.concatenate(
        [a + (b - a) * fine for a, b in zip(knots[:-1], knots[1:], strict=True)] + [knots[-1:]]
    )


def _record_segment(rec: _Recorder, seg: Segment, sol, t_stop: float) -> None:
    """Path rows at the solver steps and SUBSTEPS dense-output points between them.

    The segment ends at ``t_stop`` (the last step, or an exit found inside it by
    :func:`_missed_exit`); its last row is the state the next segment starts from.
    """
    ts = sol.t
    if len(ts) > 1:
        knots = ts if t_stop == ts[-1] else np.concatenate([ts[ts < t_stop], [t_stop]])
        grid = _dense_grid(knots)
        ys = sol.sol(grid)
        ys[:, -1] = _state_at(sol, t_stop)
    else:
        grid, ys = ts, sol.y
    for i, t in enumerate(grid):
        rec.row(seg, float(t), ys[:, i])


def _finish(params, theta0, beta0, rec: _Recorder, status: str) -> Interaction:
    path = pd.DataFrame(rec.rows, columns=list(rec.columns))
    events = pd.DataFrame(rec.events, columns=list(EVENT_COLUMNS))
    return Interaction(
        params=params,
        theta0=float(theta0),
        beta0=float(beta0),
        path=path,
        events=events,
        status=status,
    )
