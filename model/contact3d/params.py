"""Physical parameters of a sphere pair for the three-dimensional model (docs/contact3d.md).

The roughness lives in a :class:`~.topography.Topography`; this holds the rest: size
ratio, densities, friction and the closure.  Validation is that of the axisymmetric
model (:class:`sedtrack.model.contact.params.ContactParams`, built here without roughness), so
the two refuse the same values with the same messages.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..contact.params import ContactParams


@dataclass(frozen=True)
class PairParams:
    """λ, γ, μf and the closure of one sphere pair (dimensionless).

    Parameters
    ----------
    gamma : float
        γ = (ρ2 − ρ)/(ρ1 − ρ); λ²γ < 1.
    lam : float
        λ = a2/a1, within [0.01, 100].
    mu_f : float
        Friction coefficient, 0 ≤ μf ≤ 100.
    closure : {"paper", "consistent"}
        The axisymmetric model's presets: cap curvature factor κ and lubrication order.
    kappa : float, optional
        κ of every bump cap h = ξ_i − |β|²/(κλ) (0 < κ ≤ 10); default the closure's.
    order : {"leading", "full"}, optional
        Lubrication order (P, G and r̂ in contact); default the closure's.

    The axisymmetric knob ``squeeze="printed"`` has no counterpart: it lets the
    lubrication see a gap rate the geometry does not have (docs/contact3d.md, §6).
    """

    gamma: float
    lam: float
    mu_f: float
    closure: str = "consistent"
    kappa: float | None = None
    order: str | None = None

    def __post_init__(self) -> None:
        axi = self.axisymmetric()
        for name in ("gamma", "lam", "mu_f", "kappa", "order"):
            object.__setattr__(self, name, getattr(axi, name))

    def axisymmetric(self, **roughness) -> ContactParams:
        """These parameters as :class:`ContactParams` (roughness fields from ``roughness``,
        none by default), with the profile's squeeze."""
        values = dict(xi_L=None, xi_S=None, phi_L=None)
        values.update(roughness)
        return ContactParams(
            **values,
            gamma=self.gamma,
            lam=self.lam,
            mu_f=self.mu_f,
            closure=self.closure,
            kappa=self.kappa,
            order=self.order,
            squeeze="profile",
        )

    @classmethod
    def from_axisymmetric(cls, params: ContactParams) -> PairParams:
        """The pair of an axisymmetric parameter set (its roughness goes to a topography).

        Raises ``ValueError`` for ``squeeze="printed"``, which has no 3D counterpart.
        """
        if params.squeeze != "profile":
            raise ValueError(
                f"squeeze = {params.squeeze!r}: the three-dimensional model has "
                "only the profile's squeeze; allowed: 'profile'"
            )
        return cls(
            gamma=params.gamma,
            lam=params.lam,
            mu_f=params.mu_f,
            closure=params.closure,
            kappa=params.kappa,
            order=params.order,
        )
