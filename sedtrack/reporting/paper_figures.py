"""Reproductions of the paper's model figures
(``python -m sedtrack.reporting.paper_figures reports``).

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
from functools import cache
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from sedtrack.files import io  # noqa: E402
from sedtrack.files.units import to_degrees  # noqa: E402
from sedtrack.model.contact import CLOSURES, ContactParams, Interaction, simulate  # noqa: E402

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
    marked: tuple[str, ...] = ()  # runs whose events are labelled (default: the first)

    @property
    def marked_runs(self) -> tuple[str, ...]:
        """Labels of the runs whose events the plot names."""
        return self.marked or (self.runs[0].label,)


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


#: Figure 4's printed (θ, β1, ξ) at each event (§4.1, deg), the CSL sign misprint corrected.
FIG4_TRIPLES = {
    "S": (14.6, -2.3, 0.059),
    "LC": (29.0, -17.3, 0.015),
    "CS": (30.0, -17.9, 0.012),
    "CSL": (47.6, -27.3, 0.012),
    "CL": (51.2, -27.3, 0.012),
}


def triples_match(result: Interaction) -> bool:
    """Each printed triple of figure 4 within 1° in θ and β1 and 0.001 in ξ.

    The printed values carry 0.1° and two digits of ξ; the margins cover that rounding
    and the paper's unknown solver accuracy (as tests/contact/test_paper_figures.py).
    """
    events = result.events
    for label, (theta, beta1, xi) in FIG4_TRIPLES.items():
        rows = events[events.label == label]
        if not len(rows):
            return False
        row = rows.iloc[0]
        if (
            abs(math.degrees(row.theta) - theta) > 1.0
            or abs(math.degrees(row.beta1) - beta1) > 1.0
            or abs(row.xi - xi) > 0.001
        ):
            return False
    return True


# -- the figures ----------------------------------------------------------------------
register(
    Figure(
        4,
        "two bump heights (thick) against one (thin, ξ = 0.012)",
        FIG4,
        (Run("two scales"), Run("one scale", {"xi_L": None, "phi_L": None}, thin=True)),
        "omega",
        marked=("two scales", "one scale"),
        printed=tuple(
            ("two scales", lab, th)
            for lab, th in (("S", 14.6), ("LC", 29.0), ("CS", 30.0), ("CSL", 47.6), ("CL", 51.2))
        ),
        claims=(
            Claim(
                "IC → S → LC → CS → CSL → CL, no apex before 90°",
                lambda r: seq(r["two scales"]) == ["IC", "LC", "CS", "CSL", "CL", "END"],
            ),
            Claim(
                "printed (θ, β1, ξ) of S, LC, CS, CSL, CL within 1°, 1°, 0.001",
                lambda r: triples_match(r["two scales"]),
            ),
            Claim(
                "CSL is sliding (ω = ω1 ≠ ω2)",
                lambda r: "sliding" in set(r["two scales"].path.query("stage == 'CSL'")["mode"]),
            ),
            Claim(
                "small bumps alone: slipping begins near 20° (18°-22°)",
                lambda r: (
                    abs(
                        math.degrees(r["one scale"].events.query("label == 'S'").theta.iloc[0]) - 20
                    )
                    <= 2
                ),
            ),
        ),
    )
)
register(
    Figure(
        6,
        "friction coefficient",
        FIG6,
        tuple(Run(f"μf = {m:.2f}", {"mu_f": m}) for m in (0.10, 0.15, 0.20)),
        "xi_beta",
        marked=("μf = 0.15",),  # "the arrows are for μf = 0.15" (caption)
        claims=(
            Claim(
                "five stages and the apex AL before 90° (μf = 0.15)",
                lambda r: (
                    [s for s in seq(r["μf = 0.15"]) if s != "IC"][:4] == ["LC", "CS", "CSL", "CL"]
                    and "AL" in seq(r["μf = 0.15"])
                ),
            ),
        ),
    )
)
register(
    Figure(7, "rotation angles against time (μf = 0.15)", FIG6, (Run("μf = 0.15"),), "rotation")
)
register(
    Figure(
        8,
        "large bump height",
        FIG6,
        (Run("ξL = 0.02", {"xi_L": 0.02}, thin=True), Run("ξL = 0.05", {"xi_L": 0.05})),
        "xi_beta_omega",
        marked=("ξL = 0.02", "ξL = 0.05"),
        claims=(
            Claim("ξL = 0.02: no CSL", lambda r: "CSL" not in entered(r["ξL = 0.02"])),
            Claim(
                "ξL = 0.05: C2L and no CS",
                lambda r: "C2L" in entered(r["ξL = 0.05"]) and "CS" not in entered(r["ξL = 0.05"]),
            ),
        ),
    )
)
register(
    Figure(
        9,
        "small bump height",
        FIG6,
        (Run("ξS = 0.002", {"xi_S": 0.002}, thin=True), Run("ξS = 0.024", {"xi_S": 0.024})),
        "xi_beta_omega",
        marked=("ξS = 0.002", "ξS = 0.024"),
        claims=(
            Claim(
                "ξS = 0.024: no LC before CS", lambda r: before(seq(r["ξS = 0.024"]), "CS", "LC")
            ),
            Claim(
                "ξS = 0.002: LC then CL before any CS",
                lambda r: (
                    before(seq(r["ξS = 0.002"]), "LC", "CL")
                    and before(seq(r["ξS = 0.002"]), "CL", "CS")
                ),
            ),
        ),
    )
)
register(
    Figure(
        10,
        "large bump spacing",
        FIG6,
        (Run("ΦL = 24°", {"phi_L": D(24)}, thin=True), Run("ΦL = 36°", {"phi_L": D(36)})),
        "xi_beta_omega",
        marked=("ΦL = 24°", "ΦL = 36°"),
        claims=(
            Claim(
                "ΦL = 24°: no small-bump contact",
                lambda r: not {"CS", "CSL"} & entered(r["ΦL = 24°"]),
            ),
            Claim(
                "ΦL = 36°: CS and no CSL",
                lambda r: "CS" in entered(r["ΦL = 36°"]) and "CSL" not in entered(r["ΦL = 36°"]),
            ),
        ),
    )
)
register(
    Figure(
        11,
        "initial bump position β0",
        FIG6,
        tuple(Run(f"β0 = {b}°", beta0=b) for b in (0, -5, -10, -15, -20, -25)),
        "xi_beta",
        claims=(
            Claim(
                "only β0 = −15° starts on the small bumps",
                lambda r: (
                    [k for k, v in r.items() if v.events.to_stage.iloc[0] == "CS"] == ["β0 = -15°"]
                ),
            ),
            Claim(
                "β0 = −25° never reaches the small bumps",
                lambda r: not {"CS", "CSL"} & entered(r["β0 = -25°"]),
            ),
        ),
    )
)
register(
    Figure(
        12,
        "initial contact angle θ0",
        FIG6,
        tuple(Run(f"θ0 = {t}°", theta0=t) for t in (10, 20, 30, 40, 50, 60, 70)),
        "xi_beta",
        marked=("θ0 = 30°", "θ0 = 40°", "θ0 = 50°"),  # either side of the threshold
        claims=(
            Claim(
                "small-bump contact for θ0 ≤ 40°, none for θ0 ≥ 50° (threshold ≈ 46°)",
                lambda r: all(
                    bool({"CS", "CSL"} & entered(v)) == (int(k[5:-1]) <= 40) for k, v in r.items()
                ),
            ),
        ),
    )
)


# -- figure 12's threshold ----------------------------------------------------------------
#: Starting angles θ0 (deg) on which the threshold is first bracketed.
THRESHOLD_GRID = tuple(range(10, 80, 5))
#: Width (deg) to which the bracket is then bisected.
THRESHOLD_WIDTH = 0.2
#: Figures whose §4 statements a reading of figure 12 must keep.
KEPT_FIGURES = (4, 6, 8, 9, 10, 11)


@dataclass(frozen=True)
class Reading:
    """One reading of figure 12, examined for its threshold of small-bump contact.

    ``knobs`` change the paper closure (κ, ``order``, ``squeeze``, or ``closure``) and
    are also tried on the figures of :data:`KEPT_FIGURES`; ``changes`` change figure
    12's own parameters only (μf).  ``margin`` is the criterion: ``None`` counts a run
    that enters CS or CSL, a number one whose least gap is within (1 + margin)·ξS.
    """

    text: str
    knobs: dict = field(default_factory=dict)
    changes: dict = field(default_factory=dict)
    margin: float | None = None


READINGS = (
    Reading("paper closure, μf = 0.15 (the caption; the test)"),
    Reading("μf = 0.10 (figure 6's lowest)", changes={"mu_f": 0.10}),
    Reading("μf = 0.20 (figure 6's highest)", changes={"mu_f": 0.20}),
    Reading("criterion: least ξ within 5% of ξS", margin=0.05),
    Reading("criterion: least ξ within 10% of ξS", margin=0.10),
    Reading("criterion: least ξ within 20% of ξS", margin=0.20),
    Reading("squeeze of (2.32) as printed (κ_q = 1)", knobs={"squeeze": "printed"}),
    Reading("full lubrication order (L(ξ), G(ξ))", knobs={"order": "full"}),
    Reading("κ = 1.75", knobs={"kappa": 1.75}),
    Reading("κ = 1.5", knobs={"kappa": 1.5}),
    Reading("consistent closure (κ = 1, full order)", knobs={"closure": "consistent"}),
    Reading("sensitivity, against the caption: ξS = 0.010", changes={"xi_S": 0.010}),
    Reading("sensitivity, against the caption: ΦL = 33°", changes={"phi_L": D(33)}),
)


def small_bump_contact(params: ContactParams, theta0: float, margin: float | None = None) -> bool:
    """Whether the run from (θ0 in deg, β0 = 0) has small-bump contact (see :class:`Reading`)."""
    result = simulate(params, D(theta0), 0.0, record=False)
    if margin is None:
        return bool({"CS", "CSL"} & entered(result))
    return bool(result.path.xi.min() <= (1.0 + margin) * params.xi_S)


def threshold(params: ContactParams, margin: float | None = None) -> tuple[float, str]:
    """θ0 (deg) above which small-bump contact disappears, and a note.

    Bracketed on :data:`THRESHOLD_GRID`, where contact must hold up to some θ0 and
    nowhere after it (else NaN and the flags as the note), then bisected to
    :data:`THRESHOLD_WIDTH`; the midpoint of the last bracket is returned.
    """
    flags = [small_bump_contact(params, t, margin) for t in THRESHOLD_GRID]
    marks = "".join("x" if f else "." for f in flags)
    if not (marks.startswith("x") and marks.endswith(".") and ".x" not in marks):
        return math.nan, f"not one change on the grid: {marks}"
    i = marks.index("x.")
    lo, hi = float(THRESHOLD_GRID[i]), float(THRESHOLD_GRID[i + 1])
    while hi - lo > THRESHOLD_WIDTH:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if small_bump_contact(params, mid, margin) else (lo, mid)
    return 0.5 * (lo + hi), ""


def failed_claims(knobs: dict) -> tuple[str, ...]:
    """The statements of :data:`KEPT_FIGURES` that fail with the paper closure and these
    knobs ("fig N: text"); computed once per set of knobs."""
    return _failed_claims(tuple(sorted(knobs.items())))


@cache
def _failed_claims(knobs: tuple) -> tuple[str, ...]:
    failed = []
    for number in KEPT_FIGURES:
        fig = FIGURES[number]
        results = simulate_figure(fig, "paper", dict(knobs))
        failed += [f"fig {number}: {c.text}" for c in fig.claims if not c.check(results)]
    return tuple(failed)


def threshold_study() -> pd.DataFrame:
    """Every reading of :data:`READINGS`: its threshold and the statements it breaks."""
    rows = []
    for reading in READINGS:
        base = ContactParams(**{**FIGURES[12].base, **reading.changes}, closure="paper")
        params = base.with_(**reading.knobs) if reading.knobs else base
        theta, note = threshold(params, reading.margin)
        rows.append(
            dict(
                reading=reading.text,
                threshold_deg=theta,
                note=note,
                failed_claims="; ".join(failed_claims(reading.knobs)),
            )
        )
    return pd.DataFrame(rows)


def closest_approach(theta0s: tuple[float, ...] = tuple(range(34, 52, 2))) -> pd.DataFrame:
    """Figure 12, paper closure: the free flight after the first loss of contact (LC).

    For each θ0 (deg): the event that ends the flight and its (θ, β1, ξ), the gap at
    LC, the least gap of the run over ξS and the *shortfall*: how much faster (as a
    fraction) the gap would have had to close in ln ξ during the flight to reach ξS by
    the time it met the next bump, ln(ξ_min/ξS)/ln(ξ_LC/ξ_min).
    """
    params = ContactParams(**FIGURES[12].base, closure="paper")
    rows = []
    for theta0 in theta0s:
        result = simulate(params, D(theta0), 0.0)
        events = result.events.reset_index(drop=True)
        lc = int(events.index[events.label == "LC"][0])
        nxt, least = events.iloc[lc + 1], result.path.xi.min()
        rows.append(
            dict(
                theta0_deg=theta0,
                xi_LC=events.xi.iloc[lc],
                next_event=nxt.label,
                theta_deg=math.degrees(nxt.theta),
                beta1_deg=math.degrees(nxt.beta1),
                xi=nxt.xi,
                least_xi_over_xi_S=least / params.xi_S,
                shortfall=math.log(least / params.xi_S) / math.log(events.xi.iloc[lc] / least),
            )
        )
    return pd.DataFrame(rows)


def squeeze_evidence() -> pd.DataFrame:
    """Figure 4's printed (θ, β1, ξ) beside the paper closure's with either squeeze of (2.32)."""
    fig = FIGURES[4]
    runs = {
        sq: simulate_figure(fig, "paper", {"squeeze": sq})["two scales"].events
        for sq in ("profile", "printed")
    }
    rows = []
    for label, printed in FIG4_TRIPLES.items():
        row = dict(event=label, printed=printed)
        for sq, events in runs.items():
            hit = events[events.label == label]
            row[f"squeeze_{sq}"] = (
                None
                if not len(hit)
                else (
                    math.degrees(hit.theta.iloc[0]),
                    math.degrees(hit.beta1.iloc[0]),
                    hit.xi.iloc[0],
                )
            )
        rows.append(row)
    return pd.DataFrame(rows)


# -- drawing ----------------------------------------------------------------------------
def _deg(series) -> pd.Series:
    return series.map(math.degrees)


#: Event labels: font size (pt), gap between a point and its label and between labels (pt).
LABEL_SIZE, LABEL_OFFSET, LABEL_GAP = 7.0, 10.0, 2.0


def _mark_events(ax, marked: list[tuple[Interaction, str]], top=None) -> None:
    """Label each event of every (result, colour) in ``marked`` at its (θ, ξ) on ``ax``.

    Labels sit above their point (below it in the top quarter of the axes); one that
    would overlap a label already placed is moved a row further out, and a thin leader
    line joins every label to its point.  They are drawn on ``top`` (twin axes drawn
    over ``ax``) when given, so that no curve covers them.  Called last on a panel,
    after its limits and legend are set; the layout is fixed first so that the
    distances in points hold in the saved figure.
    """
    ax.figure.tight_layout()
    to_points = 72.0 / ax.figure.dpi
    row = LABEL_SIZE + LABEL_GAP
    placed: list[tuple[float, float, float]] = []  # (x, y of the label's centre, width)
    events = pd.concat(
        [res.events.assign(colour=colour) for res, colour in marked], ignore_index=True
    )
    events = events[~events.label.isin(["IC", "END"])]
    for ev in events.sort_values("theta", kind="stable").itertuples():
        point = (math.degrees(ev.theta), ev.xi)
        display = ax.transData.transform(point)
        x, y = display * to_points
        side = -1.0 if ax.transAxes.inverted().transform(display)[1] > 0.75 else 1.0
        width = 0.62 * LABEL_SIZE * len(ev.label) + LABEL_GAP
        level = 0
        while True:
            dy = side * (LABEL_OFFSET + level * row)
            centre = y + dy + side * LABEL_SIZE / 2
            if not any(
                abs(x - px) < (width + pw) / 2 + LABEL_GAP and abs(centre - py) < row
                for px, py, pw in placed
            ):
                break
            level += 1
        placed.append((x, centre, width))
        (top or ax).annotate(
            ev.label,
            point,
            xycoords=ax.transData,
            xytext=(0, dy),
            textcoords="offset points",
            ha="center",
            va="bottom" if side > 0 else "top",
            fontsize=LABEL_SIZE,
            color=ev.colour,
            zorder=5,
            bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none", alpha=0.8),
            arrowprops=dict(arrowstyle="-", lw=0.5, color=ev.colour, shrinkA=0, shrinkB=0),
        )


def _legend(ax, ncol: int) -> None:
    """The panel's legend above it, clear of the curves and the event labels."""
    ax.legend(
        fontsize=6.5,
        ncol=ncol,
        loc="lower left",
        bbox_to_anchor=(0.0, 1.01),
        frameon=False,
        borderaxespad=0.0,
        columnspacing=1.2,
    )


def _xi_beta(ax, results: dict[str, Interaction], fig: Figure) -> None:
    twin = ax.twinx()
    marked = []
    for run in fig.runs:
        res = results[run.label]
        lw = 0.7 if run.thin else 1.4
        (line,) = ax.plot(_deg(res.path.theta), res.path.xi, "--", lw=lw, label=run.label)
        twin.plot(_deg(res.path.theta), _deg(res.path.beta1), "-", lw=lw, color=line.get_color())
        if run.label in fig.marked_runs:
            marked.append((res, matplotlib.colors.to_hex(line.get_color())))
    ax.set_xlabel("θ (deg)")
    ax.set_ylabel("ξ (dashed)")
    twin.set_ylabel("β1 (deg, solid)")
    _legend(ax, ncol=3)
    _mark_events(ax, marked, top=twin)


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
    _legend(ax, ncol=3)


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
    ax.set_xlabel("θ (deg)")
    ax.set_ylabel("ω a1/u1⁰")
    twin.set_ylabel("ξ (dashed)")
    _legend(ax, ncol=2)
    _mark_events(twin, [(results[label], "k") for label in fig.marked_runs])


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
    # the labelled panel last: its labels are placed on the final layout
    "xi_beta_omega": (2, lambda axes, r, f: (_omegas(axes[1], r, f), _xi_beta(axes[0], r, f))),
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
def simulate_figure(fig: Figure, closure: str, knobs: dict | None = None) -> dict[str, Interaction]:
    """All runs of a figure with one closure (its knobs, or these ``knobs`` changed)."""
    out = {}
    for run in fig.runs:
        params = ContactParams(**{**fig.base, **run.changes}, closure=closure)
        if knobs:
            params = params.with_(**knobs)
        out[run.label] = simulate(params, D(run.theta0), D(run.beta0))
    return out


def event_table(fig: Figure, closure: str, results: dict[str, Interaction]) -> pd.DataFrame:
    """Events of every run, angles in degrees, tagged with figure, closure and run."""
    frames = [
        to_degrees(res.events).assign(figure=fig.number, closure=closure, run=label)
        for label, res in results.items()
    ]
    table = pd.concat(frames, ignore_index=True)
    return table[
        ["figure", "closure", "run", *[c for c in table if c not in ("figure", "closure", "run")]]
    ]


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
    if 12 in (numbers or FIGURES):
        study, approach = threshold_study(), closest_approach()
        io.write_csv(out / "fig12_threshold.csv", study)
        io.write_csv(out / "fig12_approach.csv", approach)
        sections.append(_threshold_section(study, approach))
    if 4 in (numbers or FIGURES):
        sections.append(_decisions_section(squeeze_evidence()))
    return io.write_text(out / "README.md", README_HEAD + "\n".join(sections))


def _section(fig: Figure, events: pd.DataFrame, claims: list[list[bool]]) -> str:
    lines = [
        f"## Figure {fig.number}: {fig.title}",
        "",
        " ".join(f"![{c}](fig{fig.number:02d}_{c}.png)" for c in CLOSURES),
        "",
        f"Events: `fig{fig.number:02d}_events.csv`.",
        "",
    ]
    if fig.printed:
        lines += [
            "| event | printed θ (deg) | " + " | ".join(f"{c} θ" for c in CLOSURES) + " |",
            "|---|---|" + "---|" * len(CLOSURES),
        ]
        for run, label, theta in fig.printed:
            ours = [_first_theta(events[events.closure == c], run, label) for c in CLOSURES]
            lines.append(
                f"| {label} | {theta:.1f} | " + " | ".join(f"{t:.1f}" for t in ours) + " |"
            )
        lines.append("")
    if fig.claims:
        lines += [
            "| statement of §4 | " + " | ".join(CLOSURES) + " |",
            "|---|" + "---|" * len(CLOSURES),
        ]
        for i, claim in enumerate(fig.claims):
            marks = " | ".join("holds" if c[i] else "**fails**" for c in claims)
            lines.append(f"| {claim.text} | {marks} |")
        lines.append("")
    sequences = events[events.label.isin(["IC", "S", "R", "LC", "CS", "CSL", "CL", "C2L", "AL"])]
    lines += ["| closure | run | events (θ in deg) |", "|---|---|---|"]
    for (closure, run), grp in sequences.groupby(["closure", "run"], sort=False):
        text = " ".join(f"{lab} {th:.1f}" for lab, th in zip(grp.label, grp.theta_deg, strict=True))
        lines.append(f"| {closure} | {run} | {text} |")
    return "\n".join(lines) + "\n"


def _triple(t) -> str:
    return "—" if t is None else f"{t[0]:.1f}°, {t[1]:.1f}°, {t[2]:.4f}"


def _threshold_section(study: pd.DataFrame, approach: pd.DataFrame) -> str:
    """Figure 12's threshold: the readings examined and the free flight that decides it."""
    paper = study.threshold_deg.iloc[0]
    at46 = approach[approach.theta0_deg == 46].iloc[0]
    base = ContactParams(**FIGURES[12].base, closure="paper")
    window = math.degrees(base.phi_L - base.phi_L_min)
    lines = [
        "## Figure 12's threshold: why 46° is not reproduced",
        "",
        THRESHOLD_TEXT.format(
            paper=paper,
            window=window,
            least46=at46.least_xi_over_xi_S,
            short46=100 * at46.shortfall,
        ),
        "",
        f"Each reading's threshold (θ0 bracketed on {THRESHOLD_GRID[0]}°, "
        f"{THRESHOLD_GRID[1]}°, …, {THRESHOLD_GRID[-1]}° and bisected to "
        f"{THRESHOLD_WIDTH}°; `fig12_threshold.csv`) and the §4 statements of figures "
        + ", ".join(map(str, KEPT_FIGURES))
        + " it breaks when its knobs are used there "
        "(μf, the criterion and the sensitivity rows change figure 12 alone):",
        "",
        "| reading | threshold θ0 (deg) | statements of figures 4, 6, 8–11 it breaks |",
        "|---|---|---|",
    ]
    for row in study.itertuples():
        theta = f"{row.threshold_deg:.1f}" if math.isfinite(row.threshold_deg) else row.note
        lines.append(f"| {row.reading} | {theta} | {row.failed_claims or 'none'} |")
    lines += [
        "",
        "The paper closure's free flight after the first loss of contact "
        "(`fig12_approach.csv`; shortfall: how much faster the gap would have had to "
        "close, in ln ξ, to reach ξS before the next bump):",
        "",
        "| θ0 (deg) | ξ at LC | ends by | at θ, β1 (deg) | ξ there | least ξ/ξS | shortfall |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in approach.itertuples():
        lines.append(
            f"| {row.theta0_deg:g} | {row.xi_LC:.4f} | {row.next_event} | "
            f"{row.theta_deg:.1f}, {row.beta1_deg:.1f} | {row.xi:.4f} | "
            f"{row.least_xi_over_xi_S:.3f} | {max(100 * row.shortfall, 0.0):.0f}% |"
        )
    return "\n".join(lines) + "\n"


def _decisions_section(squeeze: pd.DataFrame) -> str:
    """The paper preset's squeeze, with its evidence, and the misprint of (2.51)."""
    failed = failed_claims({"squeeze": "printed"})
    lines = [
        "## Decisions and misprints behind the paper closure",
        "",
        "### The squeeze term of (2.32): derived from the κ = 2 profile, not as printed",
        "",
        SQUEEZE_TEXT,
        "",
        "| event | printed (θ, β1, ξ) | preset (squeeze from the profile) | squeeze as printed |",
        "|---|---|---|---|",
    ]
    for row in squeeze.itertuples():
        lines.append(
            f"| {row.event} | {_triple(row.printed)} | "
            f"{_triple(row.squeeze_profile)} | {_triple(row.squeeze_printed)} |"
        )
    lines += [
        "",
        "With the squeeze as printed these statements of §4 fail (all hold with "
        "the preset): " + ("; ".join(failed) or "none") + ".",
        "",
        "### (2.51): the numerator is C, not C·μf",
        "",
        MISPRINT_251_TEXT,
    ]
    return "\n".join(lines) + "\n"


README_HEAD = """# Paper figure reproductions (Zhao & Davis, figures 4 and 6–12)

Generated by `python -m sedtrack.reporting.paper_figures reports` (`make figures`); do not edit
by hand.
Each figure is simulated with both closures of `model.contact` (see `model/README.md`):

- **paper**: the paper's leading-order model. Bump profile ξ = ξL − β1²/(κλ) with κ = 2
  (the factor the printed (θ, β1, ξ) triples of figure 4 and the stage sequences of
  figures 8, 10 and 11 imply; eq. 2.30 has κ = 1), L = L1ξ and the Reynolds squeeze
  resistance, contact kinematics at s = 2, and the squeeze term of eq. (2.32) derived
  from that same κ = 2 profile (the printed (2.32) carries dξ/dβ1 of κ = 1; the
  evidence is in "Decisions and misprints" at the end).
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

Not reproduced: figure 12's threshold of small-bump contact (46° in §4.3; the paper
closure gives about 36°). Every reading we examined is in "Figure 12's threshold" below.

In the plots events are labelled at their (θ, ξ) in their run's colour, for the runs a
caption names (figure 6: μf = 0.15) or all of them where there are two (figures 4, 8–10),
for θ0 = 30°, 40°, 50° in figure 12 (either side of the threshold), else for the first
run; a label that would collide with another is moved a row further out, and a thin
leader line joins each label to its point.

"""

THRESHOLD_TEXT = """\
§4.3: with figure 6's parameters (the caption: ξL = 0.036, ξS = 0.008, ΦL = 30°, γ = 0.02,
λ = 1, μf = 0.15) contact via the small bumps "disappears for θ0 > 46°". With the paper
closure it disappears above θ0 = {paper:.1f}°. The test
(`tests/contact/test_paper_figures.py::test_fig12_threshold_46_degrees`: contact at 42°,
none at 50°) is a strict xfail.

The mechanism is the paper's own: the larger θ0, the weaker the normal gravity C cosθ, so
the pair leaves the first bump (LC) higher up its profile, and the free gap then closes
more slowly (d ln ξ/dT = −2(1−λ²γ)L1 cosθ/(1+λ), eq. 2.12) while the next bump comes
round at ω̂1 − ω̂. With κ = 2 and ΦL = 30° the small bumps can be reached only in a window
of ΦL − ΦL,min = {window:.1f}° of β1 between two bumps (eq. 2.43 with κ), so the race is
tight: at θ0 = 46° the next bump meets the free pair at ξ = {least46:.2f} ξS, and the gap
would have had to close {short46:.0f}% faster during the flight to reach ξS first (table
below). The flight is thus what decides the threshold, and the paper checks it only once:
figure 4's LC → CS (29.0° → 30.0°, β1 −17.3° → −17.9°) is reproduced to within 0.1° in
Δθ and Δβ1 (`test_fig4_free_flight`), but that flight is too short (1°) to pin the free
rates to better than about a quarter, so a slower relative rotation in the paper's free
flight cannot be excluded; nothing in §2 says what it would be.

Readings examined (thresholds in the table below):

- **μf.** The caption gives 0.15 (what the test uses); the text's "same as figure 6"
  also allows 0.10 or 0.20. Across that range the threshold moves by about a degree.
- **The criterion.** "Small-bump contact" as a CS or CSL stage (the test), or as a ξ curve
  that merely dips towards ξS. Even a dip to within 20% of ξS counts only to the low
  forties, and such a dip is not contact (f_n = 0 all along); a margin chosen to pass
  would loosen the test, so it is not adopted.
- **The squeeze as printed** (κ_q = 1 in (2.32)): a few degrees higher, and it breaks the
  statements listed (figure 4's printed triples, figure 6's apex, figure 8's C2L).
- **The lubrication order** (L(ξ), G(ξ) in place of L1ξ): L/ξ < L1 slows the free
  approach and lowers the threshold, and figure 4's printed triples are lost.
- **κ.** The threshold rises as κ falls (a wider window), entering 46° ± 4° only near
  κ = 1.5. κ = 2 is fixed by figure 4's printed triples; κ = 1.75 already loses figure
  4's CSL, and κ = 1.5 breaks figures 8, 9 and 10 too.
- **The consistent closure** (κ = 1, full order) lands inside 46° ± 4° but breaks most
  statements of figures 4, 6 and 8–11.
- **The NC → bump event** (CL from free flight). Dropping it, so that a bump met from NC
  is ignored, puts the threshold near 49°, but then at θ0 = 46° the pair lands on the
  small bumps with the approaching bump's profile at about three times ξS (the bump
  inside the light sphere), and figure 9's ξS = 0.002 run, the paper's own example of a
  bump met from NC (LC, then CL), loses its CL
  (`test_fig12_ignoring_bumps_met_from_nc_is_not_a_reading`).
- **Sensitivity** (against the caption): ξS = 0.010 or ΦL = 33° would each move the
  threshold to the mid forties; nothing in the paper points to such a misprint.

So no reading consistent with docs/model.md and with figures 4, 6 and 8–11 gives 46° ± 4°:
those that reach the band either change κ (against figure 4's triples and figures 8–10)
or let a bump pass through the light sphere. The xfail stays."""

SQUEEZE_TEXT = """\
On a pivot the gap follows the profile, so the squeeze resistance of (2.31) is set by
dξ/dT = −2β1(ω̂1 − ω̂)/(κλ). The printed (2.32) (and (2.41), which follows from it) uses
dδ/dt ≈ −a1β1(1 + 1/λ)(ω1 − ω), the rate of κ = 1, whereas the printed figures' profile
is κ = 2 (docs/model.md). The preset derives the squeeze from the κ = 2 profile (κ_q = κ);
`squeeze="printed"` keeps the printed one. Evidence: (i) figure 4's printed triples
(table) follow with the derived squeeze to within 0.6° and 0.0005, while with the printed
one contact is lost 2.5° of β1 early at ξ = 0.027 instead of 0.015
(`test_fig4_printed_triples`, `test_fig4_squeeze_as_printed_misses_the_printed_triples`);
(ii) with the printed squeeze, at loss of contact the lubrication implies a gap rate twice
the profile's, so the free gap closes faster than the receding bump falls and passes
through it (`Dynamics.bracket` then drops that bump); with the derived one the gap and
the profile leave LC at the same rate; (iii) the statements of §4 listed after the table."""

MISPRINT_251_TEXT = """\
The rigid → sliding angle of held contact (CSL, C2L) follows from f_t = μf f_n with
f_t = P̃ sinθ (2.50), b = β1f_n^L/λ = Q̃ sinθ (2.49) and the sliding normal balance
f_n − μf b = C cosθ ((2.48) with f_t^L = μf f_n^L): tanθs = C μf/(P̃ − μf² Q̃) =
C/(P̃/μf − μf Q̃). The printed bracket of (2.51) equals P̃/μf − μf Q̃ (since
α8 Q̃ = α7 P̃ − α6), so its numerator must be C; the printed C·μf is a different angle
unless μf = 1. How it is checked against the linear solve:
`tests/contact/test_algebra.py::test_held_slip_angle_is_2_51` evaluates the corrected
(2.51) for random mobility values (hypothesis) and solves the rigid and the sliding CSL
systems there: the rigid friction reaches μf f_n (to 1e-3 relative) and the two agree,
while the printed form misses the threshold. On the real hydrodynamics,
`test_fig6_held_slip_angle_is_corrected_2_51` finds figure 6's slip inside CSL (S at
37.2° for μf = 0.15, 45.9° for 0.20; (2.51) has no β1) at the corrected closed form to
1e-6°, and the printed form some 30° earlier (6.5° for μf = 0.15, before CSL begins)."""


if __name__ == "__main__":
    print(generate(Path(sys.argv[1] if len(sys.argv) > 1 else "reports")))
