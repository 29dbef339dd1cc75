"""Blurred rims: the blurred edge model against independent computations, and the
accuracy the issue asks for on blurred, noisy frames (issue 14, "What must be true").

* :func:`coverage.blurred_coverage` against a numerical convolution of the exact
  pixel coverage (:func:`coverage.coverage`) with a sampled Gaussian;
* :func:`edgefit.overlap` for facing rims against the bivariate normal probability;
* the model's Jacobian with a blur against central finite differences;
* centre accuracy of :func:`locate` on frames drawn independently of the model (exact
  area coverage, then ``cv2.GaussianBlur``, noise, 8 bits; tests/tracking/frames.py):
  radius 30 px, blur sigma 0-3 px, noise 0-8 grey levels, discs apart and touching;
  radius 3 px; and a sequence tracked through touching without an identity swap.
"""

import numpy as np
import pytest
from scipy.signal import fftconvolve
from scipy.special import ndtr
from scipy.stats import multivariate_normal

from sedtrack.tracking import edgefit
from sedtrack.tracking.coverage import blurred_coverage, coverage, footprint
from sedtrack.tracking.locate import locate
from sedtrack.tracking.pipeline import ViewSettings, track_view
from sedtrack.tracking.video import Frame
from tests.tracking.frames import Disc, draw

SHAPE = (240, 300)


@pytest.mark.parametrize("alpha", [0.0, 0.3, np.pi / 4, 1.2])
@pytest.mark.parametrize("sigma", [0.05, 0.3, 1.0, 3.0])
@pytest.mark.parametrize("size", [(1.0, 1.0), (1.0, 1.8)])
def test_blurred_coverage_is_the_convolved_pixel(alpha, sigma, size):
    hi, lo = footprint(np.array(np.cos(alpha)), np.array(np.sin(alpha)), *size)
    d = np.linspace(-6.0, 6.0, 121)
    cov, dens, dsigma = blurred_coverage(d, hi, lo, sigma)
    u = np.linspace(-30.0, 30.0, 120001)  # step 5e-4 px: the sampled kernel's error
    sharp, _ = coverage(u, hi, lo)
    kernel = np.exp(-0.5 * (u / sigma) ** 2)
    num = np.interp(d, u, fftconvolve(sharp - 0.5, kernel / kernel.sum(), mode="same") + 0.5)
    # measured 1.7e-7 at sigma 0.05 (a kernel 100 samples wide), below 3e-8 elsewhere
    assert np.abs(cov - num).max() < 1e-6
    h = 1e-5
    up, down = (blurred_coverage(d, hi, lo, sigma + s)[0] for s in (h, -h))
    left, right = (blurred_coverage(d + s, hi, lo, sigma)[0] for s in (h, -h))
    # smooth in both: central differences exact to O(h^2) and rounding (1e-16 / 1e-5)
    assert np.abs((up - down) / (2 * h) - dsigma).max() < 1e-8
    assert np.abs((left - right) / (2 * h) - dens).max() < 1e-8


@pytest.mark.parametrize("rho", [-1.0, -0.9, -0.5, -0.2])
def test_overlap_of_facing_rims_is_the_bivariate_probability(rho):
    z = np.linspace(-2.5, 2.5, 11)
    z1, z2 = (v.ravel() for v in np.meshgrid(z, z))
    c1, c2 = ndtr(z1), ndtr(z2)
    if rho == -1.0:  # P(X < z1, -X < z2), the two half-planes facing each other
        exact = np.maximum(c1 + c2 - 1.0, 0.0)
    else:
        exact = multivariate_normal([0.0, 0.0], [[1.0, rho], [rho, 1.0]]).cdf(
            np.column_stack([z1, z2])
        )
    got, d1, d2 = edgefit.overlap(c1, c2, np.full(z1.size, rho))
    # exact at rho = -1 (discs apart add their coverages) and at the half levels;
    # the interpolation between is within 0.033 (measured, rho = -0.7)
    assert np.abs(got - exact).max() < (1e-12 if rho == -1.0 else 0.034)
    assert np.all((d1 >= 0) & (d2 >= 0))


@pytest.mark.parametrize("distance", [75.0, 60.3, 45.0])  # apart, touching, overlapping
def test_blurred_model_jacobian_matches_finite_differences(distance):
    p = np.array([[50.3, 40.7, 20.2, 190.0], [50.3 + distance, 41.9, 19.6, 150.0]])
    xs, ys = np.meshgrid(np.arange(0.0, 150.0), np.arange(5.0, 80.0))
    px, py = xs.ravel(), ys.ravel()
    bg, sigma = 40.0, 1.7
    normals = edgefit.edge_normals(px, py, p)  # held, as in the fit: the model's input
    _, jac = edgefit.model(
        px, py, p, bg, (0, 1), normals=normals, jacobian=True, blur=sigma, blur_jacobian=True
    )
    h = 1e-5

    def at(q, s=sigma, b=bg):
        return edgefit.model(px, py, q, b, (0, 1), normals=normals, blur=s)

    for c in range(10):
        lo, hi = p.copy(), p.copy()
        if c < 8:
            lo.flat[c] -= h
            hi.flat[c] += h
            num = (at(hi) - at(lo)) / (2 * h)
        elif c == 8:
            num = (at(p, sigma + h) - at(p, sigma - h)) / (2 * h)
        else:
            num = (at(p, b=bg + h) - at(p, b=bg - h)) / (2 * h)
        # smooth in every parameter but where the overlap's rule switches (a few pixels
        # of the overlapping pair, O(h) there); the normals are held on both sides
        err = np.abs(num - jac[:, c])
        scale = np.abs(jac[:, c]).max()
        assert np.quantile(err, 0.99) < 1e-6 * scale, c
        assert err.max() < 1e-3 * scale, c


def _pair(rng, gap, blur, noise, seed, r=30.0, marker=None):
    x1, y1 = 150 + rng.random(), 120 + rng.random()
    a = rng.uniform(-np.pi, np.pi)
    x2, y2 = x1 + (2 * r + gap) * np.cos(a), y1 + (2 * r + gap) * np.sin(a)
    discs = [
        Disc(x1, y1, r, 200, marker, rng.uniform(0, 180)),
        Disc(x2, y2, r, 200, marker, rng.uniform(0, 180)),
    ]
    frame = draw(SHAPE, discs, 40, noise, seed, blur=blur)
    return frame, np.array([[x1, y1], [x2, y2]])


def _matched(df, truth):
    got = df[["x", "y"]].to_numpy()
    if np.nansum((got - truth) ** 2) > np.nansum((got[::-1] - truth) ** 2):
        got = got[::-1]
    return got


#: The issue's limits: centre RMS 0.05 px for blur <= 1 px, 0.1 px at 3 px (2 px is
#: held to the looser), gap bias 0.05 px.
def _limit(blur):
    return 0.05 if blur <= 1.0 else 0.1


@pytest.mark.slow
@pytest.mark.parametrize("blur", [0.0, 0.5, 1.0, 2.0, 3.0])
@pytest.mark.parametrize("noise", [0.0, 3.0, 8.0])
def test_blurred_discs_apart_and_touching(blur, noise):
    rng = np.random.default_rng(int(10 * blur + noise))
    for gap in (25.0, 0.3):
        errs, gaps = [], []
        for k in range(4):
            frame, truth = _pair(rng, gap, blur, noise, k)
            df = locate(frame, 30.0)
            got = _matched(df, truth)
            errs.append(got - truth)
            gaps.append(np.hypot(*(got[0] - got[1])) - np.hypot(*(truth[0] - truth[1])))
            # modelled, not flagged: only CONTACT (a joint fit) may be set
            assert (df.quality & ~8).eq(0).all(), (gap, k, df.quality.tolist())
        rms = float(np.sqrt(np.mean(np.square(errs))))
        # the whole grid, 8 frames a case, is in reports/accuracy/tracking.md
        assert rms <= _limit(blur), (gap, rms)
        assert abs(np.mean(gaps)) <= 0.05, (gap, np.mean(gaps))


@pytest.mark.parametrize("blur", [0.0, 1.0])
def test_striped_blurred_discs_touching(blur):
    rng = np.random.default_rng(7)
    errs = []
    for k in range(6):
        frame, truth = _pair(rng, 0.3, blur, 3.0, k, marker="stripe")
        errs.append(_matched(locate(frame, 30.0), truth) - truth)
    assert np.sqrt(np.mean(np.square(errs))) <= 0.05


@pytest.mark.parametrize("blur", [0.0, 0.8])
def test_radius_three_pixels(blur):
    rng = np.random.default_rng(3)
    errs = []
    for k in range(12):
        x, y = 40 + rng.random(), 30 + rng.random()
        frame = draw((60, 80), [Disc(x, y, 3.0, 200)], 40, 3.0, k, blur=blur)
        df = locate(frame, 3.0, n=1)
        assert df.quality.eq(0).all()
        errs.append(df[["x", "y"]].to_numpy()[0] - (x, y))
    # the 0.1 px; noise 3 over the ~60 pixels of a 3-px rim
    assert np.sqrt(np.mean(np.square(errs))) <= 0.1


@pytest.mark.parametrize("blur", [1.0, 3.0])
def test_identities_hold_through_touching_blurred(blur):
    # one disc rolling half round the other (gap 0.3 px), both equal and drifting,
    # blurred and noisy: each track keeps its disc in every frame
    frames, truth = [], []
    for i in range(30):
        a = np.pi * i / 29
        x1, y1 = 120.0 + 0.7 * i, 120.0
        x2, y2 = x1 + 60.3 * np.cos(a), y1 - 60.3 * np.sin(a)
        d = [Disc(x1, y1, 30, 200), Disc(x2, y2, 30, 200)]
        frames.append(Frame(i, i / 30, draw(SHAPE, d, 40, 3.0, i, blur=blur)))
        truth.append((x1, y1))
    tracks = track_view(frames, ViewSettings(radius_px=30.0, marker=None))
    first = tracks[tracks.frame == 0].set_index("track")
    t1 = int(np.hypot(first.x_px - truth[0][0], first.y_px - truth[0][1]).idxmin())
    for i, (x1, y1) in enumerate(truth):
        row = tracks[(tracks.frame == i) & (tracks.track == t1)].iloc[0]
        assert np.hypot(row.x_px - x1, row.y_px - y1) < 0.1, i


@pytest.mark.parametrize("polarity", [-1, 1])
def test_contrast_fifteen_on_a_gradient_is_found_in_every_frame(tmp_path, polarity):
    """Issue 14: a sphere 15 grey levels off a background with a gradient (60 to 140
    across the frame) and 25 % vignetting, noise 3, through a lossless video: the
    survey builds the per-pixel background and every frame has the sphere, within
    1 px (its centre's noise: 3 grey levels over ~60 rim pixels of a 15-level step,
    a few hundredths of a pixel; 1 px only says the right blob was taken)."""
    import cv2

    from sedtrack.tracking.survey import survey
    from sedtrack.tracking.video import read_frames
    from tests.tracking.frames import disc_coverage

    h, w = 240, 320
    yy, xx = np.mgrid[:h, :w]
    ramp = (60.0 + 80.0 * xx / w) * (1 - 0.25 * ((xx - w / 2) ** 2 + (yy - h / 2) ** 2) / 200**2)
    rng = np.random.default_rng(5)
    path = tmp_path / "side.avi"
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), 30.0, (w, h), False)
    truth = []
    for i in range(60):
        x, y = 40.0 + 4.0 * i + 0.37, 40.0 + 2.6 * i + 0.81
        cov = disc_coverage((h, w), x, y, 10.0)
        img = ramp + polarity * 15.0 * cov + rng.normal(0.0, 3.0, (h, w))
        vw.write(np.clip(np.rint(img), 0, 255).astype(np.uint8))
        truth.append((x, y))
    vw.release()
    found = survey(path, 1, None)
    assert found.background.per_pixel and found.background.polarity == polarity, found.notes
    tracks = track_view(
        read_frames(path),
        ViewSettings(radius_px=None, n=1, marker=None),
        "side",
        found.background,
    )
    assert len(tracks) == 60
    err = np.hypot(tracks.x_px - [t[0] for t in truth], tracks.y_px - [t[1] for t in truth])
    assert tracks.quality.eq(0).all(), tracks[tracks.quality != 0][["frame", "reason"]]
    assert err.max() <= 1.0, err.max()
