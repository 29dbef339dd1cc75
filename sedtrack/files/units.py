"""SI ↔ the model's dimensionless scaling (paper §2).

Lengths are scaled by a1, velocities by the Stokes velocity of the heavy sphere,
u1⁰ = 2(ρ1 − ρ)g a1²/(9μ) (from eq. 2.6, 6πμa1u1⁰ = (4/3)πa1³(ρ1 − ρ)g), time by
a1/u1⁰ (T = t·u1⁰/a1) and gaps by the mean radius, ξ = 2δ/(a1 + a2).  The two density
and size ratios are γ = (ρ2 − ρ)/(ρ1 − ρ) and λ = a2/a1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from sedtrack.files.toml_schema import positive

if TYPE_CHECKING:
    import pandas as pd

#: Standard gravity (m/s²).
G_STANDARD = 9.80665


def stokes_velocity(
    radius_m: float,
    density_kg_m3: float,
    fluid_density_kg_m3: float,
    viscosity_pa_s: float,
    gravity_m_s2: float = G_STANDARD,
) -> float:
    """Settling speed (m/s) of an isolated sphere, u⁰ = 2(ρs − ρ)g a²/(9μ).

    From the balance of Stokes drag and buoyant weight, 6πμa u⁰ = (4/3)πa³(ρs − ρ)g
    (eq. 2.6 for sphere 1, 2.7 for sphere 2); sphere 1's is the model's velocity scale u1⁰.
    """
    return (
        2.0
        * (density_kg_m3 - fluid_density_kg_m3)
        * gravity_m_s2
        * radius_m**2
        / (9.0 * viscosity_pa_s)
    )


@dataclass(frozen=True)
class PairScales:
    """Radii (m), densities (kg/m³), viscosity (Pa s) and gravity (m/s²) of one pair.

    Sphere 1 is the heavy one (larger Stokes velocity); ρ1 > ρ is required.
    """

    radius1_m: float
    radius2_m: float
    density1_kg_m3: float
    density2_kg_m3: float
    fluid_density_kg_m3: float
    viscosity_pa_s: float
    gravity_m_s2: float = G_STANDARD

    def __post_init__(self) -> None:
        for name, unit in (
            ("radius1_m", "m"),
            ("radius2_m", "m"),
            ("density1_kg_m3", "kg/m³"),
            ("density2_kg_m3", "kg/m³"),
            ("fluid_density_kg_m3", "kg/m³"),
            ("viscosity_pa_s", "Pa s"),
            ("gravity_m_s2", "m/s²"),
        ):
            object.__setattr__(self, name, positive(name, getattr(self, name), unit))
        if self.density1_kg_m3 <= self.fluid_density_kg_m3:
            raise ValueError(
                f"density1_kg_m3 = {self.density1_kg_m3!r} must exceed "
                f"fluid_density_kg_m3 = {self.fluid_density_kg_m3!r} "
                "(sphere 1 must settle)"
            )
        if self.lam**2 * self.gamma >= 1.0:
            raise ValueError(
                f"density2_kg_m3 = {self.density2_kg_m3!r} with radius2_m = "
                f"{self.radius2_m!r} gives λ²γ = {self.lam**2 * self.gamma:.6g}"
                " ≥ 1 (λ = a2/a1, γ = (ρ2 − ρ)/(ρ1 − ρ)); allowed range < 1 "
                "(sphere 1 must settle faster: swap the spheres)"
            )

    @property
    def lam(self) -> float:
        """λ = a2/a1."""
        return self.radius2_m / self.radius1_m

    @property
    def gamma(self) -> float:
        """γ = (ρ2 − ρ)/(ρ1 − ρ)."""
        rho = self.fluid_density_kg_m3
        return (self.density2_kg_m3 - rho) / (self.density1_kg_m3 - rho)

    @property
    def u10_m_s(self) -> float:
        """Stokes velocity of sphere 1, u1⁰ = 2(ρ1 − ρ)g a1²/(9μ) (eq. 2.6)."""
        return stokes_velocity(
            self.radius1_m,
            self.density1_kg_m3,
            self.fluid_density_kg_m3,
            self.viscosity_pa_s,
            self.gravity_m_s2,
        )

    @property
    def time_scale_s(self) -> float:
        """a1/u1⁰: seconds per unit of T."""
        return self.radius1_m / self.u10_m_s

    @property
    def mean_radius_m(self) -> float:
        """(a1 + a2)/2, the length that scales ξ and s."""
        return 0.5 * (self.radius1_m + self.radius2_m)

    def to_T(self, t_s):
        """T = t·u1⁰/a1."""
        return t_s / self.time_scale_s

    def to_seconds(self, T):
        """t = T·a1/u1⁰."""
        return T * self.time_scale_s

    def to_xi(self, delta_m):
        """ξ = 2δ/(a1 + a2)."""
        return delta_m / self.mean_radius_m

    def to_gap_m(self, xi):
        """δ = ξ(a1 + a2)/2."""
        return xi * self.mean_radius_m

    def to_metres(self, length_over_a1):
        """A length in units of a1 (the model's lab frame) in metres."""
        return length_over_a1 * self.radius1_m

    def to_m_s(self, velocity_over_u10):
        """A velocity in units of u1⁰ in m/s."""
        return velocity_over_u10 * self.u10_m_s

    def contact_inputs(
        self, delta_L_m: float | None = None, delta_S_m: float | None = None
    ) -> dict[str, float | None]:
        """``lam, gamma, xi_L, xi_S`` for ``model.contact.ContactParams`` from bump heights
        in metres (``None``: that roughness scale is absent)."""
        return {
            "lam": self.lam,
            "gamma": self.gamma,
            "xi_L": None
            if delta_L_m is None
            else self.to_xi(positive("delta_L_m", delta_L_m, "m")),
            "xi_S": None
            if delta_S_m is None
            else self.to_xi(positive("delta_S_m", delta_S_m, "m")),
        }

    def path_in_si(self, path: pd.DataFrame) -> pd.DataFrame:
        """A copy of a model path with SI columns added: ``t_s`` from ``T``, ``gap_m`` from
        ``xi`` and, for lab positions over a1 (``x1, z1, x2, z2``), ``*_m``."""
        out = path.copy()
        if "T" in out:
            out["t_s"] = self.to_seconds(out["T"])
        if "xi" in out:
            out["gap_m"] = self.to_gap_m(out["xi"])
        for col in ("x1", "z1", "x2", "z2"):
            if col in out:
                out[f"{col}_m"] = self.to_metres(out[col])
        return out


#: Columns of a model path or event table that hold angles (radians inside the model).
ANGLE_COLUMNS = ("theta", "beta1", "phi1", "phi2")


def radian_columns_in_degrees(table: pd.DataFrame) -> pd.DataFrame:
    """A copy of a table with every ``*_rad`` column in degrees, renamed ``*_deg``."""
    cols = [c for c in table.columns if isinstance(c, str) and c.endswith("_rad")]
    out = table.copy()
    for col in cols:
        out[col] = out[col].map(math.degrees)
    return out.rename(columns={c: c[: -len("_rad")] + "_deg" for c in cols})


def to_degrees(table: pd.DataFrame) -> pd.DataFrame:
    """A copy of a path or event table with its angle columns in degrees, renamed ``*_deg``."""
    out = table.copy()
    for col in ANGLE_COLUMNS:
        if col in out:
            out[col] = out[col].map(math.degrees)
    return out.rename(columns={c: f"{c}_deg" for c in ANGLE_COLUMNS if c in out})


#: The principal range of β0, the angle of the large bump nearest the contact point
#: when contact begins (paper §2, figure 3's sign): (−ΦL, 0].  The bumps repeat every
#: ΦL along sphere 1's equator, so β0 and β0 + k·ΦL are the same start; every input is
#: folded into this range (:func:`fold_beta0`) and every fit reports it there.  0 (a
#: bump at the contact point) stays 0, and −ΦL, the same start, reads 0.
BETA0_RANGE = "(−ΦL, 0]"


def fold_beta0(beta0: float, phi_L: float) -> float:
    """β0 moved by whole periods ΦL into :data:`BETA0_RANGE` (both in one unit)."""
    if not (math.isfinite(beta0) and math.isfinite(phi_L) and phi_L > 0):
        raise ValueError(
            f"beta0 = {beta0!r}, phi_L = {phi_L!r}: need a finite β0 and ΦL > 0 to fold"
        )
    return 0.0 - (-beta0) % phi_L + 0.0


def fold_note(beta0: float, phi_L: float, unit: str = "°") -> str | None:
    """Why a β0 outside :data:`BETA0_RANGE` reads differently once folded (None when it
    is inside), in ``unit`` (the unit both are given in)."""
    folded = fold_beta0(beta0, phi_L)
    if folded == beta0:
        return None
    turns = round((beta0 - folded) / phi_L)
    return (
        f"β0 = {beta0:+.6g}{unit} is folded by {turns:+d} period(s) ΦL = {phi_L:.6g}{unit} "
        f"into {BETA0_RANGE}: {folded:.6g}{unit} (the large bumps repeat every ΦL, so "
        "both are the same start)"
    )
