"""Which contacts hold and how they slide: the complementarity problem of one event.

docs/contact3d.md, §4.  Unilateral contact with Coulomb friction at an instant is a
small linear complementarity problem: for the touching contacts T, a held set A ⊆ T and
a friction mode are consistent when

    F_i ≥ 0 (i ∈ A),   dg_j/dT ≥ 0 (j ∈ T \\ A),
    stick: |f| ≤ μf ΣF,   slip: v = s û with s ≥ 0 and ΣF ≥ 0.

With a handful of touching contacts the modes are enumerated exactly
(:func:`select`), in the order that the event implies (:func:`orders`); within a set
the stick mode comes first, then the slip directions by their angle from the stick
friction (:func:`choose_mode`).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from .contacts import slip_residual
from .dynamics import SMALL, Dynamics3D, Segment3D

#: Slip directions scanned for roots at an event (then refined).
SCAN = 24
#: Relative slack of the friction cone (that of sedtrack.model.contact.dynamics.consistent_mode).
CONE_SLACK = 1e-12


def subsets(items: tuple[int, ...], sizes) -> list[tuple[int, ...]]:
    """Sorted subsets of ``items`` of the given sizes, in that order of sizes."""
    return [tuple(sorted(c)) for n in sizes for c in itertools.combinations(sorted(items), n)]


def orders(
    kind: str, held: tuple[int, ...], touching: tuple[int, ...], contact: int | None = None
) -> list[tuple[int, ...]]:
    """Candidate held sets in the order the event implies (module docstring).

    ``kind``: ``"release"`` (``contact`` let go: held minus it first, then every set by
    size), ``"touch"`` (``contact`` reached: sets containing it by size, then the
    others), ``"start"`` (first contact: the touching set first, then fewer),
    ``"ahead"`` (no mode keeps ``held`` past a friction threshold: its proper subsets,
    largest first).
    """
    n = len(touching)
    if kind == "release":
        first = tuple(c for c in held if c != contact)
        rest = [s for s in subsets(touching, range(n + 1)) if s != first]
        return [first] + rest
    if kind == "touch":
        every = subsets(touching, range(n + 1))
        return [s for s in every if contact in s] + [s for s in every if contact not in s]
    if kind == "start":
        return subsets(touching, range(n, 0, -1))
    if kind == "ahead":
        return subsets(held, range(len(held) - 1, -1, -1))
    raise ValueError(f"kind = {kind!r}; allowed: release, touch, start, ahead")


def slip_roots(dyn: Dynamics3D, seg: Segment3D, y: np.ndarray, prefer: float) -> list[float]:
    """Slip directions α with v(α) × û(α) = 0 and v·û ≥ 0, nearest to ``prefer`` first.

    α is scanned on :data:`SCAN` directions starting at ``prefer`` (so the plane's ±e_θ
    are scan points when the stick friction lies in the plane), sign changes of the
    residual are refined by the secant iteration of :meth:`Dynamics3D.slip_direction`.
    """
    grid = prefer + 2.0 * math.pi * np.arange(SCAN) / SCAN
    res = []
    for a in grid:
        sol = dyn.solve_at(seg, y, float(a))
        e, s = slip_residual(sol, float(a))
        res.append((e, s, max(math.hypot(*sol.v), 1e-300)))
    found: list[float] = []
    for i, a in enumerate(grid):
        e, s, scale = res[i]
        e_next = res[(i + 1) % SCAN][0]
        start = None
        if abs(e) <= 1e-13 * scale:
            start = float(a)
        elif e * e_next < 0.0:
            start = float(a) + math.pi / SCAN
        if start is None:
            continue
        try:
            root, sol = dyn.slip_direction(seg, y, start)
        except RuntimeError:
            continue
        if slip_residual(sol, root)[1] >= 0.0 and all(
            abs(math.remainder(root - r, 2 * math.pi)) > 1e-9 for r in found
        ):
            found.append(root)
    return sorted(found, key=lambda r: abs(math.remainder(r - prefer, 2 * math.pi)))


def choose_mode(dyn: Dynamics3D, contacts: tuple[int, ...], y: np.ndarray) -> Segment3D | None:
    """Stick if its friction fits the cone, else the consistent slip nearest its direction.

    A slip of direction α is consistent when v·û ≥ 0 (friction opposes the slip) and the
    total normal force is compressive (``sedtrack.model.contact.dynamics.consistent_mode`` in the
    plane).  ``None`` when no mode is consistent.
    """
    if not contacts:
        return Segment3D((), "none")
    stick = Segment3D(contacts, "stick")
    sol = dyn.solution(stick, y)
    if sol.f_t <= dyn.mu * sol.f_n * (1.0 + CONE_SLACK):
        return stick
    prefer = math.atan2(sol.f[1], sol.f[0])
    # the root nearest the stick friction, by the secant iteration from it: taken when it
    # is closer than the scan's spacing and consistent (the scan would take it first)
    try:
        alpha, trial = dyn.slip_direction(stick.with_mode("slip"), y, prefer)
    except RuntimeError:
        pass
    else:
        near = abs(math.remainder(alpha - prefer, 2.0 * math.pi)) < math.pi / SCAN
        if near and slip_residual(trial, alpha)[1] >= 0.0 and trial.f_n >= 0.0:
            return stick.with_mode("slip", alpha)
    for alpha in slip_roots(dyn, stick.with_mode("slip"), y, prefer):
        slip = stick.with_mode("slip", alpha)
        trial = dyn.solve_at(slip, y)
        if slip_residual(trial, alpha)[1] >= 0.0 and trial.f_n >= 0.0:
            return slip
    return None


def consistent(
    dyn: Dynamics3D,
    seg: Segment3D,
    y: np.ndarray,
    touching: tuple[int, ...],
    skip: int | None = None,
) -> bool:
    """Normal complementarity of ``seg`` (its forces ≥ 0, the other touching contacts'
    gaps not closing); ``skip``: a contact just let go, whose gap rate is 0 there."""
    sol = dyn.solution(seg, y)
    if sol.F and min(sol.F) < 0.0:
        return False
    others = tuple(c for c in touching if c not in seg.contacts and c != skip)
    return not others or float(dyn.gap_rates(seg, sol, y, others).min()) >= 0.0


def select(
    dyn: Dynamics3D,
    y: np.ndarray,
    candidates: list[tuple[int, ...]],
    touching: tuple[int, ...],
    skip: int | None = None,
) -> Segment3D | None:
    """The first candidate set with a consistent mode and normal complementarity."""
    for contacts in candidates:
        if not dyn.independent(contacts, y):
            continue
        seg = choose_mode(dyn, contacts, y)
        if seg is not None and consistent(dyn, seg, y, touching, skip):
            return seg
    return None


def touching_at(
    dyn: Dynamics3D, seg: Segment3D, y: np.ndarray, extra: int | None = None
) -> tuple[int, ...]:
    """The contacts touching at y: those held by ``seg`` and ``extra``."""
    out = set(seg.contacts)
    if extra is not None:
        out.add(extra)
    return tuple(sorted(out))


__all__ = [
    "SMALL",
    "choose_mode",
    "consistent",
    "orders",
    "select",
    "slip_roots",
    "subsets",
    "touching_at",
]
