"""Ensemble averages of the separation, eq. (5.1), and the distribution behind them.

    ⟨ξ(θ)⟩ = ∫_0^θ ∫_{−ΦL}^0 ξ(θ; β0, θ0) dβ0 sinθ0 cosθ0 dθ0 / (ΦL sin²θ / 2)      (5.1)

β0 is uniform on [−ΦL, 0] and θ0 has the weight sinθ0 cosθ0 (first contacts of spheres
placed at random far apart).  With u = sin²θ0 the weight is du/2, uniform, so the
quadrature is the midpoint rule in u on [0, 1) (``n_theta0`` nodes) times the midpoint
rule in β0 (``n_beta0`` nodes): every interaction carries the same weight, and one set
of interactions serves every θ.  At a given θ the u-cells below U = sin²θ count fully;
the cell containing U counts with the fraction of it below U when its node θ0 ≤ θ (else
not at all: ξ(θ) does not exist before first contact), and the normalisation
ΦL sin²θ/2 of eq. (5.1) becomes the sum of the weights used (exact for the weight; the
truncation error is at most half a u-cell).  Interactions start at first
contact (:func:`sedtrack.model.contact.simulate`) and ξ(θ) is read off the path by linear
interpolation in θ.

Any ``concurrent.futures.Executor`` may carry the work: one task per θ0 node (all its
β0), results collected in submission order and reduced in one fixed order, so every
executor gives bit-identical averages.
"""

from __future__ import annotations

import math
from concurrent.futures import as_completed
from dataclasses import dataclass

import numpy as np

from ..contact import ContactParams, simulate
from .fast_ensemble import BLOCKS, fast_rows

#: Solver tolerances of the reference path (those of the contact model's defaults).
REFERENCE = {"rtol": 1e-8, "atol": 1e-11}
#: Looser tolerances of the reference path (compared in reports/accuracy/ensembles.md).
FAST = {"rtol": 1e-5, "atol": 1e-8}
#: Ensemble methods: one solve_ivp run per interaction, or the batched fast path.
METHODS = ("reference", "fast")
#: Relative tolerance for "ξ sits on the small bumps" (the contact model sets ξ = ξS).
ON_SMALL = 1e-12
#: The contact model locates θ = π/2 to rounding; a path ending this close counts as
#: reaching it (its last ξ is ξ(π/2)).
END_SLACK = 1e-9


def _check_count(name: str, value: object) -> int:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or not (1 <= value <= 100_000)
    ):
        raise ValueError(
            f"{name} = {value!r} is outside the allowed range: an integer in [1, 100000]"
        )
    return int(value)


def _check_theta(theta) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(theta, dtype=float))
    if arr.ndim != 1 or arr.size == 0 or not np.all((arr > 0.0) & (arr <= math.pi / 2)):
        raise ValueError(f"theta = {theta!r} is outside the allowed range (0, pi/2] (rad)")
    return arr


def _check_params(params: object) -> ContactParams:
    if not isinstance(params, ContactParams) or not params.has_large:
        raise ValueError(
            f"params = {params!r}: eq. (5.1) needs ContactParams with large bumps (xi_L, phi_L)"
        )
    return params


def theta0_nodes(n_theta0: int) -> np.ndarray:
    """Midpoints in u = sin²θ0 on [0, 1): θ0 nodes of equal weight sinθ0 cosθ0 dθ0."""
    u = (np.arange(n_theta0) + 0.5) / n_theta0
    return np.arcsin(np.sqrt(u))


def beta0_nodes(phi_L: float, n_beta0: int) -> np.ndarray:
    """Midpoints of [−ΦL, 0]."""
    return -phi_L * (np.arange(n_beta0) + 0.5) / n_beta0


def separation_at(path, theta0: float, theta: np.ndarray) -> np.ndarray:
    """ξ at each θ from one interaction's path (NaN before θ0 and after the path)."""
    th, xi = path["theta"].to_numpy(), path["xi"].to_numpy()
    if np.any(np.diff(th) < 0.0):
        raise RuntimeError(
            f"theta is not monotone along the interaction from theta0 = "
            f"{theta0:g}; cannot read xi(theta)"
        )
    right = xi[-1] if th[-1] >= math.pi / 2 - END_SLACK else math.nan
    out = np.interp(np.minimum(theta, th[-1]), th, xi, left=math.nan)
    out = np.where(theta > th[-1], right, out)
    return np.where(theta < theta0, math.nan, out)


def interaction(
    params: ContactParams,
    theta0: float,
    beta0: float,
    rtol: float,
    atol: float,
    record: bool = False,
):
    """One first contact (:func:`sedtrack.model.contact.simulate`); a failure names its angles.

    Only ξ(θ) is read, so by default the path is the contact model's ``record=False``
    one (``T, theta, xi`` at the same output points, bit-identical to the full path's).
    """
    try:
        return simulate(params, theta0, beta0, rtol=rtol, atol=atol, record=record)
    except RuntimeError as err:
        raise RuntimeError(f"interaction theta0 = {theta0!r}, beta0 = {beta0!r}: {err}") from err


def interaction_row(
    params: ContactParams,
    theta0: float,
    betas: np.ndarray,
    theta: np.ndarray,
    rtol: float,
    atol: float,
    record: bool = False,
) -> np.ndarray:
    """ξ(θ; β0, θ0) for one θ0 and every β0, shape (len(betas), len(theta)) (one task).

    ``record`` is passed to :func:`interaction` (the full path gives identical values).
    """
    return np.array(
        [
            separation_at(
                interaction(params, theta0, float(b), rtol, atol, record).path, theta0, theta
            )
            for b in betas
        ]
    )


def fast_block(
    params: ContactParams,
    theta0: np.ndarray,
    betas: np.ndarray,
    theta: np.ndarray,
    rtol: float,
    atol: float,
) -> tuple[np.ndarray, np.ndarray]:
    """ξ(θ; β0, θ0) of :func:`~sedtrack.model.encounter.fast_ensemble.fast_rows` (one task).

    The interactions the fast path cannot follow in θ (NaN rows with sequence None
    there) are computed by the reference path, :func:`interaction` at ``rtol``,
    ``atol``.  Returns ``(xi, by_reference)``, the second a boolean mask of shape
    (len(theta0), len(betas)) naming them.
    """
    xi, seqs = fast_rows(params, theta0, betas, theta)
    by_reference = np.array([s is None for s in seqs]).reshape(xi.shape[:2])
    for i, j in zip(*np.nonzero(by_reference), strict=True):
        t0 = float(theta0[i])
        path = interaction(params, t0, float(betas[j]), rtol, atol).path
        xi[i, j] = separation_at(path, t0, theta)
    return xi, by_reference


@dataclass(frozen=True)
class Ensemble:
    """Interactions on the (θ0, β0) quadrature grid and their separations at each θ.

    Attributes
    ----------
    theta : ndarray (n_theta,)
    theta0, beta0 : ndarray
        Quadrature nodes (rad); every (θ0, β0) pair has the same weight.
    cells : bool
        ``theta0`` are the midpoints of equal cells in u = sin²θ0 (:func:`theta0_nodes`),
        so the cell containing sin²θ can be weighted by its part below θ; False for
        nodes given by hand (then every node with θ0 ≤ θ counts fully).
    xi : ndarray (n_theta0, n_beta0, n_theta)
        ξ(θ; β0, θ0), NaN for θ < θ0.
    xi_S : float or None
        Height of the small bumps (the point mass of the distribution).
    by_reference : ndarray (n_theta0, n_beta0) of bool or None
        With ``method="fast"``: the interactions computed by the reference path because
        the fast path cannot follow them in θ (:func:`fast_block`); None otherwise.
    """

    theta: np.ndarray
    theta0: np.ndarray
    beta0: np.ndarray
    xi: np.ndarray
    xi_S: float | None
    cells: bool = True
    by_reference: np.ndarray | None = None

    def weights(self) -> np.ndarray:
        """Weight of each θ0 node at each θ, shape (n_theta0, n_theta) (module docstring)."""
        started = self.theta0[:, None] <= self.theta[None, :]
        if not self.cells:
            return started.astype(float)
        n = self.theta0.size
        below = np.sin(self.theta)[None, :] ** 2 * n - np.arange(n)[:, None]
        return np.where(started, np.clip(below, 0.0, 1.0), 0.0)

    @property
    def mean(self) -> np.ndarray:
        """⟨ξ(θ)⟩ of eq. (5.1) at every θ (NaN where no θ0 node is ≤ θ)."""
        w = self.weights()
        if np.any(np.isnan(self.xi) & (w > 0)[:, None, :]):
            raise RuntimeError("an interaction stopped before theta = pi/2 (NaN in xi)")
        rows = np.where(w > 0, np.nansum(self.xi, axis=1), 0.0)  # (n_theta0, n_theta)
        total = np.sum(w * rows, axis=0)
        norm = np.sum(w, axis=0) * self.beta0.size
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(norm > 0, total / norm, math.nan)

    def mean_fixed(self, i_theta0: int) -> np.ndarray:
        """⟨ξ(θ)⟩ over β0 alone for the θ0 node ``i_theta0`` (figure 15's solid curves)."""
        row = self.xi[i_theta0]
        started = self.theta0[i_theta0] <= self.theta
        return np.where(started, row.sum(axis=0, where=started[None, :]) / row.shape[0], math.nan)

    def distribution(self, i_theta: int) -> tuple[np.ndarray, np.ndarray, float]:
        """Distribution of ξ at ``theta[i_theta]``: samples, weights and the point mass.

        Returns ``(xi, w, p_S)``: the samples off the small bumps with their weights and
        the total weight ``p_S`` of those sitting at ξS (weights sum to 1 with ``p_S``).
        """
        node_w = self.weights()[:, i_theta]
        use = node_w > 0
        if not np.any(use):
            return np.empty(0), np.empty(0), math.nan
        x = self.xi[use, :, i_theta].ravel()
        w = np.repeat(node_w[use] / (node_w.sum() * self.beta0.size), self.beta0.size)
        on = (
            np.abs(x - self.xi_S) <= ON_SMALL * self.xi_S
            if self.xi_S is not None
            else np.zeros(x.size, bool)
        )
        return x[~on], w[~on], float(w[on].sum())


def sample_separations(
    params: ContactParams,
    theta,
    n_theta0: int = 32,
    n_beta0: int = 32,
    executor=None,
    rtol: float = REFERENCE["rtol"],
    atol: float = REFERENCE["atol"],
    theta0=None,
    method: str = "reference",
    on_task=None,
) -> Ensemble:
    """Run the (θ0, β0) ensemble; ``theta0`` overrides the nodes (fixed-θ0 averages).

    ``on_task(done, total)``, when given, is called as each task finishes (for progress).

    ``method="fast"`` integrates the interactions together
    (:mod:`sedtrack.model.encounter.fast_ensemble`,
    :data:`~sedtrack.model.encounter.fast_ensemble.BLOCKS` tasks of θ0 rows; ``rtol``, ``atol``
    apply only to the interactions it cannot follow in θ, :func:`fast_block`, named in
    the result's ``by_reference``); ``"reference"`` runs one
    :func:`sedtrack.model.contact.simulate` per interaction (one task per θ0 node).
    """
    if method not in METHODS:
        raise ValueError(f"method = {method!r}; allowed: {', '.join(METHODS)}")
    params = _check_params(params)
    theta = _check_theta(theta)
    n_beta0 = _check_count("n_beta0", n_beta0)
    if theta0 is None:
        nodes = theta0_nodes(_check_count("n_theta0", n_theta0))
    else:
        nodes = np.atleast_1d(np.asarray(theta0, dtype=float))
        if nodes.ndim != 1 or not np.all((nodes > 0.0) & (nodes < math.pi / 2)):
            raise ValueError(f"theta0 = {theta0!r} is outside the allowed range (0, pi/2)")
    betas = beta0_nodes(params.phi_L, n_beta0)
    if method == "fast":
        task = fast_block
        args = [
            (params, block, betas, theta, rtol, atol)
            for block in np.array_split(nodes, min(BLOCKS, nodes.size))
        ]
    else:
        task = interaction_row
        args = [(params, float(t0), betas, theta, rtol, atol) for t0 in nodes]
    if executor is None:
        rows = []
        for a in args:
            rows.append(task(*a))
            if on_task is not None:
                on_task(len(rows), len(args))
    else:
        futures = [executor.submit(task, *a) for a in args]
        if on_task is not None:
            for done, _ in enumerate(as_completed(futures), 1):
                on_task(done, len(args))
        rows = [f.result() for f in futures]
    if method == "fast":
        xi = np.concatenate([r[0] for r in rows])
        by_reference = np.concatenate([r[1] for r in rows])
    else:
        xi, by_reference = np.stack(rows), None
    return Ensemble(
        theta=theta,
        theta0=nodes,
        beta0=betas,
        xi=xi,
        xi_S=params.xi_S,
        cells=theta0 is None,
        by_reference=by_reference,
    )


def average_separation(
    params: ContactParams,
    theta,
    n_theta0: int = 32,
    n_beta0: int = 32,
    executor=None,
    rtol: float = REFERENCE["rtol"],
    atol: float = REFERENCE["atol"],
    method: str = "reference",
) -> Ensemble:
    """⟨ξ(θ)⟩ of eq. (5.1) with its distribution; read ``.mean`` and ``.distribution``.

    Parameters
    ----------
    params : ContactParams
        Must have large bumps (β0 ranges over their spacing ΦL).
    theta : float or array_like
        Angles (rad) in (0, π/2] at which to average; one ensemble serves them all.
    n_theta0, n_beta0 : int
        Quadrature nodes in u = sin²θ0 and in β0.
    executor : concurrent.futures.Executor, optional
        Carries one task per θ0 node; serial in this process when omitted.
    rtol, atol : float
        Tolerances of every interaction (:data:`REFERENCE` by default, :data:`FAST`).
    method : {"reference", "fast"}
        One ``simulate`` per interaction, or all integrated together
        (:mod:`sedtrack.model.encounter.fast_ensemble`; needs small bumps; tolerances apply
        only to the interactions it computes by the reference path, :func:`fast_block`).
    """
    return sample_separations(params, theta, n_theta0, n_beta0, executor, rtol, atol, method=method)
