"""Reproductions of the paper's model figures (``python -m sedtrack.figures reports``).

Each figure is a :class:`Figure` in :data:`FIGURES`: its parameters (§4 text and
captions), the runs it overlays, how it is drawn (a key of :data:`PLOTTERS`), the
values the paper prints and the statements §4 makes about it (:class:`Claim`).  For
both closures every figure is simulated, drawn to ``reports/paper/figNN_<closure>.png``
and its events written to ``reports/paper/figNN_events.csv`` (angles in degrees);
``reports/paper/README.md`` gathers the printed values beside ours and says which
statements hold.  New figures register themselves with :func:`register`, new kinds of
drawing with :data:`PLOTTERS`.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from model.contact import CLOSURES, ContactParams, Interaction, simulate  # noqa: E402
from sedtrack import io  # noqa: E402
from sedtrack.commands.model import to_degrees  # noqa: E402

D = math.radians
#: Figure 6's parameters (§4.2), the base of figures 6-12.
FIG6 = dict(xi_L=0.036, xi_S=0.008, phi_L=D(30), gamma=0.02, lam=1.0, mu_f=0.15)
#: Figure 4's parameters (§4.1).
FIG4 = dict(xi_L=0.06, xi_S=0.012, phi_L=D(45), gamma=0.02, lam=1.0, mu_f=0.15)


@dataclass(frozen=True)
class Run:
    """One curve of a figure: changes to the figure's parameters and the start (deg)."""

    label: str
    changes: dict = field(default_factory=dict)
    theta0: float = 10.0
    beta0: float = 0.0
    thin: bool = False


@dataclass(frozen=True)
class Claim:
    """A statement of §4 about a figure, checked on the simulated runs (by label)."""

    text: str
    check: Callable[[dict[str, Interaction]], bool]


@dataclass(frozen=True)
class Figure:
    """One reproduced figure."""

    number: int
    title: str
    base: dict
    runs: tuple[Run, ...]
    kind: str
    printed: tuple[tuple[str, str, float], ...] = ()  # (run label, event label, θ in deg)
    claims: tuple[Claim, ...] = ()


FIGURES: dict[int, Figure] = {}


def register(fig: Figure) -> Figure:
    """Add a figure to :data:`FIGURES` (later issues add figures 13 and 15 this way)."""
    FIGURES[fig.number] = fig
    return fig


def seq(result: Interaction) -> list[str]:
    """Stage-changing event labels of a run."""
    return result.stage_sequence()


def entered(result: Interaction) -> set[str]:
    """Stages a run ever enters."""
    return set(result.events.to_stage) - {""}


def before(items: list[str], a: str, b: str) -> bool:
    """``a`` occurs and comes before any ``b``."""
    return a in items and (b not in items or items.index(a) < items.index(b))


# -- the figures ----------------------------------------------------------------------
register(Figure(
    4, "two bump heights (thick) against one (thin, ξ = 0.012)", FIG4,
    (Run("two scales"), Run("one scale", {"xi_L": None, "phi_L": None}, thin=True)),
    "omega",
    printed=tuple(("two scales", lab, th) for lab, th in
                  (("S", 14.6), ("LC", 29.0), ("CS", 30.0), ("CSL", 47.6), ("CL", 51.2))),
    claims=(
        Claim("IC → S → LC → CS → CSL → CL, no apex before 90°",
              lambda r: seq(r["two scales"]) == ["IC", "LC", "CS", "CSL", "CL", "END"]),
        Claim("CSL is sliding (ω = ω1 ≠ ω2)",
              lambda r: "sliding" in set(r["two scales"].path.query("stage == 'CSL'")["mode"])),
        Claim("small bumps alone: slipping begins near 20° (18°-22°)",
              lambda r: abs(math.degrees(r["one scale"].events.query("label == 'S'")
                                         .theta.iloc[0]) - 20) <= 2),
    )))
register(Figure(
    6, "friction coefficient", FIG6,
    tuple(Run(f"μf = {m:.2f}", {"mu_f": m}) for m in (0.10, 0.15, 0.20)), "xi_beta",
    claims=(
        Claim("five stages and the apex AL before 90° (μf = 0.15)",
              lambda r: [s for s in seq(r["μf = 0.15"]) if s != "IC"][:4]
              == ["LC", "CS", "CSL", "CL"] and "AL" in seq(r["μf = 0.15"])),
    )))
register(Figure(7, "rotation angles against time (μf = 0.15)", FIG6, (Run("μf = 0.15"),),
                "rotation"))
register(Figure(
    8, "large bump height", FIG6,
    (Run("ξL = 0.02", {"xi_L": 0.02}, thin=True), Run("ξL = 0.05", {"xi_L": 0.05})),
    "xi_beta_omega",
    claims=(
        Claim("ξL = 0.02: no CSL", lambda r: "CSL" not in entered(r["ξL = 0.02"])),
        Claim("ξL = 0.05: C2L and no CS",
              lambda r: "C2L" in entered(r["ξL = 0.05"]) and "CS" not in entered(r["ξL = 0.05"])),
    )))
register(Figure(
    9, "small bump height", FIG6,
    (Run("ξS = 0.002", {"xi_S": 0.002}, thin=True), Run("ξS = 0.024", {"xi_S": 0.024})),
    "xi_beta_omega",
    claims=(
        Claim("ξS = 0.024: no LC before CS", lambda r: before(seq(r["ξS = 0.024"]), "CS", "LC")),
        Claim("ξS = 0.002: LC then CL before any CS",
              lambda r: before(seq(r["ξS = 0.002"]), "LC", "CL")
              and before(seq(r["ξS = 0.002"]), "CL", "CS")),
    )))
register(Figure(
    10, "large bump spacing", FIG6,
    (Run("ΦL = 24°", {"phi_L": D(24)}, thin=True), Run("ΦL = 36°", {"phi_L": D(36)})),
    "xi_beta_omega",
    claims=(
        Claim("ΦL = 24°: no small-bump contact",
              lambda r: not {"CS", "CSL"} & entered(r["ΦL = 24°"])),
        Claim("ΦL = 36°: CS and no CSL",
              lambda r: "CS" in entered(r["ΦL = 36°"]) and "CSL" not in entered(r["ΦL = 36°"])),
    )))
register(Figure(
    11, "initial bump position β0", FIG6,
    tuple(Run(f"β0 = {b}°", beta0=b) for b in (0, -5, -10, -15, -20, -25)), "xi_beta",
    claims=(
        Claim("only β0 = −15° starts on the small bumps",
              lambda r: [k for k, v in r.items() if v.events.to_stage.iloc[0] == "CS"]
              == ["β0 = -15°"]),
        Claim("β0 = −25° never reaches the small bumps",
              lambda r: not {"CS", "CSL"} & entered(r["β0 = -25°"])),
    )))
register(Figure(
    12, "initial contact angle θ0", FIG6,
    tuple(Run(f"θ0 = {t}°", theta0=t) for t in (10, 20, 30, 40, 50, 60, 70)), "xi_beta",
    claims=(
        Claim("small-bump contact for θ0 ≤ 40°, none for θ0 ≥ 50° (threshold ≈ 46°)",
              lambda r: all(bool({"CS", "CSL"} & entered(v)) == (int(k[5:-1]) <= 40)
                            for k, v in r.items())),
    )))


# -- drawing ----------------------------------------------------------------------------
def _deg(series) -> pd.Series:
    return series.map(math.degrees)


def _mark_events(ax, result: Interaction) -> None:
    for _, ev in result.events.iterrows():
        if ev.label not in ("IC", "END"):
            ax.annotate(ev.label, (math.degrees(ev.theta), ev.xi), fontsize=7,
                        xytext=(0, 8), textcoords="offset points", ha="center",
                        arrowprops=dict(arrowstyle="-", lw=0.5))


def _xi_beta(ax, results: dict[str, Interaction], fig: Figure) -> None:
    twin = ax.twinx()
    for run in fig.runs:
        res = results[run.label]
        lw = 0.7 if run.thin else 1.4
        (line,) = ax.plot(_deg(res.path.theta), res.path.xi, "--", lw=lw, label=run.label)
        twin.plot(_deg(res.path.theta), _deg(res.path.beta1), "-", lw=lw, color=line.get_color())
    _mark_events(ax, results[fig.runs[0].label])
    ax.set_xlabel("θ (deg)")
    ax.set_ylabel("ξ (dashed)")
    twin.set_ylabel("β1 (deg, solid)")
    ax.legend(fontsize=7, loc="upper left")


def _omegas(ax, results: dict[str, Interaction], fig: Figure) -> None:
    for run in fig.runs:
        res = results[run.label]
        lw = 0.7 if run.thin else 1.4
        th = _deg(res.path.theta)
        ax.plot(th, res.path.omega1, ":", lw=lw, color="C0", label=f"ω1 {run.label}")
        ax.plot(th, res.path.omega2, "--", lw=lw, color="C1", label=f"ω2 {run.label}")
        ax.plot(th, res.path.omega, "-", lw=lw, color="C2", label=f"ω {run.label}")
    ax.set_xlabel("θ (deg)")
    ax.set_ylabel("ω a1/u1⁰")
    ax.legend(fontsize=6, ncol=2)


def _plot_omega(axes, results, fig):
    ax = axes[0]
    twin = ax.twinx()
    for run in fig.runs:
        res = results[run.label]
        lw = 0.7 if run.thin else 1.6
        th = _deg(res.path.theta)
        twin.plot(th, res.path.xi, "--", lw=lw, color="k")
        ax.plot(th, res.path.omega1, "-", lw=lw, color="C0", label=f"ω1, {run.label}")
        ax.plot(th, res.path.omega2, ":", lw=lw, color="C1", label=f"ω2, {run.label}")
    _mark_events(twin, results[fig.runs[0].label])
    ax.set_xlabel("θ (deg)")
    ax.set_ylabel("ω a1/u1⁰")
    twin.set_ylabel("ξ (dashed)")
    ax.legend(fontsize=7, loc="upper left")


def _plot_rotation(axes, results, fig):
    ax = axes[0]
    res = results[fig.runs[0].label]
    p = res.path
    ax.plot(p["T"], _deg(p.theta - p.theta.iloc[0]), "-", label="θ − θ0")
    ax.plot(p["T"], _deg(p.phi1), ":", label="heavy sphere φ1")
    ax.plot(p["T"], _deg(p.phi2), "--", label="light sphere φ2")
    ax.set_xlabel("T = t u1⁰/a1")
    ax.set_ylabel("angle rotated (deg)")
    ax.legend(fontsize=7)


#: How each kind of figure is drawn: (number of panels, function(axes, results, fig)).
PLOTTERS: dict[str, tuple[int, Callable]] = {
    "omega": (1, _plot_omega),
    "xi_beta": (1, lambda axes, r, f: _xi_beta(axes[0], r, f)),
    "xi_beta_omega": (2, lambda axes, r, f: (_xi_beta(axes[0], r, f), _omegas(axes[1], r, f))),
    "rotation": (1, _plot_rotation),
}


def draw(fig: Figure, results: dict[str, Interaction], closure: str, out: Path) -> Path:
    """Draw one figure for one closure into ``out`` (PNG, written atomically)."""
    panels, plotter = PLOTTERS[fig.kind]
    f, axes = plt.subplots(1, panels, figsize=(6.2 * panels, 4.2), squeeze=False)
    plotter(list(axes[0]), results, fig)
    f.suptitle(f"Figure {fig.number}: {fig.title} (closure {closure!r})", fontsize=10)
    f.tight_layout()
    with io.atomic_path(out) as tmp:
        f.savefig(tmp, format="png", dpi=110)
    plt.close(f)
    return out


def plot_single(result: Interaction, out: str | Path) -> Path:
    """ξ and β1 against θ for one encounter (``sedtrack model --plot``)."""
    fig = Figure(0, "one encounter", {}, (Run("encounter"),), "xi_beta")
    return draw(fig, {"encounter": result}, result.params.closure, Path(out))


# -- running and reporting ----------------------------------------------------------------
def simulate_figure(fig: Figure, closure: str) -> dict[str, Interaction]:
    """All runs of a figure with one closure."""
    out = {}
    for run in fig.runs:
        params = ContactParams(**{**fig.base, **run.changes}, closure=closure)
        out[run.label] = simulate(params, D(run.theta0), D(run.beta0))
    return out


def event_table(fig: Figure, closure: str, results: dict[str, Interaction]) -> pd.DataFrame:
    """Events of every run, angles in degrees, tagged with figure, closure and run."""
    frames = [to_degrees(res.events).assign(figure=fig.number, closure=closure, run=label)
              for label, res in results.items()]
    table = pd.concat(frames, ignore_index=True)
    return table[["figure", "closure", "run", *[c for c in table if c not in
                                                  ("figure", "closure", "run")]]]


def _first_theta(events: pd.DataFrame, run: str, label: str) -> float:
    rows = events[(events.run == run) & (events.label == label)]
    return float(rows.theta_deg.iloc[0]) if len(rows) else math.nan


def generate(reports: Path, numbers: list[int] | None = None) -> Path:
    """Simulate, draw and tabulate every (or the chosen) figure; return README's path."""
    out = Path(reports) / "paper"
    sections = []
    for number in sorted(numbers or FIGURES):
        fig = FIGURES[number]
        tables, claims = [], []
        for closure in CLOSURES:
            results = simulate_figure(fig, closure)
            draw(fig, results, closure, out / f"fig{number:02d}_{closure}.png")
            tables.append(event_table(fig, closure, results))
            claims.append([c.check(results) for c in fig.claims])
        events = pd.concat(tables, ignore_index=True)
        io.write_csv(out / f"fig{number:02d}_events.csv", events)
        sections.append(_section(fig, events, claims))
    return io.write_text(out / "README.md", README_HEAD + "\n".join(sections))


def _section(fig: Figure, events: pd.DataFrame, claims: list[list[bool]]) -> str:
    lines = [f"## Figure {fig.number}: {fig.title}", "",
             " ".join(f"![{c}](fig{fig.number:02d}_{c}.png)" for c in CLOSURES), "",
             f"Events: `fig{fig.number:02d}_events.csv`.", ""]
    if fig.printed:
        lines += ["| event | printed θ (deg) | " + " | ".join(f"{c} θ" for c in CLOSURES) + " |",
                  "|---|---|" + "---|" * len(CLOSURES)]
        for run, label, theta in fig.printed:
            ours = [_first_theta(events[events.closure == c], run, label) for c in CLOSURES]
            lines.append(f"| {label} | {theta:.1f} | " + " | ".join(f"{t:.1f}" for t in ours)
                         + " |")
        lines.append("")
    if fig.claims:
        lines += ["| statement of §4 | " + " | ".join(CLOSURES) + " |",
                  "|---|" + "---|" * len(CLOSURES)]
        for i, claim in enumerate(fig.claims):
            marks = " | ".join("holds" if c[i] else "**fails**" for c in claims)
            lines.append(f"| {claim.text} | {marks} |")
        lines.append("")
    sequences = events[events.label.isin(["IC", "S", "R", "LC", "CS", "CSL", "CL", "C2L",
                                          "AL"])]
    lines += ["| closure | run | events (θ in deg) |", "|---|---|---|"]
    for (closure, run), grp in sequences.groupby(["closure", "run"], sort=False):
        text = " ".join(f"{lab} {th:.1f}" for lab, th in zip(grp.label, grp.theta_deg,
                                                             strict=True))
        lines.append(f"| {closure} | {run} | {text} |")
    return "\n".join(lines) + "\n"


README_HEAD = """# Paper figure reproductions (Zhao & Davis, figures 4 and 6–12)

Generated by `python -m sedtrack.figures reports` (`make figures`); do not edit by hand.
Each figure is simulated with both closures of `model.contact` (see `model/README.md`):

- **paper**: the paper's leading-order model. Bump profile ξ = ξL − β1²/(κλ) with κ = 2
  (the factor the printed (θ, β1, ξ) triples of figure 4 and the stage sequences of
  figures 8, 10 and 11 imply; eq. 2.30 has κ = 1), L = L1ξ and the Reynolds squeeze
  resistance, contact kinematics at s = 2, and the squeeze term of eq. (2.32) derived
  from that same κ = 2 profile. The printed (2.32) carries dξ/dβ1 of κ = 1; with it
  figure 4's loss of contact comes 2.5° of β1 early (ξ = 0.027 instead of the printed
  0.015) and, after it, the free gap closes twice as fast as the bump recedes, so a
  bump is passed through. With the profile's own squeeze every printed figure-4 triple
  is reproduced to within 0.6° and 0.0005.
- **consistent**: the two-sphere geometry (κ = 1, eq. 2.30), the full L(ξ) and the full
  radial resistance from the mobility functions in the normal force balance, the
  squeeze from the same profile, and the exact centre distance in the rotation rate
  of the line of centres. At ξ = 0.05, L/ξ is 21% below L1 (λ = 1, measured in
  reports/hydrodynamics.md), and κ = 1 makes the bumps half as wide in β1², so the
  stages come in a different order: the pair descends sooner (LC at smaller θ), and
  with narrower bumps reaches the small bumps more often and meets the next bump later.

The closures differ most where the bump geometry decides the order of stages
(figures 8 for ξL = 0.05 and 10 for ΦL = 24°: C2L with κ = 2, small-bump contact with
κ = 1), and least on the small bumps (CS) where only the lubrication order differs.

Not reproduced: figure 12's threshold. With the paper closure small-bump contact
disappears for θ0 above about 36°, not 46°: after loss of contact the next bump is met
from NC at a gap just above ξS (0.0089 against 0.008 at θ0 = 40°). Dropping that check
would give 46–50°, but lets the bump pass through the light sphere, and figure 9
(ξS = 0.002: LC, then CL before any CS) shows the paper does meet bumps from NC.
The consistent closure's threshold is about 48°.

"""


if __name__ == "__main__":
    print(generate(Path(sys.argv[1] if len(sys.argv) > 1 else "reports")))
