"""Quality bit flags of the tracks and pair tables (0 = good), and which rows they spoil.

The bits are set by tracking (their meaning in full: :mod:`sedtrack.tracking`); the
estimators, the fits and the reports read a pair table's rows through :func:`usable`.
"""

from __future__ import annotations

from enum import IntFlag

import numpy as np
import pandas as pd


class Quality(IntFlag):
    """Why a row should be read with care.  Several bits may be set at once."""

    MISSING = 1  #: sphere not found in this frame: position NaN
    BORDER = 2  #: disc cut by the image border (leaving the field)
    OCCLUDED = 4  #: too little rim visible (hidden behind the other sphere): NaN
    CONTACT = 8  #: image touches or overlaps the other sphere's (jointly fitted)
    RADIUS = 16  #: fitted radius differs from the hint by more than 5 %
    FIT = 32  #: edge fit did not converge or leaves much of its band unexplained
    IDENTITY = 64  #: identity assignment ambiguous in this frame
    MARKER = 128  #: marker angle not measurable (no marker contrast, occluded)
    PLANE = 256  #: plane of motion more than 10 degrees off the side view
    SYNC = 512  #: no top-view sample within one frame of this instant
    DEPTH = 1024  #: y unavailable: NaN; theta, gap in the run's plane of motion
    HIDING = 2048  #: another sphere is hidden behind this one, which may bias it


def describe(bits: int) -> str:
    """Names of the flags set in ``bits``, e.g. ``"BORDER|CONTACT"``; "" for 0."""
    return "|".join(f.name for f in Quality if bits & f)


#: Quality flags that make a row's ξ and θ unusable: no position, a cut or hidden
#: disc, a failed fit, or uncertain identities.  PLANE (a plane of motion off the side
#: view) is not one: θ and ξ are 3-D (tracking.fuse); it spoils only φ
#: (:data:`PHI_UNUSABLE`).  CONTACT (discs touching in the image) is kept: it is where
#: contact is measured.
XI_UNUSABLE = Quality.MISSING | Quality.BORDER | Quality.OCCLUDED | Quality.FIT | Quality.IDENTITY

#: Flags that spoil the rotation angles but not the centres: a marker not seen, or a plane
#: of motion too far off the side view for its angle to be the rotation about its normal.
PHI_UNUSABLE = Quality.MARKER | Quality.PLANE


def usable(pair: pd.DataFrame, col: str) -> np.ndarray:
    """Rows whose ``col`` is usable: no :data:`XI_UNUSABLE` flag (nor PHI_UNUSABLE for φ)."""
    bad = int(XI_UNUSABLE | (PHI_UNUSABLE if col.startswith("phi") else 0))
    return (pair["quality"].to_numpy() & bad) == 0
