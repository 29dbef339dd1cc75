"""Tracking: both spheres' centres, gap and rotations from side and top video (paper §3).

Pipeline, one DataFrame or frozen dataclass per arrow (docs/architecture.md):

- :mod:`~sedtrack.tracking.video` reads any video OpenCV decodes, or a folder of
  images, with the container's timestamps, optionally split into fields;
- :func:`~sedtrack.tracking.locate.locate` finds the discs in one grey frame and fits
  their rims to a hundredth of a pixel (:mod:`~sedtrack.tracking.edgefit`, exact
  pixel coverage of the edge), touching and overlapping discs jointly;
- :mod:`~sedtrack.tracking.pipeline` follows them through a video (a fast re-fit from
  the predicted circles, with the previous frame's depth order and, for shaded
  spheres, its shading held; a whole-frame search when that fails), keeping
  identities by motion and appearance (:mod:`~sedtrack.tracking.identity`) and
  measuring the marker angles (:mod:`~sedtrack.tracking.rotation`);
- :mod:`~sedtrack.tracking.fuse` synchronises the cameras from x, names each top-view
  disc from the side view (:mod:`~sedtrack.tracking.crossview`), and builds the pair
  table (schema.PAIR); :mod:`~sedtrack.tracking.run` does a whole experiment folder
  (``sedtrack track``), :mod:`~sedtrack.tracking.overlay` the annotated video.

This package imports neither :mod:`sedtrack.model` nor the renderer: a measurement must not
lean on the model it tests, nor on the code that drew its test frames.

Quality flags
-------------
The ``quality`` column of the tracks and pair tables is a sum of bits
(:class:`~sedtrack.files.quality.Quality`); 0 means nothing to report.  A pair row
carries the bits of both spheres' side rows and the top rows it used.

====  ==========  ===========================================================
bit   name        meaning
====  ==========  ===========================================================
1     MISSING     sphere not found in this frame; position NaN
2     BORDER      disc cut by the image border (leaving the field); fitted
                  from the visible rim
4     OCCLUDED    less than 35 % of the rim visible, or only a crescent
                  narrower than 2 px beside the sphere in front; position NaN
8     CONTACT     image touches or overlaps the other sphere's; both fitted
                  jointly (accurate: see tests/tracking/test_locate.py)
16    RADIUS      fitted radius more than 5 % from the hint (radius x scale):
                  the hint, the scale or the detection is wrong
32    FIT         edge fit not converged (last step > 0.01 px), or its band
                  badly explained (truncated residual RMS > half the threshold)
64    IDENTITY    two assignments of discs to spheres nearly as likely
128   MARKER      marker angle not measurable in this frame
256   PLANE       plane of motion more than 10 degrees off the side view:
                  rotation angles are then not about its normal
512   SYNC        no top-view sample within one frame of this instant
1024  DEPTH       y unavailable (no top view, or hidden there): y NaN, theta
                  and gap computed as if the pair lay in the run's plane of
                  motion (the side view's without a top view; see fuse)
2048  HIDING      the other sphere is hidden behind this one; its sliver may
                  bias this centre by up to half their separation
====  ==========  ===========================================================
"""

from sedtrack.files.quality import Quality, describe
from sedtrack.tracking.locate import locate, refine

__all__ = ["Quality", "describe", "locate", "refine"]
