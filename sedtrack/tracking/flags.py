"""Quality bit flags of the tracks and pair tables (0 = good); see :mod:`sedtrack.tracking`."""

from __future__ import annotations

from enum import IntFlag


class Quality(IntFlag):
    """Why a row should be read with care.  Several bits may be set at once."""

    MISSING = 1        #: sphere not found in this frame: position NaN
    BORDER = 2         #: disc cut by the image border (leaving the field)
    OCCLUDED = 4       #: too little rim visible (hidden behind the other sphere): NaN
    CONTACT = 8        #: image touches or overlaps the other sphere's (jointly fitted)
    RADIUS = 16        #: fitted radius differs from the hint by more than 5 %
    FIT = 32           #: edge fit did not converge or leaves much of its band unexplained
    IDENTITY = 64      #: identity assignment ambiguous in this frame
    MARKER = 128       #: marker angle not measurable (no marker contrast, occluded)
    PLANE = 256        #: plane of motion more than 10 degrees off the side view
    SYNC = 512         #: no top-view sample within one frame of this instant
    DEPTH = 1024       #: y unavailable: NaN; theta, gap in the run's plane of motion
    HIDING = 2048      #: another sphere is hidden behind this one, which may bias it


def describe(bits: int) -> str:
    """Names of the flags set in ``bits``, e.g. ``"BORDER|CONTACT"``; "" for 0."""
    return "|".join(f.name for f in Quality if bits & f)
