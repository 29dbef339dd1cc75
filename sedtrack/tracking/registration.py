"""Camera shake: each frame registered to the background by a translation.

A handheld camera moves the whole scene by tens of pixels from frame to frame
(water_tank_handheld in tests/tracking/test_real_footage.py: about 60 px).  The shift
of a frame against the background is found by phase correlation
(``cv2.phaseCorrelate``, Hanning-windowed) to a pixel or so, then refined by ECC
(``cv2.findTransformECC``, a translation), both on frames halved in size: phase
correlation alone reaches a fraction of a pixel on a textured image, ECC refines it
far further, and halving the frames cuts ECC's cost for a precision still far under
the 1 px a 4-px sphere is measured to.  The
background is moved onto the frame rather than the frame onto the background, so that
every measured position stays in the frame's own pixels.
A translation is the model: rotation, zoom and parallax between near and far objects
remain, and show as a larger temporal noise of the registered background where they
act (:mod:`~sedtrack.tracking.background`), which is where they count for little.
"""

from __future__ import annotations

import cv2
import numpy as np

#: Phase correlation on frames reduced by this factor in each direction.
REDUCE = 2


def _reduced(img: np.ndarray) -> np.ndarray:
    img = np.asarray(img, dtype=np.float32)
    h, w = img.shape
    return cv2.resize(img, (w // REDUCE, h // REDUCE), interpolation=cv2.INTER_AREA)


#: ECC's iterations and the step (half-size px) that ends them.
ECC_ITERATIONS, ECC_EPS = 30, 1e-3


class Registrar:
    """Shifts of frames against one reference image (column, row, px).

    ``shift(frame)`` is the (dx, dy) that moves ``frame`` onto the reference: a point
    at (x, y) in the reference sits at (x - dx, y - dy) in the frame.
    """

    def __init__(self, reference: np.ndarray):
        self.reference = _reduced(reference)
        self.window = cv2.createHanningWindow(self.reference.shape[::-1], cv2.CV_32F)

    def shift(self, frame: np.ndarray, refine: bool = True) -> tuple[float, float]:
        """The shift of ``frame``; phase correlation alone when not ``refine``."""
        small = _reduced(frame)
        (dx, dy), _ = cv2.phaseCorrelate(small, self.reference, self.window)
        if not refine:
            return float(dx * REDUCE), float(dy * REDUCE)
        warp = np.float32([[1.0, 0.0, -dx], [0.0, 1.0, -dy]])
        try:
            _, warp = cv2.findTransformECC(
                self.reference,
                small,
                warp,
                cv2.MOTION_TRANSLATION,
                (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, ECC_ITERATIONS, ECC_EPS),
                None,
                3,
            )
            dx, dy = -float(warp[0, 2]), -float(warp[1, 2])
        except cv2.error:  # ECC did not converge (a frame without texture): keep the first
            pass
        return float(dx * REDUCE), float(dy * REDUCE)


def move(img: np.ndarray, dx: float, dy: float, fill: float | None = None) -> np.ndarray:
    """``img`` (grey or colour) moved by (dx, dy) px (bilinear); the border is
    repeated, or ``fill``."""
    m = np.float32([[1.0, 0.0, dx], [0.0, 1.0, dy]])
    h, w = img.shape[:2]
    if fill is None:
        return cv2.warpAffine(
            img, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
        )
    return cv2.warpAffine(
        img, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=fill
    )
