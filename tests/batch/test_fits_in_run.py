"""Fits (b) and (c) inside ``sedtrack run``: settings, skips, stamps, and the same numbers
as the direct calls.

Tracking is replaced by the steps of :mod:`tests.batch.steps` that write a pair table
from the contact model (fit b) or an exact inverted-pair fall (fit c) and then run the
real analysis (:func:`sedtrack.pipeline.steps.pair_analysis`, :func:`~sedtrack.pipeline.steps.
inverted_pair_analysis`); tracking on video is tested in test_steps.py.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sedtrack.cli import main
from sedtrack.files.columns import read_table
from sedtrack.files.experiment import known_values
from sedtrack.files.names import BATCH_REPORT, BATCH_STAMP, EXPERIMENT_REPORT, FIT_FILE
from sedtrack.files.quality import Quality
from sedtrack.files.schema import PAIR
from sedtrack.fits import contact_fits, theta_bins
from sedtrack.fits.separations import SeparationModel, fit_separations
from sedtrack.fits.settings import (
    UNMATCHED,
    ModelFitSettings,
    RotationSettings,
    SeparationSettings,
    find_fit_settings,
    read_fit_settings,
)
from sedtrack.pipeline.batch import run_batch
from tests.batch.steps import (
    CONTACT,
    contact_pair_step,
    echo_step,
    inverted_pair_table,
    inverted_table_step,
    write_experiment_folder,
)
from tests.test_report import parse

CONTACT_TOML = {
    "xi_S": CONTACT["xi_S"],
    "phi_L_deg": CONTACT["phi_L_deg"],
    "closure": CONTACT["closure"],
}
#: Fit (b) as cheap as it gets: one start, covariance intervals (the profile of β0 costs
#: tens of fits; it is D2's and tested in tests/fitting).
ROTATIONS = {"contact_xi": 0.065, "sigma_deg": 0.12, "beta0_starts": 1, "profile": []}
#: Fit (c) on 10° bins with a 6 × 6 ensemble (its first contact angle is 16.8°).
SEPARATIONS = {
    "xi_L": 0.05,
    "mu_f": 0.2,
    "n_theta0": 6,
    "n_beta0": 6,
    "bin_width_deg": 10.0,
    "estimator": "exact",
}


def settings(**sections) -> ModelFitSettings:
    return ModelFitSettings.from_dict(
        {"schema_version": 1, "contact": CONTACT_TOML, **sections}, "test settings"
    )


def write_toml(path: Path, text: str) -> Path:
    path.write_text("schema_version = 1\n" + text)
    return path


# ------------------------------------------------------------------------ the settings


def test_settings_file_round_trips_and_refuses_what_it_does_not_know(tmp_path):
    good = write_toml(
        tmp_path / FIT_FILE,
        "[contact]\nxi_S = 0.0057\nphi_L_deg = 29.0\n"
        '[rotations]\ncontact_xi = 0.045\n[separations]\nfree = ["xi_L"]\n',
    )
    fit = read_fit_settings(good)
    assert fit.contact.phi_L == pytest.approx(math.radians(29.0))  # degrees at the boundary
    assert fit.separations.free == ("xi_L",) and fit.rotations.profile == ("beta0",)
    assert ModelFitSettings.of_step({"fit": fit}) is fit  # handed over, not rebuilt
    assert ModelFitSettings.of_step({}) == ModelFitSettings()
    # the file is named by its resolved path: the stamps do not depend on its spelling
    assert fit.source == str(good.resolve())
    assert read_fit_settings(tmp_path / ".." / tmp_path.name / FIT_FILE) == fit
    assert find_fit_settings(tmp_path) == fit  # ROOT/fit.toml by default
    assert fit.rotation_reason() is None and fit.separation_reason() is None
    # each step's stamp holds only the sections it reads
    pair, batch = fit.for_step("pair"), fit.for_step("batch")
    assert pair.separations is None and pair.rotations == fit.rotations
    assert batch.rotations is None and batch.separations == fit.separations
    assert "separations" not in pair.record() and "rotations" not in batch.record()
    assert fit.for_step("inverted-pair") is None
    bad = {
        "[contact]\nxi_S = 0.01\nphi_L_deg = 29.0\nfoo = 1\n": r"unknown key\(s\) \['foo'\]",
        "[contact]\nxi_S = 0.01\nphi_L_deg = 120.0\n": r"phi_L_deg = 120.0: must be in \(0, 90\]",
        "[rotations]\ncontact_xi = 0.05\n": r"\[contact\] is missing",
        "[contact]\nxi_S = 0.01\nphi_L_deg = 29.0\n[rotations]\n": r"missing key\(s\) "
        r"\['contact_xi'\]",
        '[contact]\nxi_S = 0.01\nphi_L_deg = 29.0\n[separations]\nfree = ["beta0"]\n': (
            "free = \\['beta0'\\]"
        ),
        '[contact]\nxi_S = 0.01\nphi_L_deg = 29.0\nclosure = "exact"\n': "closure = 'exact'",
        "[fits]\n": r"unknown key\(s\) \['fits'\]",
        'source = "elsewhere"\n': r"unknown key\(s\) \['source'\]",
    }
    for text, message in bad.items():
        with pytest.raises(ValueError, match=message):
            read_fit_settings(write_toml(tmp_path / "bad.toml", text))
    with pytest.raises(ValueError, match="schema_version = 2"):
        ModelFitSettings.from_dict({"schema_version": 2})
    with pytest.raises(ValueError, match="n_theta0 = 1"):
        SeparationSettings(n_theta0=1)
    with pytest.raises(ValueError, match="sigma_deg = 0"):
        RotationSettings(contact_xi=0.05, sigma_deg=0)
    with pytest.raises(ValueError, match="errors = 'ar2': must be one of ar1, white"):
        RotationSettings(contact_xi=0.05, errors="ar2")
    with pytest.raises(ValueError, match="no such file"):
        find_fit_settings(tmp_path, tmp_path / "missing.toml")
    # no file: every fit skipped, saying where the settings would come from
    none = find_fit_settings(tmp_path / "nowhere")
    assert "no fit settings: put fit.toml in ROOT" in none.rotation_reason()
    assert "has no [rotations] section" in settings().rotation_reason()
    only = settings(rotations={**ROTATIONS, "folders": ["run-*", "b?"]})
    assert only.rotation_reason("run-07") is None and only.rotation_reason("b1") is None
    assert "'b12' matches none of folders = ['run-*', 'b?']" in only.rotation_reason("b12")
    # a folder fit (b) does not run on gets only that fact, and says so in its step
    assert only.for_step("pair", "b12").record() == {
        "schema_version": 1,
        "source": "test settings",
        UNMATCHED: True,
    }
    assert only.for_step("pair", "b1") == only.for_step("pair")
    skipped = ModelFitSettings.of_step({"fit": only.for_step("pair", "b12")})
    assert "'b12' matches none of the [rotations] folders" in skipped.rotation_reason("b12")
    assert skipped.record() == only.for_step("pair", "b12").record()  # its fits.json record


def test_the_command_line_refuses_a_bad_settings_file(tmp_path, capsys):
    write_experiment_folder(tmp_path / "root" / "a", "pair", "55 -20 1")
    bad = write_toml(tmp_path / "bad.toml", "[contact]\nxi_S = 0.6\nphi_L_deg = 29.0\n")
    assert main(["run", str(tmp_path / "root"), "--fit-settings", str(bad)]) != 0
    assert "xi_S = 0.6: must be in (0, 0.5)" in capsys.readouterr().err


# ---------------------------------------------------------------------------- fit (b)


def test_first_contact_is_the_first_usable_row_within_contact_xi():
    pair = contact_fits_table(
        xi=[0.2, 0.08, 0.06, 0.05, 0.05, 0.04], theta_deg=[20, 25, 30, 36, 35.9, 91]
    )
    pair.loc[2, "quality"] = int(Quality.MARKER)  # its φ is unusable: not first contact
    theta0, rows = contact_fits.first_contact(pair, 0.065)
    assert math.degrees(theta0) == pytest.approx(36.0)
    # rows from there to 90°, sorted by θ, those below θ0 dropped (35.9°: noise)
    assert np.degrees(rows["theta"]).tolist() == pytest.approx([36.0])
    with pytest.raises(ValueError, match="no usable row with xi <= contact_xi = 0.01"):
        contact_fits.first_contact(pair, 0.01)


def contact_fits_table(xi, theta_deg) -> pd.DataFrame:
    n = len(xi)
    zeros = np.zeros(n)
    return PAIR.validate(
        pd.DataFrame(
            {
                "t": np.arange(n, dtype=float),
                "x1": zeros,
                "y1": zeros,
                "z1": zeros,
                "x2": zeros,
                "y2": zeros,
                "z2": zeros,
                "theta": np.radians(theta_deg),
                "gap": zeros,
                "xi": np.asarray(xi, float),
                "phi1": zeros,
                "phi2": zeros,
                "quality": np.zeros(n, dtype=np.int64),
            }
        )
    )


@pytest.mark.slow
def test_fit_b_inside_run_is_the_direct_call_and_recovers_the_contact(tmp_path):
    root = tmp_path / "root"
    write_experiment_folder(root / "contact", "pair", "55 -20 1")  # θ0 = 55°, β0 = −20°, seed 1
    fit = settings(rotations=ROTATIONS)
    res = run_batch(root, tmp_path / "out", steps={"pair": contact_pair_step}, fit=fit, jobs=1)
    (member,) = res.members
    assert member.status == "ran", member.reason
    s = member.summary
    assert s["rotations status"] == "converged"
    outdir = Path(member.outdir)
    # the direct call on the pair table the step wrote gives the step's numbers exactly
    pair = PAIR.validate(read_table(outdir / "pair.csv"))
    known = known_values(root / "contact")  # γ as experiment.toml's densities give it
    direct, theta0, _ = contact_fits.rotation_fit(
        pair, fit.contact, fit.rotations, known.lam, known.gamma
    )
    assert s["theta0 (deg)"] == math.degrees(theta0) == pytest.approx(55.0)
    assert s["mu_f"] == direct["mu_f"].value and s["xi_L"] == direct["xi_L"].value
    assert s["beta0 (deg)"] == math.degrees(direct["beta0"].value)
    assert s["xi_L lower 68.3%"] == direct["xi_L"].lower
    assert s["xi_L upper 68.3%"] == direct["xi_L"].upper
    assert s["beta0 (deg) lower 68.3%"] < s["beta0 (deg)"] < s["beta0 (deg) upper 68.3%"]
    # the tolerances, on one seeded contact with 0.12° angle noise (the tracker's
    # level on rendered samples): β0 within 1°, μf within 0.02, ξL within 5%
    assert abs(s["beta0 (deg)"] - (-20.0)) < 1.0
    assert abs(s["mu_f"] - CONTACT["mu_f"]) < 0.02
    assert s["xi_L"] == pytest.approx(CONTACT["xi_L"], rel=0.05)
    record = json.loads((outdir / "fits.json").read_text())
    assert record["settings"] == fit.for_step("pair").record()
    est = {e["name"]: e for e in record["fits"]["rotations"]["estimates"]}
    assert est["beta0_deg"]["value"] == s["beta0 (deg)"]  # degrees in the record
    assert est["theta0_deg"]["fixed"] and est["theta0_deg"]["value"] == pytest.approx(55.0)
    page = (outdir / EXPERIMENT_REPORT).read_text()
    parse(page)
    assert "figure 14, fit b" in page and "theta0 = 55° measured (fixed)" in page
    assert page.count("data:image/png;base64,") == 4  # 3 of the measurement + fit (b)


def test_absent_settings_skip_fits_b_and_c_with_the_reason(tmp_path):
    root = tmp_path / "root"
    write_experiment_folder(root / "contact", "pair", "55 -20 1")
    res = run_batch(root, tmp_path / "out", steps={"pair": contact_pair_step}, jobs=1)
    (member,) = res.members
    why = "figure 14's fit (b, rotations) not run: no fit settings"
    assert (
        member.summary["rotations status"] == f"skipped: {why}: put fit.toml in ROOT or "
        "give --fit-settings FILE (sedtrack run --help shows the format)"
    )
    assert "beta0 (deg)" not in member.summary
    page = (Path(member.outdir) / EXPERIMENT_REPORT).read_text()
    assert "not fitted: figure 14&#x27;s fit (b, rotations) not run" in page
    assert res.batch.summary["separations status"].startswith(
        "skipped: figure 15's fit (c, separations) not run: no fit settings"
    )


# ---------------------------------------------------------------------------- fit (c)


def test_theta_at_inversion_is_the_median_of_the_last_usable_rows_before_t0():
    table = inverted_pair_table(40.0, 0.02)
    t = table["t"].to_numpy()
    before = np.flatnonzero(t <= 1.0)
    table.loc[before[-7:], "theta"] = np.radians([10, 41, 42, 43, 44, 45, 46])
    table.loc[before[-1], "quality"] = int(Quality.MISSING)  # 46°: unusable, left out
    table.loc[t > 1.0, "theta"] = math.pi  # after the turn (cameras fixed in the lab)
    # the last five usable rows at or before t0 = 1 s: 41…45°
    assert math.degrees(contact_fits.theta_at_inversion(table, 1.0)) == pytest.approx(43.0)
    # the acute angle from the vertical: the other side of the vertical (−θ), both that
    # and swapped identities (180° − θ), swapped identities (θ − 180°) read the same;
    # near ±180° (the atan2 branch cut) each row folds to near 0° before the median
    # (1°, 1°, 0.5°, 2°, 1.5°)
    for angles in (
        [-41, -42, -43, -44, -45],
        [139, 138, 137, 136, 135],
        [-139, -138, -137, -136, -135],
    ):
        table.loc[before[-6:-1], "theta"] = np.radians(angles)
        assert math.degrees(contact_fits.theta_at_inversion(table, 1.0)) == pytest.approx(43.0)
    table.loc[before[-6:-1], "theta"] = np.radians([179.0, -179.0, 179.5, -178.0, 178.5])
    assert math.degrees(contact_fits.theta_at_inversion(table, 1.0)) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="no usable row at or before the inversion"):
        contact_fits.theta_at_inversion(table, float(t[0]) - 1.0)


@pytest.mark.parametrize(
    "angles", [[40, -140, 40, -140], [43, -43, 43, -43], [40, 140, 40, 140], [-40, 140, -140, 40]]
)
def test_theta_at_inversion_of_an_even_number_of_rows_folds_each_row_first(angles):
    # four usable rows (fewer than INVERSION_ROWS, an even count): the median of two
    # middle rows must not average two branches (swapped identities, the mirror side);
    # every row here is the same 40° or 43° contact
    table = inverted_pair_table(40.0, 0.02)
    before = np.flatnonzero(table["t"].to_numpy() <= 1.0)
    table.loc[before[:-4], "quality"] = int(Quality.MISSING)
    table.loc[before[-4:], "theta"] = np.radians(angles)
    expected = 43.0 if 43 in angles else 40.0
    assert math.degrees(contact_fits.theta_at_inversion(table, 1.0)) == pytest.approx(expected)


#: Three 10° bins, two runs each, 2° either side of the middle (θ at inversion).
MIDDLES = (35.0, 55.0, 75.0)
SPREAD = 0.003


def inverted_root(tmp_path: Path, truth: dict) -> Path:
    """Inverted-pair folders whose ξ0 are the (5.1) means at each bin's middle ± SPREAD."""
    model = SeparationModel(
        gamma=0.02,
        lam=1.0,
        closure=CONTACT["closure"],
        n_theta0=SEPARATIONS["n_theta0"],
        n_beta0=SEPARATIONS["n_beta0"],
    )
    means = model.means(truth, np.radians(MIDDLES))
    root = tmp_path / "root"
    for i, (mid, mean) in enumerate(zip(MIDDLES, means, strict=True)):
        for j, sign in enumerate((-1, 1)):
            write_experiment_folder(
                root / f"inv{i}{j}", "inverted-pair", f"{mid + 2 * sign} {mean + sign * SPREAD}"
            )
    return root


@pytest.mark.slow
def test_fit_c_inside_run_is_the_direct_call_and_recovers_the_model(tmp_path):
    truth = {
        "xi_L": CONTACT["xi_L"],
        "xi_S": CONTACT["xi_S"],
        "mu_f": CONTACT["mu_f"],
        "phi_L": math.radians(CONTACT["phi_L_deg"]),
    }
    root = inverted_root(tmp_path, truth)
    # ξL free alone: each trial point of fit (c) costs about a second here, and the
    # direct call repeats the fit; μf at its true value
    # direct call on the same bins with their measured spread (fit (c)'s default weights
    # by the model's spread, tests/fitting/test_separation_fit.py)
    fit = settings(
        separations={**SEPARATIONS, "free": ["xi_L"], "mu_f": truth["mu_f"], "spread": "measured"}
    )
    out = tmp_path / "out"
    res = run_batch(root, out, steps={"inverted-pair": inverted_table_step}, fit=fit, jobs=2)
    assert not res.failed, [(m.name, m.reason) for m in res.failed]
    s = res.batch.summary
    assert s["separations status"] == "converged"
    # the direct path from each member's θ at inversion and ξ0 (exact law; the step's ξ0
    # is the estimator's, test_steps.py), binned and fitted
    points = [
        {"theta_deg": m.summary["theta at inversion (deg)"], "xi": m.summary["xi0 exact"]}
        for m in res.members
    ]
    assert sorted(p["theta_deg"] for p in points) == pytest.approx([33, 37, 53, 57, 73, 77])
    binned = theta_bins.points_by_theta(pd.DataFrame(points), fit.separations.edges_deg)
    model = SeparationModel(
        gamma=res.members[0].summary["gamma"],
        lam=1.0,
        closure=CONTACT["closure"],
        n_theta0=6,
        n_beta0=6,
    )
    direct = fit_separations(binned, model, {**truth, "xi_L": SEPARATIONS["xi_L"]}, free=["xi_L"])
    assert s["xi_L (fit c)"] == direct["xi_L"].value and "mu_f (fit c)" not in s
    # each bin's mean is the model's mean at its middle (the ± spreads cancel, the exact
    # estimator returns ξ0 of a noise-free exact fall to ~1e-6): the truth comes back to
    # far below its interval (ξL ± 0.005 here)
    assert s["xi_L (fit c)"] == pytest.approx(truth["xi_L"], rel=1e-3)
    page = (out / BATCH_REPORT).read_text()
    parse(page)
    assert "figure 15, fit c" in page and page.count("data:image/png;base64,") == 1
    est = {e["name"]: e for e in s["separations"]["estimates"]}
    assert est["phi_L_deg"]["fixed"] and est["phi_L_deg"]["value"] == pytest.approx(45.0)


def test_fit_c_with_too_few_runs_says_what_it_has_and_needs(tmp_path):
    root = tmp_path / "root"
    write_experiment_folder(root / "a", "inverted-pair", "33 0.02")
    write_experiment_folder(root / "b", "inverted-pair", "37 0.03")
    write_experiment_folder(root / "c", "inverted-pair", "180 0.03")  # the pair was never rolled
    res = run_batch(
        root,
        tmp_path / "out",
        steps={"inverted-pair": inverted_table_step},
        fit=settings(separations=SEPARATIONS),
        jobs=1,
    )
    # the members ran; the batch step, asked for a fit (c) it cannot make, failed with
    # the reason (and still wrote its report)
    assert res.failed == [res.batch]
    assert res.batch.reason.startswith("fit (c): failed: 2 inverted-pair runs give 1")
    status = res.batch.summary["separations status"]
    assert status == (
        "failed: 2 inverted-pair runs give 1 usable θ bin(s) (≥ 2 runs and a "
        "spread each; 1 reached); 2 free parameters (xi_L, mu_f) need at "
        "least 3"
    )
    page = (tmp_path / "out" / BATCH_REPORT).read_text()
    assert "left out of fit (c): c: θ at inversion 0°: the pair was not rolled" in page


def test_fit_c_bins_a_run_at_90_degrees_and_warns_of_runs_outside_the_edges():
    # θ = 90° exactly is the last edge of 10° bins: it is in the closed last bin with
    # the 85° run (one usable bin, not zero); 95° lies outside every bin and is named
    points = pd.DataFrame(
        {
            "name": ["a", "b", "c"],
            "theta_deg": [85.0, 90.0, 95.0],
            "xi": [0.02, 0.03, 0.04],
            "lam": 1.0,
            "gamma": 0.02,
        }
    )
    sep = settings(separations=SEPARATIONS).separations
    out = contact_fits.separation_fit(points, settings().contact, sep)
    assert out.result.startswith("3 inverted-pair runs give 1 usable θ bin(s)")
    assert out.binned["runs"].tolist() == [2]
    assert "1 run(s) with θ at inversion outside the bin edges 0°…90°, left out: c" in (
        out.warnings
    )


# ---------------------------------------------------------------------------- stamps


def test_a_changed_section_reruns_only_the_steps_that_read_it(tmp_path):
    root = tmp_path / "root"
    for name, kind in (("p", "pair"), ("q", "pair"), ("v", "inverted-pair")):
        write_experiment_folder(root / name, kind, "1 2")
    log = tmp_path / "log"
    steps = {"pair": echo_step, "inverted-pair": echo_step}

    stamp = tmp_path / "out" / BATCH_STAMP

    def run(fit):
        if log.exists():
            log.unlink()
        before = stamp.stat().st_mtime_ns if stamp.exists() else None
        run_batch(root, tmp_path / "out", steps=steps, settings={"log": str(log)}, fit=fit, jobs=1)
        # whether the batch step ran (its stamp rewritten) or was current; it fails either
        # way here (echo steps give fit (c) no run to fit)
        batch = "current" if stamp.stat().st_mtime_ns == before else "ran"
        return sorted(log.read_text().split()) if log.exists() else [], batch

    rotations = {**ROTATIONS, "folders": ["p"]}  # fit (b) on p only, not on q
    base = {"rotations": rotations, "separations": SEPARATIONS}
    assert run(settings(**base)) == (["p", "q", "v"], "ran")
    assert run(settings(**base)) == ([], "current")
    assert run(settings(**{**base, "separations": {**SEPARATIONS, "mu_f": 0.3}})) == ([], "ran")
    assert run(settings(**{**base, "rotations": {**rotations, "sigma_deg": 0.2}})) == (
        ["p"],
        "ran",
    )  # the batch reruns too: a member's stamp changed
    contact = {**CONTACT_TOML, "xi_S": 0.011}
    assert run(
        ModelFitSettings.from_dict(
            {"schema_version": 1, "contact": contact, **base}, "test settings"
        )
    ) == (["p"], "ran")  # q reads no [contact]: fit (b) does not run on it


def test_root_fit_toml_is_read_by_default_and_kept_out_of_other_kinds_stamps(tmp_path):
    root = tmp_path / "root"
    for name, kind in (("p", "pair"), ("v", "inverted-pair")):
        write_experiment_folder(root / name, kind, "1 2")
    toml = write_toml(
        root / FIT_FILE,
        "[contact]\nxi_S = 0.01\nphi_L_deg = 30.0\n[rotations]\ncontact_xi = 0.05\n",
    )
    res = run_batch(
        root, tmp_path / "out", steps={"pair": echo_step, "inverted-pair": echo_step}, jobs=1
    )
    assert not res.failed
    stamps = {
        m.name: json.loads((Path(m.outdir) / "stamp.json").read_text())["settings"]
        for m in res.members
    }
    assert stamps["p"]["settings"]["fit"] == read_fit_settings(toml).for_step("pair").record()
    assert stamps["p"]["settings"]["fit"]["source"] == str(toml.resolve())
    assert "fit" not in stamps["v"]["settings"]
    # fit.toml is no experiment folder's input: the folders' inputs are their own files
    assert all(
        str(toml) not in json.loads((Path(m.outdir) / "stamp.json").read_text())["inputs"]
        for m in res.members
    )


def test_a_fit_that_fails_fails_its_folder_and_keeps_its_outputs(tmp_path):
    """Fit (b) asked for on a contact whose first contact the settings cannot find (ξ
    never below contact_xi = 1e-4): the folder is failed, with the fit's reason in the
    batch summary, a non-zero exit, and its report and fits.json kept (they say why);
    a rerun finds its stamp current and still calls it failed."""
    root = tmp_path / "root"
    write_experiment_folder(root / "contact", "pair", "55 -20 1")
    fit = settings(rotations={**ROTATIONS, "contact_xi": 1e-4})
    for _ in range(2):
        res = run_batch(root, tmp_path / "out", steps={"pair": contact_pair_step}, fit=fit, jobs=1)
        (member,) = res.members
        assert member.status == "failed" and res.failed == [member]
        assert member.reason.startswith("fit rotations: failed: no usable row with xi <=")
    outdir = Path(member.outdir)
    assert (outdir / EXPERIMENT_REPORT).exists() and (outdir / "fits.json").exists()
    table = pd.read_csv(tmp_path / "out" / "batch-summary.csv")
    assert "fit rotations: failed" in " ".join(table.astype(str).to_numpy().ravel())
