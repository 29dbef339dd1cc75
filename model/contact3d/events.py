"""Exits of a three-dimensional segment as located events, and where each leads.

docs/contact3d.md, §5.  Guards use the plane's :class:`sedtrack.model.contact.events.Guard` (so
the plane's arming shift and its re-check of skipped crossings,
``sedtrack.model.contact.simulate._missed_exit``, apply unchanged); kinds that read the state
alone carry the plane's geometric names (``end``, ``small``, ``touch``):

=========  ============================================  =========================
kind       guard g(T, y), exit where it crosses            leads to
=========  ============================================  =========================
end        |θ| − θ_end, up                                 END
slip       μf ΣF − |f| (stick), down                       slip (S)
stick      v·û (slip), down                                stick (R)
release    F_i of a held contact i, down                   select, i let go first
small      ln ξ − ln ξS (layer not held), down             select, the layer touching
touch      ξ − max_{j ∉ A} h_j, down                       select, bump j touching
end        free past π/2 above every cap (θ_end > π/2)     END
=========  ============================================  =========================

"select" is :func:`sedtrack.model.contact3d.complementarity.select` with the order of that
event.  The apex of a single pivot (AL) is not an exit: it is located after each
segment (:func:`apex_times`) for the event table.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..contact.events import TOL, Guard, _shifted
from .complementarity import choose_mode, consistent, orders, select
from .dynamics import LOGXI, SMALL, Dynamics3D, Segment3D


def _label(before: Segment3D, after: Segment3D) -> str:
    """The plane's event label for entering ``after``: LC, CS, CSL, CL, C2L, …"""
    stage = after.stage
    if stage == "NC":
        return "LC"
    if stage == "L":
        return "CL"
    return stage


def guards(
    dyn: Dynamics3D, seg: Segment3D, y0: np.ndarray, theta_end: float = math.pi / 2
) -> list[Guard]:
    """The exits of ``seg``, armed against y0 (a guard at zero is shifted by TOL)."""
    topo = dyn.topo
    force = dyn.local(dyn.gap(seg, y0), True)[0]  # normal-load scale
    geo = lambda y: dyn.geometry(y)  # noqa: E731
    sol = lambda y: dyn.solution(seg, y)  # noqa: E731
    out = [Guard("end", lambda t, y: abs(geo(y).theta) - theta_end, 1.0, 1.0)]
    if theta_end > math.pi / 2 and not seg.contacts:
        log_top = math.log(topo.top)
        out.append(
            Guard(
                "end",
                lambda t, y: min(abs(geo(y).theta) - math.pi / 2, y[LOGXI] - log_top),
                1.0,
                1.0,
            )
        )
    if seg.mode == "stick":
        out.append(Guard("slip", lambda t, y: dyn.mu * sol(y).f_n - sol(y).f_t, -1.0, force))
    elif seg.mode == "slip":
        out.append(Guard("stick", lambda t, y: dyn.slip_speed(seg, y), -1.0, 1.0))
    # on the small bumps alone ΣF = P cosθ, > 0 before π/2 when the load P presses: no
    # release there (the plane's CS has its lift-off guard only past π/2, where END
    # would otherwise tie with it)
    if seg.contacts != (SMALL,) or theta_end > math.pi / 2 or force <= 0.0:
        for i, c in enumerate(seg.contacts):
            out.append(Guard("release", lambda t, y, i=i: float(sol(y).F[i]), -1.0, force, bump=c))
    if topo.xi_S is not None and SMALL not in seg.contacts:
        log_floor = math.log(topo.xi_S)
        out.append(
            Guard(
                "small", lambda t, y: math.log(dyn.gap(seg, y)) - log_floor, -1.0, 1.0, bump=SMALL
            )
        )
    free = watched(dyn, seg, y0)
    if free:
        idx = np.array(free)
        out.append(
            Guard(
                "touch",
                lambda t, y: dyn.gap(seg, y) - float(dyn.caps(geo(y))[idx].max()),
                -1.0,
                topo.top,
            )
        )
    armed = []
    for g in out:
        value = g.fun(0.0, y0)
        if abs(value) <= TOL * g.scale:
            g = _shifted(g, g.direction * TOL * g.scale)
        armed.append(g)
    return armed


def watched(dyn: Dynamics3D, seg: Segment3D, y0: np.ndarray) -> list[int]:
    """Bumps the touch guard watches: not held, not ignored, cap not above the gap.

    A cap above the gap at a segment's start belongs to a bump the pair has passed
    through (the plane's ``Dynamics.passed``; ``paper`` closure only).
    """
    if not dyn.topo.n_bumps:
        return []
    caps = dyn.caps(dyn.geometry(y0))
    limit = dyn.gap(seg, y0) * (1.0 + 1e-9)
    return [
        j
        for j in range(dyn.topo.n_bumps)
        if j not in seg.contacts and j not in seg.ignore and caps[j] <= limit
    ]


def touched(dyn: Dynamics3D, seg: Segment3D, guard: Guard, y: np.ndarray) -> int:
    """The contact a ``small``/``touch`` exit reached: the layer, or the tallest free cap."""
    if guard.kind == "small":
        return SMALL
    caps = dyn.caps(dyn.geometry(y))
    limit = dyn.gap(seg, y) * (1.0 + 1e-6)  # bumps passed through (PT) sit far above
    free = [
        j
        for j in range(dyn.topo.n_bumps)
        if j not in seg.contacts and j not in seg.ignore and caps[j] <= limit
    ]
    return int(free[int(np.argmax(caps[free]))])


def mode_ahead(dyn: Dynamics3D, seg: Segment3D, y: np.ndarray) -> Segment3D | None:
    """The consistent mode of ``seg``'s contacts 10⁻⁹ rad of θ further along its flow
    (``sedtrack.model.contact.events.mode_ahead``); ``None`` if there is none."""
    rates = dyn.rates(seg, y)
    omega = abs(float(dyn.solution(seg, y).w[0]))
    step = 1e-9 / max(omega, 1e-12)
    ahead = y + step * rates
    mode = choose_mode(dyn, seg.contacts, ahead)
    if mode is None or not consistent(dyn, mode, ahead, seg.contacts):
        return None
    return mode


def _with_gap(dyn: Dynamics3D, before: Segment3D, after: Segment3D, y: np.ndarray) -> np.ndarray:
    """State for ``after``: the free gap starts at the gap it leaves (the plane's _lift)."""
    if not after.contacts and before.contacts:
        y = np.array(y, dtype=float)
        y[LOGXI] = math.log(dyn.gap(before, y))
    return y


def transition(
    dyn: Dynamics3D, seg: Segment3D, guard: Guard, y: np.ndarray
) -> tuple[str, Segment3D | None, np.ndarray, int | None]:
    """(label, next segment, its state, contact involved) for the exit ``guard`` at y."""
    y = np.array(y, dtype=float)
    kind = guard.kind
    if kind == "end":
        return "END", None, y, None
    contact = touched(dyn, seg, guard, y) if kind in ("small", "touch") else guard.bump
    touching = tuple(
        sorted(set(seg.contacts) | ({contact} if kind in ("small", "touch") else set()))
    )
    y = dyn.project(touching, y)  # their caps back at the gap (Dynamics3D.project)
    if kind in ("slip", "stick"):
        nxt = mode_ahead(dyn, seg, y)
        if nxt is None:
            # no mode keeps these contacts (the plane's Painlevé case): let some go
            nxt = select(dyn, y, orders("ahead", seg.contacts, seg.contacts), seg.contacts)
            if nxt is None:
                raise RuntimeError(
                    f"no consistent contact set or friction mode past theta = "
                    f"{dyn.geometry(y).theta:g} in {seg} (Coulomb friction without a "
                    "quasi-static solution)"
                )
            return _label(seg, nxt), nxt, _with_gap(dyn, seg, nxt, y), None
        if (nxt.mode == "stick") == (seg.mode == "stick"):  # only grazed: flip as located
            if kind == "stick":
                nxt = seg.with_mode("stick")
            else:
                f = dyn.solution(seg, y).f
                nxt = seg.with_mode("slip", math.atan2(f[1], f[0]))
        dyn.forget(nxt)
        return ("R" if nxt.mode == "stick" else "S"), nxt, y, None
    if kind == "release":
        cands = orders("release", seg.contacts, seg.contacts, contact)
        nxt = select(dyn, y, cands, seg.contacts, skip=contact)
    elif kind in ("small", "touch"):
        nxt = select(dyn, y, orders("touch", seg.contacts, touching, contact), touching)
    else:
        raise ValueError(f"unknown exit {kind!r}")
    if nxt is None and kind == "touch" and not seg.contacts:
        # A bump met from no contact that can be neither held (it would pull) nor left
        # (the gap closes onto it): with the paper closure the rate of the line of
        # centres jumps by O(ξ) at LC (r̂ = 1 + λ in contact, eq. 2.29, exact without),
        # so the free gap can overtake the bump just left.  The plane lets the pair
        # pass it (sedtrack.model.contact.events.transition, "touch"); so does this model, and
        # logs it as PT.
        return "PT", replace(seg, ignore=seg.ignore + (contact,)), y, contact
    if nxt is None:
        raise RuntimeError(
            f"no consistent contact set at theta = {dyn.geometry(y).theta:g} "
            f"after {kind} of contact {contact} in {seg}"
        )
    dyn.forget(nxt)
    if nxt.contacts == seg.contacts and nxt.mode == seg.mode:
        return "", nxt, y, contact  # not an exit after all: same set, new guards
    return _label(seg, nxt), nxt, _with_gap(dyn, seg, nxt, y), contact
