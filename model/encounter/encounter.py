"""One whole encounter: approach, contact, separation (paper §2, figure 13).

The heavy sphere 1 starts far above the light sphere 2 with horizontal offset
Δŷ0 = 2Δy0/(a1 + a2) (``offset``).  Free motion (2.12)–(2.15) (:mod:`.free`) brings the
gap down to the bump envelope (ξL, or ξS without large bumps); there the contact model
(:func:`sedtrack.model.contact.simulate`, started without contact at that gap, with the nearest
large bump at ``beta0``) takes over with the closure's own near-contact forms and runs
through the contact stages past θ = π/2 until contact is over for good: free, past π/2,
with the gap back at the bump envelope (``simulate(..., theta_end=π)``);
free motion then carries the pair apart.  The hand-overs in and out are both at the
envelope and without contact, so ξ is continuous at both, and so is dξ/dT with the
consistent closure (both sides are the full eq. 2.12); with the paper closure the
contact model's L = L1ξ makes dξ/dT jump there by the factor L(ξ)/(L1ξ) (tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.integrate import cumulative_trapezoid

from ..contact import ContactParams, simulate
from ..contact.simulate import EVENT_COLUMNS
from . import free
from .lab_frame import contact_velocities, lab_velocity

PATH_COLUMNS = (
    "T",
    "dx",
    "dz",
    "xi",
    "theta",
    "beta1",
    "stage",
    "mode",
    "x1",
    "z1",
    "x2",
    "z2",
    "phi1",
    "phi2",
)
#: Smallest gap followed without contact (smooth spheres head-on approach it forever).
XI_FLOOR = 1e-10
#: Labels of the events that make the first physical contact.
CONTACT_LABELS = ("CL", "CS", "C2L", "CSL")


@dataclass(frozen=True)
class Encounter:
    """The result of :func:`encounter` (dimensionless; ``sedtrack`` converts with u1⁰).

    Attributes
    ----------
    path : pandas.DataFrame
        ``T`` (0 at first contact, or at the closest approach without contact), the
        relative position of sphere 1 from sphere 2 ``dx, dz`` in (a1+a2)/2 (figure 13's
        Δx̂, Δẑ), ``xi``, ``theta`` (rad), ``beta1`` (rad, nearest bump on sphere 1),
        ``stage`` ("approach", the contact stages, "separation"), ``mode``, the lab
        positions ``x1, z1, x2, z2`` over a1 (z up, sphere 2 starts at the origin) and
        the rotation angles ``phi1, phi2`` (rad, positive in the sense of increasing θ).
    events : pandas.DataFrame
        The contact model's events (T shifted as in ``path``); empty without contact.
    status : {"separated", "no contact", "fixed point"}
        "fixed point": head-on (offset 0), θ stays 0 and the pair never separates.
    lateral_displacement : float
        Far-field offset after minus before, in (a1+a2)/2, signed like ``offset`` (0 for
        smooth spheres by fore–aft symmetry); NaN for a fixed point.
    theta_contact : float
        θ where the gap met the bump envelope (NaN without contact).
    """

    params: ContactParams
    offset: float
    beta0: float
    path: pd.DataFrame
    events: pd.DataFrame
    status: str
    lateral_displacement: float
    theta_contact: float


def _no_events() -> pd.DataFrame:
    return pd.DataFrame(columns=list(EVENT_COLUMNS))


def _check(params: ContactParams, offset: float, beta0: float, start: float) -> None:
    if not isinstance(params, ContactParams):
        raise ValueError(f"params = {params!r} must be a ContactParams")
    if not (math.isfinite(start) and 4.0 <= start <= 1e3):
        raise ValueError(f"start = {start!r} is outside the allowed range [4, 1000]")
    if not (math.isfinite(offset) and abs(offset) < 0.5 * start):
        raise ValueError(
            f"offset = {offset!r} is outside the allowed range "
            f"(-{0.5 * start:g}, {0.5 * start:g}) (|offset| < start/2)"
        )
    if params.has_large and not -params.phi_L <= beta0 <= 0.0:
        raise ValueError(
            f"beta0 = {beta0!r} is outside the allowed range [-phi_L, 0] = [{-params.phi_L:g}, 0]"
        )


def _free_frame(T, ys, stage: str, beta_ref: tuple[float, float, float]) -> pd.DataFrame:
    """Path rows of a free segment; β1 follows dβ1/dT = ω̂1 − ω̂ from a reference state."""
    beta_c, phi1_c, theta_c = beta_ref
    return pd.DataFrame(
        {
            "T": T,
            "xi": np.exp(ys[:, free.U]),
            "theta": ys[:, free.THETA],
            "beta1": beta_c + (ys[:, free.PHI1] - phi1_c) - (ys[:, free.THETA] - theta_c),
            "stage": stage,
            "mode": "none",
            "x2": ys[:, free.X2],
            "z2": ys[:, free.Z2],
            "phi1": ys[:, free.PHI1],
            "phi2": ys[:, free.PHI2],
        }
    )


def _contact_frame(
    params: ContactParams, path: pd.DataFrame, y_hand: np.ndarray, t_hand: float
) -> pd.DataFrame:
    """Contact-model rows in the encounter's frame, sphere 2 moved by (2.25)–(2.26)."""
    lam, gamma = params.lam, params.gamma
    v = np.empty((len(path), 2))
    for i, (th, xi, f_t, w1) in enumerate(
        zip(path.theta, path.xi, path.f_t, path.omega1, strict=True)
    ):
        u = contact_velocities(lam, gamma, 2.0 + xi, th, f_t, w1)
        v[i] = lab_velocity(u[2], u[3], th)
    T = path["T"].to_numpy()
    return pd.DataFrame(
        {
            "T": T + t_hand,
            "xi": path.xi,
            "theta": path.theta,
            "beta1": path.beta1,
            "stage": path.stage,
            "mode": path["mode"],
            "x2": y_hand[free.X2] + cumulative_trapezoid(v[:, 0], T, initial=0.0),
            "z2": y_hand[free.Z2] + cumulative_trapezoid(v[:, 1], T, initial=0.0),
            "phi1": y_hand[free.PHI1] + path.phi1,
            "phi2": y_hand[free.PHI2] + path.phi2,
        }
    )


def encounter(
    params: ContactParams,
    offset: float,
    beta0: float = 0.0,
    *,
    start: float = 20.0,
    rtol: float = 1e-8,
    atol: float = 1e-11,
) -> Encounter:
    """The relative trajectory of figure 13 and the lab-frame motion of both spheres.

    Parameters
    ----------
    params : ContactParams
        Roughness, friction, λ, γ and the closure (smooth spheres: no roughness).
    offset : float
        Far-field horizontal offset Δŷ0 = 2Δy0/(a1+a2); the sign picks the side
        (a negative offset mirrors the encounter in x).
    beta0 : float
        Angle (rad) of the nearest large bump on sphere 1 when the gap first meets the
        bump envelope, in [−ΦL, 0]; ignored without large bumps.
    start : float
        Centre distance s = 2r/(a1+a2) where the free motion starts and ends, in
        [4, 1000]; the far-field offset is corrected to it exactly (free.tail_factor).
    rtol, atol : float
        Solver tolerances (free motion and the contact model).
    """
    offset, beta0, start = float(offset), float(beta0), float(start)
    _check(params, offset, beta0, start)
    lam, gamma = params.lam, params.gamma
    side = -1.0 if offset < 0 else 1.0
    rho_in = abs(offset)
    rho0 = rho_in * free.tail_factor(lam, gamma, start)
    if rho0 >= start:
        raise ValueError(f"offset = {offset!r} is too large for start = {start!r}")
    y0 = np.array([math.log(start - 2.0), math.asin(rho0 / start), 0.0, 0.0, 0.0, 0.0])
    rough = params.has_large or params.has_small
    envelope = params.xi_L if params.has_large else (params.xi_S if rough else XI_FLOOR)
    t_max = 1e4 * (1.0 + lam) / (1.0 - lam**2 * gamma)
    log_far, log_envelope = math.log(start - 2.0), math.log(envelope)
    far = free.event(lambda y: y[free.U] - log_far, 1.0)
    meet = free.event(lambda y: y[free.U] - log_envelope, -1.0)
    kw = {"rtol": rtol, "atol": atol}
    T, ys, hit = free.integrate(lam, gamma, y0, 0.0, [meet, far], t_max, **kw)
    if hit is None:
        raise RuntimeError(f"free motion did not finish by T = {t_max:g}")
    if hit == 1:  # passed without touching: T = 0 at the closest approach (θ = π/2)
        t0 = float(np.interp(math.pi / 2, ys[:, free.THETA], T))
        approach = _free_frame(T - t0, ys, "separation", (beta0, 0.0, 0.0))
        approach.loc[approach.theta < math.pi / 2, "stage"] = "approach"
        return _result(
            params,
            offset,
            beta0,
            side,
            [approach],
            _no_events(),
            "no contact",
            rho_in,
            start,
            math.nan,
        )
    y_hand, t_hand = ys[-1].copy(), float(T[-1])
    theta_c = float(y_hand[free.THETA])
    if not rough:  # smooth and head-on: the gap closes forever at θ = 0
        frame = _free_frame(T - t_hand, ys, "approach", (beta0, 0.0, theta_c))
        return _result(
            params,
            offset,
            beta0,
            side,
            [frame],
            _no_events(),
            "fixed point",
            rho_in,
            start,
            theta_c,
        )
    ref = (beta0, float(y_hand[free.PHI1]), theta_c)
    xi0 = envelope if params.has_large else None
    contact = simulate(
        params,
        min(theta_c, math.nextafter(math.pi / 2, 0.0)),
        beta0,
        xi0=xi0,
        theta_end=math.pi,
        rtol=rtol,
        atol=atol,
    )
    touch = contact.events[contact.events.label.isin(CONTACT_LABELS)]
    t_touch = float(touch["T"].iloc[0]) if len(touch) else 0.0
    shift = -t_hand - t_touch
    frames = [
        _free_frame(T + shift, ys, "approach", ref),
        _contact_frame(params, contact.path, y_hand, shift + t_hand),
    ]
    events = contact.events.assign(T=contact.events["T"] + shift + t_hand)
    if contact.status != "separated":
        return _result(
            params, offset, beta0, side, frames, events, contact.status, rho_in, start, theta_c
        )
    last = frames[-1].iloc[-1]
    y1 = np.array([math.log(last.xi), last.theta, last.phi1, last.phi2, last.x2, last.z2])
    T2, ys2, hit2 = free.integrate(lam, gamma, y1, float(last["T"]), [far], t_max, **kw)
    if hit2 is None:
        raise RuntimeError(f"separation did not finish by T = {t_max:g}")
    frames.append(
        _free_frame(T2, ys2, "separation", (float(last.beta1), float(last.phi1), float(last.theta)))
    )
    return _result(params, offset, beta0, side, frames, events, "separated", rho_in, start, theta_c)


def _result(
    params, offset, beta0, side, frames, events, status, rho_in, start, theta_c
) -> Encounter:
    path = pd.concat(frames, ignore_index=True)
    s = 2.0 + path.xi.to_numpy()
    theta = path.theta.to_numpy()
    r_hat = 0.5 * (1.0 + params.lam) * s
    path["x2"] *= side
    path["dx"] = side * s * np.sin(theta)
    path["dz"] = s * np.cos(theta)
    path["x1"] = path.x2 + side * r_hat * np.sin(theta)
    path["z1"] = path.z2 + r_hat * np.cos(theta)
    if status == "fixed point":
        shift = math.nan
    else:
        rho_out = abs(path.dx.iloc[-1]) / free.tail_factor(params.lam, params.gamma, start)
        shift = side * (rho_out - rho_in)
    return Encounter(
        params=params,
        offset=offset,
        beta0=beta0,
        path=path[list(PATH_COLUMNS)],
        events=events,
        status=status,
        lateral_displacement=shift,
        theta_contact=theta_c,
    )
