"""Surfaces as data: the large bumps and the small-bump layer of the heavy sphere.

A :class:`Topography` holds the large bumps as unit vectors in the body frame of
sphere 1 with individual heights ξ_i = 2δ_i/(a1 + a2), and the small-bump layer as one
contact height ξS (docs/contact3d.md, §3 and §7).  Generators, each reproducible from a
seed (an integer or a ``numpy.random.Generator``):

- :func:`ring`: the paper's surface, ΦL spacing on one great circle, one height (§2);
- :func:`poisson`, :func:`hard_core`: random positions uniform on the sphere, a Poisson
  number of them or a fixed number at a minimum angular spacing (random sequential
  addition);
- heights: :class:`Constant`, :class:`LogNormal`, :class:`Empirical` (a measured list,
  e.g. :func:`heights_from_csv`), each truncated to (ξS, ``XI_MAX``];
- :func:`effective_layer_height`: a layer of small bumps with a height distribution as
  one contact height.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..contact.params import XI_MAX

#: Attempts per bump before random sequential addition gives up (jammed).
RSA_ATTEMPTS = 2000
#: Draws per bump before a truncated height distribution gives up.
HEIGHT_ATTEMPTS = 1000


def _rng(seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ValueError(
            f"seed = {seed!r}: give an integer or a numpy.random.Generator "
            "(results must be reproducible)"
        )
    return np.random.default_rng(int(seed))


@dataclass(frozen=True)
class Topography:
    """Large bumps and the small-bump layer of sphere 1 (body frame, dimensionless).

    Parameters
    ----------
    directions : array_like (N, 3)
        Unit vectors to the bumps in the body frame (normalised here; N may be 0).
    heights : array_like (N,)
        ξ_i of each bump, ξS < ξ_i ≤ 0.5 (a bump at or below the layer never touches).
    xi_S : float or None
        Height of the small-bump layer, 0 < ξS < 0.5; ``None``: no layer.
    label : str
        What generated it (for tables and reports).
    """

    directions: np.ndarray
    heights: np.ndarray
    xi_S: float | None
    label: str = ""
    meta: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        d = np.array(self.directions, dtype=float).reshape(-1, 3)
        h = np.array(self.heights, dtype=float).reshape(-1)
        if d.shape[0] != h.size:
            raise ValueError(
                f"directions has {d.shape[0]} rows but heights has {h.size} "
                "values; allowed: one height per bump"
            )
        norms = np.linalg.norm(d, axis=1)
        if np.any(~np.isfinite(norms)) or np.any(norms <= 0.0):
            raise ValueError("directions: every row must be a finite nonzero vector")
        d = d / norms[:, None]
        if self.xi_S is not None:
            xs = float(self.xi_S)
            if not 0.0 < xs < XI_MAX:
                raise ValueError(
                    f"xi_S = {self.xi_S!r} is outside the allowed range (0, {XI_MAX:g})"
                )
            object.__setattr__(self, "xi_S", xs)
        floor = self.xi_S if self.xi_S is not None else 0.0
        bad = ~((h > floor) & (h <= XI_MAX))
        if np.any(bad):
            raise ValueError(
                f"heights = {h[bad][:3].tolist()}…: every bump height must be in "
                f"({floor:g}, {XI_MAX:g}] (above the small-bump layer)"
            )
        d.setflags(write=False)
        h.setflags(write=False)
        object.__setattr__(self, "directions", d)
        object.__setattr__(self, "heights", h)

    @property
    def n_bumps(self) -> int:
        """Number of large bumps."""
        return int(self.heights.size)

    @property
    def floor(self) -> float:
        """Smallest gap the roughness allows: ξS, or 0 without the layer."""
        return self.xi_S if self.xi_S is not None else 0.0

    @property
    def top(self) -> float:
        """Largest contact height (the roughness envelope): max ξ_i, or ξS."""
        return float(self.heights.max()) if self.n_bumps else self.floor

    def cap_radius(self, kappa: float, lam: float) -> np.ndarray:
        """Angular radius of each bump's cap above the layer, √(κλ(ξ_i − ξS)) (rad)."""
        return np.sqrt(kappa * lam * (self.heights - self.floor))

    def mirrored(self, normal) -> Topography:
        """The mirror image through the body plane with this normal."""
        n = np.asarray(normal, dtype=float)
        n = n / np.linalg.norm(n)
        d = self.directions - 2.0 * np.outer(self.directions @ n, n)
        return Topography(d, self.heights, self.xi_S, f"mirror of {self.label}", self.meta)

    def projected(self, normal, half_width: float) -> Topography:
        """The paper's abstraction of this surface: the bumps within ``half_width`` (rad)
        of the great circle with this body normal, moved onto it along meridians (§2.2:
        "large bumps that are located on or near the equator"); the others dropped."""
        n = np.asarray(normal, dtype=float)
        n = n / np.linalg.norm(n)
        off = self.directions @ n
        keep = np.abs(off) < math.sin(half_width)
        d = self.directions[keep] - np.outer(off[keep], n)
        return Topography(d, self.heights[keep], self.xi_S, f"{self.label}, projected", self.meta)

    def rotated(self, matrix) -> Topography:
        """The same surface with every bump turned by a body rotation matrix."""
        d = self.directions @ np.asarray(matrix, dtype=float).T
        return Topography(d, self.heights, self.xi_S, self.label, self.meta)

    def to_frame(self) -> pd.DataFrame:
        """One row per bump: ``x, y, z`` (body frame, unit) and ``xi`` (height)."""
        return pd.DataFrame(
            {
                "x": self.directions[:, 0],
                "y": self.directions[:, 1],
                "z": self.directions[:, 2],
                "xi": self.heights,
            }
        )


# -- heights -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Constant:
    """Every bump at height ``xi`` (dimensionless)."""

    xi: float

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return np.full(n, float(self.xi))


@dataclass(frozen=True)
class LogNormal:
    """ln ξ normal with median ``median`` (so ln median is its mean) and s.d. ``sigma``."""

    median: float
    sigma: float

    def __post_init__(self) -> None:
        if not 0.0 < self.median <= XI_MAX:
            raise ValueError(
                f"median = {self.median!r} is outside the allowed range (0, {XI_MAX:g}]"
            )
        if not 0.0 <= self.sigma <= 3.0:
            raise ValueError(
                f"sigma = {self.sigma!r} is outside the allowed range [0, 3] (s.d. of ln ξ)"
            )

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return self.median * np.exp(self.sigma * rng.standard_normal(n))


@dataclass(frozen=True)
class Empirical:
    """Heights drawn with replacement from measured values (dimensionless)."""

    values: tuple[float, ...]

    def __post_init__(self) -> None:
        v = np.asarray(self.values, dtype=float)
        if v.size == 0 or np.any(~np.isfinite(v)) or np.any(v <= 0.0):
            raise ValueError("values: need at least one finite positive height")
        object.__setattr__(self, "values", tuple(float(x) for x in v))

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.choice(np.asarray(self.values), size=n, replace=True)


def heights_from_csv(
    path: str | Path, a1_m: float, a2_m: float, column: str = "height_m"
) -> Empirical:
    """Measured bump heights δ (metres, one per row of ``column``) as ξ = 2δ/(a1 + a2).

    Parameters
    ----------
    path : str or Path
        CSV file with a header row.
    a1_m, a2_m : float
        Radii of the heavy and the light sphere (m).
    column : str
        Name of the column of heights in metres.
    """
    for name, value in (("a1_m", a1_m), ("a2_m", a2_m)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} = {value!r} is outside the allowed range (0, inf) m")
    table = pd.read_csv(path)
    if column not in table.columns:
        raise ValueError(
            f"column = {column!r} is not in {path} (columns: {', '.join(map(str, table.columns))})"
        )
    delta = pd.to_numeric(table[column], errors="coerce").to_numpy(dtype=float)
    if np.any(~np.isfinite(delta)):
        raise ValueError(f"{path}: column {column!r} has non-numeric or missing values")
    return Empirical(tuple(2.0 * delta / (a1_m + a2_m)))


def draw_heights(dist, rng: np.random.Generator, n: int, floor: float) -> np.ndarray:
    """n heights from ``dist`` truncated to (floor, XI_MAX] by rejection."""
    out = np.empty(0)
    for _ in range(HEIGHT_ATTEMPTS):
        draw = dist.sample(rng, max(n - out.size, 1) * 2)
        out = np.concatenate([out, draw[(draw > floor) & (draw <= XI_MAX)]])
        if out.size >= n:
            return out[:n]
    raise ValueError(
        f"heights: {dist!r} puts almost no mass in ({floor:g}, {XI_MAX:g}] "
        "(above the small-bump layer)"
    )


def effective_layer_height(dist, n_patch: int, seed, draws: int = 4000) -> float:
    """One contact height for a layer of small bumps with heights ``dist``.

    The pair rests on the tallest of the ``n_patch`` small bumps under its contact
    patch, so the uniform layer of the model has the expected maximum of n_patch draws
    (estimated from ``draws`` seeded repetitions).
    """
    if isinstance(n_patch, bool) or not isinstance(n_patch, int) or n_patch < 1:
        raise ValueError(f"n_patch = {n_patch!r} is outside the allowed range: an integer ≥ 1")
    rng = _rng(seed)
    return float(np.mean(dist.sample(rng, n_patch * draws).reshape(draws, n_patch).max(axis=1)))


# -- positions -----------------------------------------------------------------------------
def count_for_spacing(spacing: float) -> float:
    """Bumps on the sphere at mean angular spacing Φ (rad), as in a hexagonal packing:
    N = 8π/(√3 Φ²) (each bump owns a hexagon of area √3Φ²/2 on the unit sphere)."""
    if not 0.0 < spacing <= math.pi / 2:
        raise ValueError(f"spacing = {spacing!r} is outside the allowed range (0, pi/2] rad")
    return 8.0 * math.pi / (math.sqrt(3.0) * spacing**2)


def uniform_directions(rng: np.random.Generator, n: int) -> np.ndarray:
    """n unit vectors uniform on the sphere."""
    v = rng.standard_normal((n, 3))
    return v / np.linalg.norm(v, axis=1)[:, None]


def ring(
    xi_L: float | None, phi_L: float | None, xi_S: float | None, span: float = math.pi
) -> Topography:
    """The paper's surface: bumps at angles jΦL on the body x–y great circle, j = 0, ±1, …

    Bump 0 is on the body x axis and bump j at angle jΦL towards the body y axis (so a
    rotation about the body z axis moves them along the circle).  Bumps are placed for
    |jΦL| < ``span`` (the axisymmetric model's bumps repeat for every j; an encounter
    never turns the sphere far enough to tell).  ``xi_L = None``: the layer alone.
    """
    if (xi_L is None) != (phi_L is None):
        raise ValueError("xi_L and phi_L go together: give both or neither")
    if xi_L is None:
        return Topography(np.empty((0, 3)), np.empty(0), xi_S, "small bumps only")
    if not 0.0 < phi_L <= math.pi / 2:
        raise ValueError(f"phi_L = {phi_L!r} is outside the allowed range (0, pi/2] rad")
    jmax = int(math.ceil(span / phi_L)) - 1
    j = np.arange(-jmax, jmax + 1)
    angles = j * phi_L
    dirs = np.column_stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)])
    return Topography(
        dirs,
        np.full(j.size, float(xi_L)),
        xi_S,
        f"ring ΦL = {math.degrees(phi_L):g}°",
        {"index": j},
    )


#: Closest approach of two bumps in :func:`random_surface`, as a fraction of the spacing.
HARD_CORE = 0.6


def random_surface(
    spacing: float, xi_L: float, xi_S: float | None, sigma: float = 0.0, seed=0
) -> Topography:
    """Bumps uniform on the sphere at mean spacing ``spacing`` (rad; the number from
    :func:`count_for_spacing`), none closer than ``HARD_CORE`` × spacing, heights ξL
    (``sigma = 0``) or lognormal with median ξL and log-s.d. ``sigma``."""
    if not 0.0 <= sigma <= 5.0:
        raise ValueError(f"sigma = {sigma!r} is outside the allowed range [0, 5]")
    heights = Constant(xi_L) if sigma == 0 else LogNormal(xi_L, sigma)
    n = int(round(count_for_spacing(spacing)))
    return hard_core(n, HARD_CORE * spacing, heights, xi_S, seed=seed)


def poisson(mean_count: float, heights, xi_S: float | None, seed) -> Topography:
    """A Poisson number (mean ``mean_count``) of bumps uniform on the sphere."""
    if not 0.0 <= mean_count <= 1e5:
        raise ValueError(f"mean_count = {mean_count!r} is outside the allowed range [0, 1e5]")
    rng = _rng(seed)
    n = int(rng.poisson(mean_count))
    dirs = uniform_directions(rng, n)
    h = draw_heights(heights, rng, n, xi_S or 0.0)
    return Topography(dirs, h, xi_S, f"Poisson n̄ = {mean_count:g}")


def hard_core(count: int, min_spacing: float, heights, xi_S: float | None, seed) -> Topography:
    """``count`` bumps uniform on the sphere, no two closer than ``min_spacing`` (rad).

    Random sequential addition: candidates uniform on the sphere, rejected when too
    close to a bump already placed; ``ValueError`` when the sphere jams.
    """
    if isinstance(count, bool) or not isinstance(count, int | np.integer) or count < 0:
        raise ValueError(f"count = {count!r} is outside the allowed range: an integer ≥ 0")
    if not 0.0 <= min_spacing < math.pi:
        raise ValueError(f"min_spacing = {min_spacing!r} is outside the allowed range [0, pi) rad")
    rng = _rng(seed)
    cos_min = math.cos(min_spacing)
    placed = np.empty((0, 3))
    for _ in range(int(count)):
        for _attempt in range(RSA_ATTEMPTS):
            cand = uniform_directions(rng, 1)[0]
            if placed.shape[0] == 0 or np.max(placed @ cand) < cos_min:
                placed = np.vstack([placed, cand])
                break
        else:
            raise ValueError(
                f"count = {count} bumps at min_spacing = {min_spacing:g} rad jam "
                f"the sphere after {placed.shape[0]}; allowed: fewer or closer"
            )
    h = draw_heights(heights, rng, int(count), xi_S or 0.0)
    return Topography(
        placed, h, xi_S, f"hard-core N = {count}, spacing ≥ {math.degrees(min_spacing):.3g}°"
    )
