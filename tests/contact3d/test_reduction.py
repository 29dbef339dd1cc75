"""The 3D model with the paper's ring in the plane of motion is the axisymmetric model.

docs/contact3d.md, §6: every term of the 3D rows reduces to the plane's, so the two
integrations differ only by their own solver error.  Both run at the contact model's
default tolerances (rtol 1e-8, atol 1e-11) on different state variables (θ, β against
e_r and quaternions); their paths agree to ~1.5e-7 (measured), and the issue's
tolerance 1e-6 in ξ and angles would be broken at once by any term of O(β²) or O(ξ)
(≥ 1e-4 here) that differed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sedtrack.model.contact import ContactParams, simulate
from sedtrack.model.contact3d import simulate_axisymmetric
from sedtrack.reporting.paper_figures import FIGURES

TOL = 1e-6
D = math.radians


def _cases():
    seen, out = set(), []
    for number in (4, 6, 7, 8, 9, 10, 11, 12):
        fig = FIGURES[number]
        for run in fig.runs:
            key = (tuple(sorted({**fig.base, **run.changes}.items())), run.theta0, run.beta0)
            if key not in seen:  # figure 7 is figure 6's μf = 0.15 run
                seen.add(key)
                out.append(pytest.param(fig.base, run, id=f"fig{number}-{run.label}"))
    return out


@pytest.mark.parametrize("closure", ["paper", "consistent"])
@pytest.mark.parametrize(("base", "run"), _cases())
def test_figure_runs_reduce(base, run, closure):
    params = ContactParams(**{**base, **run.changes}, closure=closure)
    plane = simulate(params, D(run.theta0), D(run.beta0))
    times = plane.path["T"].to_numpy()
    space = simulate_axisymmetric(params, D(run.theta0), D(run.beta0), times=times)
    assert space.stage_sequence() == plane.stage_sequence()
    ev2 = plane.events[~plane.events.label.isin(["S", "R"])]
    ev3 = space.events[~space.events.label.isin(["S", "R", "PT"])]
    assert np.max(np.abs(ev2.theta.to_numpy() - ev3.theta_rad.to_numpy())) < TOL
    assert np.max(np.abs(ev2.xi.to_numpy() - ev3.xi.to_numpy())) < TOL
    # along the path, at the plane's output times: rates jump at events and β1 changes
    # its reference bump at AL, so times within 1e-7 of an event of either run (located
    # to ~1e-10 apart) are left out
    instants = np.concatenate([plane.events["T"], space.events["T"]])
    keep = np.min(np.abs(times[:, None] - instants[None, :]), axis=1) > 1e-7
    p2 = plane.path[keep]
    p3 = space.times.drop_duplicates("T").set_index("T").loc[p2["T"]]
    for a, b in (
        ("xi", "xi"),
        ("theta", "theta_rad"),
        ("phi1", "phi1_rad"),
        ("phi2", "phi2_rad"),
        ("omega", "omega"),
        ("omega1", "omega1"),
        ("omega2", "omega2"),
    ):
        assert np.max(np.abs(p2[a].to_numpy() - p3[b].to_numpy())) < TOL, a
    if params.has_large:
        assert np.max(np.abs(p2["beta1"].to_numpy() - p3["beta1_rad"].to_numpy())) < TOL
        assert np.max(np.abs(p3["beta1_side_rad"].to_numpy())) < 1e-12
    # nothing leaves the plane: the azimuth and the sideways rates stay at rounding
    assert np.max(np.abs(space.path["azimuth_rad"])) < 1e-12
    assert np.max(np.abs(space.path["omega_side"])) < 1e-12
