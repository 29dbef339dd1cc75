"""How the spheres of a scene move: the exact truth behind every rendered frame.

Three motions, one per scene kind (docs/architecture.md, "Folders"):

``PrescribedPath`` (kind ``pair``)
    Both centres and both rotation angles given at knots and interpolated linearly; a
    straight-line relative path is the two-knot case.
``ContactPath`` (kind ``pair``, ``model = "contact"``)
    The contact stage of an encounter from the two-roughness model
    (:func:`sedtrack.model.contact.simulate`, paper §2): from first contact at θ0, β0 to
    θ = π/2.  The model gives the relative motion (θ, ξ) and both rotation angles; the
    light sphere is held at ``light_centre_m``.
``EncounterPath`` (kind ``pair``, ``model = "encounter"``)
    A whole encounter from :func:`sedtrack.model.encounter.encounter` (paper §2, figure 13):
    approach from far above, the contact stages, separation; both spheres move in the
    lab frame (their settling and the drift of the light sphere, eqs. 2.8–2.11 and
    2.25–2.26), converted to SI with :class:`sedtrack.files.units.PairScales`.
``PlaneFall`` (kind ``plane``)
    A sphere under a horizontal plane falls away after the vessel is inverted, the
    experiment behind eq. (3.1).  The gap δ obeys dδ/dt = U0·f(δ/a)·r(t), with U0 the
    Stokes velocity, f the normal mobility of a sphere near a plane and r the inversion
    ramp (below).  ``law = "exact"`` takes Brenner's (1961) f from
    :func:`sedtrack.model.sphere_plane.normal_mobility`; ``law = "lubrication"`` the law
    f = δ/(a + δ) from which eq. (3.1) is derived.
``InvertedPairFall`` (kind ``inverted-pair``)
    The heavy sphere directly below the light one falls away after inversion (eq. 3.2):
    θ = π in eq. (2.12), so dξ/dT = 2(1 − λ²γ)L(ξ)/(1 + λ) with T = t·u1⁰/a1, and each
    centre moves with eqs. (2.8)–(2.9) along the vertical.  ``law = "exact"`` takes
    L(ξ) from :func:`sedtrack.model.hydrodynamics.relative_mobility` (2.13); ``law =
    "lubrication"`` the leading order L = L1 ξ (2.16) under which eq. (3.2) is exact.
    The speeds of the two centres use the exact x-functions either way.
    ``theta_deg`` is the angle θ the pair had rolled to when the vessel was turned
    (§5, figure 15): the cameras turn with the vessel, so in their frame the line of
    centres keeps that angle and the fall runs along it (the whole motion is rotated
    about the light sphere's rest centre in the x–z plane); 180° (the default) is the
    heavy sphere straight below.  With ``theta_deg`` ≠ 180 the cameras' frame is
    therefore not "world z up, gravity −z" (docs/architecture.md) after t0: gravity lies
    along the line of centres, and the heavy sphere moves along (−sin θ, 0, +cos θ),
    i.e. *up* in the image for θ < 90°.  The tracker names the heavy sphere as the one
    that descends faster in the image, so it names these spheres swapped and the pair
    table reads θ as θ − 180° (e.g. −148° for 32°); ξ is symmetric and
    :func:`sedtrack.fits.contact_fits.theta_at_inversion` takes the acute angle, so fit (c)
    is unaffected, but any consumer of x1…z2, and any such sample with λ ≠ 1 (where
    the swap changes which radius and density belong to which track), would need the
    tracker told that the cameras turn with the vessel.

Inversion ramp.  An instantaneous inversion at ``inversion_s`` = t0 gives r = 1 after t0
and 0 before (the sphere rests at its initial gap).  A finite ``inversion_duration_s`` τ
rotates the vessel at a constant rate: the component of gravity pulling the sphere off
its contact is −cos(π s/τ), s = t − t0, which is positive only for s > τ/2, so
r(s) = max(0, −cos(π s/τ)) for s < τ and 1 after.  The cameras turn with the vessel and
the tangential component of gravity during the turn is not modelled.  Because r only
rescales time, every fall is solved once in the *effective time* R(t) = ∫ r dt.

Angles are radians here; the scene file gives degrees.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline
from scipy.special import lambertw

from sedtrack.files.toml_schema import (
    Between,
    Finite,
    OneOf,
    Positive,
    Vector,
    check_keys,
    key,
)
from sedtrack.files.units import fold_beta0
from sedtrack.model.contact.params import CLOSURES


def _vec3(name: str, v) -> tuple[float, float, float]:
    v = tuple(float(c) for c in v)
    if len(v) != 3 or not all(math.isfinite(c) for c in v):
        raise ValueError(f"{name} = {v!r}: must be three finite numbers (m)")
    return v


def _azimuth():
    """The key of the plane of motion's azimuth (every pair motion)."""
    return key(
        "azimuth ψ of the plane of motion from +x", unit="degrees", check=Finite(), default=0.0
    )


def _centre(doc: str):
    """The key of a sphere's centre (m), at the origin by default."""
    return key(doc, unit="m", check=Vector("[x, y, z]", Finite()), default=(0.0, 0.0, 0.0))


def _closure():
    """The key of the contact model's closure (the model-driven motions)."""
    return key(
        "'consistent' or 'paper' (docs/model.md, \"Closures\")",
        check=OneOf(tuple(CLOSURES)),
        default="consistent",
    )


@dataclass(frozen=True)
class Trajectory:
    """Both centres (m, world frame, z up) and rotation angles (rad) at times ``t``.

    ``light`` is all NaN for a plane fall.  ``azimuth`` is the plane of motion's azimuth
    ψ from +x (rad); rotations are about its normal n = (sin ψ, −cos ψ, 0), positive
    in the sense of increasing θ (docs/architecture.md).
    """

    t: np.ndarray
    heavy: np.ndarray
    light: np.ndarray
    phi1: np.ndarray
    phi2: np.ndarray
    azimuth: float = 0.0


# --------------------------------------------------------------------------- pair


@dataclass(frozen=True)
class PrescribedPath:
    """Centres and rotation angles at knots, linear in between (kind ``pair``)."""

    t_s: tuple[float, ...] = key(
        "knot times, strictly increasing; the path holds still outside them", unit="s"
    )
    heavy_m: tuple[tuple[float, float, float], ...] = key(
        "the heavy sphere's centre at each knot, [x, y, z]", unit="m"
    )
    light_m: tuple[tuple[float, float, float], ...] = key(
        "the light sphere's centre at each knot, [x, y, z]", unit="m"
    )
    phi1_deg: tuple[float, ...] | None = key(
        "the heavy sphere's rotation angle at each knot (default 0)",
        unit="degrees",
        default=None,
    )
    phi2_deg: tuple[float, ...] | None = key(
        "the light sphere's rotation angle at each knot (default 0)",
        unit="degrees",
        default=None,
    )
    azimuth_deg: float = _azimuth()

    def __post_init__(self):
        n = len(self.t_s)
        if n < 2:
            raise ValueError(f"motion.t_s = {self.t_s!r}: needs at least two knots")
        t = np.asarray(self.t_s, dtype=float)
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ValueError(f"motion.t_s = {self.t_s!r}: must be finite and strictly increasing")
        for name in ("heavy_m", "light_m", "phi1_deg", "phi2_deg"):
            val = getattr(self, name)
            if val is not None and len(val) != n:
                raise ValueError(
                    f"motion.{name} has {len(val)} rows: must have one per knot of motion.t_s ({n})"
                )
        for name in ("heavy_m", "light_m"):
            for row in getattr(self, name):
                _vec3(f"motion.{name} row", row)
        check_keys(self, "motion.")

    def trajectory(self, t: np.ndarray) -> Trajectory:
        """The centres and angles at times ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        knots = np.asarray(self.t_s, dtype=float)

        def lerp(rows):
            a = np.asarray(rows, dtype=float)
            return np.stack([np.interp(t, knots, a[:, k]) for k in range(a.shape[1])], -1)

        zero = np.zeros(len(knots))
        phi1 = np.radians(self.phi1_deg if self.phi1_deg is not None else zero)
        phi2 = np.radians(self.phi2_deg if self.phi2_deg is not None else zero)
        return Trajectory(
            t,
            lerp(self.heavy_m),
            lerp(self.light_m),
            np.interp(t, knots, phi1),
            np.interp(t, knots, phi2),
            math.radians(self.azimuth_deg),
        )

    def min_distance(self) -> tuple[float, float]:
        """Exact minimum centre distance over the path and the time it occurs (m, s).

        The relative position is linear on each segment, so its minimum norm there is at
        the clipped vertex of a parabola.
        """
        d = np.asarray(self.light_m, float) - np.asarray(self.heavy_m, float)
        best = (float(np.linalg.norm(d[0])), float(self.t_s[0]))
        for k in range(len(d) - 1):
            a, b = d[k], d[k + 1] - d[k]
            bb = float(b @ b)
            s = 0.0 if bb == 0 else min(max(-float(a @ b) / bb, 0.0), 1.0)
            dist = float(np.linalg.norm(a + s * b))
            if dist < best[0]:
                best = (dist, self.t_s[k] + s * (self.t_s[k + 1] - self.t_s[k]))
        return best


@functools.lru_cache(maxsize=8)
def _contact_path(params, theta0: float, beta0: float) -> tuple[np.ndarray, ...]:
    """(T, θ, ξ, φ1, φ2) of one contact, from the model's dense output (cached)."""
    from sedtrack.model.contact import simulate

    run = simulate(params, theta0, beta0)
    if run.status != "separated":
        raise ValueError(
            f"motion: the contact model stopped with status {run.status!r} "
            f"(θ0 = {math.degrees(theta0):g}°)"
        )
    p = run.path
    return tuple(p[c].to_numpy(dtype=float) for c in ("T", "theta", "xi", "phi1", "phi2"))


@dataclass(frozen=True)
class ContactPath:
    """One contact from the two-roughness model (kind ``pair``, ``model = "contact"``).

    The roughness (heavy sphere's bumps: small_m, large_m, spacing_deg) and friction
    come from the scene's heavy sphere, λ and γ from both spheres (docs/model.md's ξS, ξL =
    2δ/(a1 + a2), ΦL, μf).  Scene time t maps to the model's T = (t − contact_s)·u1⁰/a1;
    before contact and after θ = π/2 the path holds still.  Between the model's dense
    output points θ, ξ, φ1, φ2 are interpolated linearly (the frames and truth.csv use
    the same interpolated values, so the truth is exact for the video).
    """

    theta0_deg: float = key(
        "initial angle θ0 of the line of centres from gravity",
        unit="degrees",
        check=Between(0, 90, "[)"),
    )
    beta0_deg: float = key(
        "initial angle β0 of the nearest large bump; any value, folded by whole periods ΦL "
        "into (−ΦL, 0] (sedtrack.files.units.fold_beta0)",
        unit="degrees",
        check=Finite(),
        default=0.0,
    )
    contact_s: float = key("scene time of first contact", unit="s", check=Finite(), default=0.0)
    azimuth_deg: float = _azimuth()
    light_centre_m: tuple[float, float, float] = _centre("the light sphere's (fixed) centre")
    closure: str = _closure()
    model: str = key(
        "'contact' (selects this motion)", check=OneOf(("contact",)), default="contact"
    )

    def __post_init__(self):
        check_keys(self, "motion.")

    def trajectory(self, t, scales, params) -> Trajectory:
        """Centres and angles at ``t`` (s) for PairScales ``scales`` and ContactParams."""
        beta0 = math.radians(self.beta0_deg)
        if params.phi_L is not None:
            beta0 = fold_beta0(beta0, params.phi_L)
        big_t, theta, xi, phi1, phi2 = _contact_path(params, math.radians(self.theta0_deg), beta0)
        a1, a2 = scales.radius1_m, scales.radius2_m
        t = np.asarray(t, dtype=float)
        # T = t·u1⁰/a1 in this order (scales.to_T divides by a1/u1⁰, which rounds
        # differently and would move data_samples' committed truth in the last digit)
        tt = (t - self.contact_s) * scales.u10_m_s / a1
        th, x = np.interp(tt, big_t, theta), np.interp(tt, big_t, xi)
        psi = math.radians(self.azimuth_deg)
        e = np.array([math.cos(psi), math.sin(psi), 0.0])
        e_r = np.sin(th)[:, None] * e - np.cos(th)[:, None] * np.array([0.0, 0.0, 1.0])
        light = np.broadcast_to(np.asarray(self.light_centre_m, float), (len(t), 3)).copy()
        heavy = light - ((a1 + a2) * (2.0 + x) / 2)[:, None] * e_r  # r = (a1+a2)s/2
        return Trajectory(
            t, heavy, light, np.interp(tt, big_t, phi1), np.interp(tt, big_t, phi2), psi
        )


def _smooth_pieces(big_t: np.ndarray) -> list[slice]:
    """The runs of a model path between its events (rows repeated at an event's T)."""
    cuts = [0, *(np.flatnonzero(np.diff(big_t) <= 0) + 1), len(big_t)]
    return [slice(a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True) if b > a]


def piecewise_cubic(big_t: np.ndarray, values: np.ndarray):
    """Interpolate the columns of ``values`` over ``big_t``, one cubic spline per run.

    Model paths are smooth between events and kinked at them (a stage change repeats
    the event's T), so each run between repeats gets its own not-a-knot spline (error
    O(h⁴) inside a run, h the output spacing) and a kink stays a kink; a run of one
    point is a constant.  Returns f(T) → array (len(T), n_columns); outside ``big_t``
    the end values are held.
    """
    big_t = np.asarray(big_t, dtype=float)
    values = np.asarray(values, dtype=float)
    pieces = [
        (
            big_t[p][0],
            big_t[p][-1],
            CubicSpline(big_t[p], values[p], axis=0) if p.stop - p.start > 1 else None,
            values[p][0],
        )
        for p in _smooth_pieces(big_t)
    ]

    def at(tt):
        tt = np.clip(np.asarray(tt, dtype=float), big_t[0], big_t[-1])
        out = np.empty((len(tt), values.shape[1]))
        done = np.zeros(len(tt), dtype=bool)
        for lo, hi, spline, const in pieces:
            inside = ~done & (tt >= lo) & (tt <= hi)
            out[inside] = spline(tt[inside]) if spline is not None else const
            done |= inside
        return out

    return at


@functools.lru_cache(maxsize=8)
def _encounter_path(params, offset: float, beta0: float, start: float):
    """(T, columns x1, z1, x2, z2, phi1, phi2, status) of one encounter (cached)."""
    from sedtrack.model.encounter import encounter

    run = encounter(params, offset, beta0, start=start)
    p = run.path
    return (
        p["T"].to_numpy(dtype=float),
        p[["x1", "z1", "x2", "z2", "phi1", "phi2"]].to_numpy(dtype=float),
        run.status,
    )


@dataclass(frozen=True)
class EncounterPath:
    """A whole encounter from ``model.encounter`` (kind ``pair``, ``model = "encounter"``).

    The heavy sphere starts far above the light one with a horizontal offset and falls
    past it (paper §2, figure 13); roughness and friction come from the scene's heavy
    sphere (its bumps, as in the paper's model; none: smooth spheres), λ and γ from both
    spheres.  Scene time t maps to the model's T = (t − contact_s)·u1⁰/a1, T = 0 at first
    contact (or at the closest approach without contact).  The model's lab frame (x, z),
    x the side the heavy sphere passes on, is placed in the world with x along −e,
    e = (cos ψ, sin ψ, 0), so that the pair table's θ (from e, docs/architecture.md) is the
    model's θ; rotation angles are the model's φ1, φ2.  Between the model's output
    points the centres and angles are cubic splines of T, one per run between events
    (:func:`piecewise_cubic`); the frames and truth.csv use the same values.
    """

    offset_m: float | None = key(
        "far-field horizontal offset Δy0 of the heavy sphere's centre, ≥ 0 (give it or offset)",
        unit="m",
        default=None,
    )
    offset: float | None = key(
        "the same as Δŷ0 = 2Δy0/(a1 + a2), ≥ 0 (give it or offset_m)", default=None
    )
    beta0_deg: float = key(
        "angle of the nearest large bump when the gap first meets the bump envelope; any "
        "value, folded by whole periods ΦL into (−ΦL, 0] (ignored without large bumps)",
        unit="degrees",
        check=Finite(),
        default=0.0,
    )
    contact_s: float = key("scene time of T = 0", unit="s", check=Finite(), default=0.0)
    azimuth_deg: float = _azimuth()
    light_centre_m: tuple[float, float, float] = _centre("the light sphere's centre at contact_s")
    start_distance_m: float | None = key(
        "centre distance at which the heavy sphere starts above the light one (and where the "
        "path ends below it), between 4 and 1000 mean radii (a1 + a2)/2 (default 20)",
        unit="m",
        check=Positive(),
        default=None,
    )
    closure: str = _closure()
    model: str = key(
        "'encounter' (selects this motion)", check=OneOf(("encounter",)), default="encounter"
    )

    def __post_init__(self):
        if self.model != "encounter":
            raise ValueError(f"motion.model = {self.model!r}: must be 'encounter'")
        if (self.offset_m is None) == (self.offset is None):
            raise ValueError("motion: give exactly one of offset_m (m) and offset (Δŷ0)")
        for name in ("offset_m", "offset"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v >= 0):
                raise ValueError(
                    f"motion.{name} = {v!r}: must be ≥ 0 (the side the heavy "
                    "sphere passes on is set by azimuth_deg; add 180 to mirror)"
                )
        check_keys(self, "motion.")

    def model_inputs(self, scales) -> tuple[float, float, float]:
        """(offset Δŷ0, β0 in rad, start s) for :func:`sedtrack.model.encounter.encounter`.

        ``scales`` is the pair's :class:`sedtrack.files.units.PairScales`; a value outside the
        model's range raises ValueError naming the scene key.
        """
        mean = scales.mean_radius_m
        start = 20.0 if self.start_distance_m is None else self.start_distance_m / mean
        if not 4.0 <= start <= 1e3:
            raise ValueError(
                f"motion.start_distance_m = {self.start_distance_m!r}: must be in "
                f"[{4 * mean:.6g}, {1e3 * mean:.6g}] m (4 to 1000 mean radii)"
            )
        offset = self.offset if self.offset is not None else self.offset_m / mean
        if not offset < 0.5 * start:
            key = "offset" if self.offset is not None else "offset_m"
            raise ValueError(
                f"motion.{key} = {getattr(self, key)!r}: must be below half the "
                f"start distance ({0.5 * start:g} mean radii, "
                f"{0.5 * start * mean:.6g} m)"
            )
        return offset, math.radians(self.beta0_deg), start

    def _path(self, scales, params):
        offset, beta0, start = self.model_inputs(scales)
        if params.phi_L is not None:
            beta0 = fold_beta0(beta0, params.phi_L)
        try:
            return _encounter_path(params, offset, beta0, start)
        except ValueError as err:  # the model names its own argument (beta0)
            raise ValueError(f"motion (beta0_deg = {self.beta0_deg!r}): {err}") from None

    def time_span(self, scales, params) -> tuple[float, float, str]:
        """The scene times (s) the encounter covers, from its start to its end, and the
        model's status ('separated', 'no contact', or why the encounter stopped early)."""
        big_t, _, status = self._path(scales, params)
        return (
            self.contact_s + scales.to_seconds(big_t[0]),
            self.contact_s + scales.to_seconds(big_t[-1]),
            status,
        )

    def trajectory(self, t, scales, params) -> Trajectory:
        """Centres and angles at ``t`` (s) for PairScales ``scales`` and ContactParams."""
        big_t, cols, _ = self._path(scales, params)
        at = piecewise_cubic(big_t, cols)
        t = np.asarray(t, dtype=float)
        x1, z1, x2, z2, phi1, phi2 = at(scales.to_T(t - self.contact_s)).T
        x0, z0 = at(np.array([0.0]))[0, 2:4]  # the light sphere at T = 0
        psi = math.radians(self.azimuth_deg)
        e = np.array([math.cos(psi), math.sin(psi), 0.0])
        up = np.array([0.0, 0.0, 1.0])
        c = np.asarray(self.light_centre_m, dtype=float)

        def world(x, z):
            return (
                c - scales.to_metres(x - x0)[:, None] * e + scales.to_metres(z - z0)[:, None] * up
            )

        return Trajectory(t, world(x1, z1), world(x2, z2), phi1, phi2, psi)


# --------------------------------------------------------------------------- inversion


def effective_time(t, t0: float, duration: float | None) -> np.ndarray:
    """R(t) = ∫_{t0}^{t} r dt' for the inversion ramp r of the module docstring (s)."""
    s = np.asarray(t, dtype=float) - t0
    if not duration:
        return np.clip(s, 0.0, None)
    tau = duration
    phase = np.pi * np.clip(s, 0.0, tau) / tau
    turning = np.where(s > tau / 2, (tau / np.pi) * (1.0 - np.sin(phase)), 0.0)
    return np.where(s >= tau, tau / np.pi + (s - tau), turning)


def _integrate_log_gap(rate, x0: float, r_max: float, r_eval: np.ndarray, carried=None):
    """Solve d ln x/dR = rate(x)/x from x(0) = x0; return x at ``r_eval`` ≥ 0.

    With ``carried`` also return C(R) = ∫_0^R carried(x) dR', integrated alongside.
    The logarithm keeps the near-contact start, where x grows exponentially, well
    conditioned (docs/model.md, "Physically sensible, and numerically stable": ξ → ξS in
    NC).  Tolerances (rtol 1e-11) are far below any pixel: the truth is exact to the
    precision of double arithmetic.
    """
    r_eval = np.asarray(r_eval, dtype=float)
    if r_max <= 0:
        x = np.full_like(r_eval, x0)
        return x if carried is None else (x, np.zeros_like(r_eval))

    def rhs(_r, y):
        x = math.exp(y[0])
        out = [rate(x) / x]
        if carried is not None:
            out.append(float(carried(x)))
        return out

    y0 = [math.log(x0)] + ([0.0] if carried is not None else [])
    sol = solve_ivp(
        rhs, (0.0, r_max), y0, method="DOP853", rtol=1e-11, atol=1e-13, dense_output=True
    )
    if not sol.success:
        raise RuntimeError(f"fall integration failed: {sol.message}")
    y = sol.sol(np.clip(r_eval, 0.0, r_max))
    y = y.reshape(len(y0), -1)
    x = np.where(r_eval > 0, np.exp(y[0]).reshape(r_eval.shape), x0)  # exact at rest
    return x if carried is None else (x, y[1].reshape(r_eval.shape))


def lubrication_plane_gap(delta0_over_a: float, u0_r_over_a) -> np.ndarray:
    """Closed form of the lubrication fall dδ/dt = U0 δ/(a + δ), in units of a.

    a ln(δ/δ0) + (δ − δ0) = U0 R, so (δ/a) e^{δ/a} = (δ0/a) e^{δ0/a + U0R/a} and
    δ/a = W((δ0/a)·exp(δ0/a + U0R/a)) with W the principal Lambert function (computed
    in logarithms for large arguments).  The reference for :class:`PlaneFall`'s
    integration under the same law.
    """
    log_arg = math.log(delta0_over_a) + delta0_over_a + np.asarray(u0_r_over_a, float)
    small = log_arg < 600
    out = np.empty_like(log_arg)
    out[small] = lambertw(np.exp(log_arg[small])).real
    # W(e^L) = L − ln W: a few fixed-point steps converge for L ≥ 600
    w = log_arg[~small].copy()
    for _ in range(8):
        w = log_arg[~small] - np.log(w)
    out[~small] = w
    return out


LAWS = ("exact", "lubrication")


def _check_law(law: str) -> None:
    if law not in LAWS:
        raise ValueError(f"motion.law = {law!r}: must be one of {LAWS}")


def plane_mobility(law: str = "exact"):
    """U/U0 of a sphere moving normal to a plane, as a function of the gap h = δ/a.

    ``exact``: Brenner (1961), :func:`sedtrack.model.sphere_plane.normal_mobility`;
    ``lubrication``: h/(1 + h), the law behind eq. (3.1).
    """
    _check_law(law)
    if law == "exact":
        from sedtrack.model.sphere_plane import normal_mobility

        return normal_mobility
    return lambda h: h / (1.0 + h)


@dataclass(frozen=True)
class PlaneFall:
    """A sphere falling away from the plane above it after inversion (kind ``plane``)."""

    gap0_m: float = key(
        "gap δ0 between the sphere's nominal surface and the plane at rest",
        unit="m",
        check=Positive(),
    )
    inversion_s: float = key("the instant t0 the fall starts", unit="s", check=Finite())
    plane_z_m: float = key(
        "height of the plane's lower face", unit="m", check=Finite(), default=0.0
    )
    position_m: tuple[float, float] = key(
        "the sphere's horizontal position",
        unit="m",
        check=Vector("[x, y]", Finite()),
        default=(0.0, 0.0),
    )
    inversion_duration_s: float | None = key(
        "a finite inversion (the ramp of the module docstring); absent: instantaneous",
        unit="s",
        check=Positive(),
        default=None,
    )
    law: str = key(
        "'exact' (Brenner 1961) or 'lubrication' (δ/(a + δ))",
        check=OneOf(LAWS),
        default="exact",
    )

    def __post_init__(self):
        check_keys(self, "motion.")

    def gap(self, t, radius_m: float, u0: float) -> np.ndarray:
        """Gap δ(t) (m) for a sphere of radius ``radius_m`` with Stokes velocity ``u0``."""
        f = plane_mobility(self.law)
        r = effective_time(t, self.inversion_s, self.inversion_duration_s) * u0 / radius_m
        h = _integrate_log_gap(f, self.gap0_m / radius_m, float(np.max(r, initial=0.0)), r)
        return h * radius_m

    def trajectory(self, t, radius_m: float, u0: float) -> Trajectory:
        """The sphere's centre below the plane (``light`` is NaN, angles 0)."""
        t = np.asarray(t, dtype=float)
        z = self.plane_z_m - radius_m - self.gap(t, radius_m, u0)
        heavy = np.stack(
            [np.full_like(t, self.position_m[0]), np.full_like(t, self.position_m[1]), z], -1
        )
        zero = np.zeros_like(t)
        return Trajectory(t, heavy, np.full_like(heavy, np.nan), zero, zero)


# --------------------------------------------------------------------------- inverted pair


def pair_mobility(lam: float, gamma: float, law: str = "exact"):
    """(L(ξ), S(ξ)) for the inverted pair, vectorised over ξ.

    L is the relative mobility along the line of centres, eq. (2.13) (``exact``) or its
    leading order L1 ξ, eq. (2.16) (``lubrication``).  S = (u1 + u2)/u1⁰ is the sum of
    the two centres' downward speeds at θ = π from eqs. (2.8)–(2.9):
    S = x11a + 2λ³γ x12a/(1+λ) + 2 x21a/(1+λ) + λ²γ x22a, with x21a = x12a in the
    Jeffrey & Onishi normalisation.
    """
    from sedtrack.model.hydrodynamics import (
        mobility_functions,
        near_contact_constants,
        relative_mobility,
    )

    _check_law(law)

    def total(xi):
        m = mobility_functions(lam, 2.0 + np.asarray(xi, dtype=float))
        return (
            m.x11a
            + m.x12a * 2 * lam**3 * gamma / (1 + lam)
            + 2 / (1 + lam) * m.x12a
            + lam**2 * gamma * m.x22a
        )

    if law == "exact":
        return (lambda xi: relative_mobility(lam, gamma, 2.0 + np.asarray(xi, float))[0]), total
    return near_contact_constants(lam, gamma).L, total


def _tabulated(funcs, lo: float, hi: float, n: int = 385):
    """Cubic splines in ln ξ of ln f for each vectorised f, on [lo, hi] (geometric grid).

    The two-sphere functions are costly on their reference path, and an ODE calls them
    hundreds of times; one vectorised call on the grid and a spline (error ~h⁴,
    h = ln(hi/lo)/n; the tests compare it with direct quadrature) keep a scene cheap.
    """
    grid = np.geomspace(lo, hi, n)
    lg = np.log(grid)
    splines = [CubicSpline(lg, np.log(f(grid))) for f in funcs]
    return [lambda x, s=s: np.exp(s(np.log(x))) for s in splines]


@dataclass(frozen=True)
class InvertedPairFall:
    """The heavy sphere directly below the light one falls away (kind ``inverted-pair``)."""

    gap0_m: float = key(
        "nominal surface gap at rest; ξ0 = 2·gap0/(a1 + a2)", unit="m", check=Positive()
    )
    inversion_s: float = key("the instant t0 the fall starts", unit="s", check=Finite())
    light_centre_m: tuple[float, float, float] = _centre("the light sphere's centre at rest")
    inversion_duration_s: float | None = key(
        "a finite inversion; absent: instantaneous", unit="s", check=Positive(), default=None
    )
    law: str = key(
        "'exact' (L from eq. 2.13) or 'lubrication' (L = L1 ξ, eq. 2.16)",
        check=OneOf(LAWS),
        default="exact",
    )
    theta_deg: float = key(
        "θ of the line of centres in the cameras' frame (the pair table's θ, whose 180° is the "
        "heavy sphere straight below the light one)",
        unit="degrees",
        check=Between(0.0, 180.0, "(]"),
        default=180.0,
    )

    def __post_init__(self):
        check_keys(self, "motion.")

    def trajectory(self, t, scales) -> Trajectory:
        """Both centres at ``t`` (s) for the pair's PairScales ``scales`` (a1, a2, λ, γ, u1⁰).

        ξ follows dξ/dT = 2(1 − λ²γ)L(ξ)/(1 + λ) (eq. 2.12 at θ = π); the two centres
        follow from the growth of the gap, ∫(u1 − u2) dt, and the sum of the two
        downward speeds from eqs. (2.8)–(2.9), ∫(u1 + u2) dt, integrated alongside ξ:
        the heavy sphere drops by half their sum, the light one by half their difference.
        """
        a1, a2, lam, gamma = scales.radius1_m, scales.radius2_m, scales.lam, scales.gamma
        c = 2 * (1 - lam**2 * gamma) / (1 + lam)
        t = np.asarray(t, dtype=float)
        # T = t·u1⁰/a1 in this order, as in ContactPath.trajectory
        big_t = effective_time(t, self.inversion_s, self.inversion_duration_s) * scales.u10_m_s / a1
        t_max = float(np.max(big_t, initial=0.0))
        xi0 = scales.to_xi(self.gap0_m)
        mob = pair_mobility(lam, gamma, self.law)
        # bound ξ for the table: the exact L < 1 (it rises to 1 far apart), so
        # ξ ≤ ξ0 + cT; the leading-order L = L1 ξ gives ξ = ξ0 exp(c L1 T)
        if self.law == "exact":
            hi = xi0 + 1.05 * c * t_max
        else:
            hi = xi0 * math.exp(1.05 * c * float(mob[0](1.0)) * t_max)
        L, total = _tabulated(mob, xi0, hi + 1e-9 * xi0)
        xi, drop_sum = _integrate_log_gap(lambda x: c * L(x), xi0, t_max, big_t, total)
        if xi.max(initial=xi0) > hi:
            raise RuntimeError(f"ξ reached {xi.max():g}, beyond the table's bound {hi:g}")
        drop_sum = drop_sum * a1  # ∫(u1 + u2) dt in m, downwards
        sep = (xi - xi0) * (a1 + a2) / 2  # increase of the gap (m)
        drop1 = (drop_sum + sep) / 2
        drop2 = (drop_sum - sep) / 2
        x2, y2, z2 = self.light_centre_m
        z1_rest = z2 - (a1 + a2) - self.gap0_m
        heavy = np.stack([np.full_like(t, x2), np.full_like(t, y2), z1_rest - drop1], -1)
        light = np.stack([np.full_like(t, x2), np.full_like(t, y2), z2 - drop2], -1)
        if self.theta_deg != 180.0:
            heavy, light = (_turned(c, self.light_centre_m, self.theta_deg) for c in (heavy, light))
        zero = np.zeros_like(t)
        return Trajectory(t, heavy, light, zero, zero)


def _turned(centres: np.ndarray, pivot, theta_deg: float) -> np.ndarray:
    """``centres`` (n × 3, m) rotated in the x–z plane about ``pivot`` by π − θ.

    The rotation takes the straight-up direction (0, 0, 1) of the light sphere seen from
    the heavy one to (sin θ, 0, −cos θ), which the pair table reads as θ.
    """
    phi = math.pi - math.radians(theta_deg)
    c, s = math.cos(phi), math.sin(phi)
    rel = centres - np.asarray(pivot, dtype=float)
    out = centres.copy()
    out[:, 0] = pivot[0] + c * rel[:, 0] + s * rel[:, 2]
    out[:, 2] = pivot[2] - s * rel[:, 0] + c * rel[:, 2]
    return out
