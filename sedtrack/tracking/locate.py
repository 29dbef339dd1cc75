"""Locate the spheres in one grey frame: detection, sub-pixel edge fit, flags.

:func:`locate` is the whole-frame entry point: it estimates the background level and
the disc contrast (:mod:`~sedtrack.tracking.detect`), finds blobs and their starting
circles, and fits every blob's discs jointly (:mod:`~sedtrack.tracking.edgefit`), so
touching or overlapping discs are separated by the fit, not by a cut.  That whole
search is :func:`find_discs`; :func:`locate` first tries a quick route
(:func:`quick_discs`: detection against the frame's own background, a start from edge
rays, one exact-stage fit per group of touching discs) and runs the whole search only
where the quick route cannot vouch for its answer.  For a blob
with two overlapping discs both compositing orders are fitted and the better kept:
the front disc is the sphere nearer the camera.  :func:`refine` re-fits discs from
known starting circles (the previous frame's, when tracking).  The ``*_discs``
variants return plain row dicts, for loops where a DataFrame per frame costs more
than the fit.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pandas as pd

from sedtrack.files.quality import Quality
from sedtrack.tracking import detect, edgefit, moments, rays
from sedtrack.tracking.background import (
    QUANTUM,
    ViewBackground,
    deviation,
    frame_level,
    pixel_noise,
)

#: Fitted radius more than this fraction away from the hint: the hint is wrong.
RADIUS_TOLERANCE = 0.05

#: A fitted disc whose step over the background is below this many noise standard
#: deviations is no disc (FIT): the noise of one pixel, seen in all of them, is what a
#: background of structure or compression shows, not a sphere.
MIN_CONTRAST_NOISE = 3.0
#: ... nor one whose step is below one grey level (noiseless 8-bit frames).
MIN_CONTRAST_LEVELS = 1.0


def min_contrast(noise: float | None) -> float:
    """The smallest step (grey levels) a fitted disc may have over the background."""
    return max(MIN_CONTRAST_NOISE * (noise or 0.0), MIN_CONTRAST_LEVELS)


#: With a sphere missing, a disc this much (px) larger than the hint may hide it: HIDING.
HIDING_EXCESS = 0.1
#: A blob taken as one disc is re-fitted as two when that lowers the fit's score by this.
SPLIT_GAIN = 0.8

#: Step (px) that ends a re-fit of uniform discs.  Gauss-Newton on the rim band
#: contracts the error by a factor of about 0.05 per step there (the second step over
#: the first, tracking noisy frames), so stopping after a step below this leaves about
#: 0.05 x its size, ~1e-3 px (tests/tracking/test_fast_path.py); a tracking start is
#: within about 0.03 px, so most re-fits take one step.
REFINE_TOL = 0.03
#: Step (px) that ends a re-fit of shaded spheres: their steps are damped and the
#: Jacobian leaves out the shading's dependence on the geometry, so they converge
#: more slowly and are run to a tighter step.
SHADED_REFINE_TOL = 1e-3

COLUMNS = [
    "x",
    "y",
    "r",
    "level",
    "rim",
    "rms",
    "x_sigma",
    "y_sigma",
    "blob",
    "front",
    "quality",
    "background",
]


_BORDER, _CONTACT, _FIT, _RADIUS, _OCCLUDED, _HIDING = (
    int(f)
    for f in (
        Quality.BORDER,
        Quality.CONTACT,
        Quality.FIT,
        Quality.RADIUS,
        Quality.OCCLUDED,
        Quality.HIDING,
    )
)


def hints(radius_px) -> tuple[float, ...]:
    """The radius hints (column pixels) of ``radius_px``: None, a number, or one per
    sphere (unequal spheres); each must be > 0."""
    if radius_px is None:
        return ()
    out = tuple(float(r) for r in np.atleast_1d(radius_px))
    if not out or not all(r > 0 for r in out):
        raise ValueError(
            f"radius_px: must be > 0 (one number or one per sphere) or None, got {radius_px}"
        )
    return out


def problem(x: float, y: float, r: float, shape) -> str:
    """Why a fitted disc (x, y in this image's columns and rows, r in column pixels) is
    no measurement ("" if it may be): not finite, a radius under
    :data:`edgefit.MIN_RADIUS`, or a centre off the frame."""
    if not all(math.isfinite(v) for v in (x, y, r)):
        return "fit: not finite"
    if not r >= edgefit.MIN_RADIUS:
        return f"fit: radius {r:.3g} px"
    if not (-0.5 <= x <= shape[1] - 0.5 and -0.5 <= y <= shape[0] - 0.5):
        return f"fit: centre ({x:.1f}, {y:.1f}) px off the frame"
    return ""


def _rows(fit: edgefit.DiscFit, blob: int, radius_px, shape, noise=None) -> list[dict]:
    rows = []
    expected = hints(radius_px)
    k = len(fit.params)
    least = min_contrast(noise)
    for m in range(k):
        x, y, r, level = (float(v) for v in fit.params[m])
        sx, sy = (np.nan, np.nan) if fit.centre_sigma is None else fit.centre_sigma[m]
        q = 0  # plain ints: IntFlag arithmetic costs more than the rest of a row
        reason = problem(x, y, r, shape)
        if fit.border[m]:
            q |= _BORDER
        if k > 1:
            q |= _CONTACT
        if reason:  # no disc: a fit can run off to a radius through zero
            q |= _FIT | int(Quality.MISSING)
            x = y = r = sx = sy = np.nan
        elif fit.poor:
            q |= _FIT
            reason = "fit: not converged" if not fit.converged else "fit: band unexplained"
        elif not abs(level - fit.background) >= least:
            q |= _FIT
            reason = f"fit: contrast {abs(level - fit.background):.1f} < {least:.1f} grey levels"
        if (
            np.isfinite(r)
            and expected
            and min(abs(r / e - 1.0) for e in expected) > RADIUS_TOLERANCE
        ):
            q |= _RADIUS  # no sphere has this radius
        if fit.rim[m] < edgefit.MIN_RIM:
            q |= _OCCLUDED
            x = y = r = sx = sy = np.nan
        elif k > 1 and any(fit.rim[j] < edgefit.MIN_RIM for j in range(k) if j != m):
            q |= _HIDING
        rows.append(
            dict(
                x=x,
                y=y,
                r=r,
                level=level,
                rim=fit.rim[m],
                rms=fit.rms,
                x_sigma=float(sx),
                y_sigma=float(sy),
                blob=blob,
                front=fit.order.index(m) == 0,
                quality=q,
                background=fit.background,
                shade=None if fit.shade is None else fit.shade[m],
                blur=fit.blur,
                reason=reason,
            )
        )
    return rows


#: Two discs whose images overlap by more than this (px) have a depth order the fit
#: can tell (:func:`_fit_blob` tries both); less, and the order is the default.
MIN_OVERLAP = 0.5


def overlapping(circles, spacing: float = 1.0) -> bool:
    """Do the first two ``circles`` (x, y, r, ... in column pixels and this image's
    rows, ``spacing`` the rows' height over the columns') overlap by more than
    :data:`MIN_OVERLAP`?"""
    p = np.asarray(circles, dtype=float)
    dist = np.hypot(p[0, 0] - p[1, 0], (p[0, 1] - p[1, 1]) * spacing)
    return bool(dist < p[0, 2] + p[1, 2] - MIN_OVERLAP)


def _fit_blob(frame, circles, background, pixel_height, row_step, shaded=False, order=None, **kw):
    """Fit a blob's discs; with two overlapping discs try both orders, keep the better.

    Discs whose starting images overlap by more than :data:`MIN_OVERLAP` hold the blur
    given (``blur`` in ``kw``, see :func:`edgefit.fit_discs`; None: sharp).
    ``order`` (front first), optional: the order the discs had in the previous frame.
    Two spheres whose images overlap cannot change places in depth without
    interpenetrating, so that order is fitted first and kept unless its fit is poor.
    ``shaded`` None: as uniform discs, unless the uniform fit is poor or shows shading
    (:func:`edgefit.shading_evident`) and a shaded fit explains the rims clearly better
    (:func:`edgefit.prefers_shading`).
    """
    if shaded is None:
        flat = _fit_blob(frame, circles, background, pixel_height, row_step, False, order, **kw)
        if not flat.poor and not edgefit.shading_evident(frame, flat, pixel_height, row_step):
            return flat
        fit = _fit_blob(frame, circles, background, pixel_height, row_step, True, order, **kw)
        better = edgefit.prefers_shading(frame, flat, fit, background, pixel_height, row_step)
        return fit if better else flat
    first = (0, 1) if order is None else tuple(order)
    if len(circles) == 2 and overlapping(circles, pixel_height * row_step):
        # where the images overlap, the front rim over the disc behind trades the blur
        # for the discs' places: the blur is held at what is known (none: sharp)
        kw = kw | {"blur": kw.get("blur") or 0.0, "fit_blur": False}
    fit = edgefit.fit_discs(
        frame,
        circles,
        background,
        order=first,
        pixel_height=pixel_height,
        row_step=row_step,
        shaded=shaded,
        **kw,
    )
    if len(circles) == 2 and (order is None or fit.poor):
        if overlapping(fit.params, pixel_height * row_step):
            other = edgefit.fit_discs(
                frame,
                circles,
                background,
                order=first[::-1],
                pixel_height=pixel_height,
                row_step=row_step,
                shaded=shaded,
                **kw,
            )
            if other.score < fit.score:
                fit = other
    return fit


MISSING_ROW = dict(
    x=np.nan,
    y=np.nan,
    r=np.nan,
    level=np.nan,
    rim=0.0,
    rms=np.nan,
    x_sigma=np.nan,
    y_sigma=np.nan,
    blob=-1,
    front=False,
    quality=int(Quality.MISSING),
    background=np.nan,
    shade=None,
    blur=np.nan,
    reason="",
)


def as_frame(rows: list[dict]) -> pd.DataFrame:
    """The rows of :func:`find_discs` or :func:`refine_discs` as a DataFrame."""
    df = pd.DataFrame(rows, columns=COLUMNS)
    return df.astype({"blob": "int64", "front": bool, "quality": "int64"})


def find_discs(
    frame: np.ndarray,
    radius_px: float | None = None,
    n: int = 2,
    background=None,
    pixel_height: float = 1.0,
    row_step: int = 1,
    shaded: bool | None = None,
    blur: float | None = None,
    model: ViewBackground | None = None,
    predicted: np.ndarray | None = None,
) -> list[dict]:
    """:func:`locate` as a list of row dicts (with the fitted ``background`` level,
    ``shade``, the shading vector of a shaded fit or None, ``blur``, the fit's Gaussian
    blur in px, and ``reason``, why a row is no measurement or "", too).

    ``blur``: the camera's blur where known (px), fitted from there; None fits it from
    :data:`edgefit.BLUR_START`.  ``model``: the camera's background in this frame
    (:class:`~sedtrack.tracking.background.ViewBackground`, in this image's rows); with
    a per-pixel level the discs are found as departures from it beyond its noise, the
    candidates tried best first (:func:`detect.candidates`, scored with ``predicted``,
    (k, 3) circles x, y, r, where known) until ``n`` fits are discs; without, by the
    frame's own level (:func:`detect.levels`), forced to the model's polarity if set.
    """
    frame = np.asarray(frame)
    if frame.ndim != 2:
        raise ValueError(f"frame: expected a 2-D grey image, got shape {frame.shape}")
    if n < 1:
        raise ValueError(f"n: must be at least 1, got {n}")
    if model is not None and model.per_pixel:
        return _find_against_model(
            frame, radius_px, n, model, pixel_height, row_step, shaded, blur, predicted
        )
    expected = hints(radius_px)
    size = float(np.mean(expected)) if expected else None  # sizes the detection
    lv = detect.levels(frame, background, model.polarity if model is not None else 0)
    rows: list[dict] = []
    if lv.contrast != 0.0:
        mask = detect.foreground(frame, lv, background)
        if model is not None and model.region is not None:
            mask &= model.region
        spacing = pixel_height * row_step
        if spacing != 1.0:  # detect on square pixels, fit in the original frame
            rows_sq = int(round(frame.shape[0] * spacing))
            mask = cv2.resize(mask, (frame.shape[1], rows_sq), interpolation=cv2.INTER_NEAREST)
        found = detect.blobs(mask, n, size)
        short = n - sum(len(c) for c, _ in found)  # discs not seen as blobs
        for b, (circles, split) in enumerate(found):
            new, hid = _fit_candidate(
                frame,
                circles,
                split if short > 0 else None,
                b,
                background,
                radius_px,
                lv.noise,
                pixel_height,
                row_step,
                shaded,
                blur,
            )
            short -= hid
            if (
                short > 0
                and len(new) == 1
                and (not expected or new[0]["r"] > max(expected) + HIDING_EXCESS)
            ):
                new[0]["quality"] |= int(Quality.HIDING)  # the missing one may be behind
            rows += new
            if len(rows) >= n:
                break
    return rows[:n] + [dict(MISSING_ROW) for _ in range(n - len(rows))]


def _fit_candidate(
    frame, circles, split, b, background, radius_px, noise, pixel_height, row_step, shaded, blur
):
    """Fit one blob's starting circles (and, with ``split``, the two overlapping discs
    a missing sphere behind would make, kept when clearly better): (rows, 1 if the
    split was kept else 0)."""
    spacing = pixel_height * row_step
    hiding = split is not None  # a sphere missing may be behind
    fit = _fit_blob(
        frame,
        _rows_scaled(circles, spacing),
        background,
        pixel_height,
        row_step,
        shaded,
        noise=noise,
        # a blur fitted to one disc would take up the crescent of one behind it,
        # so where one may hide the blur is held, as for overlapping discs
        blur=(blur or 0.0) if hiding else blur,
        fit_blur=not hiding,
    )
    kept = 0
    if hiding:
        # a sphere is missing: is it behind this one (two overlapping discs)?
        two = _fit_blob(
            frame,
            _rows_scaled(split, spacing),
            background,
            pixel_height,
            row_step,
            shaded,
            noise=noise,
            blur=blur or 0.0,
        )
        if two.score < SPLIT_GAIN * fit.score and _plausible(two, fit.params[0, 2], noise):
            fit, kept = two, 1
    return _rows(fit, b, radius_px, frame.shape, noise), kept


def square_pixels(z: np.ndarray, region: np.ndarray | None, spacing: float):
    """A deviation map and its region of interest resampled to square pixels (rows
    ``spacing`` column pixels apart): discs are detected on square pixels and fitted in
    the original frame."""
    if spacing == 1.0:
        return z, region
    rows_sq = int(round(z.shape[0] * spacing))
    z = cv2.resize(z, (z.shape[1], rows_sq), interpolation=cv2.INTER_LINEAR)
    if region is not None:
        region = cv2.resize(region, (z.shape[1], rows_sq), interpolation=cv2.INTER_NEAREST)
    return z, region


def _find_against_model(
    frame, radius_px, n, model, pixel_height, row_step, shaded, blur, predicted
) -> list[dict]:
    """:func:`find_discs` against a per-pixel background (its docstring)."""
    expected = hints(radius_px)
    size = float(np.mean(expected)) if expected else None
    spacing = pixel_height * row_step
    noise = float(np.median(model.noise))
    z, region = square_pixels(
        deviation(frame, model.level, model.noise, model.polarity), model.region, spacing
    )
    if predicted is not None:
        predicted = np.asarray(predicted, dtype=float) * (1.0, spacing, 1.0)
    dev = deviation(frame, model.level, np.ones_like(model.noise), model.polarity)
    least = min_contrast(noise)
    rows: list[dict] = []
    failed: list[dict] = []
    short = n
    for b, cand in enumerate(detect.candidates(z, n, size, region, predicted)):
        if len(rows) >= n or b >= n + MAX_TRIED:
            break
        circles, mom = cand.circles, None
        if len(circles) == 1:  # one sphere's image alone: its moments (moments.measure)
            x, y, r = (float(v) for v in circles[0, :3])
            mom = moments.measure(dev, model.noise, x, y / spacing, r, spacing)
            why = _moment_problem(mom, least, frame.shape)
            if why:
                failed.append(dict(MISSING_ROW, reason=why))
                continue
            circles = np.array([[mom[0], mom[1] * spacing, mom[2]]])
        new, hid = _fit_candidate(
            frame,
            circles,
            cand.split if short > len(cand.circles) else None,
            b,
            model.level,
            radius_px,
            noise,
            pixel_height,
            row_step,
            shaded,
            blur,
        )
        good = [r for r in new if not r["quality"] & (_FIT | int(Quality.MISSING))]
        if mom is not None and not (len(good) == len(new) == 1 and _agree(good[0], mom, spacing)):
            # the edge fit failed or strayed from the moments: the moments are the
            # measurement (a small sphere's few rim pixels, a highlight, compression)
            good, new = [_moment_row(mom, b, model, frame.shape)], []
        if len(good) < len(new):
            failed += [r for r in new if r["quality"] & (_FIT | int(Quality.MISSING))]
            if not good:
                continue
        rows += good
        short = n - len(rows)
    rows = rows[:n]
    missing = [dict(MISSING_ROW) for _ in range(n - len(rows))]
    if failed and missing:  # say what the best candidate that failed was
        missing[0]["reason"] = "detection: " + failed[0]["reason"]
    elif missing:
        missing[0]["reason"] = "detection: nothing departs from the background as a sphere"
    return rows + missing


#: Candidates tried beyond the number of spheres before a frame's search gives up.
MAX_TRIED = 4
#: The smallest sphere image measured (area-equivalent radius, px): the edge fit resolves
#: 3 px; smaller blobs against a per-pixel background are compression
#: speckle or the ends of moving structures.
MIN_SPHERE_PX = 2.0
#: The edge fit of a lone sphere is kept when its centre lies within this fraction of
#: the radius (or :data:`AGREE_PX`) of the moments' and its radius within
#: :data:`AGREE_RADIUS` of theirs; else the moments are the measurement.
AGREE_CENTRE, AGREE_PX, AGREE_RADIUS = 0.1, 0.5, 0.2


def _moment_problem(mom, least: float, shape) -> str:
    """Why a candidate's moments (:func:`moments.measure`) are no sphere ("" if they
    may be one)."""
    if mom is None:
        return "detection: no departure from the background beyond its noise"
    x, y, r, step = mom
    if not r >= MIN_SPHERE_PX:
        return f"detection: a blob of radius {r:.2g} px (smaller than {MIN_SPHERE_PX:g} px)"
    if not step >= least:
        return f"detection: contrast {step:.1f} < {least:.1f} grey levels"
    return problem(x, y, r, shape)


def _agree(row: dict, mom, spacing: float) -> bool:
    """Does an edge-fit row agree with the moments of the same sphere?"""
    x, y, r, _ = mom
    d = np.hypot(row["x"] - x, (row["y"] - y) * spacing)
    return bool(d <= max(AGREE_PX, AGREE_CENTRE * r) and abs(row["r"] / r - 1.0) <= AGREE_RADIUS)


def _moment_row(mom, blob: int, model: ViewBackground, shape) -> dict:
    """The row of a sphere measured by its moments (x column, y image row, r px)."""
    x, y, r, step = mom
    h, w = shape
    ix, iy = min(max(int(round(x)), 0), w - 1), min(max(int(round(y)), 0), h - 1)
    bg = float(model.level[iy, ix])
    polarity = model.polarity or -1
    border = x - r < 0 or y - r < 0 or x + r > w - 1 or y + r > h - 1
    return dict(
        MISSING_ROW,
        x=x,
        y=y,
        r=r,
        level=bg + polarity * step,
        rim=1.0,
        blob=blob,
        front=True,
        quality=_BORDER if border else 0,
        background=bg,
    )


def _plausible(fit: edgefit.DiscFit, radius: float, noise: float | None) -> bool:
    """Converged, radii within a factor 1.5 of ``radius``, every disc off the background."""
    r, level = fit.params[:, 2], fit.params[:, 3]
    return (
        not fit.poor
        and bool(np.all((r > radius / 1.5) & (r < radius * 1.5)))
        and bool(np.all(np.abs(level - fit.background) >= min_contrast(noise)))
    )


def _rows_scaled(circles: np.ndarray, spacing: float) -> np.ndarray:
    out = circles.copy()
    out[:, 1] /= spacing
    return out


def locate(
    frame: np.ndarray,
    radius_px: float | None = None,
    n: int = 2,
    background=None,
    pixel_height: float = 1.0,
    row_step: int = 1,
    shaded: bool | None = None,
) -> pd.DataFrame:
    """Find up to ``n`` discs in a grey frame and fit their rims to sub-pixel accuracy.

    Parameters
    ----------
    frame : 2-D array
        One grey frame (any real dtype).  Pixel centres at integer coordinates.
    radius_px : float or sequence of float, optional
        Expected radius in column pixels, or one per sphere when they differ.  It sets
        the size of the detection (their mean); the fitted radius is free, and a fit more than
        5 % from every hint sets the RADIUS flag.
    n : int
        Number of spheres expected.  Missing ones are rows with NaN and MISSING.
    background : None, float or 2-D array
        None: a constant background fitted around each blob; a number: that level;
        an array: a per-pixel background model (:func:`detect.median_background`).
    pixel_height : float
        Pixel height over width (column scale over row scale).
    row_step : int
        2 for one field of an interlaced frame (every other row): its rows are whole
        pixels two frame rows apart.  ``y`` is then in the field's own rows.
    shaded : bool, optional
        Fit shaded, blurred spheres (a Lambertian grey level across each disc, see
        :func:`edgefit.fit_discs`) instead of uniform discs; None (default) decides
        per blob, from whether the uniform fit shows shading.

    Returns
    -------
    DataFrame
        ``n`` rows: ``x, y`` (column, row of the centre), ``r`` (column pixels),
        ``level`` (disc grey level), ``rim`` (visible fraction of the rim), ``rms``
        (fit residual, grey levels), ``x_sigma, y_sigma`` (the centre's standard
        errors, px: :func:`sedtrack.tracking.edgefit.centre_errors`; NaN without an
        edge fit), ``blob`` (discs fitted together share it),
        ``front`` (in front within its blob) and ``quality`` (bit flags).

    Notes
    -----
    On square pixels without a per-pixel ``background`` the quick route
    (:func:`quick_discs`) answers where it can: ``n`` discs found, none overlapping
    another nor near the border, every fit converged and explaining its band.  Any
    other frame, and any frame of tall pixels or fields, gets the whole search
    (:func:`find_discs`), which a clip's whole-frame searches run too.  One frame has
    no temporal background: the quick route detects against the frame's own, a
    median over six radii (:func:`~sedtrack.tracking.background.frame_level`), and
    fits a constant level around each group of discs, as the whole search does.
    """
    rows = None
    if pixel_height == 1.0 and row_step == 1 and not isinstance(background, np.ndarray):
        rows = quick_discs(np.asarray(frame), radius_px, n, background, shaded)
    if rows is None:
        rows = find_discs(frame, radius_px, n, background, pixel_height, row_step, shaded)
    return as_frame(rows)


#: The quality bits a quick answer may carry (:func:`quick_discs`); any other sends the
#: frame to the whole search.
QUICK_FLAGS = _CONTACT
#: :func:`quick_discs` detects on the frame reduced by this factor where the spheres'
#: radius is at least :data:`QUICK_MIN_RADIUS` px (a start within a couple of pixels is
#: all the edge rays need).
QUICK_REDUCE = 2
QUICK_MIN_RADIUS = 8.0


def quick_discs(
    frame: np.ndarray,
    radius_px=None,
    n: int = 2,
    background=None,
    shaded: bool | None = None,
) -> list[dict] | None:
    """:func:`locate`'s quick route on square pixels: rows as :func:`find_discs`, or
    None where it cannot vouch for them and the whole search must run.

    1. Detection against the frame's own robust background
       (:func:`background.frame_level <sedtrack.tracking.background.frame_level>`, a
       median over six radii: the stand-in for the temporal background of a clip) in
       units of the frame's pixel noise (:func:`background.pixel_noise
       <sedtrack.tracking.background.pixel_noise>`), by the candidates of recorded
       footage (:func:`detect.candidates`), on the frame reduced by
       :data:`QUICK_REDUCE`; the spheres' side is the frame's (:func:`detect.levels`).
       A given constant ``background`` is that level.
    2. A start within a few hundredths of a pixel from edge rays
       (:func:`rays.edge_circles <sedtrack.tracking.rays.edge_circles>`), and for
       ``shaded`` None or True each disc's shading from a regression of its inside
       on the surface normal (:func:`edgefit.shading_regressions`).
    3. One fit per group of discs within 3 px (:func:`groups`): the joint fit only
       where discs touch.  Uniform discs: the exact stage of :func:`edgefit.fit_discs`
       from the start (``near``), the blur fitted from :data:`edgefit.BLUR_START`;
       shaded spheres (``shaded`` True, or None and the regression shows shading by
       :func:`edgefit.shading_evident`'s criterion): :func:`edgefit.fit_shaded`.

    None when the detection does not give ``n`` discs, two of them overlap (the
    depth order is the whole search's, :func:`_fit_blob`), the rays miss a rim, a disc
    is within two radii of the border, or any row carries a flag but CONTACT.
    """
    expected = hints(radius_px)
    lv = detect.levels(frame, background)
    if lv.contrast == 0.0 or n < 1:
        return None
    polarity = 1 if lv.contrast > 0 else -1
    if expected:
        size = float(np.mean(expected))
    else:
        area = float(detect.foreground(frame, lv, background).sum())
        size = math.sqrt(max(area, 1.0) / (n * math.pi))
    if background is None:
        level = frame_level(frame, size)
    else:
        level = np.full(frame.shape, float(background), np.float32)
    noise = max(pixel_noise(frame[::4]), QUANTUM)  # every fourth row: the same spread
    z = deviation(frame, level, np.float32(noise), polarity)
    f = QUICK_REDUCE if size >= QUICK_MIN_RADIUS else 1
    if f > 1:
        h, w = z.shape
        z = cv2.resize(z, (w // f, h // f), interpolation=cv2.INTER_AREA)
    found = []
    for cand in detect.candidates(z, n, size / f):
        found += list(cand.circles)
        if len(found) >= n:
            break
    if len(found) != n:
        return None
    circles = np.array(found, dtype=float)
    circles[:, :2] = f * circles[:, :2] + 0.5 * (f - 1)  # reduced pixel centres
    circles[:, 2] *= f
    if not _inside(circles, frame.shape):
        return None
    edges = rays.edge_circles(frame, circles, polarity)
    if edges is None:
        return None
    start, sharp = edges[0], edges[1] < rays.SHARP_WIDTH
    if not _inside(start, frame.shape) or any(
        overlapping(start[[i, j]]) for i in range(n) for j in range(i + 1, n)
    ):
        return None
    rows: list[dict] = []
    for b, idx in groups(start):
        fit = _quick_fit(frame, start[idx], background, lv, shaded, sharp)
        if fit is None:
            return None
        rows += _rows(fit, b, radius_px, frame.shape, lv.noise)
    if any(r["quality"] & ~QUICK_FLAGS for r in rows):
        return None
    return rows


def _inside(circles: np.ndarray, shape) -> bool:
    """Every disc at least its radius plus 3 px clear of the frame's border."""
    x, y, r = circles[:, 0], circles[:, 1], circles[:, 2] + 3.0
    return bool(
        np.all((x - r >= 0) & (y - r >= 0) & (x + r <= shape[1] - 1) & (y + r <= shape[0] - 1))
    )


def _quick_fit(frame, start, background, lv, shaded, sharp):
    """The fit of one group of :func:`quick_discs` (its step 3), or None.  ``sharp``:
    the rims are no wider than a sharp pixel's (:data:`rays.SHARP_WIDTH
    <sedtrack.tracking.rays.SHARP_WIDTH>`), so the blur is held at 0; else it is
    fitted from :data:`edgefit.BLUR_START`."""
    blur = 0.0 if sharp else edgefit.BLUR_START
    k = len(start)
    coefs: dict = {}
    bg = lv.background if background is None else float(background)
    if shaded is not False:
        inner = []
        for x, y, r in start.tolist():
            patch = frame[
                max(int(y - 0.5 * r), 0) : int(y + 0.5 * r) + 1,
                max(int(x - 0.5 * r), 0) : int(x + 0.5 * r) + 1,
            ]
            inner.append(float(np.median(patch)))
        guess = edgefit.DiscFit(
            np.column_stack([start, inner]),
            bg,
            np.ones(k),
            np.zeros(k, bool),
            np.nan,
            True,
            tuple(range(k)),
        )
        coefs = dict(edgefit.shading_regressions(frame, guess))
        lit = any(
            np.linalg.norm(c[1:]) > edgefit.SHADING_EVIDENT * abs(inner[m] - bg)
            for m, c in coefs.items()
        )
    if not shaded and not (shaded is None and lit):
        flat = _fit_blob(
            frame,
            start,
            background,
            1.0,
            1,
            False,
            stages=(1.0,),
            noise=lv.noise,
            bg_start=bg,
            near=True,
            blur=blur,
            fit_blur=blur > 0.0,
        )
        if shaded is False or not flat.poor:
            return flat
    if len(coefs) < k:
        return None
    discs = np.column_stack([start, [coefs[m][0] for m in range(k)]])
    shade = np.array([coefs[m][1:] for m in range(k)])
    fit = edgefit.fit_shaded(
        frame, discs, shade, background, noise=lv.noise, bg_start=bg, blur=blur, band=edgefit.BAND
    )
    if fit.poor:  # the rim band alone may leave the shading loose: the shaded band
        fit = edgefit.fit_shaded(
            frame,
            np.column_stack([fit.params]),
            fit.shade,
            background,
            noise=lv.noise,
            bg_start=fit.background,
            blur=fit.blur if fit.blur > 0.0 else blur,
        )
    return None if fit.poor else fit


def groups(
    circles: np.ndarray, pixel_height: float = 1.0, row_step: int = 1
) -> list[tuple[int, list[int]]]:
    """Which ``circles`` (x, y, r, ...: column pixels and this image's rows) are fitted
    together: those whose images come within 3 px of each other, as (blob, indices)
    pairs."""
    k = len(circles)
    blobs = list(range(k))
    for i in range(k):
        for j in range(i + 1, k):
            d = np.hypot(
                circles[i, 0] - circles[j, 0],
                (circles[i, 1] - circles[j, 1]) * pixel_height * row_step,
            )
            if d < circles[i, 2] + circles[j, 2] + 3.0:
                blobs = [blobs[i] if b == blobs[j] else b for b in blobs]
    return [(b, [i for i in range(k) if blobs[i] == b]) for b in sorted(set(blobs))]


def refine_discs(
    frame: np.ndarray,
    circles: np.ndarray,
    radius_px: float | None = None,
    background=None,
    pixel_height: float = 1.0,
    row_step: int = 1,
    noise: float | None = None,
    bg_start: float | None = None,
    near: bool = True,
    shaded: bool = False,
    held: tuple[np.ndarray, float] | None = None,
    front: np.ndarray | None = None,
    blur: float = 0.0,
) -> list[dict]:
    """Re-fit discs from starting circles (k, 4: x, y, r, level) within about a pixel.

    Discs whose starting images come within 3 px of each other are fitted jointly.
    Only the exact-pixel stage runs, on a 1.5-px band (:data:`edgefit.SHADED_BAND` for shaded
    spheres), to a last step below
    :data:`REFINE_TOL` (:data:`SHADED_REFINE_TOL` for shaded spheres): the fast path
    of tracking.  ``near``: the circles are within about 0.1 px (see
    :func:`edgefit.fit_discs`); ``shaded``: fit shaded spheres (from the uniform
    refit, see :func:`edgefit.fit_discs`); ``held``: with ``shaded``, the (k, 3)
    shading vectors of ``circles`` to hold and the box-pixel width to start from (the
    previous frame's), which skips the fits of shading (:func:`edgefit.fit_discs`); ``front``
    (k booleans): which circles were in front in the previous frame, so that two
    fitted together keep their depth order (see :func:`_fit_blob`); give it only when
    they overlapped there (:func:`overlapping`), else the order is only the default;
    ``blur``: the uniform discs' blur (px) to re-fit from, 0 to hold them sharp.
    Returns row dicts as :func:`find_discs`.
    """
    circles = np.asarray(circles, dtype=float)
    k = len(circles)
    rows: list[dict] = [{}] * k
    for b, idx in groups(circles, pixel_height, row_step):
        order = None  # known when exactly one of two was in front of the other
        if front is not None and len(idx) == 2 and front[idx[0]] != front[idx[1]]:
            order = (0, 1) if front[idx[0]] else (1, 0)
        fit = _fit_blob(
            frame,
            circles[idx],
            background,
            pixel_height,
            row_step,
            shaded,
            order,
            stages=(1.0,),
            band=1.5,
            noise=noise,
            tol=SHADED_REFINE_TOL if shaded else REFINE_TOL,
            bg_start=bg_start,
            near=near,
            held=None if held is None else (held[0][idx], held[1]),
            blur=blur,
            fit_blur=blur > 0.0,
        )
        for i, row in zip(idx, _rows(fit, b, radius_px, frame.shape, noise), strict=True):
            rows[i] = row
    return rows


def refine(
    frame: np.ndarray,
    circles: np.ndarray,
    radius_px: float | None = None,
    background=None,
    pixel_height: float = 1.0,
    row_step: int = 1,
) -> pd.DataFrame:
    """:func:`refine_discs` as a DataFrame."""
    return as_frame(refine_discs(frame, circles, radius_px, background, pixel_height, row_step))
