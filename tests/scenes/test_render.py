"""The renderer's edges are exact: area, centroid and edge profile against analysis."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from sedtrack.scenes.render import Camera, Disc, Surface, disc_coverage, render_frame


def _moments(frame, background=0.0):
    w = frame - background
    rows, cols = np.indices(frame.shape)
    m = w.sum()
    return m, (w * cols).sum() / m, (w * rows).sum() / m


CASES = [
    (31.3, 30.8, 30.0, 30.0),
    (40.0, 40.0, 30.0, 30.0),
    (33.71, 29.13, 7.3, 7.3),
    (35.5, 36.5, 12.25, 12.25),
    (40.2, 38.9, 27.0, 24.3),
    (36.02, 35.97, 2.2, 3.1),
]


@pytest.mark.parametrize("x, y, rx, ry", CASES)
def test_area_and_centroid_are_exact(x, y, rx, ry):
    frame = render_frame((80, 80), [Disc(x, y, rx, ry, level=1.0)])
    area, cx, cy = _moments(frame)
    # The coverage is a closed form; only round-off (~1e-13 per pixel) separates the
    # sum from π rx ry.  The issue asks for 1e-4; the closed form gives ~1e-14.
    assert abs(area / (math.pi * rx * ry) - 1) < 1e-10
    # The centroid of coverage-weighted pixel centres differs from the disc centre only
    # by the sub-pixel position of each rim pixel's covered part (≲ 1e-3 px measured);
    # the bound is 0.005 px.
    assert abs(cx - x) < 0.005 and abs(cy - y) < 0.005


def test_centroid_over_random_subpixel_positions():
    rng = np.random.default_rng(7)
    errs = []
    for _ in range(200):
        x, y = rng.uniform(30, 34, 2)
        r = rng.uniform(3, 25)
        _, cx, cy = _moments(render_frame((64, 64), [Disc(x, y, r, level=200.0)]))
        errs.append(max(abs(cx - x), abs(cy - y)))
    assert max(errs) < 0.005


def _quad_coverage(i, j, x, y, rx, ry):
    """Pixel (i, j)'s covered area by adaptive quadrature of the chord length.

    The integrand's kinks (where the chord end crosses a pixel edge) are passed to quad
    as break points, and the range is cut to where the ellipse reaches the pixel's rows.
    """

    def chord(col):
        half = ry * math.sqrt(max(1 - ((col - x) / rx) ** 2, 0.0))
        lo, hi = max(i - 0.5, y - half), min(i + 0.5, y + half)
        return max(hi - lo, 0.0)

    edges = (i - 0.5 - y, i + 0.5 - y)
    near = 0.0 if edges[0] <= 0 <= edges[1] else min(abs(e) for e in edges)
    if near >= ry:
        return 0.0
    reach = rx * math.sqrt(1 - (near / ry) ** 2)
    lo, hi = max(j - 0.5, x - reach), min(j + 0.5, x + reach)
    if hi <= lo:
        return 0.0
    kinks = [
        x + sg * rx * math.sqrt(1 - (e / ry) ** 2) for e in edges if abs(e) < ry for sg in (-1, 1)
    ]
    kinks = [k for k in kinks if lo < k < hi]
    return quad(chord, lo, hi, points=kinks or None, epsabs=1e-14, epsrel=1e-12, limit=200)[0]


@pytest.mark.parametrize("x, y, rx, ry", CASES[:5])
def test_edge_profile_equals_analytic_coverage(x, y, rx, ry):
    box, cov = disc_coverage((80, 80), x, y, rx, ry)
    rows = range(box[0].start, box[0].stop)
    cols = range(box[1].start, box[1].stop)
    edge = [(a, b) for a, i in enumerate(rows) for b, j in enumerate(cols) if 0 < cov[a, b] < 1]
    assert len(edge) > 4 * min(rx, ry)  # a rim was found
    rng = np.random.default_rng(1)
    for a, b in (edge[k] for k in rng.choice(len(edge), 40, replace=False)):
        ref = _quad_coverage(rows[a], cols[b], x, y, rx, ry)
        # quadrature to 1e-12; the closed form to round-off
        assert cov[a, b] == pytest.approx(ref, abs=1e-9)


def test_straight_edge_limit():
    # A huge disc's rim is locally straight: the coverage across it is the ramp
    # clip(½ − d, 0, 1), d the signed distance of the pixel centre from the edge.
    r = 1e5
    x, y = 10.0, 0.3 + r  # top edge at row 0.3
    box, cov = disc_coverage((20, 20), x, y, r)
    col = cov[:, 10 - box[1].start]
    rows = np.arange(box[0].start, box[0].stop)
    want = np.clip(rows - 0.3 + 0.5, 0, 1)
    assert np.allclose(col, want, atol=1e-6)  # curvature sagitta over a pixel: 1/(8r)


def test_partly_outside_and_outside_the_frame():
    frame = render_frame((40, 40), [Disc(-3.0, 20.0, 10.0, level=1.0)])
    # exact area of the part inside x ≥ −½: segment of a circle of radius 10 cut 2.5
    # from the centre, the closed form r²acos(d/r) − d√(r² − d²)
    d, r = 2.5, 10.0
    seg = r * r * math.acos(d / r) - d * math.sqrt(r * r - d * d)
    assert frame.sum() == pytest.approx(seg, rel=1e-10)
    assert render_frame((40, 40), [Disc(-30.0, 20.0, 10.0)]).sum() == 0


def test_nearer_disc_covers_farther():
    far = Disc(20.0, 20.0, 8.0, level=100.0, depth=2.0)
    near = Disc(24.0, 20.0, 8.0, level=200.0, depth=1.0)
    frame = render_frame((40, 40), [near, far])
    assert frame[20, 24] == pytest.approx(200.0)
    assert frame[20, 14] == pytest.approx(100.0)


def test_clean_camera_is_the_quantised_analytic_frame():
    discs = [Disc(20.3, 18.7, 9.1, level=210.0)]
    cam = Camera((40, 48), effects=(), seed=5, name="side")
    got = cam.frame([discs], background=15.0)
    want = np.clip(np.rint(render_frame((40, 48), discs, 15.0)), 0, 255).astype(np.uint8)
    assert np.array_equal(got, want)


def test_uniform_surface_is_not_sampled():
    # A surface with markers but level 1 everywhere must equal the uniform disc: the
    # sampled path and the exact path agree where the pattern is flat.
    flat = Surface(stripes=(((1.0, 0.0, 0.0), 0.2, 1.0),))
    a = render_frame((40, 40), [Disc(20.2, 19.6, 9.0, level=150.0, surface=flat)])
    b = render_frame((40, 40), [Disc(20.2, 19.6, 9.0, level=150.0)])
    assert np.allclose(a, b, atol=1e-12)


def test_bad_disc_is_refused():
    with pytest.raises(ValueError, match="rx"):
        disc_coverage((10, 10), 5, 5, -1.0)
