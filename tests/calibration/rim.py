"""Rim points of a bright sphere image on a dark background, for the tests.

In production the 2-D fit of sedtrack.tracking supplies the edge points; here a plain
stand-in: the outline where the image crosses the level halfway between the background
and the sphere's plateau, found along rays from the blob's centroid (bilinear profiles,
sampled every 0.05 px) at ``n`` angles.  With exact pixel coverage the half-level crossing
of a straight edge errs by at most ±0.1 px and alternates in sign with the edge's phase
in the pixel, so it does not bias a fitted radius.
"""

import numpy as np
from scipy.ndimage import map_coordinates


def rim_points(image: np.ndarray, background: float, level: float, n: int = 720):
    """(columns, rows) of ``n`` rim points (module doc)."""
    img = image.astype(float)
    half = 0.5 * (background + level)
    rows, cols = np.nonzero(img > half)
    c0, r0 = cols.mean(), rows.mean()
    reach = 1.5 * np.hypot(cols - c0, rows - r0).max()
    s = np.arange(0.0, reach, 0.05)
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False)
    out_c, out_r = [], []
    for a in angles:
        pc, pr = c0 + s * np.cos(a), r0 + s * np.sin(a)
        prof = map_coordinates(img, [pr, pc], order=1, mode="nearest")
        below = np.nonzero(prof < half)[0]
        if len(below) == 0 or below[0] == 0:
            continue
        k = below[0]
        f = (prof[k - 1] - half) / (prof[k - 1] - prof[k])
        out_c.append(pc[k - 1] + f * (pc[k] - pc[k - 1]))
        out_r.append(pr[k - 1] + f * (pr[k] - pr[k - 1]))
    return np.array(out_c), np.array(out_r)
