"""Named recovery scenes for figure 13's fits, made with :func:`sedtrack.model.encounter.encounter`.

A scene is one whole encounter sampled at evenly spaced instants (like video frames),
with Gaussian noise on Δx̂ from a seed; the fits see (Δx̂, Δẑ, ξ, θ) only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sedtrack.model.contact import ContactParams
from sedtrack.model.encounter import free
from sedtrack.model.encounter.encounter import encounter


@dataclass(frozen=True)
class TrajectoryScene:
    name: str
    params: ContactParams
    offset: float
    beta0: float
    frames: int
    noise: float  # in (a1 + a2)/2

    def truth(self, closure: str | None = None):
        """The encounter, and the ξ90 that figure 13's downstream fit measures.

        That is ξ at θ = π/2 of the free motion the pair follows once contact is over:
        the encounter's free separation traced back to θ = π/2 (independently of the
        fit's forward integration).  When contact lasts past π/2 (the pair still pivots
        on a bump) it differs from the gap the pair had at π/2.
        """
        params = self.params if closure is None else self.params.with_(closure=closure)
        enc = encounter(params, self.offset, self.beta0)
        first = enc.path[enc.path["stage"] == "separation"].iloc[0]
        y0 = np.array([math.log(first["xi"]), first["theta"], 0.0, 0.0, 0.0, 0.0])
        back = free.event(lambda y: y[free.THETA] - math.pi / 2, -1.0)
        _, ys, hit = free.integrate(params.lam, params.gamma, y0, 0.0, [back], -1e3)
        assert hit == 0, "the traced-back separation never reached θ = π/2"
        return enc, float(np.exp(ys[-1, free.U]))

    def data(self, seed: int, closure: str | None = None):
        """(Δx̂, Δẑ, ξ, θ) at ``frames`` instants, Δx̂ with noise."""
        enc, _ = self.truth(closure)
        path = enc.path
        t = np.linspace(path["T"].min(), path["T"].max(), self.frames)
        rows = path.iloc[np.searchsorted(path["T"].to_numpy(), t).clip(0, len(path) - 1)]
        noise = np.random.default_rng(seed).normal(0, self.noise, len(rows))
        return (
            rows["dx"].to_numpy() + noise,
            rows["dz"].to_numpy(),
            rows["xi"].to_numpy(),
            rows["theta"].to_numpy(),
        )


#: §4's figure-4 parameters with Δŷ0 = 0.3 and β0 = −17°; 300 frames over the whole
#: encounter; Δx̂ noise 0.003 (0.05 px tracking error at 19 px per radius is 0.0026).
FIGURE13 = TrajectoryScene(
    name="figure-4 parameters, offset 0.3, noise 0.003",
    params=ContactParams(
        xi_L=0.06,
        xi_S=0.012,
        phi_L=math.radians(45),
        gamma=0.02,
        lam=1.0,
        mu_f=0.15,
        closure="paper",
    ),
    offset=0.3,
    beta0=math.radians(-17.0),
    frames=300,
    noise=0.003,
)
