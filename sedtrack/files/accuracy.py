"""The accuracy knob: one setting, ``fast``, ``default`` or ``reference``, for every costly step.

``sedtrack run``, ``track``, ``ensemble`` and ``model`` take ``--accuracy LEVEL``
(:func:`sedtrack.cli.options.add_accuracy`), the Python face takes ``accuracy=LEVEL``
(:mod:`sedtrack.api`).  Each level is defined here, once, as what it sets in each stage
(:data:`PRESETS`); the stages read it through the functions below.  ``default`` changes
nothing: every stage runs with the values its settings and options give, as without the
knob.  What each level costs and gains is measured in reports/accuracy/knob.md.

========================  ==========================  ===================  ======================
stage                     fast                        default              reference
========================  ==========================  ===================  ======================
tracking (run, track)     each camera's background    experiment.toml's    as default
                          ``"level"``: every frame    ``background``
                          re-fitted from the          (``auto``)
                          predicted circles
mobility path (model)     the fast path (per-λ        the fast path        the reference series
                          interpolants)                                    at every gap
grid (ensemble, fit c)    half the θ0 and β0 nodes    as given             twice the θ0 and β0
                          of eq. (5.1) (at least 2)                        nodes
fit (b) (run)             one local fit, intervals    fit.toml's           twice the starts,
                          from the covariance (no     ``beta0_starts``     profile intervals of
                          profiles)                   and ``profile``      β0, μf and ξL
========================  ==========================  ===================  ======================

The mobility path has nothing cheaper than its fast path, so ``fast`` and ``default``
agree there; tracking has nothing more exact than ``auto``'s choice of background, so
``reference`` and ``default`` agree there (a per-pixel background forced on every view
loses spheres that stay in one place: reports/accuracy/knob.md).
"""

from __future__ import annotations

from dataclasses import dataclass

#: The settings of the knob, cheapest first.
LEVELS = ("fast", "default", "reference")
#: The setting that changes nothing.
DEFAULT = "default"
#: The most nodes of an ensemble grid and the most fit starts a level may ask for (the
#: ranges fit.toml accepts, :mod:`sedtrack.fits.settings`).
MAX_NODES = 1024
MAX_STARTS = 64


@dataclass(frozen=True)
class Preset:
    """What one level sets in each stage (None: the stage's own setting is kept).

    ``tracking_background`` replaces every camera's ``background`` option
    (:class:`sedtrack.files.experiment.ExperimentCamera`); ``mobility`` is ``"fast"``
    (:func:`sedtrack.model.hydrodynamics.fast.fast_mobility`) or ``"reference"``
    (:func:`sedtrack.model.hydrodynamics.mobility_functions` at every gap);
    ``grid_scale`` multiplies the θ0 and β0 nodes of an eq. (5.1) ensemble;
    ``beta0_starts_scale`` multiplies fit (b)'s local fits (None: exactly one);
    ``profile`` is ``"none"`` (covariance intervals), ``"given"`` or ``"all"`` (every
    fitted contact parameter).
    """

    tracking_background: str | None
    mobility: str
    grid_scale: float
    beta0_starts_scale: float | None
    profile: str


#: Each level, in one place.
PRESETS = {
    "fast": Preset("level", "fast", 0.5, None, "none"),
    "default": Preset(None, "fast", 1.0, 1.0, "given"),
    "reference": Preset(None, "reference", 2.0, 2.0, "all"),
}

#: What the levels change in each stage, in the words of ``--help``
#: (:func:`sedtrack.cli.options.add_accuracy`).
STAGE_HELP = {
    "tracking": "tracking: fast re-fits every frame from the predicted circles (each "
    "camera's background 'level'), default and reference keep experiment.toml's "
    "background",
    "mobility": "mobility functions: fast and default the fast path (interpolants), "
    "reference the reference series at every gap",
    "grid": "ensemble grid: fast half the theta0 and beta0 nodes (at least 2), reference "
    "twice as many, default as given",
    "fit": "fit (b): fast one local fit with covariance intervals (no profiles), "
    "reference twice fit.toml's beta0_starts and profiles of beta0, mu_f and xi_L, "
    "default fit.toml's",
}


def describe(*stages: str) -> str:
    """The help of the knob in a command whose costly steps are ``stages``."""
    return "; ".join(STAGE_HELP[s] for s in stages)


def preset(level: str) -> Preset:
    """The :class:`Preset` of ``level``; a clear error for anything else."""
    try:
        return PRESETS[level]
    except (KeyError, TypeError):
        raise ValueError(f"accuracy = {level!r}: must be one of {', '.join(LEVELS)}") from None


def grid(level: str, nodes: int) -> int:
    """The ensemble nodes (θ0 or β0) at ``level`` for ``nodes`` as given."""
    scaled = round(nodes * preset(level).grid_scale)
    return nodes if level == DEFAULT else min(max(scaled, 2), MAX_NODES)


def beta0_starts(level: str, starts: int) -> int:
    """Fit (b)'s local fits at ``level`` for ``starts`` as given."""
    scale = preset(level).beta0_starts_scale
    return 1 if scale is None else min(round(starts * scale), MAX_STARTS)


def profile(level: str, given: tuple[str, ...], fitted: tuple[str, ...]) -> tuple[str, ...]:
    """The profiled parameters at ``level``: none, ``given``, or every one of ``fitted``."""
    return {"none": (), "given": tuple(given), "all": tuple(fitted)}[preset(level).profile]


def tracking_background(level: str) -> str | None:
    """Every camera's ``background`` option at ``level``; None: experiment.toml's."""
    return preset(level).tracking_background


def mobility(level: str) -> str:
    """The mobility path at ``level``: ``"fast"`` or ``"reference"``."""
    return preset(level).mobility
