"""The combination of colour channels that shows the spheres best against the noise.

A dark red bead on a grey wall (water_tank_handheld) differs from the wall by 106,
128 and 56 grey levels in blue, green and red, and the luma weighs green 0.59: the
best single channel is not the luma, and the best combination is neither.  For
spheres whose colour differs from the background's by the vector ``delta`` (per
channel, grey levels) under noise of covariance ``S`` (channels x channels), the
linear combination ``w . pixel`` with the largest contrast-to-noise ratio is Fisher's
discriminant, ``w`` proportional to ``S^-1 delta`` (:func:`weights`); its ratio is
``sqrt(delta . S^-1 delta)``, which the luma's ``(l . delta) / sqrt(l . S l)`` never
exceeds (Cauchy-Schwarz in the metric ``S``).  The weights are scaled to sum to 1 (a
grey background keeps its grey level) when their sum is well away from 0, else to
unit absolute sum.

:func:`best` keeps only combinations that show a grey background grey (weights summing
to more than half their absolute sum, so the background stays positive and its
exposure measurable) and the spheres on the side of their polarity: Fisher's where
it does, else the best single channel or the luma.
"""

from __future__ import annotations

import numpy as np

#: The luma's weights (blue, green, red), as ``cv2.COLOR_BGR2GRAY``.
LUMA = (0.114, 0.587, 0.299)


def weights(delta: np.ndarray, residuals: np.ndarray) -> tuple[float, float, float]:
    """Fisher's weights (blue, green, red) for the contrast ``delta`` (3,) against noise
    sampled as ``residuals`` (N, 3), frame minus background at background pixels.

    The noise covariance is the residuals' (a small ridge, 1e-6 of its trace, keeps it
    invertible where channels are copies of each other)."""
    delta = np.asarray(delta, dtype=float)
    cov = np.cov(np.asarray(residuals, dtype=float), rowvar=False)
    cov = cov + np.eye(3) * 1e-6 * max(np.trace(cov), 1e-12)
    w = np.linalg.solve(cov, delta)
    total = w.sum()
    scale = total if abs(total) > 0.25 * np.abs(w).sum() else np.abs(w).sum()
    w = w / scale
    return tuple(float(v) for v in w)


def contrast_to_noise(w, delta: np.ndarray, residuals: np.ndarray) -> float:
    """The contrast over the noise standard deviation of the combination ``w``."""
    w = np.asarray(w, dtype=float)
    cov = np.cov(np.asarray(residuals, dtype=float), rowvar=False)
    return float(abs(w @ delta) / np.sqrt(max(w @ cov @ w, 1e-12)))


def best(delta: np.ndarray, residuals: np.ndarray, polarity: int) -> tuple[float, float, float]:
    """The combination with the largest contrast-to-noise ratio among the luma, each
    single channel and Fisher's (:func:`weights`, when it sums to more than half its
    absolute sum), keeping the spheres ``polarity`` (-1 dark, +1 bright) side up."""
    options = [LUMA, (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
    fisher = np.asarray(weights(delta, residuals))
    if fisher.sum() > 0.5 * np.abs(fisher).sum():
        options.append(tuple(float(v) for v in fisher))
    delta = np.asarray(delta, dtype=float)
    kept = [w for w in options if polarity * float(np.dot(w, delta)) > 0] or [LUMA]
    return max(kept, key=lambda w: contrast_to_noise(w, delta, residuals))
