"""Estimators of roughness (eq. 3.1) and nominal separation (eq. 3.2) from inverted falls.

Modules
-------
formulas
    The paper's closed forms (3.1) and (3.2), their domains, uncertainty propagation and
    the leading-order bias of (3.1).
falls
    Fall laws (lubrication, Brenner 1961, leading-order and exact two-sphere L(ξ)),
    tabulated for fast evaluation, and synthetic falls made with them.
tracks
    (3.1) and (3.2) on measured tracks: crossing times with their uncertainty.
fits
    Whole-track lmfit estimators with t0 given and the rate as a nuisance.
workflow
    One call per estimate (flag filtering, every method), shared by the commands and the
    batch steps.
results
    An outcome printed and written (``roughness.json``, ``separation.json``).
study
    The bias and cost study behind ``reports/accuracy/estimators.md``.
"""

from sedtrack.estimators.formulas import (
    Estimate,
    lubrication_bias,
    roughness_from_fall_times,
    separation_from_times,
)

__all__ = [
    "Estimate",
    "lubrication_bias",
    "roughness_from_fall_times",
    "separation_from_times",
]
