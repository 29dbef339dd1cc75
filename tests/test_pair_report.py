"""The pair experiment's report: its error table against the truth, and a valid page."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from sedtrack.files.schema import PAIR
from sedtrack.reporting.pair import truth_error, write_pair_report
from tests.test_report import parse


def straight_pair(n=50) -> pd.DataFrame:
    """A made-up pair table: the heavy sphere sliding round the light one at contact."""
    t = np.linspace(0, 2, n)
    theta = np.radians(5 + 40 * t)
    a, xi = 3e-3, 0.02 + 0.001 * np.sin(t)
    d = a * (2 + xi)
    return PAIR.validate(
        pd.DataFrame(
            {
                "t": t,
                "x1": -d * np.sin(theta),
                "y1": 0.0,
                "z1": d * np.cos(theta),
                "x2": 0.0,
                "y2": 0.0,
                "z2": 0.0,
                "theta": theta,
                "gap": a * xi,
                "xi": xi,
                "phi1": 0.3 * t,
                "phi2": -0.1 * t,
                "quality": np.zeros(n, dtype=np.int64),
            }
        )
    )


def test_truth_error_sees_a_known_offset_and_skips_flagged_rows():
    truth = straight_pair()
    pair = truth.copy()
    pair["theta"] += np.radians(0.5)
    pair.loc[pair.index[::2], "xi"] += 1e-3 * np.array([1, -1] * 13)[: len(pair.index[::2])]
    pair.loc[7, ["phi1", "quality"]] = [99.0, 4]  # OCCLUDED: a wild value, left out
    pair.loc[9, ["phi2", "quality"]] = [99.0, 128]  # MARKER: bad φ, its ξ still counts
    pair.loc[11, "quality"] = 8  # CONTACT: discs touch in the image, all usable
    err = truth_error(pair, truth).set_index("quantity")
    assert err.loc["theta", "bias"] == pytest.approx(0.5, rel=1e-9)
    assert err.loc["theta", "rms"] == pytest.approx(0.5, rel=1e-9)
    assert err.loc["phi1", "max abs"] == pytest.approx(0.0, abs=1e-9)  # row 7 left out
    assert err.loc["phi1", "rows"] == len(pair) - 2
    assert err.loc["phi2", "max abs"] == pytest.approx(0.0, abs=1e-9)
    assert err.loc["xi", "rows"] == len(pair) - 1
    dxi = (pair.xi - truth.xi)[pair.index != 7]
    assert err.loc["xi", "rms"] == pytest.approx(np.sqrt(np.mean(dxi**2)), rel=1e-12)


def test_pair_report_is_a_valid_page(tmp_path):
    truth = straight_pair()
    pair = truth.copy()
    pair.loc[3, "quality"] = 2
    pair.loc[[5, 6], "xi"] = -0.5  # overlapping surfaces: impossible, warned
    summary = write_pair_report(
        tmp_path / "r.html", "run <1>", pair, 3e-3, truth, warnings=["top view: <sphere hidden>"]
    )
    page = (tmp_path / "r.html").read_text()
    checker = parse(page)
    assert sum(v.startswith("data:image/png;base64,") for k, v in checker.attrs if k == "src") == 3
    assert "run <1>" in "".join(checker.text) and "top view: <sphere hidden>" in page.replace(
        "&lt;", "<"
    ).replace("&gt;", ">")
    assert summary["rows"] == 50 and summary["usable rows"] == 49  # row 3 is BORDER
    assert summary["rms theta (deg)"] == pytest.approx(0.0, abs=1e-12)
    assert "ξ &lt; 0 on 2 usable rows" in page


def test_plane_off_the_side_view_spoils_rotations_not_centres():
    """PLANE: the 3D centres (θ, ξ) stand, the side view's angle is not the rotation."""
    truth = straight_pair()
    pair = truth.copy()
    pair.loc[3, ["phi1", "phi2", "quality"]] = [99.0, 99.0, 256]  # PLANE
    err = truth_error(pair, truth).set_index("quantity")
    assert err.loc["xi", "rows"] == err.loc["theta", "rows"] == len(pair)
    assert err.loc["phi1", "rows"] == err.loc["phi2", "rows"] == len(pair) - 1
    assert err.loc["phi1", "max abs"] == pytest.approx(0.0, abs=1e-9)


def test_fit_tables_show_angles_in_degrees_and_reasons_for_fits_not_made(tmp_path):
    import lmfit

    from sedtrack.fits.engine import fit
    from sedtrack.fits.records import Skipped, estimates_table

    # a straight line in a radian-valued parameter named as an angle of the rotation fit
    x = np.linspace(0, 1, 20)
    y = 0.5 + 0.25 * x + np.random.default_rng(1).normal(0, 0.01, x.size)
    p = lmfit.Parameters()
    p.add("beta0", 0.1)
    p.add("slope", 0.0)
    res = fit(lambda q, x, y: q["beta0"] + q["slope"] * x - y, p, (x, y))
    table = estimates_table(res).set_index("name")
    assert list(table.index) == ["beta0_deg", "slope"]
    for col in ("value", "stderr", "lower", "upper"):
        assert table.loc["beta0_deg", col] == pytest.approx(
            np.degrees(getattr(res["beta0"], col)), rel=1e-12
        )
        assert table.loc["slope", col] == getattr(res["slope"], col)
    write_pair_report(
        tmp_path / "r.html",
        "run",
        straight_pair(),
        3e-3,
        fits=[("A fit", res), ("Not made", "too few rows"), ("Skipped", Skipped("no settings"))],
    )
    page = (tmp_path / "r.html").read_text()
    parse(page)
    assert "beta0_deg" in page
    assert "not fitted: too few rows" in page and "not fitted: no settings" in page
