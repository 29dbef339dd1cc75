"""State, stage configuration and rates of one encounter.

State y = (θ, β, u, φ1, φ2): θ the angle of the line of centres from gravity, β the
angle on sphere 1 from the line of centres to bump 0 (large bumps sit at β + jΦL for
every integer j; bump 0 is the one at β0 when contact starts), u = ln ξ (integrated
only without contact; eq. 2.12 in ln ξ, so the exponential approach to a bump stays
well resolved) and φi = ∫ω̂i dT.  On a pivot the gap follows from β (eq. 2.30 with κ),
and β is the state, not ξ: dξ/dβ = 0 at the apex would make ξ singular.

    dθ/dT = ω̂,   dβ/dT = ω̂1 − ω̂ (2.1),   du/dT = −2(1−λ²γ)(L/ξ)cosθ/(1+λ) (NC only),
    dφi/dT = ω̂i.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .hydro import Hydro
from .params import ContactParams
from .stages import MODES, Solution, solve

THETA, BETA, LOGXI, PHI1, PHI2 = range(5)


@dataclass(frozen=True)
class Segment:
    """One stage and mode with the bumps it involves.

    Attributes
    ----------
    stage : {"NC", "L", "CS", "CSL", "C2L"}
    mode : str
        One of ``MODES[stage]``.
    sigma : int
        Sign of the slip velocity when slipping/sliding, else 0.
    bumps : tuple of int
        Large bumps in contact: the pivot (L), the held bump (CSL), A and B (C2L).
    watch : tuple of int
        Without a large-bump contact (NC, CS): the two bumps bracketing the line of
        centres, the only ones that can be met next.
    """

    stage: str
    mode: str = "none"
    sigma: int = 0
    bumps: tuple[int, ...] = ()
    watch: tuple[int, ...] = ()

    @property
    def stick(self) -> bool:
        """Rolling or rigid (no slip at the contacts)."""
        return self.mode in ("rolling", "rigid")

    def with_mode(self, stick: bool, sigma: int = 0) -> Segment:
        """The same contacts in the no-slip mode or the slipping mode of sign ``sigma``."""
        modes = MODES[self.stage]
        return replace(self, mode=modes[0] if stick else modes[1], sigma=0 if stick else sigma)


class Dynamics:
    """Rates and forces of every stage for one parameter set."""

    def __init__(self, params: ContactParams, hydro: Hydro) -> None:
        self.params = params
        self.hydro = hydro
        self._memo: tuple[object, Solution] | None = None

    # -- geometry ----------------------------------------------------------------
    def bump_angle(self, j: int, beta: float) -> float:
        """Angle of large bump j from the line of centres."""
        return beta + j * self.params.phi_L

    def bracket(self, beta: float, xi: float) -> tuple[int, ...]:
        """The bumps on either side of the line of centres that the gap ξ clears.

        A bump whose profile exceeds ξ has been passed through; that happens only when
        the squeeze term is not the profile's (the paper's closure lets the free gap
        close faster than a receding bump's profile), and such a bump is not watched.
        """
        if not self.params.has_large:
            return ()
        lo = math.floor(-beta / self.params.phi_L)
        return tuple(j for j in (lo, lo + 1) if j not in self.passed(beta, xi))

    def passed(self, beta: float, xi: float) -> set[int]:
        """Bracketing bumps whose profile exceeds the gap ξ (see :meth:`bracket`)."""
        if not self.params.has_large:
            return set()
        lo = math.floor(-beta / self.params.phi_L)
        return {
            j
            for j in (lo, lo + 1)
            if self.params.profile(self.bump_angle(j, beta)) > xi * (1.0 + 1e-9)
        }

    def gap(self, seg: Segment, y: np.ndarray) -> float:
        """Current ξ: free (NC), the pivot's profile (L, C2L) or the small bumps (CS, CSL)."""
        if seg.stage == "NC":
            return math.exp(y[LOGXI])
        if seg.stage in ("L", "C2L"):
            # trial states of a Runge-Kutta step may overshoot the floor (the exit is
            # located exactly afterwards); keep the hydrodynamics defined there
            profile = self.params.profile(self.bump_angle(seg.bumps[0], y[BETA]))
            return max(profile, 0.5 * self.params.floor, 1e-9)
        return self.params.xi_S

    def angles(self, seg: Segment, y: np.ndarray) -> tuple[float, ...]:
        """Contact angles for the stage solve (small bumps at 0)."""
        bumps = tuple(self.bump_angle(j, y[BETA]) for j in seg.bumps)
        if seg.stage in ("CS", "CSL"):
            return (*bumps, 0.0)
        return bumps

    # -- forces and rates --------------------------------------------------------
    def solution(self, seg: Segment, y: np.ndarray) -> Solution:
        """Stage solve at state y (memoised on the last call: rates and guards share it)."""
        key = (seg, y[THETA], y[BETA], y[LOGXI])
        memo = self._memo  # read once: another thread may replace it between two reads
        if memo is not None and memo[0] == key:
            return memo[1]
        p = self.params
        local = self.hydro.at(self.gap(seg, y), contact=seg.stage != "NC")
        sol = solve(
            local,
            p.lam,
            p.mu_f,
            float(y[THETA]),
            self.angles(seg, y),
            stick=seg.stick,
            sigma=seg.sigma,
        )
        self._memo = (key, sol)
        return sol

    def rates(self, seg: Segment, y: np.ndarray) -> np.ndarray:
        """dy/dT (see module docstring)."""
        sol = self.solution(seg, y)
        dlogxi = 0.0
        if seg.stage == "NC":
            p = self.params
            local = self.hydro.at(math.exp(y[LOGXI]), contact=False)
            dlogxi = -2.0 * local.approach * math.cos(y[THETA]) / (1.0 + p.lam)
        return np.array([sol.omega, sol.omega1 - sol.omega, dlogxi, sol.omega1, sol.omega2])

    def choose_mode(self, seg: Segment, y: np.ndarray) -> Segment:
        """:meth:`consistent_mode`, or slipping with the no-slip friction's sign if none."""
        mode = self.consistent_mode(seg, y)
        if mode is not None:
            return mode
        sol = self.solution(seg.with_mode(True), y)
        return seg.with_mode(False, 1 if sol.f_t >= 0 else -1)

    def consistent_mode(self, seg: Segment, y: np.ndarray) -> Segment | None:
        """No-slip if its friction fits the cone |f_t| ≤ μf f_n, else a consistent slip.

        A slipping mode of sign σ is consistent when its slip velocity has sign σ
        (friction opposes slip) and its normal load is compressive; the sign of the
        no-slip friction is tried first.  ``None`` when no mode is consistent: with a
        large μf the lever and squeeze couplings can make Coulomb's quasi-static
        problem have no solution (a Painlevé-like paradox; see model/README.md).
        """
        if seg.stage == "NC":
            return replace(seg, mode="none", sigma=0)
        stick = seg.with_mode(True)
        sol = self.solution(stick, y)
        if abs(sol.f_t) <= self.params.mu_f * sol.f_n * (1.0 + 1e-12):
            return stick
        first = 1 if sol.f_t >= 0 else -1
        for sigma in (first, -first):
            slip = seg.with_mode(False, sigma)
            trial = self.solution(slip, y)
            if sigma * trial.slip >= 0.0 and trial.f_n >= 0.0:
                return slip
        return None
