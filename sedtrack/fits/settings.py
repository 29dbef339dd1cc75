"""The model-fit settings of ``sedtrack run``: ``ROOT/fit.toml`` or ``--fit-settings FILE``.

experiment.toml holds only what a lab knows, never a model parameter (docs/architecture.md,
"Folders").  The fits of figure 14 (b, in each pair folder's step) and figure 15 (c, in
the batch step) need what one run cannot fit: the small-bump height ξS, the angle ΦL
between large bumps and the closure (docs/model.md).  This batch-level file holds them and
how each fit is run.  An absent file, or an absent section, skips that fit with a stated
reason (:meth:`ModelFitSettings.rotation_reason`, :meth:`~ModelFitSettings.
separation_reason`); unknown keys are errors.  Degrees at this boundary (``*_deg``),
radians inside.

Gaps are the one exception to "SI units and degrees at every boundary a person touches":
``xi_S``, ``xi_L``, ``xi_L_start`` and ``contact_xi`` are ξ = 2δ/(a1 + a2),
dimensionless, as the paper reports them (ξL = 0.036, ξS = 0.0057 in figures 14 and 15)
and as eq. (5.1) and the contact model take them, whereas the scene file gives the same
roughness in metres (``roughness.small_m``).  The reason: they are the model's
parameters, held fixed or fitted across the whole batch, and the fits compare ξ with ξ.
The cost: a value suits one pair of radii, so convert a bump height δ (m) by hand,
ξ = 2δ/(a1 + a2) (:meth:`sedtrack.files.units.PairScales.to_xi`).

The sections a step reads (:meth:`ModelFitSettings.for_step`) are part of its stamp,
with the file's resolved path, so a changed section reruns the steps that read it: the
batch step for ``[separations]``, the pair folders that ``[rotations] folders`` matches
for ``[rotations]``, and both for ``[contact]``.  A pair folder fit (b) does not run on
keeps only that fact in its stamp.  A rerun pair step tracks its videos again (tracking
has no stamp of its own inside the step)::

    schema_version = 1

    [contact]               # held fixed by fits (b) and (c)
    xi_S = 0.0057           # 2 δS/(a1 + a2)
    phi_L_deg = 29.0
    closure = "paper"       # or "consistent" (the default)

    [rotations]             # fit (b), figure 14
    sigma_deg = 0.1         # rotation-angle noise (χ² scale; intervals rescaled by χ²_ν)
    contact_xi = 0.07       # first contact: the first usable row with ξ ≤ contact_xi
    mu_f_start = 0.1
    beta0_starts = 4        # local fits (xi_L_start optional: default 3 ξS)
    profile = ["beta0"]     # profile-likelihood intervals for these
    angle_scale_sigma_frac = 1e-3  # tracked angles' scale error (1σ), in the intervals
    errors = "ar1"          # angle errors correlated frame to frame; "white": independent
    folders = ["*"]         # glob patterns on the pair folders' names it runs on

    [separations]           # fit (c), figure 15
    free = ["xi_L", "mu_f"]
    xi_L = 0.036            # start (free) or value (fixed); ξS and ΦL come from [contact]
    mu_f = 0.25
    bin_width_deg = 5.0
    n_theta0 = 16
    n_beta0 = 16
    estimator = "exact"     # ξ0 of the whole-track fit; "paper": eq. (3.2), biased high
    spread = "model"        # bins weighted by the (5.1) spread; "measured": across runs
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any

from sedtrack.files.names import FIT_FILE
from sedtrack.files.toml_schema import (
    Between,
    Integer,
    OneOf,
    Positive,
    build,
    check_keys,
    key,
    load_toml,
)
from sedtrack.model.contact.params import CLOSURES, XI_MAX, ContactParams

SCHEMA_VERSION = 1
#: The inverted-pair estimators of ξ0 fit (c) may bin (sedtrack.estimators.workflow).
ESTIMATORS = ("paper", "exact")
#: The fitted contact parameters of a rotation fit (the ones a profile may scan).
ROTATION_PARAMS = ("beta0", "mu_f", "xi_L")
#: The angle-error models of :func:`sedtrack.fits.rotations.fit_rotations` (it imports them).
ROTATION_ERRORS = ("ar1", "white")
#: The tracked rotation angles' scale errors (1σ, fractions) of φ1 and of φ2 that fit (b)
#: puts in its intervals by default: the RMS over rendered seeds of a touching pair
#: (200 × 160 px, shading, blur, vignetting, noise) of each sphere's tracked angle
#: scale against the truth, rounded up (reports/fitting/coverage/rendered-b.md).
ANGLE_SCALE_SIGMA = (1e-3, 4e-4)
#: Parameters of eq. (5.1) a separation fit may leave free.
SEPARATION_PARAMS = ("xi_L", "xi_S", "mu_f", "phi_L")


@dataclass(frozen=True)
class FixedContact:
    """The contact parameters a rotation fit holds fixed (dimensionless, radians)."""

    xi_S: float
    phi_L: float
    gamma: float
    lam: float
    closure: str = "consistent"

    def params(self, mu_f: float, xi_L: float) -> ContactParams:
        """The full parameter set with the fitted μf and ξL."""
        return ContactParams(
            xi_L=xi_L,
            xi_S=self.xi_S,
            phi_L=self.phi_L,
            gamma=self.gamma,
            lam=self.lam,
            mu_f=mu_f,
            closure=self.closure,
        )


#: The friction coefficient μf a fit may reach (fits (b) and (c), their starts and values).
MU_F_RANGE = (0.0, 2.0)
#: The narrowest θ bins of fit (c) (degrees).
MIN_BIN_WIDTH_DEG = 0.1
#: A bump height or gap of the settings, ξ = 2δ/(a1 + a2): within the model's range.
XI_KEY = Between(0.0, XI_MAX, "()")


@dataclass(frozen=True)
class ContactSettings:
    """What fits (b) and (c) hold fixed: ξS, ΦL (degrees) and the closure (docs/model.md)."""

    xi_S: float = key("small-bump height ξS = 2δS/(a1 + a2)", check=XI_KEY)
    phi_L_deg: float = key(
        "angle ΦL between neighbouring large bumps", unit="degrees", check=Between(0.0, 90.0, "(]")
    )
    closure: str = key(
        "the model's closure: 'paper' (the paper's leading order, reproduces its figures) or "
        "'consistent' (docs/model.md, \"Closures\")",
        check=OneOf(tuple(CLOSURES)),
        default="consistent",
    )

    def __post_init__(self):
        check_keys(self)

    @property
    def phi_L(self) -> float:
        """ΦL in radians."""
        return math.radians(self.phi_L_deg)

    def fixed(self, gamma: float, lam: float) -> FixedContact:
        """The :class:`FixedContact` of a pair (radians)."""
        return FixedContact(
            xi_S=self.xi_S, phi_L=self.phi_L, gamma=gamma, lam=lam, closure=self.closure
        )


@dataclass(frozen=True)
class RotationSettings:
    """How fit (b), figure 14 (:func:`sedtrack.fits.rotations.fit_rotations`), is run.

    The rows fitted run from first contact (the first usable row whose ξ is at most
    ``contact_xi``; its θ is the fit's θ0) to θ = 90°.
    """

    contact_xi: float = key(
        "first contact on the track: the first usable row with ξ ≤ contact_xi.  Set it just "
        "above the large bumps' height plus the tracking noise of ξ: too high starts contact "
        "early, during the approach",
        check=Between(0.0, 1.0, "()"),
    )
    sigma_deg: float = key(
        "noise of the rotation angles; it sets the χ² scale only (the intervals are "
        "rescaled by the reduced χ²)",
        unit="degrees",
        check=Positive(),
        default=0.1,
    )
    mu_f_start: float = key("start of μf", check=Between(*MU_F_RANGE), default=0.1)
    xi_L_start: float | None = key("start of ξL (default 3 ξS)", check=XI_KEY, default=None)
    beta0_starts: int = key(
        "local fits started from the best points of the β0 scan", check=Integer(1, 64), default=4
    )
    profile: tuple[str, ...] = key(
        f"parameters whose interval is their profile likelihood's (of {', '.join(ROTATION_PARAMS)};"
        " β0's χ² is kinked where the stage sequence changes); each costs some tens of fits",
        default=("beta0",),
    )
    errors: str = key(
        "the angles' errors: 'ar1' (an AR(1) series per sphere, estimated and prewhitened; "
        "tracked angles are correlated frame to frame) or 'white' (independent)",
        check=OneOf(ROTATION_ERRORS),
        default="ar1",
    )
    folders: tuple[str, ...] = key(
        "glob patterns on the pair folders' names: fit (b) runs on those that match one, and "
        "says so on the others",
        default=("*",),
    )
    angle_scale_sigma_frac: float | None = key(
        "the tracked angles' 1σ scale error (a fraction, both spheres), a systematic part of "
        f"the intervals (absent: {ANGLE_SCALE_SIGMA[0]:g} for φ1 and {ANGLE_SCALE_SIGMA[1]:g} "
        "for φ2, measured on rendered touching pairs); measure it for a new camera set-up on "
        "rendered scenes like the experiment",
        check=Between(0.0, 0.1),
        default=None,
    )

    def __post_init__(self):
        check_keys(self)
        bad = [k for k in self.profile if k not in ROTATION_PARAMS]
        if bad or len(set(self.profile)) != len(self.profile):
            raise ValueError(
                f"profile = {list(self.profile)!r}: must be distinct names from "
                f"{', '.join(ROTATION_PARAMS)}"
            )
        if not self.folders or not all(isinstance(f, str) and f for f in self.folders):
            raise ValueError(
                f"folders = {list(self.folders)!r}: must be a non-empty list of "
                "glob patterns (strings)"
            )

    @property
    def angle_scale_sigmas(self) -> tuple[float, float]:
        """The 1σ scale errors of φ1 and φ2 fit (b) is told: the setting for both, or
        :data:`ANGLE_SCALE_SIGMA`."""
        v = self.angle_scale_sigma_frac
        return ANGLE_SCALE_SIGMA if v is None else (v, v)

    def applies_to(self, name: str) -> bool:
        """True when the pair folder named ``name`` matches one of :attr:`folders`."""
        return any(fnmatchcase(name, pattern) for pattern in self.folders)


@dataclass(frozen=True)
class SeparationSettings:
    """How fit (c), figure 15 (:func:`sedtrack.fits.separations.fit_separations`), is run.

    ξS and ΦL are those of :class:`ContactSettings`; θ bins are ``bin_width_deg`` wide
    from 0°.  ``spread`` weights each bin by the (5.1) model's spread of ξ0 across runs
    (default ``model``; two or three runs a bin cannot measure one) or by the measured one.
    """

    free: tuple[str, ...] = key(
        f"the parameters fitted, distinct names from {', '.join(SEPARATION_PARAMS)}",
        default=("xi_L", "mu_f"),
    )
    estimator: str = key(
        "the inverted pairs' ξ0 binned: 'exact' (the whole-track fit with the exact L(ξ)) or "
        "'paper' (eq. 3.2 as the paper measured it, which reads exact falls 5–40 % high: the "
        "leading-order law, reports/accuracy/estimators.md)",
        check=OneOf(ESTIMATORS),
        default="exact",
    )
    spread: str = key(
        "the spread of ξ0 across runs each bin is weighted by: 'model' (the (5.1) model's; two "
        "or three runs a bin cannot measure one) or 'measured'",
        check=OneOf(("model", "measured"), "'model' or 'measured'"),
        default="model",
    )
    xi_L: float = key("ξL: a start when free, a value when fixed", check=XI_KEY, default=0.036)
    mu_f: float = key(
        "μf: a start when free, a value when fixed", check=Between(*MU_F_RANGE), default=0.25
    )
    bin_width_deg: float = key(
        f"width of the θ bins, at least {MIN_BIN_WIDTH_DEG:g}° (at most "
        f"{round(90 / MIN_BIN_WIDTH_DEG)} bins: narrower ones hold single runs, which the fit "
        "drops, and only cost memory and time)",
        unit="degrees",
        check=Between(MIN_BIN_WIDTH_DEG, 45.0),
        default=5.0,
    )
    n_theta0: int = key(
        "first-contact angles θ0 of the (5.1) ensemble", check=Integer(2, 1024), default=16
    )
    n_beta0: int = key("bump angles β0 of the (5.1) ensemble", check=Integer(2, 1024), default=16)

    def __post_init__(self):
        free = tuple(self.free)
        if not free or len(set(free)) != len(free) or any(k not in SEPARATION_PARAMS for k in free):
            raise ValueError(
                f"free = {list(free)!r}: must be distinct names from "
                f"{', '.join(SEPARATION_PARAMS)}, at least one"
            )
        check_keys(self)

    @property
    def edges_deg(self) -> list[float]:
        """Bin edges from 0° in steps of ``bin_width_deg``, the last at or beyond 90°."""
        n = math.ceil(90.0 / self.bin_width_deg - 1e-9)
        return [i * self.bin_width_deg for i in range(n + 1)]


#: The sections each step reads (the rest of the file is kept out of its stamp).
STEP_SECTIONS = {"pair": ("contact", "rotations"), "batch": ("contact", "separations")}
#: The key a step's settings hold instead of ``[contact]`` and ``[rotations]`` for a pair
#: folder that ``[rotations] folders`` does not match (:meth:`ModelFitSettings.for_step`).
UNMATCHED = "rotations not run here"

#: Why a fit is skipped when its section (or the file) is absent.
NO_FILE = (
    f"no fit settings: put {FIT_FILE} in ROOT or give --fit-settings FILE "
    "(sedtrack run --help shows the format)"
)


@dataclass(frozen=True)
class ModelFitSettings:
    """The whole settings file: each section, or None when absent.  ``source`` (the
    file's resolved path) and ``unmatched`` come from the program, never from the file:
    a ``source`` key in it is refused as unknown."""

    contact: ContactSettings | None = None
    rotations: RotationSettings | None = None
    separations: SeparationSettings | None = None
    source: str | None = None  # the file read (None: no file), named in the reasons
    #: the pair folder a step runs on matches none of ``[rotations] folders`` (the
    #: sections were left out of its stamp, :meth:`for_step`)
    unmatched: bool = False

    def __post_init__(self):
        if (self.rotations or self.separations) and self.contact is None:
            raise ValueError(
                "[contact] is missing: fits (b) and (c) need xi_S, phi_L_deg and the closure"
            )

    def _reason(self, section: str, fit: str) -> str | None:
        if self.source is None:
            return f"{fit} not run: {NO_FILE}"
        if getattr(self, section) is None:
            return f"{fit} not run: {self.source} has no [{section}] section"
        return None

    def rotation_reason(self, folder: str | None = None) -> str | None:
        """Why fit (b) is skipped (on the pair folder named ``folder``), or None when it
        can run."""
        if self.unmatched:
            return (
                f"figure 14's fit (b, rotations) not run: {folder!r} matches none of the "
                f"[rotations] folders patterns in {self.source}"
            )
        reason = self._reason("rotations", "figure 14's fit (b, rotations)")
        if reason is None and folder is not None and not self.rotations.applies_to(folder):
            return (
                f"figure 14's fit (b, rotations) not run: {folder!r} matches none of "
                f"folders = {list(self.rotations.folders)!r} in {self.source}"
            )
        return reason

    def separation_reason(self) -> str | None:
        """Why fit (c) is skipped, or None when it can run."""
        return self._reason("separations", "figure 15's fit (c, separations)")

    def to_dict(self) -> dict[str, Any]:
        """The file's content as a JSON-able dict (TOML keys, degrees), absent sections
        out, and its ``source``."""
        out: dict[str, Any] = {"schema_version": SCHEMA_VERSION}
        for name in ("contact", "rotations", "separations"):
            section = getattr(self, name)
            if section is not None:
                d = asdict(section)
                out[name] = {
                    k: list(v) if isinstance(v, tuple) else v for k, v in d.items() if v is not None
                }
        out["source"] = self.source
        return out

    def record(self) -> dict[str, Any]:
        """A step's settings as its stamp and fits record hold them: :meth:`to_dict`, or
        for a pair folder fit (b) does not run on only that fact (:data:`UNMATCHED`)."""
        if self.unmatched:
            return {"schema_version": SCHEMA_VERSION, "source": self.source, UNMATCHED: True}
        return self.to_dict()

    def for_step(self, step: str, folder: str | None = None) -> ModelFitSettings | None:
        """What the step ``step`` (a kind, or ``"batch"``) on the folder named ``folder``
        depends on: these settings with only the sections of :data:`STEP_SECTIONS` (their
        :meth:`record` goes into its stamp); None for a step that uses none.  A pair
        folder that ``[rotations] folders`` does not match gets only that fact
        (``unmatched``), so the sections' values stay out of its stamp."""
        sections = STEP_SECTIONS.get(step)
        if sections is None:
            return None
        if step == "pair" and (
            self.unmatched
            or (
                folder is not None
                and self.rotations is not None
                and not self.rotations.applies_to(folder)
            )
        ):
            return ModelFitSettings(source=self.source, unmatched=True)
        return replace(
            self, **{k: None for k in ("contact", "rotations", "separations") if k not in sections}
        )

    @classmethod
    def of_step(cls, settings: Mapping[str, Any]) -> ModelFitSettings:
        """The settings a step was given (``settings["fit"]``, :meth:`for_step`; none when
        absent)."""
        fit = settings.get("fit")
        return cls() if fit is None else fit

    def provenance(self, settings: Mapping[str, Any]) -> dict[str, Any]:
        """A step's settings for its report's provenance: the fit settings named by their
        file (the sections are in the step's fits record)."""
        return {
            **{k: v for k, v in settings.items() if k != "fit"},
            "fit settings": self.source or "none",
        }

    @classmethod
    def from_dict(cls, table: dict[str, Any], source: str | None = None) -> ModelFitSettings:
        """Settings from a parsed file (``source``: its path); errors name ``source``."""
        where = source or "fit settings"
        if not isinstance(table, dict):
            raise ValueError(f"{where}: must be a table")
        table = dict(table)
        version = table.pop("schema_version", None)
        if version != SCHEMA_VERSION:
            raise ValueError(f"{where}: schema_version = {version!r}: must be {SCHEMA_VERSION}")
        allowed = ("contact", "rotations", "separations")
        unknown = sorted(set(table) - set(allowed))
        if unknown:
            raise ValueError(
                f"{where}: unknown key(s) {unknown}; valid: schema_version, {', '.join(allowed)}"
            )
        classes = {
            "contact": ContactSettings,
            "rotations": RotationSettings,
            "separations": SeparationSettings,
        }
        sections = {k: build(classes[k], v, f"{where} [{k}]") for k, v in table.items()}
        try:
            return cls(**sections, source=source)
        except ValueError as err:
            raise ValueError(f"{where}: {err}") from None


def read_fit_settings(path: str | os.PathLike) -> ModelFitSettings:
    """Read and validate a settings file (format in the module docstring); its source is
    the resolved path, so the stamps do not depend on how the path was spelled."""
    path = Path(path)
    return ModelFitSettings.from_dict(load_toml(path), source=str(path.resolve()))


def find_fit_settings(
    root: str | os.PathLike, path: str | os.PathLike | None = None
) -> ModelFitSettings:
    """``path`` when given (it must exist), else ``ROOT/fit.toml`` when it exists, else
    no settings (every fit skipped, saying why)."""
    if path is not None:
        return read_fit_settings(path)
    default = Path(root) / FIT_FILE
    return read_fit_settings(default) if default.is_file() else ModelFitSettings()
