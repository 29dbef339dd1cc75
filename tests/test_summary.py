"""The plain-words summary at the top of each report, and what to record instead.

The advice's durations are checked against the same numbers computed by hand from the
made-up records (rates chosen so each is exact); the summary's numbers against the
tables the report shows.
"""

from __future__ import annotations

import html
import json
import math
import re
from pathlib import Path

import lmfit
import numpy as np
import pandas as pd
import pytest

from sedtrack.files.quality import Quality
from sedtrack.fits.engine import fit
from sedtrack.fits.records import Skipped
from sedtrack.reporting.advice import bins_advice, fall_advice, trajectory_advice
from sedtrack.reporting.html import Report
from sedtrack.reporting.summary import RECORD, distinct, fit_lines, truth_lines

REPO = Path(__file__).resolve().parents[1]
NUMBER = r"[-−]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"


def seconds_after(text: str, words: str) -> float:
    """The number of seconds just before ``words`` in ``text``."""
    m = re.search(rf"({NUMBER}) s,? {re.escape(words)}", text)
    assert m, f"no '… s {words}' in: {text}"
    return float(m.group(1))


def table(t, theta_deg, xi, quality=None, z1=None) -> pd.DataFrame:
    t = np.asarray(t, float)
    return pd.DataFrame(
        {
            "t": t,
            "theta": np.radians(theta_deg),
            "xi": np.asarray(xi, float),
            "z1": np.zeros_like(t) if z1 is None else z1,
            "quality": np.zeros(t.size, np.int64) if quality is None else quality,
        }
    )


def test_a_record_ending_before_90_degrees_says_how_much_longer():
    # 10 frames/s; the gap closes as ξ = 0.3·10^(−t/2) until contact at ξ = 0.03 (t = 2 s),
    # then the pair rolls in contact at 2°/s and the record ends at θ = 60°: 15 s more to
    # 90°, as long again as the closing took to reopen, and 5 frames (0.5 s).  The closing
    # runs from ξ = 0.1 (t = 2 log10 3) to within e^0.2 of contact (t = 2 (1 − 0.2/ln 10)),
    # each end read at a frame: ±0.2 s.
    t = np.arange(0, 12.0001, 0.1)
    xi = np.where(t < 2, 0.3 * 10 ** (-t / 2), 0.03)
    theta = np.where(t < 2, 40.0, 40.0 + 2.0 * (t - 2))
    text = trajectory_advice(table(t, theta, xi), upstream=False)
    assert seconds_after(text, "more to 90°") == pytest.approx(15.0, rel=1e-3)
    closing = 2 * (1 - 0.2 / math.log(10)) - 2 * math.log10(3)
    assert seconds_after(text, "so expect") == pytest.approx(closing, abs=0.2)
    assert seconds_after(text, "longer") == pytest.approx(15.0 + closing + 0.5, abs=0.2)


def test_a_gap_opening_too_slowly_is_extrapolated_and_a_lost_view_is_named():
    # from t = 8 s the gap opens as ξ = 0.02 e^{0.25 (t − 8)}; θ passes 90° at t = 10 s; the
    # last usable row is at t = 12 s (ξ = 0.02 e = 0.0544), the rows after are cut by the
    # image border: ln(0.1/0.0544)/0.25 = 2.44 s more, then 5 frames; the sphere falls at
    # 2 mm/s.
    t = np.arange(0, 14.0001, 0.1)
    theta = np.where(t < 10, 60 + 3 * t, 90 + 3 * (t - 10))
    xi = np.where(t < 8, 0.02, 0.02 * np.exp(0.25 * (t - 8)))
    quality = np.where(t > 12.00001, int(Quality.BORDER), 0)
    text = trajectory_advice(table(t, theta, xi, quality, z1=-2e-3 * t), upstream=False)
    opening = math.log(0.1 / (0.02 * math.e)) / 0.25
    assert seconds_after(text, "more to reach 0.1") == pytest.approx(opening, rel=1e-3)
    assert seconds_after(text, "longer") == pytest.approx(opening + 0.5, rel=1e-3)
    assert "BORDER" in text and "left the view" in text
    falls = float(re.search(rf"about ({NUMBER}) mm more", text).group(1))
    assert falls == pytest.approx(2.0 * (opening + 0.5), rel=1e-3)


def test_a_pair_still_touching_at_the_end_gets_no_made_up_duration():
    # ξ noisy around 0.03 with no trend and no approach in the record: the data cannot
    # say when the gap opens, and the sentence says so instead of a number
    rng = np.random.default_rng(1)
    t = np.arange(0, 6.0, 1 / 30)
    text = trajectory_advice(table(t, 5 + 15 * t, 0.03 + 5e-4 * rng.standard_normal(t.size)), False)
    assert "no approach to mirror" in text and "longer" not in text
    up = trajectory_advice(table(t, 5 + 15 * t, 0.03 + 5e-4 * rng.standard_normal(t.size)), True)
    assert "does not show the approach" in up and "release the heavy sphere higher" in up


def test_a_fall_too_short_for_its_level():
    # ξ = 0.02 e^{0.2 (t − 1)} after t0 = 1 s, recorded to t = 3 s at 20 frames/s: the
    # estimators need ξ = 0.1, reached ln(5)/0.2 s after t0
    t = np.arange(0, 3.0001, 0.05)
    xi = 0.02 * np.exp(0.2 * np.clip(t - 1, 0, None))
    text = fall_advice(t, xi, 1.0, 0.1, "ξ")
    more = math.log(0.1 / xi[-1]) / 0.2 + 5 * 0.05
    assert seconds_after(text, "longer after t0") == pytest.approx(more, rel=1e-3)


def test_runs_missing_from_fit_c_are_named_by_bin():
    binned = pd.DataFrame({"theta_lo": [30.0, 50.0], "theta_hi": [40.0, 60.0], "runs": [2, 1]})
    text = bins_advice(binned, need=3, first_deg=12.0, width_deg=10.0)
    assert "1 θ bin(s) hold two or more runs; the fit needs 3" in text
    assert "one more run with θ at inversion in each of 50–60°" in text
    assert "two runs each in 20–30°" in text  # the first free bin above 12°


def line_fit():
    x = np.linspace(0, 1, 20)
    y = 2.0 + 3.0 * x + 0.01 * np.sin(37 * x)
    p = lmfit.Parameters()
    p.add("mu_f", 1.0)
    p.add("xi_L", 1.0)
    return fit(lambda q, x, y: q["mu_f"] + q["xi_L"] * x - y, p, (x, y))


def test_a_fit_in_words_shows_the_numbers_of_its_table():
    res = line_fit()
    lines = fit_lines("Fit", res)
    result = next(text for verdict, text in lines if verdict == "result")
    rows = res.table_for_people().set_index("name")
    for name, sym in (("mu_f", "μf"), ("xi_L", "ξL")):
        m = re.search(rf"{sym} = ({NUMBER}) \[({NUMBER}), ({NUMBER})\]", result)
        for got, col in zip(m.groups(), ("value", "lower", "upper"), strict=True):
            assert float(got) == pytest.approx(rows.loc[name, col], rel=5e-4)
    assert "68.3% intervals, 20 points" in result
    assert ("pass", f"Fit: the fit converged (reduced χ² {res.redchi:.4g})") in lines


def test_truth_inside_and_outside_are_a_pass_and_a_fail():
    beside = pd.DataFrame(
        [
            {
                "quantity": "μf",
                "unit": "",
                "truth": 0.15,
                "fit": 0.16,
                "lower": 0.14,
                "upper": 0.18,
                "truth inside": "yes",
            },
            {
                "quantity": "β0",
                "unit": "deg",
                "truth": 0.0,
                "fit": 2.0,
                "lower": 1.0,
                "upper": 3.0,
                "truth inside": "no",
            },
        ]
    )
    (v1, t1), (v2, t2) = truth_lines("Fit (b)", beside)
    assert v1 == "pass" and "μf = 0.15 lies inside the interval [0.14, 0.18]" in t1
    assert v2 == "fail" and "β0 = 0° lies outside the interval [1, 3]°" in t2


def test_a_skipped_fit_that_says_what_to_record_is_a_record_instead_line():
    [(verdict, text)] = fit_lines(
        "Δŷ0", Skipped(f"only 0 upstream points; {RECORD}start 3 s earlier")
    )
    assert verdict == "record instead" and text.endswith("start 3 s earlier")
    [(verdict, _)] = fit_lines("Δŷ0", Skipped("no settings"))
    assert verdict == "note"
    [(verdict, _)] = fit_lines("Δŷ0", "the model refused")
    assert verdict == "fail"


def test_the_summary_comes_first_whatever_the_order_it_was_added_in():
    rep = Report("r")
    rep.section("Measurement")
    rep.text("body")
    rep.summary([("measured", "10 rows"), ("fail", "x <b>")])
    page = rep.html()
    assert page.index("Summary") < page.index("Measurement")
    assert '<li class="fail"><span class="verdict">Fail:</span> x &lt;b&gt;</li>' in page


def summary_items(page: Path) -> list[tuple[str, str]]:
    """(verdict, text) of each item of a report's summary, in order."""
    text = page.read_text()
    body = text[text.index("<body>") :]
    assert body.index('<section class="summary">') < body.index("<section><h2>"), page
    block = re.search(r'<section class="summary">(.*?)</section>', body, re.S).group(1)
    items = re.findall(r'<li class="[^"]*"><span class="verdict">([^<]*):</span> (.*?)</li>', block)
    return [(v.lower(), html.unescape(t)) for v, t in items]


def four(value: float) -> float:
    """A value as the summary rounds it."""
    return float(f"{value:.4g}")


@pytest.mark.slow
def test_the_demo_reports_open_with_summaries_whose_numbers_are_the_tables(demo_output):
    pages = [demo_output / "batch-report.html", *sorted(demo_output.glob("*/report.html"))]
    assert len(pages) == 13
    summaries = {
        p.parent.name if p.name == "report.html" else "batch": summary_items(p) for p in pages
    }
    for name, items in summaries.items():
        assert items[0][0] == "measured", name
    # fit (b) of pair_contact: the values and interval ends of fits.json, the truth inside
    fits = json.loads((demo_output / "pair_contact" / "fits.json").read_text())["fits"]
    rows = {e["name"]: e for e in fits["rotations"]["estimates"]}
    result = next(t for v, t in summaries["pair_contact"] if v == "result" and "figure 14" in t)
    for name, sym in (("beta0_deg", "β0"), ("mu_f", "μf"), ("xi_L", "ξL")):
        got = re.search(rf"{sym} = ({NUMBER}) \[({NUMBER}), ({NUMBER})\]", result).groups()
        want = [four(rows[name][k]) for k in ("value", "lower", "upper")]
        assert [float(g) for g in got] == want, name
    # each truth check says what the table says: the truth (β0 to within a period ΦL)
    # inside the interval or not
    truth = json.loads((REPO / "data_samples" / "pair_contact" / "truth.json").read_text())
    for name, sym in (("beta0_deg", "β0"), ("mu_f", "μf"), ("xi_L", "ξL")):
        lower, upper, t = rows[name]["lower"], rows[name]["upper"], truth[name]
        if name == "beta0_deg":
            t += truth["phi_L_deg"] * round((rows[name]["value"] - t) / truth["phi_L_deg"])
        verdict = "pass" if lower <= t <= upper else "fail"
        lines = [(v, x) for v, x in summaries["pair_contact"] if f"the truth {sym} =" in x]
        assert [v for v, _ in lines] == [verdict], (name, lines)
    # each inverted pair: the answer of separation.json, and its truth check
    for folder in [p.parent.name for p in pages if p.parent.name.startswith("inverted")]:
        est = json.loads((demo_output / folder / "separation.json").read_text())["estimates"]
        answer = next(e for e in est if e["role"] == "answer")
        result = next(t for v, t in summaries[folder] if v == "result")
        got = re.search(rf"xi0 = ({NUMBER}) ± ({NUMBER})", result).groups()
        assert [float(g) for g in got] == [four(answer["value"]), four(answer["sigma"])]
        truth = json.loads((REPO / "data_samples" / folder / "truth.json").read_text())["xi0"]
        verdict = "pass" if abs(answer["value"] - truth) <= answer["sigma"] else "fail"
        assert any(v == verdict and "the truth xi0" in t for v, t in summaries[folder])
    # the record too short for figure 13's ξ90 says what to record, with numbers from it
    record = [
        t for v, t in summaries["pair_contact"] if v == "record instead" and "ξ at θ = 90°" in t
    ]
    assert len(record) == 1 and re.search(rf"record about {NUMBER} s longer", record[0])
    assert fits["ln_xi90"]["status"].startswith("skipped: only 0 downstream points")
    assert RECORD in fits["ln_xi90"]["status"]  # the message in fits.json says it too
    # the batch index: folders counted, the same advice per folder, fit (c) with its values
    batch = summaries["batch"]
    assert batch[0][1].startswith("12 experiment folders (7 inverted-pair, 4 pair, 1 plane)")
    assert any(
        v == "record instead" and t.startswith("pair_contact, figure 13's ξ90") for v, t in batch
    )
    sep = json.loads((demo_output / "batch.json").read_text())["separations"]
    xi_L = next(e for e in sep["estimates"] if e["name"] == "xi_L")
    fit_c = next(t for v, t in batch if v == "result" and t.startswith("Fit (c)"))
    got = re.search(rf"ξL = ({NUMBER}) \[({NUMBER}), ({NUMBER})\]", fit_c).groups()
    assert [float(g) for g in got] == [four(xi_L[k]) for k in ("value", "lower", "upper")]


def test_a_truth_beside_an_interval_end_reads_differently_from_it():
    # 0.149958 rounds to 0.15 at four digits, which would print a truth of 0.15 outside
    # "[0.149, 0.15]"; one more digit tells them apart, equal values stay equal
    assert distinct(0.15, 0.149007, 0.149958, 0.149483) == ["0.15", "0.14901", "0.14996", "0.14948"]
    assert distinct(0.06, 0.0599095, 0.0601188) == ["0.06", "0.05991", "0.06012"]
    assert distinct(1.0, 1.0) == ["1", "1"]
