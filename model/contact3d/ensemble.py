"""Eq. (5.1) in three dimensions: ⟨ξ(θ)⟩ over first contacts, orientations and surfaces.

    ⟨ξ(θ)⟩ = ∫_0^θ ⟨ξ(θ; θ0, R, ψ0, topography)⟩ sinθ0 cosθ0 dθ0 / (sin²θ / 2)

(docs/contact3d.md, §8).  θ0 takes the nodes and weights of the axisymmetric ensemble
(``sedtrack.model.encounter.ensemble``: midpoints in u = sin²θ0, the cell containing sin²θ
weighted by its part below θ); at each node every sample has the same weight: sphere 1's
orientation R uniform on SO(3) (``scipy.spatial.transform.Rotation.random``), the
azimuth ψ0 of the offset uniform on [0, 2π), and topography realisation k mod K of the
K given.  All samples are drawn in the calling process from one seed, one task per θ0
node goes to any ``concurrent.futures.Executor`` (serial without one, a local process
pool, Dask's executor), and the results are gathered in submission order, so every
executor gives the same numbers.

In the plane, β0 uniform on [−ΦL, 0] is the average over rotations about the plane
normal: :func:`axisymmetric_samples` gives those orientations for the ring, with which
this ensemble is eq. (5.1) of the axisymmetric model (tests/contact3d/test_ensemble.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from ..encounter.ensemble import (
    FAST,
    Ensemble,
    _check_count,
    _check_theta,
    beta0_nodes,
    separation_at,
    theta0_nodes,
)
from .params import PairParams
from .reduction import ring_orientation
from .simulate import simulate3d
from .topography import Topography

#: Side angle |sin χ| above which a bump's contact counts as left sideways.
SIDEWAYS = 0.5
#: Columns of :attr:`Ensemble3D.samples`.
SAMPLE_COLUMNS = (
    "theta0_rad",
    "sample",
    "azimuth0_rad",
    "q_w",
    "q_x",
    "q_y",
    "q_z",
    "topography",
    "start_stage",
    "bump_contacts",
    "sideways_exits",
    "monotone",
)


def axisymmetric_samples(theta0: np.ndarray, phi_L: float, n_beta0: int) -> np.ndarray:
    """(n_theta0, n_beta0, 4) orientations putting the ring's bump 0 at the β0 nodes of
    ``sedtrack.model.encounter.ensemble`` in the plane of motion (ψ0 = 0)."""
    betas = beta0_nodes(phi_L, n_beta0)
    return np.array([[ring_orientation(float(t0), float(b)) for b in betas] for t0 in theta0])


def random_starts(n_theta0: int, n_samples: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Orientations (n_theta0, n_samples, 4), uniform on SO(3) as quaternions (w, x, y, z),
    and azimuths (n_theta0, n_samples) uniform on [0, 2π), from one seeded generator:
    the starts :func:`ensemble3d` draws."""
    rng = np.random.default_rng(seed)
    xyzw = Rotation.random(n_theta0 * n_samples, random_state=rng).as_quat()
    quats = np.column_stack([xyzw[:, 3], xyzw[:, :3]]).reshape(n_theta0, n_samples, 4)
    return quats, rng.uniform(0.0, 2.0 * math.pi, (n_theta0, n_samples))


def _xi_at(path: pd.DataFrame, theta0: float, theta: np.ndarray) -> tuple[np.ndarray, bool]:
    """ξ at each θ and whether θ rose monotonically along the path.

    A monotone path is read as in the plane (``sedtrack.model.encounter.ensemble.separation_at``);
    a path whose θ turned back (possible when the pair tips sideways) is read at the
    first time it reaches each θ.
    """
    view = path.rename(columns={"theta_rad": "theta"})
    th = view["theta"].to_numpy()
    if np.all(np.diff(th) >= 0.0):
        return separation_at(view, theta0, theta), True
    first = np.maximum.accumulate(th)
    keep = np.concatenate([[True], np.diff(first) > 0.0])
    return separation_at(view[keep].assign(theta=first[keep]), theta0, theta), False


def _summary(events: pd.DataFrame) -> tuple[str, int, int]:
    """Stage at first contact, large-bump contacts made, and how many of those ended
    sideways (|sin χ| > SIDEWAYS)."""
    made = exits = 0
    for r in events.itertuples(index=False):
        before = {c for c in r.contacts_from.split(",") if c and c != "S"}
        after = {c for c in r.contacts_to.split(",") if c and c != "S"}
        made += len(after - before)
        if r.contact in before - after and not math.isnan(r.side_rad):
            exits += abs(math.sin(r.side_rad)) > SIDEWAYS
    return str(events.to_stage.iloc[0]), made, exits


def ensemble_row(
    pair: PairParams,
    topographies: Sequence[Topography],
    theta0: float,
    quats: np.ndarray,
    azimuths: np.ndarray,
    theta: np.ndarray,
    rtol: float,
    atol: float,
) -> tuple[np.ndarray, np.ndarray, list[tuple]]:
    """One task: ξ(θ) and ψ(θ) − ψ0 of every sample at one θ0 node, and per sample
    (stage at first contact, bump contacts, sideways exits, θ monotone).  A failure
    names the sample."""
    n = quats.shape[0]
    xi = np.full((n, theta.size), math.nan)
    psi = np.full((n, theta.size), math.nan)
    info = []
    for k in range(n):
        topo = topographies[k % len(topographies)]
        try:
            r = simulate3d(
                pair,
                topo,
                theta0,
                orientation=quats[k],
                azimuth0=float(azimuths[k]),
                record=False,
                rtol=rtol,
                atol=atol,
            )
        except RuntimeError as err:
            raise RuntimeError(f"encounter theta0 = {theta0!r}, sample {k}: {err}") from err
        xi[k], monotone = _xi_at(r.path, theta0, theta)
        view = r.path.assign(xi=r.path.azimuth_rad - azimuths[k])
        psi[k] = _xi_at(view, theta0, theta)[0]
        info.append((*_summary(r.events), monotone))
    return xi, psi, info


@dataclass(frozen=True)
class Ensemble3D:
    """Encounters at the θ0 nodes × samples and their separations at each θ.

    ``mean``, ``mean_fixed`` and ``distribution`` are those of
    :class:`sedtrack.model.encounter.ensemble.Ensemble` (its second axis, β0 nodes there, holds
    the equally weighted samples here); ``azimuth`` is ψ(θ) − ψ0 per encounter (rad),
    ``samples`` one row per encounter (:data:`SAMPLE_COLUMNS`).
    """

    plane: Ensemble
    azimuth: np.ndarray
    samples: pd.DataFrame

    @property
    def theta(self) -> np.ndarray:
        return self.plane.theta

    @property
    def mean(self) -> np.ndarray:
        """⟨ξ(θ)⟩ of eq. (5.1) at every θ."""
        return self.plane.mean

    def distribution(self, i_theta: int):
        """(ξ samples off the small bumps, their weights, the point mass at ξS)."""
        return self.plane.distribution(i_theta)

    def standard_error(self) -> np.ndarray:
        """Standard error of ``mean`` at every θ from the weighted sample variance.

        Treats the encounters as independent draws with their quadrature weights (the
        θ0 nodes are strata, so this overestimates the sampling error a little).
        """
        weights = self.plane.weights()
        out = np.full(self.theta.size, math.nan)
        for i in range(self.theta.size):
            use = weights[:, i] > 0
            if not np.any(use):
                continue
            x = self.plane.xi[use, :, i].ravel()
            w = np.repeat(weights[use, i], self.plane.xi.shape[1])
            w = w / w.sum()
            mean = float(np.sum(w * x))
            n_eff = 1.0 / float(np.sum(w**2))
            out[i] = math.sqrt(float(np.sum(w * (x - mean) ** 2)) / max(n_eff - 1.0, 1.0))
        return out

    def table(self) -> pd.DataFrame:
        """Long table: ``theta0_rad, sample, theta_rad, xi, azimuth_rad`` per encounter and θ."""
        n0, ns, nt = self.plane.xi.shape
        return pd.DataFrame(
            {
                "theta0_rad": np.repeat(self.plane.theta0, ns * nt),
                "sample": np.tile(np.repeat(np.arange(ns), nt), n0),
                "theta_rad": np.tile(self.theta, n0 * ns),
                "xi": self.plane.xi.ravel(),
                "azimuth_rad": self.azimuth.ravel(),
            }
        )


def ensemble3d(
    pair: PairParams,
    topographies: Topography | Sequence[Topography],
    theta,
    *,
    n_theta0: int = 16,
    n_samples: int = 64,
    seed: int = 0,
    executor=None,
    orientations: np.ndarray | None = None,
    azimuths: np.ndarray | None = None,
    rtol: float = FAST["rtol"],
    atol: float = FAST["atol"],
) -> Ensemble3D:
    """⟨ξ(θ)⟩ of eq. (5.1) over θ0, orientations, offset azimuths and surfaces.

    Parameters
    ----------
    pair : PairParams
    topographies : Topography, sequence of Topography, or one sequence per θ0 node
        The realisations; sample k uses number k mod K (of its node's sequence when one
        is given per node).  All must share ξS.
    theta : float or array_like
        Angles (rad) in (0, π/2] at which to average.
    n_theta0, n_samples : int
        θ0 nodes (midpoints in sin²θ0) and encounters per node.
    seed : int
        Seed of the orientations and azimuths (when not given).
    executor : concurrent.futures.Executor, optional
        Runs one task per θ0 node; serial in this process when omitted.
    orientations : ndarray (n_theta0, n_samples, 4), optional
        Quaternions (w, x, y, z) of sphere 1 instead of uniform random ones.
    azimuths : ndarray (n_theta0, n_samples), optional
        ψ0 (rad) instead of uniform random ones.
    rtol, atol : float
        Solver tolerances of every encounter (the tolerance knob; default the plane's
        ``FAST``, reports/accuracy/contact3d.md).
    """
    theta = _check_theta(theta)
    n_theta0 = _check_count("n_theta0", n_theta0)
    n_samples = _check_count("n_samples", n_samples)
    if isinstance(topographies, Topography):
        per_node = [[topographies]] * n_theta0
    elif len(topographies) and not isinstance(topographies[0], Topography):
        per_node = [list(t) for t in topographies]
        if len(per_node) != n_theta0:
            raise ValueError(
                f"topographies: {len(per_node)} sequences given, one per θ0 "
                f"node needed ({n_theta0})"
            )
    else:
        per_node = [list(topographies)] * n_theta0
    every = [t for row in per_node for t in row]
    if not all(row for row in per_node) or not all(isinstance(t, Topography) for t in every):
        raise ValueError(
            "topographies: give a Topography, a non-empty sequence of them, or "
            "one such sequence per θ0 node"
        )
    if len({t.xi_S for t in every}) != 1:
        raise ValueError("topographies: all realisations must share the small-bump height xi_S")
    if not isinstance(seed, int | np.integer) or isinstance(seed, bool):
        raise ValueError(f"seed = {seed!r}: give an integer (results must be reproducible)")
    nodes = theta0_nodes(n_theta0)
    random_q, random_psi = random_starts(n_theta0, n_samples, int(seed))
    if orientations is None:
        quats = random_q
    else:
        quats = np.asarray(orientations, dtype=float)
        if quats.shape != (n_theta0, n_samples, 4):
            raise ValueError(
                f"orientations has shape {quats.shape}; allowed: ({n_theta0}, {n_samples}, 4)"
            )
    if azimuths is None:
        psi0 = random_psi
    else:
        psi0 = np.asarray(azimuths, dtype=float)
        if psi0.shape != (n_theta0, n_samples):
            raise ValueError(f"azimuths has shape {psi0.shape}; allowed: ({n_theta0}, {n_samples})")
    args = [
        (pair, per_node[i], float(t0), quats[i], psi0[i], theta, rtol, atol)
        for i, t0 in enumerate(nodes)
    ]
    if executor is None:
        rows = [ensemble_row(*a) for a in args]
    else:
        futures = [executor.submit(ensemble_row, *a) for a in args]
        rows = [f.result() for f in futures]
    xi = np.stack([r[0] for r in rows])
    psi = np.stack([r[1] for r in rows])
    samples = pd.DataFrame(
        [
            (
                float(nodes[i]),
                k,
                float(psi0[i, k]),
                *quats[i, k],
                k % len(per_node[i]),
                *rows[i][2][k],
            )
            for i in range(n_theta0)
            for k in range(n_samples)
        ],
        columns=list(SAMPLE_COLUMNS),
    )
    plane = Ensemble(
        theta=theta, theta0=nodes, beta0=np.zeros(n_samples), xi=xi, xi_S=every[0].xi_S, cells=True
    )
    return Ensemble3D(plane=plane, azimuth=psi, samples=samples)
