"""The Python API a later experiment-side issue uses: tables, columns, the contact log."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np

from sedtrack.model.contact import ContactParams
from sedtrack.model.contact3d import PairParams, simulate3d, simulate_axisymmetric
from sedtrack.model.contact3d.simulate import EVENT_COLUMNS, GAP_COLUMNS, PATH_COLUMNS
from tests.contact.helpers import FIG4
from tests.contact3d.test_hard_cases import _lab_bumps

D = math.radians


def test_tables_and_the_contact_log_in_the_plane():
    r = simulate_axisymmetric(ContactParams(**FIG4, closure="paper"), D(10), 0.0)
    assert tuple(r.path.columns) == PATH_COLUMNS and tuple(r.events.columns) == EVENT_COLUMNS
    assert r.stage_sequence() == ["IC", "LC", "CS", "CSL", "CL", "END"]
    log = r.contact_log()
    # figure 4: the first bump is left at LC, the second held in CSL then climbed (CL)
    # and held to the end
    assert log.exit.tolist() == ["LC", "END"]
    first, second = log.itertuples(index=False)
    assert math.isclose(first.theta_off_rad, r.events.theta_rad[r.events.label == "LC"].iloc[0])
    assert abs(math.sin(first.exit_side_rad)) < 1e-12  # in the plane: no sideways exit
    assert first.T_on == 0.0 and second.T_off == r.events["T"].iloc[-1]
    lean = simulate_axisymmetric(ContactParams(**FIG4, closure="paper"), D(10), 0.0, record=False)
    assert tuple(lean.path.columns) == GAP_COLUMNS
    assert np.allclose(lean.path.xi.iloc[-1], r.path.xi.iloc[-1], rtol=0, atol=1e-7)


def test_sideways_exit_is_logged():
    pair = PairParams(gamma=0.02, lam=1.0, mu_f=0.15, closure="consistent")
    theta0 = D(15)
    offsets = [(0.09 * math.cos(D(a)), 0.09 * math.sin(D(a))) for a in (30.0, -110.0)]
    r = simulate3d(
        pair, _lab_bumps(theta0, offsets, [0.03, 0.03], 0.005), theta0, times=[0.0, 1.0, 2.0]
    )
    log = r.contact_log()
    assert set(log.bump) == {0, 1}
    side = log.exit_side_rad.dropna()
    assert np.any(np.abs(np.sin(side)) > 0.5)  # left off the plane of motion
    assert list(r.times["T"]) == [0.0, 1.0, 2.0]
    q = r.times[["q1_w", "q1_x", "q1_y", "q1_z"]].to_numpy()
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0)


def test_public_names_load_lazily_from_sedtrack_model():
    """The 3D API is exported by sedtrack.model like the plane's, loaded on first use."""
    script = (
        "import sys, sedtrack.model as m, sedtrack.model.contact3d as c\n"
        "assert 'scipy.integrate' not in sys.modules, 'loaded eagerly'\n"
        "p = m.PairParams(gamma=0.02, lam=1.0, mu_f=0.15)\n"
        "assert 'sedtrack.model.contact3d.simulate' not in sys.modules\n"
        "for name in c.__all__:\n"
        "    getattr(c, name)\n"
        "for name in m.__all__:\n"
        "    obj = getattr(m, name)\n"
        "    if name in c.__all__:\n"
        "        assert obj is getattr(c, name), name\n"
        "assert m.simulate3d is c.simulate3d and m.ensemble3d is c.ensemble3d\n"
    )
    subprocess.run([sys.executable, "-c", script], check=True, timeout=120)


def test_the_example_of_the_docs_runs():
    """docs/contact3d.md, §10, as written."""
    text = (Path(__file__).parents[2] / "docs" / "contact3d.md").read_text(encoding="utf-8")
    code = text.split("## 10. From Python", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    space: dict = {}
    exec(compile(code, "docs/contact3d.md", "exec"), space)  # noqa: S102
    assert space["run"].status == "separated"
    assert len(space["run"].contact_log()) >= 1
    assert np.all(np.isfinite(space["ens"].mean))
