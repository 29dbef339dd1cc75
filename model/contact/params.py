"""Parameters of one two-sphere contact problem (paper §2, §4), frozen and validated.

Everything is dimensionless (paper scaling: lengths by a1, forces by 6πμa1u1⁰) and
angles are radians.  Roughness composes: give both ``xi_L`` (with ``phi_L``) and
``xi_S`` for the two-scale model, only ``xi_S`` for the single-scale roll/slip model
(Davis 1992), only ``xi_L``/``phi_L`` for sparse large bumps on otherwise smooth
spheres, or neither for smooth spheres, which never touch.  Absent means absent
(``None``), not zero.

Closures (see ``model/README.md``):

``"paper"``
    κ = 2 in the bump profile ξ = ξL − β1²/(κλ) (the factor the printed figures
    imply), leading-order lubrication (L = L1ξ, Reynolds resistance, contact
    kinematics at s = 2) and the squeeze term of eq. (2.32) derived from that same
    profile.  The squeeze *as printed* (dξ/dβ1 of κ = 1) is the knob
    ``squeeze="printed"``; it does not reproduce figure 4's printed (θ, β1, ξ)
    triples, the profile-consistent one does (reports/paper/README.md compares them).
``"consistent"``
    κ = 1 (the two-sphere geometry of eq. 2.30), the full L(ξ) and the full radial
    resistance from the x-functions, the squeeze term derived from the same profile
    and the exact centre distance in the rotation rate of the line of centres.

The knobs behind the presets are plain fields (``kappa``, ``order``, ``squeeze``);
a field left ``None`` takes the value of the named closure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

#: Knob values of each named closure.
CLOSURES: dict[str, dict[str, object]] = {
    "paper": {"kappa": 2.0, "order": "leading", "squeeze": "profile"},
    "consistent": {"kappa": 1.0, "order": "full", "squeeze": "profile"},
}
ORDERS = ("leading", "full")
SQUEEZES = ("printed", "profile")

#: Size ratios the mobility functions are validated for (reports/hydrodynamics.md).
LAM_RANGE = (0.01, 100.0)
#: Roughness heights must be small against the radii for the model to hold.
XI_MAX = 0.5


def interval(low: float, high: float, low_open: bool = True, high_open: bool = False) -> str:
    """``(low, high]`` and the like, bounds printed with ``:g``."""
    return f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"


class RangeError(ValueError):
    """A number outside its allowed range: the ``ValueError`` of every range check here.

    It carries the field, the value and the bounds (in the model's units: radians for
    angles), so that a boundary which shows the field in other units (degrees on the
    command line) can restate it with :meth:`restate` instead of parsing the message.

    Parameters
    ----------
    field : str
        Name of the field or argument.
    value : object
        The value given.
    low, high : float
        Bounds of the allowed range; ``low_open``/``high_open`` say whether each is
        excluded.
    allowed : str, optional
        How the message spells the range (default :func:`interval` of the bounds).
    """

    def __init__(
        self,
        field: str,
        value: object,
        low: float,
        high: float,
        low_open: bool = True,
        high_open: bool = False,
        allowed: str | None = None,
    ) -> None:
        self.field, self.value = field, value
        self.low, self.high, self.low_open, self.high_open = low, high, low_open, high_open
        allowed = allowed if allowed is not None else interval(low, high, low_open, high_open)
        super().__init__(f"{field} = {value!r} is outside the allowed range {allowed}")

    def restate(self, name: str, value: object, scale: float, unit: str) -> str:
        """The message for ``name`` given as ``value`` in units where the bounds are × ``scale``."""
        allowed = interval(self.low * scale, self.high * scale, self.low_open, self.high_open)
        return f"{name} = {value!r} is outside the allowed range {allowed} {unit}"


def _check_number(
    name: str,
    value: object,
    low: float,
    high: float,
    low_open: bool = True,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a float or raise :class:`RangeError` naming field and range."""
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        allowed = interval(low, high, low_open, high_open)
        raise ValueError(f"{name} = {value!r} is not a number; allowed range {allowed}") from None
    ok = math.isfinite(x) or (math.isinf(high) and x == high and not high_open)
    ok = ok and (x > low if low_open else x >= low) and (x < high if high_open else x <= high)
    if not ok:
        raise RangeError(name, value, low, high, low_open, high_open)
    return x


@dataclass(frozen=True)
class ContactParams:
    """Roughness, friction, densities and sizes of one sphere pair (dimensionless).

    Parameters
    ----------
    xi_L, xi_S : float or None
        Large and small bump heights, ξ = 2δ/(a1 + a2); ``None`` when absent.
        0 < xi_S < xi_L ≤ 0.5.
    phi_L : float or None
        Equatorial angle between neighbouring large bumps (rad), 0 < ΦL ≤ π/2;
        required exactly when ``xi_L`` is given.
    gamma : float
        γ = (ρ2 − ρ)/(ρ1 − ρ); λ²γ < 1 (sphere 1 must have the larger Stokes velocity).
    lam : float
        λ = a2/a1, within [0.01, 100].
    mu_f : float
        Friction coefficient, 0 ≤ μf ≤ 100.
    closure : {"paper", "consistent"}
        Named preset for the knobs below.
    kappa : float, optional
        Profile factor κ in ξ = ξL − β1²/(κλ), 0 < κ ≤ 10.
    order : {"leading", "full"}, optional
        Lubrication order: L = L1ξ and the Reynolds resistance (2.18) with contact
        kinematics at s = 2, or L(ξ) and the full resistance from the x-functions.
    squeeze : {"printed", "profile"}, optional
        Squeeze term of (2.32) as printed (dξ/dβ1 of κ = 1), or derived from the
        profile with this ``kappa``.
    """

    xi_L: float | None
    xi_S: float | None
    phi_L: float | None
    gamma: float
    lam: float
    mu_f: float
    closure: str = "consistent"
    kappa: float | None = None
    order: str | None = None
    squeeze: str | None = None

    def __post_init__(self) -> None:
        if self.closure not in CLOSURES:
            raise ValueError(f"closure = {self.closure!r}; allowed: {', '.join(CLOSURES)}")
        for name, default in CLOSURES[self.closure].items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, default)
        set_ = lambda name, v: object.__setattr__(self, name, v)  # noqa: E731
        set_("lam", _check_number("lam", self.lam, *LAM_RANGE, low_open=False))
        set_("gamma", _check_number("gamma", self.gamma, -math.inf, math.inf, low_open=True))
        if self.lam**2 * self.gamma >= 1.0:
            raise ValueError(
                f"gamma = {self.gamma!r} with lam = {self.lam!r} gives lam²·gamma = "
                f"{self.lam**2 * self.gamma:g}; allowed range lam²·gamma < 1 (sphere 1 must "
                "settle faster: swap the spheres)"
            )
        set_("mu_f", _check_number("mu_f", self.mu_f, 0.0, 100.0, low_open=False))
        set_("kappa", _check_number("kappa", self.kappa, 0.0, 10.0))
        if self.order not in ORDERS:
            raise ValueError(f"order = {self.order!r}; allowed: {', '.join(ORDERS)}")
        if self.squeeze not in SQUEEZES:
            raise ValueError(f"squeeze = {self.squeeze!r}; allowed: {', '.join(SQUEEZES)}")
        if self.xi_L is not None:
            set_("xi_L", _check_number("xi_L", self.xi_L, 0.0, XI_MAX))
            if self.phi_L is None:
                raise ValueError(
                    "phi_L = None: large bumps (xi_L) need their spacing phi_L in (0, pi/2]"
                )
            set_("phi_L", _check_number("phi_L", self.phi_L, 0.0, math.pi / 2))
        elif self.phi_L is not None:
            raise ValueError(
                f"phi_L = {self.phi_L!r} given without large bumps; allowed: None when xi_L is None"
            )
        if self.xi_S is not None:
            high = XI_MAX if self.xi_L is None else self.xi_L
            set_(
                "xi_S", _check_number("xi_S", self.xi_S, 0.0, high, high_open=self.xi_L is not None)
            )

    # -- roughness composition -------------------------------------------------
    @property
    def has_large(self) -> bool:
        """Large bumps present."""
        return self.xi_L is not None

    @property
    def has_small(self) -> bool:
        """Small bumps present."""
        return self.xi_S is not None

    @property
    def floor(self) -> float:
        """Smallest gap the roughness allows: ξS, or 0 without small bumps."""
        return self.xi_S if self.xi_S is not None else 0.0

    def profile(self, beta):
        """Gap when pivoting on a large bump at angle β, ξ = ξL − β²/(κλ) (eq. 2.30, κ);
        β a float or an array."""
        return self.xi_L - beta * beta / (self.kappa * self.lam)

    @property
    def beta_gap(self) -> float:
        """|β| at which a large bump's profile meets the floor, √(κλ(ξL − ξS))."""
        return math.sqrt(self.kappa * self.lam * (self.xi_L - self.floor))

    @property
    def phi_L_min(self) -> float:
        """Smallest spacing that lets small bumps touch between two large ones (2.43, κ)."""
        return 2.0 * self.beta_gap

    def with_(self, **changes: object) -> ContactParams:
        """A copy with some fields changed (validated again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        if "closure" in changes:
            for name in ("kappa", "order", "squeeze"):
                values[name] = None
        values.update(changes)
        return ContactParams(**values)
