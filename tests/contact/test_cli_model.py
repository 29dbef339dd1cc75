"""`sedtrack model`: degrees in, the event table out, CSV and plot on request."""

from __future__ import annotations

import pandas as pd
import pytest

from sedtrack.cli import main
from sedtrack.files.units import G_STANDARD, PairScales

ARGS = [
    "model",
    "--xi-L",
    "0.06",
    "--xi-S",
    "0.012",
    "--phi-L",
    "45",
    "--gamma",
    "0.02",
    "--lam",
    "1",
    "--mu-f",
    "0.15",
    "--theta0",
    "10",
    "--beta0",
    "0",
    "--closure",
    "paper",
]
#: Shared by both forms: everything but the pair.
COMMON = [
    "--phi-L",
    "45",
    "--mu-f",
    "0.15",
    "--theta0",
    "10",
    "--beta0",
    "-5",
    "--closure",
    "paper",
]
#: A pair with λ ≠ 1, so that a wrong length scale (a1 against (a1 + a2)/2) shows.
SI = dict(a1=3e-3, a2=2e-3, rho1=1400.0, rho2=1150.0, rho=1100.0, mu=0.5, dL=1.5e-4, dS=3e-5)
#: The same pair, converted by hand (λ = 2/3, γ = 50/300, ξ = 2δ/(a1 + a2)).
ND_ARGS = ["--lam", repr(2 / 3), "--gamma", repr(50 / 300), "--xi-L", "0.06", "--xi-S", "0.012"]
SI_ARGS = [
    "--radius1",
    "3e-3",
    "--radius2",
    "2e-3",
    "--density1",
    "1400",
    "--density2",
    "1150",
    "--fluid-density",
    "1100",
    "--viscosity",
    "0.5",
    "--delta-L",
    "1.5e-4",
    "--delta-S",
    "3e-5",
]


def test_prints_events_and_writes_path_and_plot(tmp_path, capsys):
    path, plot = tmp_path / "path.csv", tmp_path / "path.png"
    assert main([*ARGS, "--path", str(path), "--plot", str(plot)]) == 0
    out = capsys.readouterr().out
    for label in ("IC", "S", "LC", "CS", "CSL", "CL", "END"):
        assert f" {label} " in f" {out} ".replace("\n", " ")
    table = pd.read_csv(path)
    assert table.theta_deg.iloc[0] == 10.0 and abs(table.theta_deg.iloc[-1] - 90.0) < 1e-9
    assert plot.stat().st_size > 1000


def test_bad_parameter_is_a_clean_error(capsys):
    assert main([*ARGS[:-2], "--mu-f", "-1"]) == 2
    assert "mu_f" in capsys.readouterr().err


def test_theta_end_is_passed_in_degrees(tmp_path):
    path = tmp_path / "path.csv"
    assert main([*ARGS, "--theta-end", "120", "--path", str(path)]) == 0
    theta = pd.read_csv(path).theta_deg
    # the run ends at END: θ = 120° or, past 90°, free at the bump envelope before it
    assert 90.0 < theta.iloc[-1] <= 120.0 + 1e-9 and theta.iloc[-1] == theta.max()


def _run(tmp_path, name, args):
    path = tmp_path / f"{name}.csv"
    assert main(["model", *args, *COMMON, "--path", str(path)]) == 0
    return pd.read_csv(path)


@pytest.mark.slow
def test_dimensional_run_equals_the_dimensionless_one(tmp_path, capsys):
    """Round trip: the SI inputs give the run that their dimensionless values give.

    The conversion is checked by hand, λ = a2/a1, γ = (ρ2−ρ)/(ρ1−ρ), ξ = 2δ/(a1+a2)
    (paper §2), to round-off (1e-15: a quotient of sums of a few doubles); the
    dimensionless run then gets PairScales' own doubles, so the two runs must be
    bit-identical.  The SI columns are t = T a1/u1⁰, u1⁰ = 2(ρ1−ρ)g a1²/(9μ) (eq. 2.6),
    and δ = ξ(a1+a2)/2.
    """
    s = SI
    hand = dict(
        lam=s["a2"] / s["a1"],
        gamma=(s["rho2"] - s["rho"]) / (s["rho1"] - s["rho"]),
        xi_L=2 * s["dL"] / (s["a1"] + s["a2"]),
        xi_S=2 * s["dS"] / (s["a1"] + s["a2"]),
    )
    scales = PairScales(s["a1"], s["a2"], s["rho1"], s["rho2"], s["rho"], s["mu"])
    converted = scales.contact_inputs(s["dL"], s["dS"])
    for name, value in hand.items():
        assert converted[name] == pytest.approx(value, rel=1e-15), name
    si = _run(tmp_path, "si", SI_ARGS)
    out = capsys.readouterr().out
    nd = _run(
        tmp_path,
        "nd",
        [
            arg
            for name, flag in (
                ("lam", "--lam"),
                ("gamma", "--gamma"),
                ("xi_L", "--xi-L"),
                ("xi_S", "--xi-S"),
            )
            for arg in (flag, repr(converted[name]))
        ],
    )
    for label in ("LC", "CS", "CL", "AL"):  # a run through free, small- and large-bump stages
        assert f" {label} " in out.replace("\n", " ")
    pd.testing.assert_frame_equal(si[nd.columns], nd, check_exact=True)
    u10 = 2 * (s["rho1"] - s["rho"]) * G_STANDARD * s["a1"] ** 2 / (9 * s["mu"])
    # products and quotients of a few doubles: round-off, 1e-14 relative
    assert si.t_s.to_numpy() == pytest.approx(si["T"].to_numpy() * s["a1"] / u10, rel=1e-14)
    assert si.gap_m.to_numpy() == pytest.approx(
        si.xi.to_numpy() * (s["a1"] + s["a2"]) / 2, rel=1e-14
    )
    assert "t_s" in out and "gap_m" in out
    assert "t_s" not in nd and "gap_m" not in nd


def test_gap0_in_metres_is_xi0(tmp_path):
    """Starting free at δ0 = 1.6e-4 m is starting at ξ0 = 2δ0/(a1+a2) = 0.064."""
    si = _run(tmp_path, "si", [*SI_ARGS, "--gap0", "1.6e-4"])
    nd = _run(tmp_path, "nd", [*ND_ARGS, "--xi0", "0.064"])
    assert si.stage.iloc[0] == "NC" and si.xi.iloc[0] == pytest.approx(0.064, rel=1e-14)
    assert si.gap_m.iloc[0] == pytest.approx(1.6e-4, rel=1e-14)
    # λ, γ, ξL, ξS given by hand (ND_ARGS) differ from PairScales' in the last bit,
    # which moves the adaptive solver's steps: agreement to 1e-7 relative, ten times
    # the solver's rtol of 1e-8 (measured: 9e-10); a wrong scale would be O(1)
    assert si.theta_deg.to_numpy() == pytest.approx(nd.theta_deg.to_numpy(), rel=1e-7)


@pytest.mark.parametrize(
    "extra, flags",
    [
        (["--lam", "1"], ("--lam", "--radius1")),  # both forms
        (["--xi0", "0.05"], ("--xi0", "--delta-L")),  # a dimensionless start with SI inputs
        (["--lam", "1", "--gamma", "0", "--gravity", "9.8"], ("--lam", "--gravity")),
    ],
)
def test_both_forms_is_an_error_naming_the_flags(capsys, extra, flags):
    pair = [] if "--gravity" in extra else SI_ARGS
    assert main(["model", *pair, *extra, *COMMON]) == 2
    err = capsys.readouterr().err
    assert "not both" in err and all(f in err for f in flags)


def test_neither_form_is_an_error(capsys):
    assert main(["model", *COMMON]) == 2
    err = capsys.readouterr().err
    assert "--lam" in err and "--radius1" in err


@pytest.mark.parametrize("drop, flag", [("--viscosity", "--viscosity"), ("--lam", "--lam")])
def test_incomplete_form_names_the_missing_flag(capsys, drop, flag):
    args = SI_ARGS if drop == "--viscosity" else ND_ARGS
    i = args.index(drop)
    assert main(["model", *args[:i], *args[i + 2 :], *COMMON]) == 2
    assert f"missing {flag}" in capsys.readouterr().err


@pytest.mark.parametrize(
    "flag, value",
    [
        ("--radius2", "-1"),
        ("--viscosity", "nan"),
        ("--delta-S", "0"),
        ("--density1", "1000"),
        ("--delta-L", "2e-3"),
    ],
)
def test_bad_si_value_names_the_flag(capsys, flag, value):
    args = list(SI_ARGS)
    args[args.index(flag) + 1] = value
    assert main(["model", *args, *COMMON]) == 2
    assert flag in capsys.readouterr().err


@pytest.mark.parametrize("value", ["10", "5", "181"])
def test_bad_theta_end_names_the_flag(capsys, value):
    assert main([*ARGS, "--theta-end", value]) == 2
    assert "--theta-end" in capsys.readouterr().err


def test_bad_gap0_names_the_flag(capsys):
    assert main(["model", *SI_ARGS, *COMMON, "--gap0=-1e-4"]) == 2
    assert "--gap0" in capsys.readouterr().err


def test_help_teaches_units_heavy_sphere_and_closure(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["model", "--help"])
    assert stop.value.code == 0
    text = capsys.readouterr().out
    for phrase in (
        "HEAVY",
        "Pa s",
        "kg/m³",
        "(m)",
        "(deg)",
        "κ = 2",
        "--theta-end",
        "swap the spheres",
        "t_s",
    ):
        assert phrase in text, phrase


def test_gravity_sets_the_time_scale(tmp_path):
    """u1⁰ ∝ g (eq. 2.6): half the gravity, the same dimensionless run in twice the time."""
    full = _run(tmp_path, "g", SI_ARGS)
    half = _run(tmp_path, "g2", [*SI_ARGS, "--gravity", repr(G_STANDARD / 2)])
    assert half["T"].to_numpy() == pytest.approx(full["T"].to_numpy(), rel=0, abs=0)
    assert half.t_s.to_numpy() == pytest.approx(2 * full.t_s.to_numpy(), rel=1e-14)


@pytest.mark.parametrize(
    "flag, value, allowed",
    [
        ("--phi-L", "100", "(0, 90] deg"),
        ("--phi-L", "0", "(0, 90] deg"),
        ("--phi-L", "nan", "(0, 90] deg"),
        ("--theta0", "-5", "[0, 90) deg"),
    ],
)
def test_bad_angle_quotes_its_range_in_degrees(capsys, flag, value, allowed):
    """Angles are degrees on the command line, so their ranges are quoted in degrees too
    (the model checks radians: π/2 would read 1.5708, ΦL = 45° as 0.785398)."""
    args = list(ARGS)
    args[args.index(flag) + 1] = value
    assert main(args) == 2
    err = capsys.readouterr().err
    assert f"{flag} = {float(value)!r} is outside the allowed range {allowed}" in err
    assert "1.5708" not in err and "0.785398" not in err


@pytest.mark.parametrize("beta0, folded", [("5", -40.0), ("-50", -5.0), ("-45", 0.0)])
def test_any_beta0_is_folded_into_its_principal_range_and_says_so(capsys, beta0, folded):
    """β0 is periodic (the bumps repeat every ΦL = 45° here): any value runs, folded into
    (−ΦL, 0] with a note in degrees, and gives the events of the folded value."""
    args = list(ARGS)
    args[args.index("--beta0") + 1] = beta0
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "is folded by" in out and f"{folded:.6g}°" in out
    args[args.index("--beta0") + 1] = repr(folded)
    assert main(args) == 0
    again = capsys.readouterr().out.splitlines()
    assert [line.split() for line in again] == [line.split() for line in out.splitlines()[1:]]


def test_a_beta0_that_is_no_number_is_refused_in_degrees(capsys):
    args = list(ARGS)
    args[args.index("--beta0") + 1] = "nan"
    assert main(args) == 2
    assert "--beta0 = nan: must be a finite angle (deg)" in capsys.readouterr().err


def test_bad_angle_in_the_dimensional_form_quotes_degrees(capsys):
    args = list(COMMON)
    args[args.index("--phi-L") + 1] = "95"
    assert main(["model", *SI_ARGS, *args]) == 2
    assert "--phi-L = 95.0 is outside the allowed range (0, 90] deg" in capsys.readouterr().err
