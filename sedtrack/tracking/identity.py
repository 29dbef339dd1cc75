"""Keeping identities through contact and crossings: motion continuity and appearance.

The paper's spheres have equal radii, so size cannot tell them apart.  Each track
predicts its next centre by constant velocity from its last two measured centres;
every assignment of the frame's discs to the tracks (every disc found is used, up to
the number of tracks; tracks left over go unmatched) is scored by the squared
prediction misses in units of a position tolerance, plus the squared differences of
grey level and radius in units of theirs, and the cheapest wins.  When the second
cheapest is within :data:`AMBIGUOUS` of it the frame's rows get the IDENTITY flag.

Which track is the heavy sphere is decided after linking, from the whole track
(:func:`heavy_first`): it settles faster, so in the side view it descends faster.
"""

from __future__ import annotations

import math
from itertools import permutations

import numpy as np
import pandas as pd

from sedtrack.files.quality import Quality

#: Cost of leaving a track unmatched (a 4-sigma miss); a track is left unmatched only
#: when fewer discs than tracks were found, since the number of spheres is known.
UNMATCHED = 16.0
#: Cost difference below which the best assignment is flagged as ambiguous.
AMBIGUOUS = 4.0


class Linker:
    """Incremental linking of per-frame discs into ``n`` tracks (ids 0..n-1).

    Parameters
    ----------
    n : int
        Number of tracks.
    position_tol : float
        Position tolerance of a prediction, pixels.
    level_tol, radius_tol : float
        Appearance tolerances: grey levels and pixels.
    """

    def __init__(
        self, n: int, position_tol: float = 2.0, level_tol: float = 10.0, radius_tol: float = 1.0
    ):
        self.n = n
        self.tol = (position_tol, level_tol, radius_tol)
        self.history: list[list[tuple[int, float, float]]] = [[] for _ in range(n)]
        self.appearance: list[tuple[float, float] | None] = [None] * n

    def predict(self, frame: int) -> np.ndarray:
        """Predicted (x, y) of each track at ``frame``; NaN for a track never seen."""
        out = np.full((self.n, 2), np.nan)
        for i, h in enumerate(self.history):
            if len(h) >= 2:
                (f0, x0, y0), (f1, x1, y1) = h[-2], h[-1]
                s = (frame - f1) / (f1 - f0)
                out[i] = (x1 + s * (x1 - x0), y1 + s * (y1 - y0))
            elif h:
                out[i] = h[-1][1:]
        return out

    def last_seen(self, parity: int = 0, row_step: int = 1) -> np.ndarray | None:
        """(k, 3) x, y, r of the tracks seen so far at their last places (y in the rows
        of a field ``row_step``, ``parity``), or None before any was seen: where a
        whole-frame search looks first after it lost them."""
        seen = [
            (h[-1][1], (h[-1][2] - parity) / row_step, a[1])
            for h, a in zip(self.history, self.appearance, strict=True)
            if h and a is not None
        ]
        return np.array(seen) if seen else None

    def moving(self) -> bool:
        """Every track has two past centres, so its prediction carries a velocity."""
        return all(len(h) >= 2 for h in self.history)

    def _cost(self, i: int, det: dict, pred: np.ndarray) -> float:
        tp, tl, tr = self.tol
        px, py = pred[i].tolist()
        if not (math.isfinite(px) and math.isfinite(py)):
            return 0.0
        c = ((det["x"] - px) ** 2 + (det["y"] - py) ** 2) / tp**2
        if self.appearance[i] is not None:
            lv, r = self.appearance[i]
            c += ((det["level"] - lv) / tl) ** 2 + ((det["r"] - r) / tr) ** 2
        return float(c)

    def assign(self, frame: int, dets: list[dict]) -> tuple[np.ndarray, bool]:
        """Track id of each detection (-1: none) and whether the choice is ambiguous.

        ``dets`` are row dicts with ``x, y, r, level``
        (:func:`~sedtrack.tracking.locate.find_discs`).  Rows with a NaN centre are
        never assigned.  The tracks are updated.
        """
        pred = self.predict(frame)
        valid = [j for j in range(len(dets)) if math.isfinite(dets[j]["x"])]
        slots = valid + [None] * self.n
        used = min(len(valid), self.n)  # the number of spheres is known: use every disc
        predicted = bool(np.isfinite(pred).all())
        # with a disc for every track the candidates are the permutations of the discs:
        # the same set as below in another order, which only exactly equal costs see.
        # Exact ties (no prediction yet, identical discs) go to the first candidate: discs
        # to tracks in order, unmatched tracks last.  The set is sorted for that (alone it
        # iterates in an order set by hash(None), which changes from process to process).
        perms = (
            permutations(valid, self.n)
            if used == self.n and predicted
            else sorted(
                {
                    perm
                    for perm in permutations(slots, self.n)
                    if sum(j is not None for j in perm) == used
                },
                key=lambda perm: tuple((1, 0) if j is None else (0, j) for j in perm),
            )
        )
        costs = {}
        for perm in perms:
            c = sum(
                UNMATCHED if j is None else self._cost(i, dets[j], pred) for i, j in enumerate(perm)
            )
            costs[perm] = c
        ranked = sorted(costs.items(), key=lambda kv: kv[1])
        best, cbest = ranked[0]
        ambiguous = (
            len(ranked) > 1 and ranked[1][1] - cbest < AMBIGUOUS and len(valid) > 1 and predicted
        )
        ids = np.full(len(dets), -1)
        for i, j in enumerate(best):
            if j is None:
                continue
            ids[j] = i
            row = dets[j]
            self.history[i].append((frame, float(row["x"]), float(row["y"])))
            self.history[i] = self.history[i][-2:]
            if not np.isfinite(row["level"]):
                continue
            old = self.appearance[i]
            new = (float(row["level"]), float(row["r"]))
            self.appearance[i] = (
                new if old is None else (0.9 * old[0] + 0.1 * new[0], 0.9 * old[1] + 0.1 * new[1])
            )
        return ids, ambiguous


def heavy_first(tracks: pd.DataFrame) -> dict[int, int]:
    """Map track ids to sphere numbers, 1 = heavy: the track that descends faster.

    ``tracks`` has columns ``track, t, y_px`` (image row grows downward, so a larger
    mean d(row)/dt is a faster descent).  Tracks that cannot be timed keep their order.
    """
    speed = {}
    for tid, g in tracks.groupby("track"):
        g = g[np.isfinite(g.y_px)]
        speed[tid] = np.polyfit(g.t, g.y_px, 1)[0] if len(g) >= 2 and g.t.nunique() > 1 else -np.inf
    ordered = sorted(speed, key=lambda k: (-speed[k], k))
    return {tid: k + 1 for k, tid in enumerate(ordered)}


def flag_ambiguous(quality: np.ndarray, ambiguous: bool) -> np.ndarray:
    """``quality`` with IDENTITY set on every row when ``ambiguous``."""
    return quality | int(Quality.IDENTITY) if ambiguous else quality
