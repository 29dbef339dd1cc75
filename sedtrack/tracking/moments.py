"""A sphere's image measured by its contrast against a per-pixel background.

Where the background is known pixel by pixel (:mod:`~sedtrack.tracking.background`),
the departure ``dev = polarity (frame - level)`` (grey levels) is the sphere's image
alone, plus noise.  Its zeroth moment over a window around the sphere is the image's
area times its step ``C`` over the background, whatever the blur (a blur conserves the
integral), and its first moment is the centre:

* centre: ``sum(w x) / sum(w)``, ``w = dev`` where ``dev`` exceeds :data:`Z_WEIGHT`
  noise (the noise of the rest would pull the centre to the window's), the window
  re-centred :data:`ITERATIONS` times;
* step ``C``: the median of ``dev`` within half the radius of the centre (a specular
  highlight on a few pixels does not move a median);
* area-equivalent radius: ``r = sqrt(A s / pi)``, ``A = sum(dev) / C`` over the window
  (image pixels), ``s`` the rows' height over the columns' (a sphere's image whose
  width is ``s`` times its height in image rows has the column semi-axis ``r``).

This is the measurement of a small sphere (a few pixels across, where the edge model
of :mod:`~sedtrack.tracking.edgefit` has too few rim pixels to converge on real
footage: compression, highlights) and the check of the edge fit for a larger one
(:func:`sedtrack.tracking.locate.find_discs`).  Its error is the noise over the window
(``sigma sqrt(N) / C`` in the area) and the background's own error; it is unbiased
for a disc of uniform step.
"""

from __future__ import annotations

import numpy as np

#: A pixel enters the centroid's weights where its departure exceeds this many noise SDs.
Z_WEIGHT = 2.0
#: The window's radius: this many radii plus :data:`MARGIN` px (a blur of 2 px and the
#: starting circle's error fit inside).
WINDOW, MARGIN = 1.5, 4.0
#: Re-centring passes of the window.
ITERATIONS = 3


def measure(dev: np.ndarray, noise: np.ndarray, x: float, y: float, r: float, spacing: float):
    """Centre (x column, y image row), area-equivalent radius (column px) and step (grey
    levels) of the sphere image near the circle (x, y, r) in the departure map ``dev``
    (grey levels, the spheres' side positive; ``noise`` per pixel, the same shape), or
    None when its window holds no departure beyond the noise.  ``spacing``: the rows'
    height over the columns' (the pixel height times the image aspect)."""
    h, w = dev.shape
    r = max(float(r), 1.0)
    step = 0.0
    for _ in range(ITERATIONS):
        half = WINDOW * r + MARGIN
        c0, c1 = max(int(x - half), 0), min(int(x + half) + 2, w)
        r0, r1 = max(int(y - half / spacing), 0), min(int(y + half / spacing) + 2, h)
        if c1 - c0 < 2 or r1 - r0 < 2:
            return None
        d = dev[r0:r1, c0:c1]
        yy, xx = np.mgrid[r0:r1, c0:c1]
        dist = np.hypot(xx - x, (yy - y) * spacing)
        inside = dist < half
        wts = np.where(inside & (d > Z_WEIGHT * noise[r0:r1, c0:c1]), d, 0.0)
        total = float(wts.sum())
        if not total > 0:
            return None
        x, y = float((wts * xx).sum() / total), float((wts * yy).sum() / total)
        dist = np.hypot(xx - x, (yy - y) * spacing)
        core = dist < max(0.5 * r, 1.0)
        step = float(np.median(d[core])) if core.any() else 0.0
        if not step > 0:
            return None
        area = float(d[dist < half].sum()) / step
        if not area > 0:
            return None
        r = float(np.sqrt(area * spacing / np.pi))
    return x, y, r, step
