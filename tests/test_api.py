"""The Python face: its examples run, and `import sedtrack` stays light."""

import doctest
import subprocess
import sys
from pathlib import Path

import pytest

import sedtrack
import sedtrack.api

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_every_call_of_the_face_has_a_running_example(monkeypatch):
    monkeypatch.chdir(REPO)  # the examples read data_samples/
    finder = doctest.DocTestFinder()
    tests = [t for t in finder.find(sedtrack.api) if t.examples]
    documented = {t.name.rsplit(".", 1)[-1] for t in tests}
    calls = set(sedtrack.api.__all__) - {"Tracked", "load_pair", "read_scene"}
    assert calls <= documented, f"no example: {sorted(calls - documented)}"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in tests:
        runner.run(test)
    assert runner.summarize(verbose=False).failed == 0


def test_the_face_lists_what_the_package_exports():
    assert set(sedtrack.__all__) == set(sedtrack.api.__all__)
    for name in sedtrack.__all__:
        assert getattr(sedtrack, name) is getattr(sedtrack.api, name)


def test_import_sedtrack_loads_neither_numpy_nor_pandas():
    code = "import sys, sedtrack; print(sorted({'numpy', 'pandas', 'scipy'} & set(sys.modules)))"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd="/"
    )
    assert out.stdout.strip() == "[]"


def test_results_print_themselves():
    from sedtrack.estimators.formulas import Estimate
    from sedtrack.estimators.workflow import Outcome

    outcome = Outcome(
        {"paper": Estimate("xi0", 0.0123, 0.001, 0.002, "paper")}, {"exact": "needs lam"}, 40, 2
    )
    assert str(outcome).splitlines() == [
        "xi0 = 0.0123 ± 0.0022  (noise ±0.001, t0 ±0.002)   [paper]",
        "40 rows used, 2 dropped (unusable quality flags or no value)",
        "estimator exact failed: needs lam",
    ]
