"""Named recovery scenes for the separation fit (figure 15), made with the (5.1) model.

A scene is the model's ⟨ξ(θ)⟩ at the midpoints of 5° bins, with the bins' means
perturbed by Gaussian noise of the stated standard error SD/√n (n runs per bin).  The
generator and the fit use the same :class:`SeparationModel` (same ensemble size), so a
recovery test measures the fit, not the quadrature error of a small ensemble.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from sedtrack.fits.separations import SeparationModel


@dataclass(frozen=True)
class SeparationScene:
    name: str
    model: SeparationModel
    truth: dict
    theta_mid: np.ndarray  # degrees
    runs: int
    se: float  # standard error of each bin's mean, SD/√runs

    def table(self, seed: int, model: SeparationModel | None = None) -> pd.DataFrame:
        """Binned (θ, runs, mean ± SD) as :func:`sedtrack.fits.theta_bins.points_by_theta` gives."""
        mean = (model or self.model).means(self.truth, np.radians(self.theta_mid))
        rng = np.random.default_rng(seed)
        return pd.DataFrame(
            {
                "theta_mid": self.theta_mid,
                "runs": self.runs,
                "mean_xi": mean + rng.normal(0.0, self.se, mean.size),
                "sd_xi": self.se * math.sqrt(self.runs),
            }
        )


#: Figure 15's parameters (ξL = 0.036, ξS = 0.0057, ΦL = 29°, γ = 0.02, λ = 1, μf = 0.25,
#: paper closure), 14 bins of 5° from 20° to 90°, 40 runs per bin, standard error 2e-4
#: (SD 1.3e-3 across runs: far tighter than the paper's, where μf is not constrained),
#: on an 8 × 8 ensemble to keep the test short.
FIGURE15 = SeparationScene(
    name="figure-15 parameters, SE 2e-4, 8x8 ensemble",
    model=SeparationModel(gamma=0.02, lam=1.0, closure="paper", n_theta0=8, n_beta0=8),
    truth={"xi_L": 0.036, "xi_S": 0.0057, "mu_f": 0.25, "phi_L": math.radians(29.0)},
    theta_mid=np.arange(22.5, 90.0, 5.0),
    runs=40,
    se=2e-4,
)

#: Where the fits start: ξL 17% low, μf 0.1 low.
START = {"xi_L": 0.030, "mu_f": 0.15}
