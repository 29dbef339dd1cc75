"""One encounter, from first contact to θ = π/2: event-driven integration of §2.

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

from model.contact.dynamics import BETA, LOGXI, THETA, Dynamics, Segment
from model.contact.events import guards, transition, violated
from model.contact.hydro import Hydro
from model.contact.params import ContactParams

PATH_COLUMNS = ("T", "theta", "beta1", "xi", "omega", "omega1", "omega2", "phi1", "phi2",
                "stage", "mode", "f_n", "f_t", "f_n_A", "f_n_B")
EVENT_COLUMNS = ("label", "T", "theta", "beta1", "xi", "from_stage", "to_stage")
#: Exits taken at one instant before the run is declared a Zeno loop.
MAX_INSTANT = 12
#: Output points per accepted solver step (dense output).
SUBSTEPS = 4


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
        transition the instant appears twice, once for each side.
    events : pandas.DataFrame
        Columns ``label, T, theta, beta1, xi, from_stage, to_stage``; labels IC, S, R,
        LC, CS, CSL, CL, C2L, AL, END (model.md).
    status : str
        ``"separated"`` (θ reached π/2), ``"fixed point"`` (θ0 = 0: every rate is
        ∝ sinθ) or ``"max time"``.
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


def _initial(dyn: Dynamics, theta0: float, beta0: float,
             xi0: float | None) -> tuple[Segment, np.ndarray]:
    """The first segment (the IC rule of model.md) and the initial state."""
    p = dyn.params
    y = np.array([theta0, beta0, 0.0, 0.0, 0.0])
    candidates = {j: p.profile(dyn.bump_angle(j, beta0)) for j in (0, 1)} if p.has_large else {}
    top = max(candidates.values(), default=-math.inf)
    if xi0 is not None:
        if xi0 < max(top, p.floor):
            raise ValueError(f"xi0 = {xi0!r} is inside the roughness; allowed range "
                             f"xi0 >= {max(top, p.floor):g}")
        y[LOGXI] = math.log(xi0)
        return Segment("NC", watch=dyn.bracket(beta0, xi0)), y
    if top > p.floor * (1.0 + 1e-12):  # a bump exactly at the floor is not a pivot
        tied = [j for j, v in candidates.items() if math.isclose(v, top, rel_tol=1e-12)]
        seg = Segment("C2L", bumps=(0, 1)) if len(tied) == 2 else Segment(
            "L", bumps=(max(candidates, key=candidates.get),))
    elif p.has_small:
        seg = Segment("CS", watch=dyn.bracket(beta0, p.xi_S))
    else:
        raise ValueError(f"beta0 = {beta0!r} puts no bump in reach without small bumps; "
                         "give the initial gap xi0 to start without contact")
    y[LOGXI] = math.log(dyn.gap(seg, y))
    return dyn.choose_mode(seg, y), y


class _Recorder:
    """Collects path rows and events, with the paper's β1 reference (re-set at AL)."""

    def __init__(self, dyn: Dynamics) -> None:
        self.dyn = dyn
        self.ref = 0  # bump that beta1 is measured to
        self.rows: list[tuple] = []
        self.events: list[tuple] = []

    def beta1(self, beta: float) -> float:
        return self.dyn.bump_angle(self.ref, beta) if self.dyn.params.has_large else beta

    def row(self, seg: Segment, t: float, y: np.ndarray) -> None:
        sol = self.dyn.solution(seg, y)
        each = sol.f_n_each + (math.nan,) * (2 - len(sol.f_n_each))
        self.rows.append((t, y[THETA], self.beta1(y[BETA]), self.dyn.gap(seg, y), sol.omega,
                          sol.omega1, sol.omega2, y[3], y[4], seg.stage, seg.mode, sol.f_n,
                          sol.f_t, each[0], each[1]))

    def event(self, label: str, t: float, y: np.ndarray, xi: float, before: str,
              after: str) -> None:
        self.events.append((label, t, y[THETA], self.beta1(y[BETA]), xi, before, after))


def simulate(params: ContactParams, theta0: float, beta0: float = 0.0, *,
             xi0: float | None = None, max_time: float | None = None, rtol: float = 1e-8,
             atol: float = 1e-11, method: str = "RK45", max_events: int = 400,
             provider: object | None = None) -> Interaction:
    """Integrate one encounter of two rough spheres from first contact to θ = π/2.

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
    max_time : float, optional
        Give up at this T (default 1000(1+λ)/(1−λ²γ), far beyond any encounter).
    rtol, atol, method :
        Passed to ``solve_ivp``.
    max_events : int
        Refuse to continue past this many events (a bounded number is part of being
        physically sensible).
    provider : object, optional
        Source of the mobility functions (default :mod:`model.hydrodynamics`).
    """
    if not 0.0 <= float(theta0) < math.pi / 2:
        raise ValueError(f"theta0 = {theta0!r} is outside the allowed range [0, pi/2)")
    if params.has_large and not -params.phi_L <= float(beta0) <= 0.0:
        raise ValueError(f"beta0 = {beta0!r} is outside the allowed range [-phi_L, 0] = "
                         f"[{-params.phi_L:g}, 0]")
    if xi0 is not None and not 0.0 < float(xi0) <= 1.0:
        raise ValueError(f"xi0 = {xi0!r} is outside the allowed range (0, 1]")
    if xi0 is None and not (params.has_large or params.has_small):
        raise ValueError("smooth spheres never touch: give the initial gap xi0 to start "
                         "without contact")
    hydro = Hydro(params, provider)
    dyn = Dynamics(params, hydro)
    rec = _Recorder(dyn)
    seg, y = _initial(dyn, float(theta0), float(beta0), xi0)
    t = 0.0
    rec.event("IC", t, y, dyn.gap(seg, y), "", seg.stage)
    if theta0 == 0.0:  # θ = 0 is a fixed point: every rate is proportional to sinθ
        rec.row(seg, t, y)
        return _finish(params, theta0, beta0, rec, "fixed point")
    t_end = max_time if max_time is not None else 1e3 * (1 + params.lam) / (
        1 - params.lam**2 * params.gamma)
    instant, status = 0, "max time"
    while True:
        exits = guards(dyn, seg, y)
        now = next((g for g in exits if violated(g, y)), None)
        if now is None:
            sol = solve_ivp(lambda _t, yy, s=seg: dyn.rates(s, yy), (t, t_end), y,
                            method=method, rtol=rtol, atol=atol, events=exits,
                            dense_output=True)
            if sol.status == -1:
                raise RuntimeError(f"integration failed in stage {seg.stage}: {sol.message}")
            _record_segment(rec, seg, sol)
            if sol.status == 0:
                break
            now = _first_exit(exits, sol)
            t, y = float(sol.t[-1]), sol.y[:, -1].copy()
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


def _first_exit(exits, sol):
    """The terminal guard that stopped the integration (the first listed on ties)."""
    t_stop = sol.t[-1]
    for g, times in zip(exits, sol.t_events, strict=True):
        if len(times) and times[-1] == t_stop:
            return g
    raise RuntimeError("solver stopped without a located exit")


def _record_segment(rec: _Recorder, seg: Segment, sol) -> None:
    """Path rows at the solver steps and SUBSTEPS dense-output points between them."""
    ts = sol.t
    if len(ts) > 1:
        fine = np.linspace(0.0, 1.0, SUBSTEPS + 1)[:-1]
        grid = np.concatenate([a + (b - a) * fine for a, b in zip(ts[:-1], ts[1:],
                                                                    strict=True)] + [ts[-1:]])
    else:
        grid = ts
    ys = sol.sol(grid) if len(ts) > 1 else sol.y
    ys[:, -1] = sol.y[:, -1]
    for i, t in enumerate(grid):
        rec.row(seg, float(t), ys[:, i])


def _finish(params, theta0, beta0, rec: _Recorder, status: str) -> Interaction:
    path = pd.DataFrame(rec.rows, columns=list(PATH_COLUMNS))
    events = pd.DataFrame(rec.events, columns=list(EVENT_COLUMNS))
    return Interaction(params=params, theta0=float(theta0), beta0=float(beta0), path=path,
                       events=events, status=status)
