"""The exits of every stage (docs/model.md, "Stages and their exits") as located events.

Each stage exposes guards g(T, y) whose zero crossing in a given direction is an
exit; :func:`guards` builds them for a segment and :func:`transition` says where
each exit leads and with which label:

=====  =========================================================  ==================
from   exit (guard)                                               to (label)
=====  =========================================================  ==================
start  tallest candidate bump(s) press, f_n ≥ 0 at each contact  L or C2L (IC)
start  they would pull (f_n < 0): free at their gap (pressing)  NC (IC)
start  no candidate above ξS                                        CS (IC)
any    no-slip friction reaches the cone, μf f_n ∓ f_t = 0          slip (S)
any    slip velocity changes sign, σ v̂ = 0                          no-slip (R)
L      f_n = 0                                                     NC (LC)
L      pivot at its apex, β_j = 0                                  L (AL)
L      ξ reaches ξS, |β_j| = √(κλ(ξL − ξS))                        CS or CSL
L      a neighbour touches, β_j = ∓ΦL/2                            L on it (CL) or C2L
NC     ξ = ξS                                                       CS (CS)
NC     ξ reaches a bracketing bump's profile                       L (CL)
CS     an approaching bump reaches the gap, β_j = ±√(κλ(ξL − ξS))   L (CL) or CSL
CSL    f_n^S = 0 / f_n^L = 0                                        L (CL) / CS (CS)
C2L    f_n^A = 0 / f_n^B = 0                                        L on B / on A (CL)
CS     f_n = 0 (only past π/2, where P cosθ < 0)                   NC (LC)
any    |θ| = θ_end (π/2 unless asked)                               end (END)
NC     past |θ| = π/2 with ξ at the roughness envelope (θ_end > π/2)  end (END)
=====  =========================================================  ==================

END is at |θ| = θ_end, because a slipping pivot off its apex can turn the line of
centres back through θ = 0 at small θ (its contact terms in (2.29) are ∝ cosθ): the run
is then the mirror image of an encounter and ends at θ = −θ_end.

Past π/2 every stage keeps its rows: the rates are ∝ sinθ > 0 up to π and the normal
load P cosθ of (2.32)/(2.48) changes sign, so contact ends through the f_n ≥ 0 exits
(LC from L and CS, the releases of CSL and C2L) and the friction cone, which shrinks
with f_n (slip before lift-off).

A bump met from NC whose pivot would pull (f_n < 0) is not a contact: with the
squeeze term "as printed" and κ = 2 the free gap closes faster than a receding
bump's profile, and the paper lets it pass; such a bump is dropped from the watch
list (no event).  The same rule (:func:`pressing`) makes the start: when the
tallest bump at β0 or β0 + ΦL would pull at once, the pair starts free (NC) at that
bump's gap, IC → NC, exactly as if the bump had been met from NC there; the next
contact is a bump's profile (CL) or ξS (CS) reached from there.

Where an exit offers two targets the single-bump solution decides: the pair climbs
bump j when pivoting on it gives β_j(ω̂1 − ω̂) < 0 (the gap opens); leaving a pivot at
ξS, the bump moves away under small-bump contact alone when β_j(ω̂1 − ω̂) > 0 there.

A guard that is already zero when a segment starts (the exit just taken, or a
grazing contact) is shifted by ``TOL`` times its scale in its direction, so it must
genuinely cross again: this is what keeps chattering at a threshold from becoming a
Zeno loop while no real transition is skipped (it is delayed by at most that shift).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from .dynamics import BETA, LOGXI, THETA, Dynamics, Segment

#: Relative shift of a guard that starts at zero (see module docstring).
TOL = 1e-10
#: Guard kinds that read the state alone (no stage solve): cheap to check anywhere.
GEOMETRIC = frozenset({"end", "apex", "floor", "neighbour", "small", "touch", "reach"})


@dataclass
class Guard:
    """One exit: ``fun(T, y)`` crosses zero in ``direction`` (solve_ivp event protocol)."""

    kind: str
    fun: Callable[[float, np.ndarray], float]
    direction: float
    scale: float
    bump: int | None = None
    sign: int = 0
    terminal: bool = True
    shifted: bool = False  # armed at zero and shifted by TOL (grazing at the start)

    def __call__(self, t: float, y: np.ndarray) -> float:
        return self.fun(t, y)


def _shifted(guard: Guard, shift: float) -> Guard:
    base = guard.fun
    return replace(guard, fun=lambda t, y: base(t, y) - shift, shifted=True)


def guards(
    dyn: Dynamics, seg: Segment, y0: np.ndarray, theta_end: float = math.pi / 2
) -> list[Guard]:
    """The exits of ``seg``, each ready for ``solve_ivp`` and armed against y0.

    ``theta_end`` is that of :func:`sedtrack.model.contact.simulate`; past π/2 the run also ends
    when free at the roughness envelope (module docstring).
    """
    p = dyn.params
    force = dyn.hydro.at(dyn.gap(seg, y0), contact=True).load  # normal-load scale
    # |θ|: the mirror image of theta_end when θ turned back through 0 (module docstring)
    out = [Guard("end", lambda t, y: abs(y[THETA]) - theta_end, 1.0, 1.0)]
    if theta_end > math.pi / 2 and seg.stage == "NC":
        log_top = math.log(p.xi_L if p.has_large else p.floor)
        out.append(
            Guard(
                "end", lambda t, y: min(abs(y[THETA]) - math.pi / 2, y[LOGXI] - log_top), 1.0, 1.0
            )
        )
    sol = lambda y: dyn.solution(seg, y)  # noqa: E731

    if seg.stage != "NC":
        if seg.stick:
            for sign in (1, -1):
                out.append(
                    Guard(
                        "slip",
                        lambda t, y, s=sign: p.mu_f * sol(y).f_n - s * sol(y).f_t,
                        -1.0,
                        force,
                        sign=sign,
                    )
                )
        else:
            out.append(Guard("stick", lambda t, y: seg.sigma * sol(y).slip, -1.0, 1.0))

    if seg.stage == "NC":
        if p.has_small:
            log_floor = math.log(p.xi_S)
            out.append(Guard("small", lambda t, y: y[LOGXI] - log_floor, -1.0, 1.0))
        for j in seg.watch:
            out.append(
                Guard(
                    "touch",
                    lambda t, y, j=j: math.exp(y[LOGXI]) - p.profile(dyn.bump_angle(j, y[BETA])),
                    -1.0,
                    p.xi_L,
                    bump=j,
                )
            )
    elif seg.stage == "L":
        j = seg.bumps[0]
        pivot = lambda y: dyn.bump_angle(j, y[BETA])  # noqa: E731
        out.append(Guard("lift", lambda t, y: sol(y).f_n, -1.0, force))
        beta0 = pivot(y0)
        if abs(beta0) > TOL:
            out.append(
                Guard("apex", lambda t, y: pivot(y), -math.copysign(1.0, beta0), 1.0, bump=j)
            )
        if p.has_small:
            gap_angle = p.beta_gap
            out.append(Guard("floor", lambda t, y: pivot(y) + gap_angle, -1.0, 1.0, bump=j))
            out.append(Guard("floor", lambda t, y: pivot(y) - gap_angle, 1.0, 1.0, bump=j))
        half = p.phi_L / 2
        passed = dyn.passed(y0[BETA], dyn.gap(seg, y0))  # see Dynamics.bracket
        if j + 1 not in passed:
            out.append(Guard("neighbour", lambda t, y: pivot(y) + half, -1.0, 1.0, bump=j + 1))
        if j - 1 not in passed:
            out.append(Guard("neighbour", lambda t, y: pivot(y) - half, 1.0, 1.0, bump=j - 1))
    elif seg.stage == "CS":
        if theta_end > math.pi / 2:  # P cosθ < 0 past π/2: the small bumps let go
            out.append(Guard("lift", lambda t, y: sol(y).f_n, -1.0, force))
        gap_angle = p.beta_gap if seg.watch else 0.0
        for j in seg.watch:  # a bump ahead (> 0) meets the gap going down, one behind up
            side = 1.0 if dyn.bump_angle(j, y0[BETA]) > 0 else -1.0
            out.append(
                Guard(
                    "reach",
                    lambda t, y, j=j, side=side: dyn.bump_angle(j, y[BETA]) - side * gap_angle,
                    -side,
                    1.0,
                    bump=j,
                )
            )
    elif seg.stage in ("CSL", "C2L"):
        names = (
            ("release_large", "release_small") if seg.stage == "CSL" else ("release_a", "release_b")
        )
        for i, name in enumerate(names):
            out.append(Guard(name, lambda t, y, i=i: sol(y).f_n_each[i], -1.0, force))

    armed = []
    for g in out:
        g.terminal = True
        value = g.fun(0.0, y0)
        if g.direction != 0 and abs(value) <= TOL * g.scale:
            g = _shifted(g, g.direction * TOL * g.scale)
        armed.append(g)
    return armed


def violated(guard: Guard, y0: np.ndarray) -> bool:
    """The guard is already past its crossing at the start (an immediate exit)."""
    return guard.direction * guard.fun(0.0, y0) > 0.0


def pressing(dyn: Dynamics, seg: Segment, y: np.ndarray) -> Segment | None:
    """``seg`` in its mode of entry if every contact of it presses (f_n ≥ 0 at each).

    A contact whose normal force would pull is not a contact (docs/model.md, "physically
    sensible"): ``None`` then, and the pair stays or starts free at that gap.  Used at
    a bump met from NC (exit "touch") and at the start (IC).
    """
    mode = dyn.choose_mode(seg, y)
    return mode if min(dyn.solution(mode, y).f_n_each) >= 0.0 else None


def climbs(dyn: Dynamics, j: int, y: np.ndarray) -> tuple[bool, Segment]:
    """Whether pivoting on bump j opens the gap, β_j(ω̂1 − ω̂) < 0, and that segment."""
    seg = dyn.choose_mode(Segment("L", bumps=(j,)), y)
    sol = dyn.solution(seg, y)
    return dyn.bump_angle(j, y[BETA]) * (sol.omega1 - sol.omega) < 0.0, seg


def _lift(dyn: Dynamics, seg: Segment, y: np.ndarray) -> tuple[str, Segment, np.ndarray]:
    """Loss of contact with the pivot: free motion from the pivot's gap (LC)."""
    xi = dyn.gap(seg, y)
    y[LOGXI] = math.log(xi)
    return "LC", Segment("NC", watch=dyn.bracket(y[BETA], xi)), y


def _free_gap_opens(dyn: Dynamics, seg: Segment, y: np.ndarray) -> bool:
    """Without contact the gap would close more slowly than the pivot's profile falls."""
    p = dyn.params
    free = Segment("NC")
    y_free = np.array(y, dtype=float)
    xi = dyn.gap(seg, y)
    y_free[LOGXI] = math.log(xi)
    rates = dyn.rates(free, y_free)
    pivot = dyn.bump_angle(seg.bumps[0], y[BETA])
    return rates[LOGXI] * xi >= -2.0 * pivot * rates[BETA] / (p.kappa * p.lam)


def mode_ahead(dyn: Dynamics, seg: Segment, y: np.ndarray) -> Segment | None:
    """The consistent mode just past a roll/slip threshold at y.

    On the threshold the no-slip and slipping solutions coincide (v̂ = 0 and |f_t| =
    μf f_n), so the choice is made a step of 1e-9 rad in θ further along the current
    flow.  There the cone decides no-slip, and a slipping mode needs its own slip
    velocity to have its sign: with a large μf the lever and squeeze couplings can make
    the slip of the friction's own sign reverse at once, and the consistent motion then
    slips the other way (friction jumps from +μf f_n to −μf f_n).  ``None`` if no mode
    is consistent there; on a pivot the pair then leaves the bump when the free gap
    would open against its profile (LC with f_n > 0 dropping to zero).
    """
    rates = dyn.rates(seg, y)
    step = 1e-9 / max(abs(rates[THETA]), 1e-12)
    return dyn.consistent_mode(seg, y + step * rates)


def transition(
    dyn: Dynamics, seg: Segment, guard: Guard, y: np.ndarray
) -> tuple[str, Segment | None, np.ndarray]:
    """Label of the exit ``guard`` taken at state y, the next segment and its state."""
    y = np.array(y, dtype=float)
    kind = guard.kind
    if kind == "end":
        return "END", None, y
    if kind in ("slip", "stick"):
        nxt = mode_ahead(dyn, seg, y)
        if nxt is None:
            if seg.stage == "L" and _free_gap_opens(dyn, seg, y):
                return _lift(dyn, seg, y)
            raise RuntimeError(
                f"no consistent roll/slip mode past theta = {y[THETA]:g} in "
                f"{seg} (Coulomb friction without a quasi-static solution)"
            )
        if nxt.stick == seg.stick:  # the threshold is only grazed: flip as located
            nxt = seg.with_mode(True) if kind == "stick" else seg.with_mode(False, guard.sign)
        return ("R" if nxt.stick else "S"), nxt, y
    if kind == "apex":
        return "AL", seg, y
    small_only = lambda: dyn.choose_mode(  # noqa: E731
        Segment("CS", watch=dyn.bracket(y[BETA], dyn.params.xi_S)), y
    )
    if kind == "lift":
        return _lift(dyn, seg, y)
    if kind == "floor":
        j = guard.bump
        cs = small_only()
        sol = dyn.solution(cs, y)
        if dyn.bump_angle(j, y[BETA]) * (sol.omega1 - sol.omega) > 0.0:
            return "CS", cs, y
        return "CSL", dyn.choose_mode(Segment("CSL", bumps=(j,)), y), y
    if kind in ("neighbour", "reach"):
        j = guard.bump
        up, pivot = climbs(dyn, j, y)
        if up:
            return "CL", pivot, y
        if kind == "reach":
            return "CSL", dyn.choose_mode(Segment("CSL", bumps=(j,)), y), y
        pair = tuple(sorted((seg.bumps[0], j)))
        return "C2L", dyn.choose_mode(Segment("C2L", bumps=pair), y), y
    if kind == "small":
        return "CS", small_only(), y
    if kind == "touch":
        pivot = pressing(dyn, Segment("L", bumps=(guard.bump,)), y)
        if pivot is not None:
            return "CL", pivot, y
        # a receding bump the free gap overtakes without pressing on it: possible only
        # when the squeeze term is not the profile's (the paper's closure); ignore it
        return "", replace(seg, watch=tuple(w for w in seg.watch if w != guard.bump)), y
    if kind == "release_small":
        return "CL", dyn.choose_mode(Segment("L", bumps=seg.bumps), y), y
    if kind == "release_large":
        return "CS", small_only(), y
    if kind in ("release_a", "release_b"):
        other = seg.bumps[1] if kind == "release_a" else seg.bumps[0]
        return "CL", dyn.choose_mode(Segment("L", bumps=(other,)), y), y
    raise ValueError(f"unknown exit {kind!r}")
