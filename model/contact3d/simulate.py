"""One three-dimensional encounter from first contact to θ_end: the event-driven loop.

docs/contact3d.md.  :func:`simulate3d` chains segments (one contact set and friction
mode each, :mod:`.dynamics`), integrating each with ``scipy.integrate.solve_ivp``
until one of its exits (:mod:`.events`) is located and taking it; the plane's
machinery for exits a step skipped over (``sedtrack.model.contact.simulate._missed_exit``) is
reused as it is.  The result is an :class:`Encounter3D`: the path and the event table
as pandas tables, and a contact log.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from ..contact.events import violated
from ..contact.params import RangeError
from ..contact.simulate import (
    _EPS4,
    MAX_INSTANT,
    SUBSTEPS,
    _dense_grid,
    _first_exit,
    _missed_exit,
    _state_at,
)
from .complementarity import orders, select
from .dynamics import ER, LOGXI, N_STATE, PHI1, PHI2, Q1, Q2, SMALL, Dynamics3D, Segment3D
from .events import guards, transition, watched
from .geometry import azimuth, line_of_centres, quaternion_from_matrix
from .params import PairParams
from .topography import Topography

#: Columns of the full path (angles in rad, rates in u1⁰/a1, forces by 6πμa1u1⁰).
PATH_COLUMNS = (
    "T",
    "theta_rad",
    "azimuth_rad",
    "xi",
    "stage",
    "mode",
    "contacts",
    "beta1_rad",
    "beta1_side_rad",
    "f_n",
    "f_t",
    "omega",
    "omega_side",
    "omega1",
    "omega2",
    "omega1_x",
    "omega1_y",
    "omega1_z",
    "omega2_x",
    "omega2_y",
    "omega2_z",
    "phi1_rad",
    "phi2_rad",
    "q1_w",
    "q1_x",
    "q1_y",
    "q1_z",
    "q2_w",
    "q2_x",
    "q2_y",
    "q2_z",
    "f_n_min",
    "cone",
    "slip_work",
    "power",
    "power_order_xi",
    "gap_margin",
)
#: Columns with ``record=False``.
GAP_COLUMNS = ("T", "theta_rad", "azimuth_rad", "xi")
#: Largest turn of sphere 1 against the line of centres in one solver step (rad), and
#: between two points of the dense-output screen for grazing bumps (_missed_dip).
MAX_TURN = 0.02
SCREEN_TURN = MAX_TURN / SUBSTEPS
EVENT_COLUMNS = (
    "label",
    "T",
    "theta_rad",
    "azimuth_rad",
    "xi",
    "from_stage",
    "to_stage",
    "contacts_from",
    "contacts_to",
    "contact",
    "beta1_rad",
    "offset_rad",
    "side_rad",
)


def contacts_text(contacts: tuple[int, ...]) -> str:
    """Held contacts as text: bump indices and ``S`` for the small bumps."""
    return ",".join("S" if c == SMALL else str(c) for c in contacts)


@dataclass(frozen=True)
class Encounter3D:
    """The result of :func:`simulate3d`.

    Attributes
    ----------
    pair, topography :
        The inputs.
    theta0, azimuth0 : float
        Initial polar angle and azimuth of the line of centres (rad).
    orientation : ndarray (4,)
        Initial quaternion (w, x, y, z) of sphere 1, body → lab.
    path : pandas.DataFrame
        :data:`PATH_COLUMNS` (``record=False``: :data:`GAP_COLUMNS`).  ``omega`` is
        dθ/dT, ``omega_side`` = sinθ dψ/dT; ``omega1``, ``omega2`` the rotation rates
        about e_φ (the plane's ω̂1, ω̂2) and ``omega*_x…`` the lab vectors; ``phi*_rad``
        the rotation angles about the initial plane normal (the plane's φ1, φ2);
        ``beta1_rad``/``beta1_side_rad`` the e_θ/e_φ components of the reference bump's
        offset (the plane's β1: the first bump until an apex is passed, then that one);
        ``f_n`` the total normal force, ``f_t`` |f|.  For the invariants: ``f_n_min``
        the least normal force of the held contacts, ``cone`` = |f| − μf ΣF (≤ 0),
        ``slip_work`` = f·v, the rate at which friction dissipates (≥ 0), ``power`` the
        rate of work of all contact forces and torques on the pair and
        ``power_order_xi`` the size of its O(ξ) term (:func:`power`),
        ``gap_margin`` ξ − the tallest cap and layer (≥ 0, 0 at a held contact; bumps
        passed through, PT, excluded).  Each transition appears twice.
    events : pandas.DataFrame
        :data:`EVENT_COLUMNS`; labels IC, S, R, LC, CS, CSL, CL, C2L, AL, END, the 3D
        sets (CS2L, C3L …) and PT (a bump passed through: ``paper`` closure only).
        ``contact`` is the contact that touched or let go, ``offset_rad`` its |β| and
        ``side_rad`` the angle χ of β from e_θ towards e_φ (0 or π in the plane of
        motion; tipping off sideways otherwise).
    status : {"separated", "fixed point", "max time"}
    times : pandas.DataFrame or None
        The full-path columns at the requested ``times`` (dense output), if any.
    """

    pair: PairParams
    topography: Topography
    theta0: float
    azimuth0: float
    orientation: np.ndarray
    path: pd.DataFrame
    events: pd.DataFrame
    status: str
    times: pd.DataFrame | None = None

    def stage_sequence(self) -> list[str]:
        """Event labels in order, without the mode changes S, R and pass-throughs PT."""
        return [lab for lab in self.events["label"] if lab not in ("S", "R", "PT")]

    def contact_log(self) -> pd.DataFrame:
        """One row per large-bump contact episode, from the event table.

        Columns ``bump, T_on, T_off, theta_on_rad, theta_off_rad, exit, exit_side_rad,
        least_offset_rad``: when it began and ended, the event that ended it, the side
        angle χ of its offset then (0 or π: in the plane) and the least |β| while it
        was held alone (AL rows), NaN if it never passed an apex.
        """
        rows, open_ = [], {}
        ev = self.events
        for r in ev.itertuples(index=False):
            held_before = _parse(r.contacts_from)
            held_after = _parse(r.contacts_to)
            for b in held_after - held_before:
                open_[b] = dict(bump=b, T_on=r.T, theta_on_rad=r.theta_rad, least=math.nan)
            if r.label == "AL" and r.contact != "":
                b = int(r.contact)
                if b in open_:
                    least = open_[b]["least"]
                    open_[b]["least"] = (
                        r.offset_rad if math.isnan(least) else min(least, r.offset_rad)
                    )
            ended = held_before - held_after if r.label != "END" else held_before
            for b in ended:
                if b not in open_:
                    continue
                start = open_.pop(b)
                rows.append(
                    dict(
                        bump=b,
                        T_on=start["T_on"],
                        T_off=r.T,
                        theta_on_rad=start["theta_on_rad"],
                        theta_off_rad=r.theta_rad,
                        exit=r.label,
                        exit_side_rad=r.side_rad if r.contact == str(b) else math.nan,
                        least_offset_rad=start["least"],
                    )
                )
        return pd.DataFrame(
            rows,
            columns=[
                "bump",
                "T_on",
                "T_off",
                "theta_on_rad",
                "theta_off_rad",
                "exit",
                "exit_side_rad",
                "least_offset_rad",
            ],
        )


def _parse(text: str) -> set[int]:
    return {int(c) for c in text.split(",") if c and c != "S"}


class _Recorder:
    """Path rows and events, with the plane's β1 reference (re-set at each apex)."""

    def __init__(self, dyn: Dynamics3D, ref: int | None, full: bool, y0: np.ndarray) -> None:
        self.dyn = dyn
        self.full = full
        self.ref = ref
        self.columns = PATH_COLUMNS if full else GAP_COLUMNS
        self.rows: list[tuple] = []
        self.events: list[tuple] = []
        self.normal0 = dyn.geometry(y0).ep.copy()  # the initial plane normal e_φ

    def beta1(self, y: np.ndarray) -> tuple[float, float]:
        if self.ref is None:
            return math.nan, math.nan
        b = self.dyn.geometry(y).beta[self.ref]
        return float(b[0]), float(b[1])

    def values(self, seg: Segment3D, t: float, y: np.ndarray, full: bool) -> tuple:
        """One row (azimuth not yet unwrapped)."""
        geo = self.dyn.geometry(y)
        xi = self.dyn.gap(seg, y)
        if not full:
            return (t, geo.theta, azimuth(y[ER]), xi)
        sol = self.dyn.solution(seg, y)
        et, ep = geo.et, geo.ep
        om1 = sol.w1[0] * ep - sol.w1[1] * et
        om2 = sol.w2[0] * ep - sol.w2[1] * et
        q1 = y[Q1] / np.linalg.norm(y[Q1])
        q2 = y[Q2] / np.linalg.norm(y[Q2])
        b1 = self.beta1(y)
        caps = [self.dyn.floor] if self.dyn.topo.xi_S is not None else []
        if self.dyn.topo.n_bumps:
            keep = np.ones(self.dyn.topo.n_bumps, bool)
            keep[list(seg.ignore)] = False
            caps += self.dyn.caps(geo)[keep].tolist()
        return (
            t,
            geo.theta,
            azimuth(y[ER]),
            xi,
            seg.stage,
            seg.mode_name,
            contacts_text(seg.contacts),
            b1[0],
            b1[1],
            sol.f_n,
            sol.f_t,
            float(sol.w[0]),
            float(sol.w[1]),
            float(sol.w1[0]),
            float(sol.w2[0]),
            *om1,
            *om2,
            float(y[PHI1] @ self.normal0),
            float(y[PHI2] @ self.normal0),
            *q1,
            *q2,
            min(sol.F) if sol.F else math.nan,
            sol.f_t - self.dyn.mu * sol.f_n,
            sol.f[0] * sol.v[0] + sol.f[1] * sol.v[1],
            *power(self.dyn, seg, sol, y),
            xi - max(caps, default=-math.inf),
        )

    def row(self, seg: Segment3D, t: float, y: np.ndarray) -> None:
        self.rows.append(self.values(seg, t, y, self.full))

    def event(
        self,
        label: str,
        t: float,
        y: np.ndarray,
        xi: float,
        before: Segment3D,
        after: Segment3D | None,
        contact: int | None,
    ) -> None:
        geo = self.dyn.geometry(y)
        offset = side = math.nan
        if contact is not None and contact != SMALL:
            b = geo.beta[contact]
            offset, side = float(geo.angle[contact]), math.atan2(b[1], b[0])
        text = "" if contact is None else ("S" if contact == SMALL else str(contact))
        self.events.append(
            (
                label,
                t,
                geo.theta,
                azimuth(y[ER]),
                xi,
                before.stage,
                "" if after is None else after.stage,
                contacts_text(before.contacts),
                "" if after is None else contacts_text(after.contacts),
                text,
                self.beta1(y)[0],
                offset,
                side,
            )
        )


def power(dyn: Dynamics3D, seg: Segment3D, sol, y: np.ndarray) -> tuple[float, float]:
    """Rate of work of the contact forces and torques on the pair (paper scaling), and
    the size of its O(ξ) term.

    With F on sphere 2 (−F on sphere 1), P = F·(u2 − u1) + L1·ω1 + L2·ω2; the tangential
    force is f + b, the radial ΣF_i − c (c = f·b/ΣF, equal mobilisation), the torques
    J((1 + λ)b + f) on 1 and J(λf) on 2 (docs/contact3d.md, §3), (u2 − u1)_t = −r̂ w
    and (u2 − u1)·e_r = (1 + λ) dξ/dT / 2.  With held contacts this is

        P = −f·v + (1 + λ)(1 − κ) ΣF_i dξ/dT / 2 − (1 + λ) c dξ/dT / 2
            − (r̂ − (1 + λ)) (f + b)·w,

    −f·v ≤ 0 the friction's dissipation; the second term is the work a pivot's normal
    force does when the cap factor κ is not the geometry's 1 (``paper``: κ = 2); the
    last two are of O(ξ) against the others (the leading-order contact kinematics of
    §2 with the exact r̂ = (1 + λ)(1 + ξ/2) of ``consistent``), returned as the second
    value |r̂ − (1 + λ)| |(f + b)·w| + (1 + λ)|c dξ/dT|/2.
    """
    if not seg.contacts:
        return 0.0, 0.0
    lam = dyn.lam
    betas = dyn.contact_offsets(seg.contacts, dyn.geometry(y))
    b = [sum(F * bt[i] for F, bt in zip(sol.F, betas, strict=True)) / lam for i in range(2)]
    f, w, w1, w2 = sol.f, sol.w, sol.w1, sol.w2
    fn = sol.f_n
    c = (f[0] * b[0] + f[1] * b[1]) / fn if fn != 0.0 else 0.0
    r_hat = dyn.hydro.r_hat(dyn.gap(seg, y), True)
    dot = lambda a, z: a[0] * z[0] + a[1] * z[1]  # noqa: E731
    lever = ((1 + lam) * b[0] + f[0], (1 + lam) * b[1] + f[1])
    tangential = dot((f[0] + b[0], f[1] + b[1]), w)
    total = (
        -r_hat * tangential
        + (fn - c) * (1 + lam) * sol.xidot / 2
        + dot(lever, w1)
        + lam * dot(f, w2)
    )
    order_xi = abs(r_hat - (1 + lam)) * abs(tangential) + (1 + lam) * abs(c * sol.xidot) / 2
    return total, order_xi


def _orientation(orientation) -> np.ndarray:
    """(w, x, y, z) from a quaternion, a 3 × 3 matrix or a scipy Rotation."""
    if orientation is None:
        return np.array([1.0, 0.0, 0.0, 0.0])
    if hasattr(orientation, "as_matrix"):
        return quaternion_from_matrix(orientation.as_matrix())
    arr = np.asarray(orientation, dtype=float)
    if arr.shape == (3, 3):
        if not (np.allclose(arr @ arr.T, np.eye(3), atol=1e-9) and np.linalg.det(arr) > 0):
            raise ValueError("orientation: a 3 × 3 matrix must be a proper rotation")
        return quaternion_from_matrix(arr)
    if arr.shape == (4,) and np.all(np.isfinite(arr)) and np.linalg.norm(arr) > 0:
        return arr / np.linalg.norm(arr)
    raise ValueError(
        f"orientation = {orientation!r}: give a quaternion (w, x, y, z), a "
        "rotation matrix or a scipy Rotation"
    )


def initial(
    dyn: Dynamics3D, theta0: float, azimuth0: float, q1: np.ndarray, xi0: float | None
) -> tuple[Segment3D, np.ndarray]:
    """The first segment and state (docs/contact3d.md, §4, "at first contact").

    The first contact is the tallest cap (the layer if no cap rises above it); ties
    are held together if they can be (the plane's C2L at β0 = −ΦL/2), and a start
    that would pull is a free start at that gap (the plane's IC → NC; on the small
    bumps, where the load P cosθ presses whenever the pair settles, too).
    """
    y = np.zeros(N_STATE)
    y[ER] = line_of_centres(theta0, azimuth0)
    y[Q1] = q1
    y[Q2] = (1.0, 0.0, 0.0, 0.0)
    floor = dyn.floor
    caps = dyn.caps(dyn.geometry(y)) if dyn.topo.n_bumps else np.empty(0)
    top = float(caps.max()) if caps.size else -math.inf
    if xi0 is not None:
        if xi0 < max(top, floor):
            raise ValueError(
                f"xi0 = {xi0!r} is inside the roughness; allowed range xi0 >= {max(top, floor):g}"
            )
        y[LOGXI] = math.log(xi0)
        return Segment3D(), y
    if top > floor * (1.0 + 1e-12):
        tied = tuple(int(j) for j in np.flatnonzero(np.isclose(caps, top, rtol=1e-12, atol=0.0)))
        y[LOGXI] = math.log(top)
        seg = select(dyn, y, orders("start", (), tied), tied)
        return (seg if seg is not None else Segment3D()), y
    if dyn.topo.xi_S is None:
        raise ValueError(
            "no bump is in reach at this orientation and there are no small "
            "bumps; give the initial gap xi0 to start without contact"
        )
    y[LOGXI] = math.log(floor)
    seg = select(dyn, y, [(SMALL,)], (SMALL,))
    return (seg if seg is not None else Segment3D()), y


def _check(theta0, theta_end, xi0, topo) -> None:
    if not 0.0 <= float(theta0) < math.pi / 2:
        raise RangeError(
            "theta0", theta0, 0.0, math.pi / 2, low_open=False, high_open=True, allowed="[0, pi/2)"
        )
    if not float(theta0) < float(theta_end) <= math.pi:
        raise ValueError(
            f"theta_end = {theta_end!r} is outside the allowed range "
            f"(theta0, pi] = ({float(theta0):g}, {math.pi:g}]"
        )
    if xi0 is not None and not 0.0 < float(xi0) <= 1.0:
        raise ValueError(f"xi0 = {xi0!r} is outside the allowed range (0, 1]")
    if xi0 is None and topo.n_bumps == 0 and topo.xi_S is None:
        raise ValueError(
            "smooth spheres never touch: give the initial gap xi0 to start without contact"
        )


def simulate3d(
    pair: PairParams,
    topography: Topography,
    theta0: float,
    *,
    orientation=None,
    azimuth0: float = 0.0,
    xi0: float | None = None,
    theta_end: float = math.pi / 2,
    record: bool = True,
    times=None,
    reference_bump: int | None = None,
    max_time: float | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-11,
    method: str = "RK45",
    max_events: int = 400,
    provider: object | None = None,
) -> Encounter3D:
    """Integrate one three-dimensional encounter from first contact to ``theta_end``.

    Parameters
    ----------
    pair : PairParams
    topography : Topography
        The heavy sphere's bumps (body frame) and small-bump layer.
    theta0 : float
        Polar angle of the line of centres from gravity at first contact (rad),
        0 ≤ θ0 < π/2.
    orientation : quaternion (w, x, y, z), 3 × 3 rotation or scipy Rotation, optional
        Sphere 1's orientation at first contact, body → lab (default: identity).
    azimuth0 : float
        Azimuth ψ0 of the initial offset (rad).
    xi0 : float, optional
        Start without contact at this gap (needed for smooth spheres).
    theta_end : float
        End when θ reaches it, θ0 < θ_end ≤ π (past π/2 as in
        :func:`sedtrack.model.contact.simulate`).
    record : bool
        Full path (default) or ``T, theta_rad, azimuth_rad, xi`` only.
    times : array_like, optional
        Times T at which to report the full-path columns from the solver's dense
        output (``Encounter3D.times``), e.g. camera frames.
    reference_bump : int, optional
        Bump that ``beta1_rad`` is measured to until an apex is passed (default the
        bump nearest the line of centres at the start).
    max_time, rtol, atol, method, max_events, provider :
        As for :func:`sedtrack.model.contact.simulate`.
    """
    _check(theta0, theta_end, xi0, topography)
    if reference_bump is not None and not 0 <= int(reference_bump) < topography.n_bumps:
        raise ValueError(
            f"reference_bump = {reference_bump!r} is outside the allowed range "
            f"[0, {topography.n_bumps - 1}]"
        )
    q1 = _orientation(orientation)
    dyn = Dynamics3D(pair, topography, provider)
    seg, y = initial(dyn, float(theta0), float(azimuth0), q1, xi0)
    if reference_bump is None and topography.n_bumps:
        reference_bump = int(np.argmin(dyn.geometry(y).angle))
    rec = _Recorder(dyn, reference_bump, record, y)
    wanted = None if times is None else np.sort(np.asarray(times, dtype=float).ravel())
    at_times: list[tuple] = []
    t = 0.0
    rec.event("IC", t, y, dyn.gap(seg, y), Segment3D(), seg, None)
    if theta0 == 0.0:
        rec.row(seg, t, y)
        return _finish(pair, topography, theta0, azimuth0, q1, rec, "fixed point", at_times)
    t_end = (
        max_time if max_time is not None else 1e3 * (1 + pair.lam) / (1 - pair.lam**2 * pair.gamma)
    )
    instant, status = 0, "max time"
    while True:
        exits = guards(dyn, seg, y, float(theta_end))
        now = next((g for g in exits if violated(g, y)), None)
        if now is None:
            alpha0 = dyn.slip_alpha(seg, y)
            sol = solve_ivp(
                lambda _t, yy, s=seg: dyn.rates(s, yy),
                (t, t_end),
                y,
                method=method,
                rtol=rtol,
                atol=atol,
                events=exits,
                dense_output=True,
                max_step=_max_step(dyn, seg, y),
            )
            if sol.status == -1:
                raise RuntimeError(f"integration failed in {seg}: {sol.message}")
            now, t_stop = (None, float(sol.t[-1])) if sol.status == 0 else _first_exit(exits, sol)
            dyn.restart(seg, alpha0)  # the dense output is walked from the start
            missed = _missed_exit(exits, now, sol, t, t_stop)
            if missed is not None:
                now, t_stop = missed
            dip = _missed_dip(dyn, seg, exits, now, sol, t, t_stop)
            if dip is not None:
                now, t_stop = dip
            start_ref = rec.ref
            switches = _apexes(rec, dyn, seg, sol, t, t_stop)
            dyn.restart(seg, alpha0)
            _record_segment(rec, seg, sol, t_stop, start_ref, switches)
            if wanted is not None:
                dyn.restart(seg, alpha0)  # (rows first: times may end before the exit)
                last = now is None or now.kind == "end"  # the run's end time is included
                inside = (wanted >= t) & ((wanted <= t_stop) if last else (wanted < t_stop))
                _at_times(rec, seg, sol, wanted[inside], start_ref, switches, at_times)
            rec.ref = switches[-1][1] if switches else start_ref
            if now is None:
                break
            t, y = t_stop, _state_at(sol, t_stop)
            if seg.mode == "slip":  # the direction at the exit, continued along the steps
                dyn.restart(seg, alpha0)
                for i in np.flatnonzero(sol.t < t_stop):
                    dyn.slip_alpha(seg, sol.y[:, i])
                dyn.slip_alpha(seg, y)
            instant = 0
        else:
            rec.row(seg, t, y)
            instant += 1
            if instant > MAX_INSTANT:
                raise RuntimeError(
                    f"Zeno loop at T = {t:g}, theta = {dyn.geometry(y).theta:g} in {seg}"
                )
        label, nxt, y, contact = transition(dyn, seg, now, y)
        if not label:
            seg = nxt
            continue
        rec.event(label, t, y, dyn.gap(seg, y), seg, nxt, contact)
        if nxt is None:
            status = "separated"
            break
        if len(rec.events) > max_events:
            raise RuntimeError(
                f"more than {max_events} events by theta = {dyn.geometry(y).theta:g}"
            )
        seg = nxt
    return _finish(pair, topography, theta0, azimuth0, q1, rec, status, at_times)


def _max_step(dyn: Dynamics3D, seg: Segment3D, y: np.ndarray) -> float:
    """Longest step (T) turning the bumps by at most MAX_TURN relative to e_r.

    The error control of the solver does not see the bumps: in a long free flight one
    step could carry a bump through its whole cap between two output points.  At the
    segment's start rate |w1 − w| (docs/contact3d.md, §3) a step turns sphere 1 by at
    most MAX_TURN against the line of centres, so a cap is sampled every MAX_TURN /
    SUBSTEPS rad; a pass whose cap rises above the gap for less than that is not seen
    (the dense-output screen of :func:`_missed_dip` refines where the rate grew).
    """
    if not dyn.topo.n_bumps:
        return math.inf
    sol = dyn.solution(seg, y)
    rate = math.hypot(sol.w1[0] - sol.w[0], sol.w1[1] - sol.w[1])
    return MAX_TURN / rate if rate > 0.0 else math.inf


def _missed_dip(
    dyn: Dynamics3D, seg: Segment3D, exits, taken, sol, t0: float, t_stop: float
) -> tuple | None:
    """A touch the solver stepped over, if any: (guard, T) of its first crossing.

    The plane's re-check (``sedtrack.model.contact.simulate._missed_exit``) leaves out a guard
    armed at zero, and sees a crossing only where the guard is past it at an output
    point; a bump passing beside the line of centres with its cap barely reaching the gap
    dips the touch guard below zero for less than one output interval.  So the touch
    guard is screened on the dense grid, for all bumps at once
    (:meth:`Dynamics3D.caps_along`): the first grid point past the crossing, or an
    interior grid minimum that a parabola through its neighbours could take below zero
    (then minimised, bounded), brackets the first crossing, located by ``brentq``.  The
    grid is refined where the bumps turn by more than SCREEN_TURN between its points, so
    an unseen dip is shallower than (SCREEN_TURN/2)²/(κλ) whatever the step.  The
    segment's first output interval is left out, as in the plane: a dip there is the
    round-off of the exit just taken, not a new crossing.
    """
    # the taken exit too: the touch located may be a later bump than one stepped over
    guard = next((g for g in exits if g.kind == "touch"), None)
    if guard is None:
        return None
    ts = sol.t[(sol.t > t0) & (sol.t < t_stop)]
    grid = _dense_grid(np.concatenate([[t0], ts, [t_stop]]))
    if grid.size < 4:
        return None
    free = np.array(watched(dyn, seg, sol.sol(t0)), dtype=int)
    gap, top, turn = dyn.caps_along(seg, sol.sol(grid), free)
    if np.any(turn > SCREEN_TURN):  # refine where the bumps turn more than SCREEN_TURN
        parts = [grid[:1]]
        for a, b, n in zip(grid[:-1], grid[1:], np.ceil(turn[1:] / SCREEN_TURN), strict=True):
            parts.append(np.linspace(a, b, int(n) + 1)[1:])
        grid = np.concatenate(parts)
        gap, top, turn = dyn.caps_along(seg, sol.sol(grid), free)
    g = gap - top
    fun = lambda tt: guard.fun(tt, sol.sol(tt))  # noqa: E731
    lower = g[1:-1]
    depth = np.maximum(g[:-2] - lower, g[2:] - lower)
    dips = 1 + np.flatnonzero((lower <= g[:-2]) & (lower <= g[2:]) & (lower < 2.0 * depth))
    past = 1 + np.flatnonzero(g[1:] < 0.0)
    for i in sorted(set(dips.tolist()) | set(past.tolist())):
        if i < 2 or (guard is taken and i == grid.size - 1):  # (that is the exit located)
            continue
        lo = float(grid[i - 1])
        if fun(lo) <= 0.0:  # already past at the grid point before: the earlier bracket
            continue
        if fun(float(grid[i])) < 0.0:
            hi = float(grid[i])
        elif i + 1 < grid.size:
            res = minimize_scalar(
                fun, bounds=(lo, float(grid[i + 1])), method="bounded", options={"xatol": 1e-14}
            )
            if res.fun >= 0.0:
                continue
            hi = float(res.x)
        else:
            continue
        return guard, brentq(fun, lo, hi, xtol=_EPS4, rtol=_EPS4)
    return None


def _apexes(
    rec: _Recorder, dyn: Dynamics3D, seg: Segment3D, sol, t0: float, t_stop: float
) -> list[tuple[float, int]]:
    """AL events: where a lone pivot's |β| is least (the top of the path over the bump).

    Located on the dense output: grid minima of the angle, refined by a bounded scalar
    minimisation of the angle² (smooth through the apex, also in the plane where the
    angle itself has a corner); a minimum at either end of the segment is not an apex.
    Returns (T, bump) of each, where the β1 reference switches to that bump.
    """
    if len(seg.contacts) != 1 or seg.contacts[0] == SMALL:
        return []
    b = seg.contacts[0]
    ts = sol.t[(sol.t > t0) & (sol.t < t_stop)]
    grid = _dense_grid(np.concatenate([[t0], ts, [t_stop]]))
    if grid.size < 3:
        return []
    angle2 = lambda tt: float(dyn.geometry(sol.sol(tt)).angle[b]) ** 2  # noqa: E731
    values = np.array([angle2(tt) for tt in grid])
    out = []
    for i in range(1, grid.size - 1):
        if values[i] <= values[i - 1] and values[i] < values[i + 1]:
            res = minimize_scalar(
                angle2,
                bounds=(grid[i - 1], grid[i + 1]),
                method="bounded",
                options={"xatol": 1e-13},
            )
            tt = float(res.x)
            y = sol.sol(tt)
            rec.ref, before = b, rec.ref
            rec.event("AL", tt, y, dyn.gap(seg, y), seg, seg, b)
            rec.ref = before
            out.append((tt, b))
    return out


def _at_times(
    rec: _Recorder,
    seg: Segment3D,
    sol,
    times: np.ndarray,
    start_ref,
    switches: list[tuple[float, int]],
    out: list,
) -> None:
    """Full rows at requested times inside a segment (dense output), β1 as on the path."""
    rec.ref = start_ref
    pending = list(switches)
    for tt in times:
        while pending and tt >= pending[0][0]:
            rec.ref = pending.pop(0)[1]
        out.append(rec.values(seg, float(tt), sol.sol(float(tt)), True))


def _record_segment(
    rec: _Recorder, seg: Segment3D, sol, t_stop: float, start_ref, switches: list[tuple[float, int]]
) -> None:
    """Rows at the solver steps and the plane's SUBSTEPS dense points between them; the
    β1 reference switches to a bump at its AL."""
    ts = sol.t
    if len(ts) > 1:
        knots = ts if t_stop == ts[-1] else np.concatenate([ts[ts < t_stop], [t_stop]])
        grid = _dense_grid(knots)
        ys = sol.sol(grid)
        ys[:, -1] = _state_at(sol, t_stop)
    else:
        grid, ys = ts, sol.y
    rec.ref = start_ref
    pending = list(switches)
    for i, t in enumerate(grid):
        while pending and t >= pending[0][0]:
            rec.ref = pending.pop(0)[1]
        rec.row(seg, float(t), ys[:, i])


def _finish(pair, topo, theta0, azimuth0, q1, rec: _Recorder, status: str, at_times) -> Encounter3D:
    path = _unwrapped(pd.DataFrame(rec.rows, columns=list(rec.columns)), azimuth0)
    events = _unwrapped(pd.DataFrame(rec.events, columns=list(EVENT_COLUMNS)), azimuth0)
    times = (
        _unwrapped(pd.DataFrame(at_times, columns=list(PATH_COLUMNS)), azimuth0)
        if at_times
        else None
    )
    return Encounter3D(
        pair=pair,
        topography=topo,
        theta0=float(theta0),
        azimuth0=float(azimuth0),
        orientation=q1,
        path=path,
        events=events,
        status=status,
        times=times,
    )


def _unwrapped(table: pd.DataFrame, azimuth0: float) -> pd.DataFrame:
    """The azimuth made continuous along the table (rows in time order), starting at
    ψ0 as given (not reduced to (−π, π])."""
    if len(table):
        psi = np.unwrap(table["azimuth_rad"].to_numpy(dtype=float))
        psi += 2.0 * math.pi * round((azimuth0 - psi[0]) / (2.0 * math.pi))
        table["azimuth_rad"] = psi
    return table
