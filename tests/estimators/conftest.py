"""Shared settings of the estimator tests: the paper's experiment (§3)."""

import math

#: Paper §3: teflon sphere a = 0.318 cm, ρ1 = 2.154 g/cm³; fluid ρ = 1.112 g/cm³ and
#: ν = 363 cm²/s at 22 °C (so μ = 40.4 Pa s); nylon ρ2 = 1.134 g/cm³.
RADIUS_M = 3.18e-3
RHO_FLUID, RHO_HEAVY, RHO_LIGHT = 1112.0, 2154.0, 1134.0
MU_PA_S = 363e-4 * RHO_FLUID
U0_M_S = 2 * (RHO_HEAVY - RHO_FLUID) * 9.80665 * RADIUS_M**2 / (9 * MU_PA_S)
GAMMA = (RHO_LIGHT - RHO_FLUID) / (RHO_HEAVY - RHO_FLUID)
#: Side camera: 29.97 frames/s (Canon ELURA, NTSC) and 20 px/mm, so 0.05 px = 2.5 µm.
FPS = 29.97
PX_M = 1.0 / 20e3
assert math.isclose(U0_M_S, 5.69e-4, rel_tol=2e-3)


def plane_track(eps, law, noise_m=0.0, seed=0, t0=10.0, fps=FPS, fall_radii=2.6, pre=2.0):
    """Frame times and centre heights z1 (m) of a fall from δ0/a = ``eps`` under ``law``."""
    import numpy as np

    from sedtrack.estimators import falls

    rate = U0_M_S / RADIUS_M
    duration = float(law.elapsed(eps, eps + fall_radii)) / rate
    fall = falls.SyntheticFall(eps, rate, t0, fps, duration, pre=pre)
    t = fall.times()
    z = -RADIUS_M * (fall.positions(law, t) - eps)
    rng = np.random.default_rng(seed)
    return t, z + rng.normal(0.0, noise_m, t.shape) if noise_m else z


def pair_track(xi0, law, rate, noise=0.0, seed=0, t0=5.0, fps=FPS, xi_end=0.6, pre=2.0):
    """Frame times and ξ(t) of an inverted pair falling apart from ``xi0`` under ``law``."""
    import numpy as np

    from sedtrack.estimators import falls

    duration = float(law.elapsed(xi0, xi_end)) / rate
    fall = falls.SyntheticFall(xi0, rate, t0, fps, duration, pre=pre)
    t = fall.times()
    xi = fall.positions(law, t)
    rng = np.random.default_rng(seed)
    return t, xi + rng.normal(0.0, noise, t.shape) if noise else xi
