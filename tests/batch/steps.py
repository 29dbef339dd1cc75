"""Trivial step functions injected into the batch runner by the tests in this folder.

They read ``data.txt`` (numbers; ``fail`` to raise; ``crash`` to kill the worker
process), write a CSV and a small report, and append the folder's name to the log file
named by ``settings["log"]`` (if given), so a test can count which folders a run
actually redid.  While the file named by ``settings["hold"]`` exists and names a
folder, that folder's step pauses halfway (after its first file), so a test can kill a
run in the middle of a step (see ``tests/batch/killable.py``); the pausing worker's pid
goes to ``<hold>.pid``.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pandas as pd

from sedtrack.files.io import write_csv
from sedtrack.files.names import EXPERIMENT_REPORT, PAIR_TABLE
from sedtrack.files.schema import PAIR
from sedtrack.reporting.html import Report


def _log(settings, folder: Path) -> None:
    if "log" not in settings:
        return
    with open(settings["log"], "a", encoding="utf-8") as fh:
        fh.write(folder.name + "\n")


def _hold(settings, folder: Path) -> None:
    """Pause while the hold file names ``folder`` (at most a minute: never hang a test);
    the pausing worker's pid goes to ``<hold>.pid``."""
    hold = Path(settings["hold"]) if "hold" in settings else None
    if hold is not None and hold.exists() and folder.name in hold.read_text().split():
        hold.with_suffix(".pid").write_text(str(os.getpid()))
    deadline = time.monotonic() + 60
    while hold is not None and hold.exists() and folder.name in hold.read_text().split():
        if time.monotonic() > deadline:
            raise TimeoutError(f"{hold} still holds {folder.name}")
        time.sleep(0.05)


def echo_step(folder: Path, outdir: Path, settings) -> dict:
    """Double the numbers of ``data.txt`` into ``result.csv``; fail on ``fail``."""
    _log(settings, folder)
    text = (folder / "data.txt").read_text()
    if text.startswith("fail"):
        raise RuntimeError(f"deliberate failure in {folder.name}")
    if text.startswith("crash"):
        os._exit(3)  # the worker process dies as in a crash of native code
    values = [float(v) for v in text.split()]
    df = pd.DataFrame({"x": values, "twice": [2 * v for v in values]})
    write_csv(outdir / "result.csv", df)
    _hold(settings, folder)
    rep = Report(f"experiment {folder.name}")
    rep.section("Result")
    rep.table(df)
    rep.provenance([folder / "data.txt"], settings)
    rep.write(outdir / EXPERIMENT_REPORT)
    return {"n": len(values), "total": float(sum(values))}


#: The environment variable naming the hold file of :func:`env_hold_step`.
HOLD_ENV = "SEDTRACK_TEST_HOLD"


def env_hold_step(folder: Path, outdir: Path, settings) -> dict:
    """:func:`echo_step` with the hold file named by the environment (:data:`HOLD_ENV`),
    for a test that runs the ``sedtrack run`` command itself."""
    hold = os.environ.get(HOLD_ENV)
    return echo_step(folder, outdir, {**settings, **({"hold": hold} if hold else {})})


def warning_step(folder: Path, outdir: Path, settings) -> dict:
    """:func:`echo_step` whose summary carries a warning, as tracking's radius check makes."""
    return {**echo_step(folder, outdir, settings), "warnings": [f"{folder.name} looks odd"]}


def pair_table_step(folder: Path, outdir: Path, settings) -> dict:
    """Write a pair table whose ξ is the folder's first number, at θ = 5°, 10°, …, 85°."""
    xi = float((folder / "data.txt").read_text().split()[0])
    theta = np.radians(np.arange(5.0, 90.0, 5.0) + 1.0)
    n = theta.size
    zeros = np.zeros(n)
    table = PAIR.validate(
        pd.DataFrame(
            {
                "t": np.arange(n) / 30.0,
                "x1": zeros,
                "y1": zeros,
                "z1": zeros,
                "x2": zeros,
                "y2": zeros,
                "z2": zeros,
                "theta": theta,
                "gap": zeros,
                "xi": np.full(n, xi),
                "phi1": zeros,
                "phi2": zeros,
                "quality": np.zeros(n, dtype=np.int64),
            }
        )
    )
    write_csv(outdir / PAIR_TABLE, table)
    return {"rows": n}


# --------------------------------------------------- the real fits, tracking replaced

#: The pair of the fit tests: figure 4's spheres (γ = 0.02, λ = 1, paper §3's radius and
#: fluid), as experiment.toml records them (:func:`write_experiment_folder`).
RADIUS_M, RHO_FLUID, MU_PA_S = 3.18e-3, 1112.0, 40.37
RHO_HEAVY, RHO_LIGHT = 2154.0, 1112.0 + 0.02 * (2154.0 - 1112.0)
#: Figure 4's contact parameters (docs/model.md), the truth of :func:`contact_pair_step`.
CONTACT = {"xi_L": 0.06, "xi_S": 0.012, "phi_L_deg": 45.0, "mu_f": 0.15, "closure": "paper"}
#: Rotation noise added to the model's angles (deg): the tracker's 0.12° on rendered samples.
PHI_NOISE_DEG = 0.12


def write_experiment_folder(folder: Path, kind: str, data: str) -> Path:
    """An experiment folder of ``kind`` whose data file the steps read: two spheres
    (γ = 0.02, λ = 1), or the heavy one alone (``plane``, a sphere-plane fall, and
    ``single``)."""
    from sedtrack.files.experiment import (
        SCHEMA_VERSION,
        Experiment,
        ExperimentCamera,
        ExperimentFluid,
        ExperimentSphere,
        write_experiment,
    )

    folder.mkdir(parents=True)
    camera = ExperimentCamera("side", "side.mkv", (64, 48), 30.0, (1e4, 1e4), (0.0, 0.0, 0.0))
    spheres = (ExperimentSphere(1, RADIUS_M, RHO_HEAVY),) + (
        () if kind in ("plane", "single") else (ExperimentSphere(2, RADIUS_M, RHO_LIGHT),)
    )
    write_experiment(
        folder,
        Experiment(
            SCHEMA_VERSION,
            kind,
            ExperimentFluid(RHO_FLUID, MU_PA_S),
            spheres,
            (camera,),
            inversion_s=None if kind in ("pair", "single") else 1.0,
        ),
    )
    (folder / "data.txt").write_text(data)
    return folder


def contact_pair_table(theta0_deg: float, beta0_deg: float, seed: int) -> pd.DataFrame:
    """A pair table of one contact from the model (:data:`CONTACT`), φ with noise."""
    import math

    from sedtrack.model.contact.params import ContactParams
    from sedtrack.model.contact.simulate import simulate

    p = ContactParams(
        xi_L=CONTACT["xi_L"],
        xi_S=CONTACT["xi_S"],
        phi_L=math.radians(CONTACT["phi_L_deg"]),
        gamma=0.02,
        lam=1.0,
        mu_f=CONTACT["mu_f"],
        closure=CONTACT["closure"],
    )
    path = simulate(p, math.radians(theta0_deg), math.radians(beta0_deg)).path
    path = path[path["theta"] < math.pi / 2].drop_duplicates("T")
    th, xi = path["theta"].to_numpy(), path["xi"].to_numpy()
    r = (2.0 + xi) * RADIUS_M  # centre distance, (a1 + a2)/2 = a
    zeros = np.zeros(th.size)
    rng = np.random.default_rng(seed)
    noise = np.radians(PHI_NOISE_DEG)
    return PAIR.validate(
        pd.DataFrame(
            {
                "t": path["T"].to_numpy(),
                "x1": -r * np.sin(th),
                "y1": zeros,
                "z1": r * np.cos(th),
                "x2": zeros,
                "y2": zeros,
                "z2": zeros,
                "theta": th,
                "gap": xi * RADIUS_M,
                "xi": xi,
                "phi1": path["phi1"].to_numpy() + rng.normal(0.0, noise, th.size),
                "phi2": path["phi2"].to_numpy() + rng.normal(0.0, noise, th.size),
                "quality": np.zeros(th.size, dtype=np.int64),
            }
        )
    )


def contact_pair_step(folder: Path, outdir: Path, settings) -> dict:
    """The real pair step on a model contact (``data.txt``: θ0 β0 in degrees, seed)
    instead of a tracked one: :func:`sedtrack.pipeline.steps.pair_analysis`."""
    from sedtrack.pipeline import steps

    theta0, beta0, seed = (folder / "data.txt").read_text().split()
    pair = contact_pair_table(float(theta0), float(beta0), int(seed))
    write_csv(outdir / PAIR_TABLE, pair)
    return steps.pair_analysis(folder, outdir, settings, pair, {"warnings": []})


def inverted_pair_table(theta_deg: float, xi0: float) -> pd.DataFrame:
    """An exact inverted-pair fall from ``xi0`` at 30 frames/s, inverted at t0 = 1 s, whose
    line of centres stays at ``theta_deg`` (the cameras turn with the vessel)."""
    import math

    from sedtrack.estimators import falls
    from sedtrack.files.units import PairScales

    scales = PairScales(RADIUS_M, RADIUS_M, RHO_HEAVY, RHO_LIGHT, RHO_FLUID, MU_PA_S)
    law = falls.pair_exact(1.0, scales.gamma)
    rate = falls.pair_rate(1.0, scales.gamma, scales.u10_m_s, RADIUS_M)
    fall = falls.SyntheticFall(xi0, rate, 1.0, 30.0, float(law.elapsed(xi0, 0.3)) / rate)
    table = falls.inverted_pair_table(fall.times(), fall.positions(law), RADIUS_M, RADIUS_M)
    return table.assign(theta=math.radians(theta_deg))


def inverted_table_step(folder: Path, outdir: Path, settings) -> dict:
    """The real inverted-pair step on a synthetic fall (``data.txt``: θ in degrees, ξ0)
    instead of a tracked one: :func:`sedtrack.pipeline.steps.inverted_pair_analysis`."""
    from sedtrack.pipeline import steps

    theta, xi0 = (float(v) for v in (folder / "data.txt").read_text().split())
    table = inverted_pair_table(theta, xi0)
    write_csv(outdir / PAIR_TABLE, table)
    return steps.inverted_pair_analysis(folder, outdir, settings, table, [])


def comparable(out: Path) -> dict[str, str]:
    """Every text output under ``out``, with what differs between two runs of the same
    work masked: the run's time and ``out`` itself, the time_s of the summary table, and
    the hashes of outputs (which hold the time) in the stamps and manifests."""
    import json
    import re

    from sedtrack.files.names import BATCH_STAMP, BATCH_SUMMARY_CSV, MANIFEST_FILE, STAMP_FILE

    files = {}
    for p in sorted(out.rglob("*")):
        if not p.is_file() or p.suffix in (".png", ".mkv", ".mp4") or p.name == MANIFEST_FILE:
            continue
        text = p.read_text(errors="replace").replace(str(out), "OUT")
        text = re.sub(r'<span id="generated">[^<]*</span>', "", text)
        if p.name == BATCH_SUMMARY_CSV:
            text = pd.read_csv(p).drop(columns=["time_s"]).to_csv(index=False)
        if p.name in (STAMP_FILE, BATCH_STAMP):
            stamp = json.loads(text)
            stamp.pop("outputs")
            stamp["inputs"] = {k: v for k, v in stamp["inputs"].items() if "stamp" not in k}
            text = json.dumps(stamp)
        files[p.relative_to(out).as_posix()] = text
    return files
