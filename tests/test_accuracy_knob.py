"""The accuracy knob (sedtrack/files/accuracy.py): every command with a costly step parses
it, an unknown level is refused naming the allowed ones, ``default`` leaves every setting
as given (the same outputs as without the knob), and ``fast`` keeps to its stated bound."""

import shutil
from pathlib import Path

import pytest

import sedtrack
from sedtrack.cli import build_parser, main
from sedtrack.files import accuracy
from sedtrack.files.experiment import read_experiment
from sedtrack.files.schema import load_pair
from sedtrack.fits.settings import ROTATION_PARAMS, read_fit_settings
from sedtrack.pipeline.steps import accuracy_settings, track_into, with_accuracy
from tests.benchmarks.knob_report import centre_rms_px

SAMPLES = Path(__file__).resolve().parents[1] / "data_samples"
ENSEMBLE = (
    "ensemble --xi-L 0.036 --xi-S 0.0057 --phi-L 29 --gamma 0.02 --lam 1 --mu-f 0.25 "
    "--closure paper --theta 48 86 --fast --jobs 1"
).split()
#: Each command with a costly step, with its required arguments.
COMMANDS = {
    "run": ["run", "ROOT"],
    "track": ["track", "DIR"],
    "ensemble": [*ENSEMBLE, "-o", "x.csv"],
    "model": ["model", "--mu-f", "0.15", "--theta0", "10"],
}
#: Tracking at ``fast`` on data_samples/pair_clean: centre RMS against the rendered truth
#: (side px) at most twice what reports/accuracy/knob.md measured (7.5e-4 px); the code is
#: deterministic, the margin is for other OpenCV and BLAS builds.
FAST_TRACKING_BOUND_PX = 1.5e-3


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("level", accuracy.LEVELS)
def test_every_costly_command_parses_the_knob(command, level):
    parser = build_parser()
    assert parser.parse_args(COMMANDS[command]).accuracy == "default"
    assert parser.parse_args([*COMMANDS[command], "--accuracy", level]).accuracy == level


@pytest.mark.parametrize("command", COMMANDS)
def test_an_unknown_level_is_refused_naming_the_levels(command, capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args([*COMMANDS[command], "--accuracy", "best"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--accuracy" in err and all(level in err for level in accuracy.LEVELS)


def test_an_unknown_level_from_python_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="accuracy = 'best': must be one of fast, default"):
        sedtrack.track(SAMPLES / "plane_fall", out=tmp_path, accuracy="best")
    with pytest.raises(ValueError, match="must be one of"):
        sedtrack.run(tmp_path, accuracy="Fast")
    assert not any(tmp_path.iterdir())  # refused before anything was written


def test_default_keeps_every_setting_and_the_stamps():
    fit = read_fit_settings(SAMPLES / "fit.toml")
    assert with_accuracy(fit, "default") is fit
    assert accuracy_settings("default") == {}  # nothing added to the steps' stamps
    assert accuracy.tracking_background("default") is None  # experiment.toml's
    assert accuracy.mobility("default") == "fast"  # the model's default provider


def test_fast_and_reference_set_the_stated_values():
    fit = read_fit_settings(SAMPLES / "fit.toml")  # beta0_starts 2, profile beta0, 8 x 8
    fast, ref = with_accuracy(fit, "fast"), with_accuracy(fit, "reference")
    assert (fast.rotations.beta0_starts, fast.rotations.profile) == (1, ())
    assert (ref.rotations.beta0_starts, ref.rotations.profile) == (4, ROTATION_PARAMS)
    assert (fast.separations.n_theta0, fast.separations.n_beta0) == (4, 4)
    assert (ref.separations.n_theta0, ref.separations.n_beta0) == (16, 16)
    assert fast.contact == fit.contact and ref.rotations.sigma_deg == fit.rotations.sigma_deg
    assert accuracy.grid("fast", 3) == 2 and accuracy.grid("reference", 1000) == 1024
    assert accuracy_settings("fast") == {"accuracy": "fast"}


class _Stop(BaseException):  # past the commands' per-folder "except Exception"
    pass


def _ensemble_call(monkeypatch, tmp_path, *extra) -> dict:
    """The arguments ``sedtrack ensemble`` hands the ensemble (the run stopped there)."""
    from sedtrack.model.encounter import ensemble

    seen = {}

    def record(params, theta, n_theta0, n_beta0, **kw):
        seen.update(params=params, theta=list(theta), n=(n_theta0, n_beta0), **kw)
        raise _Stop

    monkeypatch.setattr(ensemble, "sample_separations", record)
    with pytest.raises(_Stop):
        main(
            [*ENSEMBLE, "--n-theta0", "6", "--n-beta0", "5", "-o", str(tmp_path / "x.csv"), *extra]
        )
    return {k: v for k, v in seen.items() if k not in ("executor", "on_task")}


def test_ensemble_default_is_today_and_the_levels_scale_the_grid(monkeypatch, tmp_path):
    plain = _ensemble_call(monkeypatch, tmp_path)
    assert _ensemble_call(monkeypatch, tmp_path, "--accuracy", "default") == plain
    assert plain["n"] == (6, 5)
    assert _ensemble_call(monkeypatch, tmp_path, "--accuracy", "fast")["n"] == (3, 2)
    ref = _ensemble_call(monkeypatch, tmp_path, "--accuracy", "reference")
    assert ref == {**plain, "n": (12, 10)}  # only the grid changes


def test_fast_tracking_keeps_to_its_stated_bound(tmp_path):
    """data_samples/pair_clean tracked at ``fast``: centre RMS of x1, z1, x2, z2 against
    the rendered truth within FAST_TRACKING_BOUND_PX (it can fail: a fast path
    that loses the sub-pixel fit, or a background option the knob does not reach)."""
    folder = tmp_path / "pair_clean"
    shutil.copytree(SAMPLES / "pair_clean", folder)
    dest = tmp_path / "out"
    dest.mkdir()
    summary = track_into(folder, dest, accuracy_settings("fast"))
    assert {v["background"] for v in summary["views"].values()} == {"one level around each disc"}
    truth = load_pair(folder / "truth.csv")
    side = next(c for c in read_experiment(folder).cameras if c.name == "side")
    rms, rows = centre_rms_px(load_pair(dest / "pair.csv"), truth, side)
    assert rows > 0.9 * len(truth)
    assert rms < FAST_TRACKING_BOUND_PX


def _handed(monkeypatch, module, name, argv) -> dict:
    """The keyword arguments the command ``argv`` hands ``module.name`` (stopped there)."""
    seen = {}

    def record(*args, **kw):
        seen.update(kw)
        raise _Stop

    monkeypatch.setattr(module, name, record)
    with pytest.raises(_Stop):
        main(argv)
    return seen


@pytest.mark.parametrize(
    "level, provider, background",
    [("default", None, None), ("fast", None, "level"), ("reference", "hydrodynamics", None)],
)
def test_model_and_track_get_the_level_s_provider_and_background(
    monkeypatch, tmp_path, level, provider, background
):
    import importlib

    from sedtrack.tracking import run as tracking

    simulate = importlib.import_module("sedtrack.model.contact.simulate")  # the module

    model = ["model", "--lam", "1", "--gamma", "0.02", "--xi-S", "0.01", "--mu-f", "0.15"]
    got = _handed(
        monkeypatch, simulate, "simulate", [*model, "--theta0", "10", "--accuracy", level]
    )
    assert (got["provider"] and got["provider"].__name__.rsplit(".")[-1]) == provider
    folder = tmp_path / "pair_clean"
    shutil.copytree(SAMPLES / "pair_clean", folder)
    track = ["track", str(folder), "-o", str(tmp_path / "out"), "--accuracy", level]
    assert _handed(monkeypatch, tracking, "track_folder", track)["background"] == background
