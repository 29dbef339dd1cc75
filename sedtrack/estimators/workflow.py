"""The two estimates as one call each, shared by ``sedtrack roughness``/``separation``
and the batch steps (``sedtrack run``), so both use the same methods and defaults.

Each takes a pair table (:data:`sedtrack.files.schema.PAIR`), keeps only the rows whose
quality flags leave the estimated column usable (:func:`sedtrack.reporting.pair.usable`:
no MISSING, BORDER, OCCLUDED, FIT or IDENTITY flag) and whose value is finite, and runs
the chosen estimators on them:

- :func:`roughness`: δ0/a of a sphere–plane fall from z1(t) — ``paper`` (eq. 3.1
  crossing times), ``lubrication`` and ``exact`` (whole-track fits with the law behind
  eq. 3.1 and Brenner's 1961 mobility);
- :func:`separation`: ξ0 of an inverted pair from ξ(t) — ``paper`` (eq. 3.2 at the levels
  ξ1, ξ2, default the paper's 0.05 and 0.10), ``leading`` (fit of the law behind eq. 3.2
  up to ξ2) and ``exact`` (fit with the exact two-sphere L(ξ), needs λ and γ).

The answer is the ``exact`` estimate; the others rest on the leading-order law behind
eqs. (3.1) and (3.2) and read several to tens of per cent off exact falls
(reports/accuracy/estimators.md), so they are references shown beside it (``role``),
each carrying the size of its model bias at its own estimate in its σ
(``sigma_model``, :func:`reference_bias`).  An estimator that refuses the track
(ValueError) is recorded with its reason instead of stopping the others.  The estimator
modules are imported when an estimate is made, so the command line can read the method
names without loading lmfit.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from sedtrack.estimators.formulas import Estimate
from sedtrack.estimators.methods import ROUGHNESS_METHODS, SEPARATION_METHODS, XI1, XI2
from sedtrack.estimators.results import failure_notes, format_estimate, rows_note
from sedtrack.files.quality import describe, usable


@dataclass(frozen=True)
class Outcome:
    """Estimates by method, the reasons of those that failed, and the rows used/dropped;
    ``print(outcome)`` shows one line per estimate with its 1σ split by source."""

    estimates: dict[str, Estimate]
    failed: dict[str, str]
    rows_used: int
    rows_dropped: int

    def record(self) -> dict:
        """What the result files keep besides the estimates: rows and failures."""
        return {
            "rows_used": self.rows_used,
            "rows_dropped": self.rows_dropped,
            "failed": dict(self.failed),
        }

    def __str__(self) -> str:
        lines = [format_estimate(e, None, e.quantity) for e in self.estimates.values()]
        return "\n".join([*lines, rows_note(self), *failure_notes(self)])


def usable_track(table: pd.DataFrame, col: str) -> tuple[np.ndarray, np.ndarray, int]:
    """(t, ``col``, rows dropped): the rows with usable flags and a finite value."""
    keep = usable(table, col) & np.isfinite(table[col].to_numpy(dtype=float))
    return (
        table["t"].to_numpy()[keep],
        table[col].to_numpy(dtype=float)[keep],
        int(keep.size - np.count_nonzero(keep)),
    )


def _run(
    jobs: Mapping[str, Callable[[], Estimate]],
    methods: Sequence[str],
    allowed: tuple[str, ...],
    table: pd.DataFrame,
    rows_used: int,
) -> tuple[dict[str, Estimate], dict[str, str]]:
    unknown = sorted(set(methods) - set(allowed))
    if unknown or not methods:
        raise ValueError(f"methods = {list(methods)!r}: choose from {', '.join(allowed)}")
    done, failed = {}, {}
    for name in allowed:
        if name in methods:
            try:
                done[name] = jobs[name]()
            except ValueError as err:
                failed[name] = str(err)
                if rows_used == 0:
                    flags = describe(int(np.bitwise_or.reduce(table["quality"].to_numpy())))
                    failed[name] += (
                        f" (no usable row: all {len(table)} dropped; flags seen: {flags or 'none'})"
                    )
    return done, failed


def roughness(
    table: pd.DataFrame,
    radius_m: float,
    t0: float,
    sigma_t0: float,
    methods: Sequence[str] = ROUGHNESS_METHODS,
    noise_m: float | None = None,
    u0_m_s: float | None = None,
    scale_sigma: float | None = None,
) -> Outcome:
    """δ0/a of a sphere–plane fall (eq. 3.1 and the whole-track fits) from a pair table.

    Parameters
    ----------
    table : DataFrame
        Pair table; its ``z1`` column (m) and ``quality`` flags are read.
    radius_m, t0, sigma_t0 : float
        Sphere radius (m), inversion instant and its 1σ (s).
    methods : sequence of str
        Subset of :data:`ROUGHNESS_METHODS`.
    noise_m, u0_m_s : float, optional
        Tracking noise of z1 (m; estimated when omitted) and a measured Stokes velocity
        (m/s; fixes it in the fits, free when omitted).
    scale_sigma : float, optional
        The camera scale's 1σ relative uncertainty: each estimate's ``sigma_scale`` is
        how far it moves when z1 is measured with a scale off by it (:func:`scale_shift`).
    """
    from sedtrack.estimators import falls, fits, formulas, tracks

    t, z, dropped = usable_track(table, "z1")
    jobs = {
        "paper": lambda: tracks.roughness_from_track(t, z, radius_m, t0, sigma_t0, noise_m),
        "lubrication": lambda: fits.fit_plane_fall(
            t, z, radius_m, t0, sigma_t0, falls.plane_lubrication(), noise_m, u0_m_s
        ),
        "exact": lambda: fits.fit_plane_fall(
            t, z, radius_m, t0, sigma_t0, falls.plane_brenner(), noise_m, u0_m_s
        ),
    }
    done, failed = _run(jobs, methods, ROUGHNESS_METHODS, table, int(t.size))

    def refit(law, x0, rate):  # the reference's own fit on an exact fall like the track
        times = t[t >= t0]
        fall = falls.plane_brenner().position(x0, rate * (times - t0), clip=True)
        return fits.fit_plane_fall(
            np.concatenate([t[t < t0], times]),
            np.concatenate([np.zeros(np.sum(t < t0)), -radius_m * (fall - x0)]),
            radius_m,
            t0,
            0.0,
            law,
            1e-9 * radius_m,
            u0_m_s,
        ).value

    if scale_sigma:
        scaled = table.assign(z1=table["z1"] * (1 + scale_sigma))
        done = scale_shift(
            done, roughness(scaled, radius_m, t0, sigma_t0, list(done), noise_m, u0_m_s)
        )
    done = reference_bias(
        done,
        {
            "paper": lambda e: formulas.bias_31(e.value, falls.plane_brenner()),
            "lubrication": lambda e: (
                refit(falls.plane_lubrication(), e.value, dict(e.details)["rate_per_s"]) / e.value
                - 1.0
            ),
        },
    )
    return Outcome(done, failed, int(t.size), dropped)


def scale_shift(done: dict[str, Estimate], scaled: Outcome) -> dict[str, Estimate]:
    """``done`` with each estimate's ``sigma_scale``: how far it moved in ``scaled``, the
    same estimators on the track re-scaled by the camera scale's 1σ."""
    return {
        name: replace(e, sigma_scale=abs(scaled.estimates[name].value - e.value))
        if name in scaled.estimates
        else e
        for name, e in done.items()
    }


def reference_bias(
    done: dict[str, Estimate], biases: Mapping[str, Callable[[Estimate], float]]
) -> dict[str, Estimate]:
    """``done`` with every estimate named in ``biases`` made a reference carrying its
    model bias: ``biases[name](estimate)`` is the estimator's relative bias on an exact
    fall at that estimate; its size times the value is ``sigma_model`` (and the bias is
    in the details, ``model_bias_rel``).  A bias that cannot be computed leaves
    ``sigma_model`` NaN: the estimate is a reference without a usable interval."""
    out = {}
    for name, e in done.items():
        if name not in biases:
            out[name] = e
            continue
        try:
            bias = float(biases[name](e))
        except (ValueError, ArithmeticError):
            bias = float("nan")
        out[name] = replace(
            e,
            role="reference",
            sigma_model=abs(bias) * e.value,
            details=e.details + (("model_bias_rel", bias),),
        )
    return out


def separation(
    table: pd.DataFrame,
    t0: float,
    sigma_t0: float,
    methods: Sequence[str] = SEPARATION_METHODS,
    xi1: float = XI1,
    xi2: float = XI2,
    noise: float | None = None,
    lam: float | None = None,
    gamma: float | None = None,
    scale_sigma: float | None = None,
) -> Outcome:
    """ξ0 of an inverted pair (eq. 3.2, corrected, and the whole-track fits) from a pair table.

    Parameters
    ----------
    table : DataFrame
        Pair table; its ``xi`` column and ``quality`` flags are read.
    t0, sigma_t0 : float
        Inversion instant and its 1σ (s).
    methods : sequence of str
        Subset of :data:`SEPARATION_METHODS`.
    xi1, xi2 : float
        Levels of eq. (3.2) (the paper's 0.05, 0.10); ξ2 also ends the leading-order fit.
    noise : float, optional
        Tracking noise of ξ (estimated when omitted).
    lam, gamma : float, optional
        λ = a2/a1 and γ = (ρ2 − ρ)/(ρ1 − ρ); without them ``exact`` fails with a reason.
    scale_sigma : float, optional
        The camera scale's 1σ relative uncertainty: a scale off by ε reads ξ as
        (2 + ξ)(1 + ε) − 2, and each estimate's ``sigma_scale`` is how far it moves so.
    """
    from sedtrack.estimators import falls, fits, formulas, tracks

    t, xi, dropped = usable_track(table, "xi")

    def exact() -> Estimate:
        if lam is None or gamma is None or not (np.isfinite(lam) and np.isfinite(gamma)):
            raise ValueError(
                f"the exact law needs finite lam and gamma, got lam = {lam!r}, "
                f"gamma = {gamma!r} (experiment.toml, or --lam/--gamma)"
            )
        return fits.fit_pair_fall(t, xi, t0, sigma_t0, falls.pair_exact(lam, gamma), noise)

    jobs = {
        "paper": lambda: tracks.separation_from_track(t, xi, t0, sigma_t0, xi1, xi2, noise),
        "leading": lambda: fits.fit_pair_fall(
            t, xi, t0, sigma_t0, falls.pair_leading_order(), noise, xi_max=xi2
        ),
        "exact": exact,
    }
    done, failed = _run(jobs, methods, SEPARATION_METHODS, table, int(t.size))
    if scale_sigma:
        scaled = table.assign(xi=(2 + table["xi"]) * (1 + scale_sigma) - 2)
        done = scale_shift(
            done, separation(scaled, t0, sigma_t0, list(done), xi1, xi2, noise, lam, gamma)
        )
    known = lam is not None and gamma is not None and np.isfinite(lam) and np.isfinite(gamma)

    def leading(e):  # the leading-order fit on an exact fall like the track
        times = t[t >= t0]
        law = falls.pair_exact(lam, gamma)
        xi_exact = law.position(e.value, dict(e.details)["rate_per_s"] * (times - t0), clip=True)
        before = np.full(int(np.sum(t < t0)), e.value)
        got = fits.fit_pair_fall(
            t,
            np.concatenate([before, xi_exact]),
            t0,
            0.0,
            falls.pair_leading_order(),
            1e-9,
            xi_max=xi2,
        )
        return got.value / e.value - 1.0

    def unknown(e):
        raise ValueError("λ and γ unknown: no exact law to measure the bias against")

    done = reference_bias(
        done,
        {
            "paper": (lambda e: formulas.bias_32(e.value, falls.pair_exact(lam, gamma), xi1, xi2))
            if known
            else unknown,
            "leading": leading if known else unknown,
        },
    )
    return Outcome(done, failed, int(t.size), dropped)
