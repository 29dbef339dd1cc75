"""Named recovery scenes for the rotation fit (figure 14), made with the contact model.

A scene is the model's φ1(θ), φ2(θ) from contact at θ0 on a grid of measured angles,
plus the tracker's offsets and Gaussian angle noise from a seed; the fit then sees
only (θ, φ1, φ2) and θ0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from sedtrack.fits.rotations import model_rotations
from sedtrack.fits.settings import FixedContact


@dataclass(frozen=True)
class RotationScene:
    name: str
    fixed: FixedContact
    beta0: float
    mu_f: float
    xi_L: float
    theta0: float
    theta: np.ndarray
    offsets: tuple[float, float]
    noise: float  # rad, the marginal standard deviation of each angle's error
    rho: float = 0.0  # the errors' AR(1) coefficient from one angle to the next

    def data(self, seed: int, closure: str | None = None):
        """(θ, φ1, φ2) with noise; ``closure`` generates with another closure than the fit's."""
        fixed = (
            self.fixed
            if closure is None
            else FixedContact(
                self.fixed.xi_S, self.fixed.phi_L, self.fixed.gamma, self.fixed.lam, closure
            )
        )
        m1, m2 = model_rotations(fixed, self.beta0, self.mu_f, self.xi_L, self.theta0, self.theta)
        rng = np.random.default_rng(seed)
        e1, e2 = (ar1_noise(rng.normal(0, self.noise, m.size), self.rho) for m in (m1, m2))
        return self.theta, m1 + self.offsets[0] + e1, m2 + self.offsets[1] + e2


def ar1_noise(z: np.ndarray, rho: float) -> np.ndarray:
    """A stationary AR(1) series of the marginal variance of the independent ``z``:
    e_0 = z_0, e_t = ρ e_(t−1) + √(1 − ρ²) z_t; ``z`` itself when ρ = 0."""
    if rho == 0:
        return z
    e = np.empty_like(z)
    e[0] = z[0]
    c = math.sqrt(1 - rho * rho)
    for t in range(1, z.size):
        e[t] = rho * e[t - 1] + c * z[t]
    return e


#: §4's figure-4 parameters (ξL = 0.06, ξS = 0.012, ΦL = 45°, γ = 0.02, λ = 1, μf = 0.15),
#: contact at θ0 = 10° with β0 = −17°, 60 angles from 12° to 85° (a 30 Hz side camera sees
#: about that many frames of contact), noise 0.5° (tracking's rotation target).
FIGURE4 = RotationScene(
    name="figure-4 parameters, 0.5° noise",
    fixed=FixedContact(xi_S=0.012, phi_L=math.radians(45), gamma=0.02, lam=1.0, closure="paper"),
    beta0=math.radians(-17.0),
    mu_f=0.15,
    xi_L=0.06,
    theta0=math.radians(10.0),
    theta=np.radians(np.linspace(12.0, 85.0, 60)),
    offsets=(0.2, -0.1),
    noise=math.radians(0.5),
)

#: Figure 14's own conditions (θ0 = 20°, β0 = −6°, ξL = 0.036, ξS = 0.0057, ΦL = 20°,
#: γ = 0.02, λ = 1, μf = 0.15), 60 angles from 22° to 85°, noise 0.12°: the rotation RMS
#: the tracker measures on rendered samples (issue 6; 0.04° on clean frames, 0.10° on the
#: camcorder sample).  Its sequence IC → C2L → S → CL → AL → LC → CL → END (closure
#: "paper") holds β0 on a pivot or between two bumps throughout, away from the start's
#: L/CS threshold that the figure-4 scene sits 0.75° from (reports/fitting/).
FIGURE14 = RotationScene(
    name="figure-14 conditions, 0.12° noise",
    fixed=FixedContact(xi_S=0.0057, phi_L=math.radians(20), gamma=0.02, lam=1.0, closure="paper"),
    beta0=math.radians(-6.0),
    mu_f=0.15,
    xi_L=0.036,
    theta0=math.radians(20.0),
    theta=np.radians(np.linspace(22.0, 85.0, 60)),
    offsets=(0.2, -0.1),
    noise=math.radians(0.12),
)

#: FIGURE14 with the tracker's errors correlated from frame to frame: AR(1), ρ = 0.7
#: (τ_int = 5.7), the same marginal 0.12° (issue 8's note; pair_contact's tracked angles
#: give ρ = 0.53 and 0.84).
FIGURE14_AR1 = replace(FIGURE14, name="figure-14 conditions, AR(1) noise 0.12°, rho 0.7", rho=0.7)
