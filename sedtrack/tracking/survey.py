"""A look over a camera's clip before tracking it: background, shake, polarity, colour.

:func:`survey` decides, from the clip itself, what :mod:`~sedtrack.tracking.pipeline`
needs beyond the frames (:class:`Survey`):

1. The first frame, searched as today's synthetic video is (one level around the
   discs, :func:`~sedtrack.tracking.locate.find_discs`): if the rest of the frame is
   one level within its noise (:func:`background.structure` below
   :data:`background.FLAT`, the found discs left out), nothing more is needed and
   nothing more is read (the background is fitted around each disc, as before).
2. Otherwise :data:`SAMPLES` frames spread over the clip are decoded; each is
   registered to the middle one by phase correlation when that steadies the
   background (:func:`_registered`); the per-pixel background and its noise are their
   temporal statistic (:func:`background.temporal`); the spheres' polarity is measured
   where not given (:func:`_polarity`), and the colour channels combined for the best
   contrast against the noise (:func:`_channels`, :mod:`~sedtrack.tracking.colour`).
3. A sphere that hardly moves over the clip is in its own background: a disc the
   first frame's search found must stand out of the per-pixel background too, or the
   background falls back to one level, with a note (:func:`_ghosts`).

Every stage's time is kept (``seconds``) for the benchmark (reports/accuracy/tracking.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from sedtrack.tracking import background as bgm
from sedtrack.tracking import colour, detect, registration
from sedtrack.tracking.background import ViewBackground
from sedtrack.tracking.video import Clip, _grey, clip_info, sample_frames

#: Frames sampled over a clip for its background: the median of 48 samples is within
#: 0.18 noise (1.25 / sqrt(48)) of the background's level where the spheres stay away,
#: and the samples of a 300-frame clip are six frames apart.
SAMPLES = 48
#: A registration is used when the samples' shifts span more than this (px) and it
#: lowers the background's median temporal noise by :data:`STEADIER` or more.
SHAKE_PX = 0.5
STEADIER = 0.8
#: A disc the first frame's search found whose inside departs from the per-pixel
#: background by less than this many noise standard deviations (median over its inner
#: half) is in the background itself (:func:`_ghosts`).
GHOST_Z = 3.0


@dataclass(frozen=True)
class Survey:
    """What :func:`survey` found.

    ``background`` (:class:`~sedtrack.tracking.background.ViewBackground`); ``weights``
    the colour channels' (blue, green, red) weights of the grey frames, None for the
    luma; ``clip`` the container's facts (:class:`~sedtrack.tracking.video.Clip`);
    ``notes`` what the user should know (each one sentence); ``seconds`` the time of
    each stage; ``aspect`` a sphere image's width over its height (given, or fitted:
    :func:`_aspect`).
    """

    background: ViewBackground
    weights: tuple[float, float, float] | None
    clip: Clip
    notes: tuple[str, ...] = ()
    seconds: dict = field(default_factory=dict)
    aspect: float = 1.0


def survey(
    path,
    n: int,
    radius_px=None,
    *,
    background: str = "auto",
    registration_mode: str = "auto",
    polarity: str = "measured",
    channels: str = "auto",
    region=None,
    pixel_height: float = 1.0,
    fps: float | None = None,
    aspect: float | None = 1.0,
) -> Survey:
    """Survey the clip at ``path`` for tracking ``n`` spheres (radius hint in column
    pixels, or None).  The keyword arguments are the camera's tracking keys
    (:class:`sedtrack.files.experiment.ExperimentCamera`); ``region`` its corners;
    ``aspect`` a sphere image's width over height, or None to fit it."""
    keys = dict(
        background=background,
        registration_mode=registration_mode,
        polarity=polarity,
        channels=channels,
        region=region,
        pixel_height=pixel_height * (aspect or 1.0),
        fps=fps,
    )
    found = _survey(path, n, radius_px, keys)
    if aspect is not None:
        return replace(found, aspect=float(aspect))
    t0 = time.perf_counter()
    fitted = _aspect(path, found, n, radius_px, pixel_height)
    seconds = found.seconds | {"aspect": time.perf_counter() - t0}
    note = f"image aspect: a sphere's image is {fitted:.3f} times as wide as it is tall (fitted)"
    return replace(found, aspect=fitted, seconds=seconds, notes=(*found.notes, note))


def _survey(path, n, radius_px, keys: dict) -> Survey:
    """:func:`survey` at one aspect (in ``pixel_height``); ``keys`` its keywords."""
    background, registration_mode, polarity, channels, region, pixel_height, fps = (
        keys[k]
        for k in (
            "background",
            "registration_mode",
            "polarity",
            "channels",
            "region",
            "pixel_height",
            "fps",
        )
    )
    from sedtrack.tracking.locate import find_discs  # locate imports background

    seconds: dict[str, float] = {}
    t0 = time.perf_counter()
    clip = clip_info(path)
    w, h = clip.size
    mask = bgm.region_mask((h, w), region)
    sign = {"measured": 0, "dark": -1, "bright": 1}[polarity]
    level_only = ViewBackground(region=mask, polarity=sign)
    notes: list[str] = []
    if background == "level":
        return Survey(level_only, None, clip, (), {"survey": time.perf_counter() - t0})
    first = sample_frames(path, [0], fps)
    grey0 = _grey(first[0][1]) if first else None
    found = (
        []
        if grey0 is None
        else find_discs(grey0, radius_px, n, None, pixel_height, 1, None, None, level_only)
    )
    if background == "auto" and grey0 is not None and _flat(grey0, found, mask):
        seconds["first frame"] = time.perf_counter() - t0
        return Survey(level_only, None, clip, (), seconds)
    t1 = time.perf_counter()
    count = clip.count or 1
    picks = np.unique(np.linspace(0, count - 1, min(count, SAMPLES)).round().astype(int))
    frames = sample_frames(path, picks, fps)
    if len(frames) < 3:
        notes.append(
            f"background: only {len(frames)} frame(s) could be sampled; one level is "
            "fitted around each sphere"
        )
        return Survey(level_only, None, clip, tuple(notes), seconds)
    colour_stack = np.stack([_as_bgr(img) for _, img in frames])  # (k, h, w, 3) uint8
    luma = np.stack([_grey(img) for img in colour_stack]).astype(np.float32)
    seconds["sampling"] = time.perf_counter() - t1
    t2 = time.perf_counter()
    shifts = _registered(luma, registration_mode)
    if shifts is not None:
        luma = _moved(luma, shifts)
        spread = float(np.ptp(np.asarray(shifts), axis=0).max())
        notes.append(f"registration: the camera moves by up to {spread:.1f} px over the clip")
    seconds["registration"] = time.perf_counter() - t2
    t3 = time.perf_counter()
    gains = _exposures(luma)
    luma /= gains[:, None, None]
    level, noise = bgm.temporal(luma)
    if sign == 0:
        sign = _polarity(luma, level, noise, n, radius_px, mask, pixel_height)
        if sign == 0:
            notes.append("polarity: no disc stands out of the background in the samples")
            sign = -1
    weights = None
    if channels == "auto" and clip.colour:
        col = _colour(colour_stack, gains, shifts)
        weights = _channels(
            col,
            luma,
            level,
            noise,
            sign,
            n,
            radius_px,
            mask,
            pixel_height,
        )
        if weights is not None:
            luma = col @ np.asarray(weights, np.float32)
            notes.append(
                "channels: blue, green, red weighed "
                + ", ".join(f"{v:.2f}" for v in weights)
                + " for the best contrast against the noise"
            )
    level, noise = bgm.temporal(luma, sign)
    seconds["background"] = time.perf_counter() - t3
    model = ViewBackground(level, noise, mask, sign, shifts is not None)
    if grey0 is not None and weights is None and _ghosts(found, grey0, model, shifts):
        if shifts is not None and registration_mode == "auto":
            # the shifts followed a sphere, not the camera: a sphere that fills much of
            # a steady frame steadies the registered stack as a shake would
            again = _survey(path, n, radius_px, keys | {"registration_mode": "none"})
            return replace(
                again,
                notes=(
                    "registration: the frames' shifts follow a sphere, not the camera; "
                    "the frames are not registered",
                    *again.notes,
                ),
            )
        notes.append(
            "background: a sphere hardly moves over the clip, so it is in its own temporal "
            "background; one level is fitted around each sphere instead"
        )
        if polarity == "measured":  # the temporal background's ghost biased it
            sign = _found_polarity(found) or sign
        return Survey(replace(level_only, polarity=sign), None, clip, tuple(notes), seconds)
    seconds["survey"] = time.perf_counter() - t0
    return Survey(model, weights, clip, tuple(notes), seconds)


def _exposures(stack: np.ndarray) -> np.ndarray:
    """Each sample's exposure relative to their median (:func:`background.exposure`)."""
    small = stack[:, :: bgm.EXPOSURE_STEP, :: bgm.EXPOSURE_STEP]
    middle = np.median(small, axis=0)
    return np.array([bgm.exposure(f, middle, step=1) for f in small])


def _moved(stack: np.ndarray, shifts) -> np.ndarray:
    """Each frame of ``stack`` (grey or colour) moved by its shift
    (:func:`registration.move`)."""
    return np.stack(
        [registration.move(f, dx, dy) for f, (dx, dy) in zip(stack, shifts, strict=True)]
    )


def _colour(colour_stack: np.ndarray, gains, shifts) -> np.ndarray:
    """The colour samples (k, h, w, 3) as float32, registered and divided by their
    exposures as the luma is."""
    out = colour_stack.astype(np.float32)
    if shifts is not None:
        out = _moved(out, shifts)
    out /= np.asarray(gains, np.float32)[:, None, None, None]
    return out


def _as_bgr(img: np.ndarray) -> np.ndarray:
    if img.ndim == 2:
        return np.repeat(img[:, :, None], 3, axis=2)
    return img[:, :, :3]


def _flat(grey: np.ndarray, found: list[dict], region) -> bool:
    """Is the first frame, without the discs found in it, one level within its noise?"""
    keep = np.ones(grey.shape, np.uint8) if region is None else region.copy()
    yy, xx = np.mgrid[: grey.shape[0], : grey.shape[1]]
    for d in found:
        if np.isfinite(d["x"]):
            keep[np.hypot(xx - d["x"], yy - d["y"]) < d["r"] + 4.0 + 3.0 * (d["blur"] or 0)] = 0
    if keep.sum() < 0.1 * keep.size:
        return False
    noise = max(bgm.pixel_noise(grey), bgm.QUANTUM)
    return (
        bgm.structure(grey.astype(np.float32), np.full(grey.shape, noise, np.float32), keep)
        < bgm.FLAT
    )


def _registered(luma: np.ndarray, mode: str) -> list[tuple[float, float]] | None:
    """Each sample's shift onto the middle one, or None when no registration is used."""
    if mode == "none":
        return None
    ref = registration.Registrar(luma[len(luma) // 2])
    if mode == "auto":  # phase correlation alone says whether the camera moves at all
        coarse = [ref.shift(f, refine=False) for f in luma]
        if float(np.ptp(np.asarray(coarse), axis=0).max()) < SHAKE_PX:
            return None
    shifts = [ref.shift(f) for f in luma]
    if mode == "translation":
        return shifts
    if float(np.ptp(np.asarray(shifts), axis=0).max()) < SHAKE_PX:
        return None
    # whole-pixel shifts for the decision: a sub-pixel move interpolates, and smooths
    # the noise by up to half, which would pass for a steadier background
    # the median noise over the frame, from every second pixel of every second row
    # (whose whole-pixel shifts are the shifts halved and rounded)
    half = luma[:, ::2, ::2]
    moved = _moved(half, np.round(np.asarray(shifts) / 2))
    before = float(np.median(bgm.temporal(half)[1]))
    after = float(np.median(bgm.temporal(moved)[1]))
    return shifts if after <= STEADIER * before else None


def _found_polarity(found: list[dict]) -> int:
    """-1 or +1: the sign of the first frame's discs' contrast against the one level
    around them (their majority); 0 when none was found."""
    signs = [np.sign(d["level"] - d["background"]) for d in found if np.isfinite(d["x"])]
    return int(np.sign(sum(signs))) if signs else 0


def _discs(stack, level, noise, sign, n, radius_px, region, pixel_height, picks=5):
    """Blobs departing from the background on the side ``sign`` in a few samples, the
    ``n`` best of each (:func:`detect.candidates`, no edge fit: the polarity and the
    colour need where the spheres are to a pixel or two, not their rims):
    [(sample, x, y, r, strength)], ``y`` in frame rows, ``strength`` the blob's
    contrast-to-noise ratio times its roundness."""
    from sedtrack.tracking.locate import hints, square_pixels

    expected = hints(radius_px)
    size = float(np.mean(expected)) if expected else None
    out = []
    for i in np.linspace(0, len(stack) - 1, min(picks, len(stack))).round().astype(int):
        z, inside = square_pixels(bgm.deviation(stack[i], level, noise, sign), region, pixel_height)
        for c in detect.candidates(z, n, size, inside)[:n]:
            for x, y, r in c.circles[:, :3]:
                out.append(
                    (int(i), float(x), float(y) / pixel_height, float(r), c.snr * c.roundness)
                )
    return out


def _polarity(stack, level, noise, n, radius_px, region, pixel_height) -> int:
    """-1 (dark) or +1 (bright): the side whose blobs stand out more strongly (their
    summed strength, :func:`_discs`) in a few samples; 0 when neither shows one."""
    best, sign = 0.0, 0
    for s in (-1, 1):
        discs = _discs(stack, level, noise, s, n, radius_px, region, pixel_height)
        strength = sum(d[4] for d in discs)
        if strength > best:
            best, sign = strength, s
    return sign


def _channels(col, luma, level, noise, sign, n, radius_px, region, pixel_height):
    """Fisher's weights of the colour channels for the discs found in a few samples
    (:func:`colour.weights`), or None when too few are found or the luma does as well.
    ``col`` holds the samples' colour (k, h, w, 3; :func:`_colour`); each channel's
    background is its median over the samples at the pixels used."""
    discs = _discs(luma, level, noise, sign, n, radius_px, region, pixel_height)
    if not discs:
        return None
    h, w = luma.shape[1:]
    yy, xx = np.mgrid[:h, :w]
    deltas, residuals = [], []
    for i, x, y, r, _ in discs:
        dist = np.hypot(xx - x, (yy - y) * pixel_height)
        inner = dist < 0.5 * r
        ring = (dist > r + 3.0) & (dist < r + 10.0)
        if inner.sum() < 3 or ring.sum() < 10:
            continue
        inside, around = col[:, inner], col[:, ring]  # (k, m, 3)
        deltas.append(np.median(inside[i], axis=0) - np.median(np.median(inside, axis=0), axis=0))
        residuals.append(around[i] - np.median(around, axis=0))
    if not deltas:
        return None
    delta = np.median(np.asarray(deltas), axis=0)
    res = np.concatenate(residuals)
    wts = colour.best(delta, res, sign)
    gain = colour.contrast_to_noise(wts, delta, res) / max(
        colour.contrast_to_noise(colour.LUMA, delta, res), 1e-9
    )
    return wts if gain > 1.05 else None


def _ghosts(found, grey0, model: ViewBackground, shifts) -> bool:
    """Does a disc found in the first frame (one level around it, a good fit) stand out
    of the per-pixel background by less than :data:`GHOST_Z` noise?"""
    level, noise = model.level, model.noise
    if shifts is not None:
        dx, dy = registration.Registrar(level).shift(grey0)
        level = registration.move(level, -dx, -dy)
        noise = registration.move(noise, -dx, -dy)
    z = bgm.deviation(grey0, level, noise, model.polarity)
    h, w = z.shape
    yy, xx = np.mgrid[:h, :w]
    for d in found:
        if not np.isfinite(d["x"]) or d["quality"] & 32:  # no disc, or a poor fit
            continue
        inner = np.hypot(xx - d["x"], yy - d["y"]) < 0.5 * d["r"]
        if inner.sum() >= 3 and np.median(z[inner]) < GHOST_Z:
            return True
    return False


#: The image aspects (width over height) a fit may find, and the golden-section
#: search's tolerance on its logarithm (0.1 %).
ASPECT_RANGE, ASPECT_TOL = (0.5, 2.0), 1e-3


def _aspect(path, found: Survey, n, radius_px, pixel_height) -> float:
    """A sphere image's width over its height: the aspect whose elliptical discs
    (circles in rows scaled by it, :func:`edgefit.fit_discs`) fit a few frames best,
    by golden-section search of the summed fit scores (1.0 when no disc is found)."""
    from sedtrack.tracking import edgefit
    from sedtrack.tracking.locate import find_discs

    count = found.clip.count or 1
    picks = np.unique(np.linspace(0, count - 1, min(count, 5)).round().astype(int))
    frames = [(i, _grey(img, found.weights)) for i, img in sample_frames(path, picks)]
    model = found.background
    starts = []
    for _, img in frames:
        view = model
        if model.per_pixel and model.register:
            dx, dy = registration.Registrar(model.level).shift(img)
            view = ViewBackground(
                registration.move(model.level, -dx, -dy),
                registration.move(model.noise, -dx, -dy),
                None,
                model.polarity,
            )
        for d in find_discs(img, radius_px, n, None, pixel_height, 1, None, None, view):
            if np.isfinite(d["x"]) and not d["quality"] & 32:
                starts.append((img, view, d))
    if not starts:
        return 1.0

    def cost(log_a: float) -> float:
        a = float(np.exp(log_a))
        total = 0.0
        for img, view, d in starts:
            fit = edgefit.fit_discs(
                img,
                np.array([[d["x"], d["y"], d["r"]]]),
                view.level,
                pixel_height=pixel_height * a,
                blur=None,
                noise=None if view.noise is None else float(np.median(view.noise)),
            )
            total += fit.score if np.isfinite(fit.score) else 1e9
        return total

    lo, hi = np.log(ASPECT_RANGE[0]), np.log(ASPECT_RANGE[1])
    g = (np.sqrt(5.0) - 1.0) / 2.0
    c, d = hi - g * (hi - lo), lo + g * (hi - lo)
    fc, fd = cost(c), cost(d)
    while hi - lo > ASPECT_TOL:
        if fc < fd:
            hi, d, fd = d, c, fc
            c = hi - g * (hi - lo)
            fc = cost(c)
        else:
            lo, c, fc = c, d, fd
            d = lo + g * (hi - lo)
            fd = cost(d)
    return float(np.exp(0.5 * (lo + hi)))
