"""Figure 15's fit (c) of ``make demo`` on the committed samples, end to end.

The six ``data_samples/inverted_theta*`` runs (two per 10° bin) are tracked, estimated
and fitted with ``data_samples/fit.toml`` exactly as ``sedtrack run data_samples`` does.
The fit must have margin: it has to converge even when one run is lost (today the exact
estimator refuses ``inverted_theta32`` on one outlier frame; the batch report names it).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from sedtrack.files.names import BATCH_REPORT, FIT_FILE
from sedtrack.fits.settings import find_fit_settings
from sedtrack.pipeline.batch import run_batch

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"
RUNS = (
    "inverted_theta32",
    "inverted_theta38",
    "inverted_theta52",
    "inverted_theta58",
    "inverted_theta72",
    "inverted_theta78",
)
#: ξL the runs were made with (data_samples/inverted_theta*.toml).
XI_L_TRUE = 0.06


@pytest.mark.slow
def test_the_demo_fit_c_converges_on_the_samples_and_names_what_it_left_out(tmp_path):
    root = tmp_path / "root"
    for name in RUNS:
        shutil.copytree(SAMPLES / name, root / name)
    shutil.copy(SAMPLES / FIT_FILE, root / FIT_FILE)
    res = run_batch(root, tmp_path / "out", fit=find_fit_settings(root), jobs=1)
    s = res.batch.summary
    assert s["separations status"] == "converged"
    # two runs per bin, ±½ SD around the model mean, through the tracker: the truth lies
    # inside the fit's 68% interval (about ±0.016 here), nothing tighter is claimed
    assert s["xi_L (fit c) lower 68.3%"] < XI_L_TRUE < s["xi_L (fit c) upper 68.3%"]
    page = (tmp_path / "out" / BATCH_REPORT).read_text()
    for m in res.failed:
        assert f"{m.name}: failed:" in page  # a lost run is named, with its reason
