"""``sedtrack roughness`` and ``sedtrack separation`` end to end on synthetic folders."""

import json

import pytest

from sedtrack.cli import main
from sedtrack.estimators import falls
from sedtrack.files.experiment import (
    SCHEMA_VERSION,
    Experiment,
    ExperimentCamera,
    ExperimentFluid,
    ExperimentSphere,
    write_experiment,
)
from tests.estimators.conftest import (
    FPS,
    GAMMA,
    MU_PA_S,
    PX_M,
    RADIUS_M,
    RHO_FLUID,
    RHO_HEAVY,
    RHO_LIGHT,
    U0_M_S,
    pair_track,
    plane_track,
)


def _experiment(kind, spheres, t0):
    side = ExperimentCamera("side", "side.mkv", (640, 480), FPS, (2e4, 2e4), (0.0, 0.0, 0.0))
    return Experiment(
        SCHEMA_VERSION,
        kind,
        ExperimentFluid(RHO_FLUID, MU_PA_S),
        spheres,
        (side,),
        inversion_s=t0,
        plane_z_m=0.0 if kind == "plane" else None,
    )


@pytest.fixture
def plane_folder(tmp_path):
    eps = 10e-6 / RADIUS_M
    t, z = plane_track(eps, falls.plane_brenner(), noise_m=0.05 * PX_M, seed=11)
    folder = tmp_path / "plane-01"
    write_experiment(
        folder, _experiment("plane", (ExperimentSphere(1, RADIUS_M, RHO_HEAVY),), 10.0)
    )
    (folder / "sedtrack").mkdir()
    falls.plane_table(t, z - RADIUS_M).to_csv(folder / "sedtrack" / "pair.csv", index=False)
    return folder, eps


def test_roughness_on_experiment_folder(plane_folder, capsys):
    folder, eps = plane_folder
    assert main(["roughness", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "δ0/a" in out and "µm" in out
    result = json.loads((folder / "sedtrack" / "roughness.json").read_text())
    by_method = {r["method"]: r for r in result["estimates"]}
    exact = next(r for m, r in by_method.items() if "Brenner" in m)
    assert abs(exact["value"] / eps - 1) < 0.02
    assert exact["value_m"] == pytest.approx(exact["value"] * RADIUS_M)
    # σ_t0 defaulted to one frame of the side camera.
    assert result["inputs"]["sigma_t0_s"] == pytest.approx(1 / FPS)
    assert len(result["estimates"]) == 3


def test_roughness_with_pair_file_and_out(plane_folder, tmp_path, capsys):
    folder, eps = plane_folder
    out = tmp_path / "out"
    code = main(
        [
            "roughness",
            "--pair",
            str(folder / "sedtrack" / "pair.csv"),
            "--radius-m",
            str(RADIUS_M),
            "--t0",
            "10.0",
            "--t0-sigma",
            "0.0334",
            "--methods",
            "paper",
            "-o",
            str(out),
        ]
    )
    assert code == 0
    result = json.loads((out / "roughness.json").read_text())
    assert [r["method"] for r in result["estimates"]] == ["eq. (3.1) crossing times"]


def test_roughness_missing_t0_is_a_clear_error(plane_folder, capsys):
    folder, _ = plane_folder
    code = main(
        ["roughness", "--pair", str(folder / "sedtrack" / "pair.csv"), "--radius-m", str(RADIUS_M)]
    )
    assert code == 2
    assert "--t0" in capsys.readouterr().err


def test_roughness_refuses_wrong_kind(tmp_path, capsys):
    folder = tmp_path / "pair-01"
    write_experiment(
        folder,
        _experiment(
            "inverted-pair",
            (ExperimentSphere(1, RADIUS_M, RHO_HEAVY), ExperimentSphere(2, RADIUS_M, RHO_LIGHT)),
            5.0,
        ),
    )
    assert main(["roughness", str(folder)]) == 2
    assert "kind 'plane'" in capsys.readouterr().err


def test_separation_on_experiment_folder(tmp_path, capsys):
    xi0 = 0.0057
    law = falls.pair_exact(1.0, GAMMA)
    rate = falls.pair_rate(1.0, GAMMA, U0_M_S, RADIUS_M)
    t, xi = pair_track(xi0, law, rate, noise=0.05 * PX_M / RADIUS_M, seed=12)
    folder = tmp_path / "inverted-01"
    write_experiment(
        folder,
        _experiment(
            "inverted-pair",
            (ExperimentSphere(1, RADIUS_M, RHO_HEAVY), ExperimentSphere(2, RADIUS_M, RHO_LIGHT)),
            5.0,
        ),
    )
    (folder / "sedtrack").mkdir()
    falls.inverted_pair_table(t, xi, RADIUS_M, RADIUS_M).to_csv(
        folder / "sedtrack" / "pair.csv", index=False
    )
    assert main(["separation", str(folder)]) == 0
    result = json.loads((folder / "sedtrack" / "separation.json").read_text())
    exact = next(r for r in result["estimates"] if "exact" in r["method"])
    assert abs(exact["value"] / xi0 - 1) < 0.02
    assert exact["value_m"] == pytest.approx(exact["value"] * RADIUS_M)
    assert "ξ0" in capsys.readouterr().out


def test_separation_bad_levels(tmp_path, capsys):
    law = falls.pair_leading_order()
    t, xi = pair_track(0.0057, law, 0.17, xi_end=0.3)
    path = tmp_path / "pair.csv"
    falls.inverted_pair_table(t, xi, RADIUS_M, RADIUS_M).to_csv(path, index=False)
    code = main(
        [
            "separation",
            "--pair",
            str(path),
            "--t0",
            "5",
            "--t0-sigma",
            "0.03",
            "--xi1",
            "0.2",
            "--xi2",
            "0.1",
            "--methods",
            "paper",
        ]
    )
    assert code == 2
    assert "xi1" in capsys.readouterr().err
