"""Reading TOML tables into validated frozen dataclasses, with errors that name the key.

Shared by the scene file (:mod:`sedtrack.scenes.scene`), ``experiment.toml``
(:mod:`sedtrack.files.experiment`) and the fit settings (:mod:`sedtrack.fits.settings`).

Each key is declared once, as a dataclass field made by :func:`key`: what it means, its
unit and what it accepts (a :class:`Check`: :class:`Positive`, :class:`Between`,
:class:`Integer`, :class:`Finite`, :class:`OneOf`, :class:`Vector`).  The dataclass runs
:func:`check_keys` on construction, so a value is checked the same way whether it comes
from a file, the command line or Python, and docs/files.md is generated from the same
declarations (``make docs``).  A check that ties several keys together stays in the
class's ``__post_init__``.

:func:`load_toml` parses a file and :func:`build` makes a dataclass from a table (unknown
keys refused with the valid ones, missing keys named, TOML types checked against the field
annotations).  Every error names the key, the value and the allowed range in the key's
unit.  Standard library only, so reading a file imports nothing else.
"""

from __future__ import annotations

import math
import numbers
import tomllib
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any


def _is_number(value) -> bool:
    """True for a real number (numpy's too), False for a bool or anything else."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def positive(name: str, value, unit: str = "") -> float:
    """Refuse ``value`` unless it is a finite number > 0 (``unit`` names its unit); return
    it as a float."""
    if not (_is_number(value) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r}: must be > 0 {unit}".rstrip())
    return float(value)


#: The ends :func:`in_range` may include: both, neither, the upper, the lower.
ENDS = ("[]", "()", "(]", "[)")


def in_range(name: str, value, lo: float, hi: float, unit: str = "", ends: str = "[]") -> None:
    """Refuse ``value`` unless it is a number between ``lo`` and ``hi``; ``ends`` says
    which ends are allowed, as interval brackets (``"[]"``: both, ``"()"``: neither, …)."""
    if ends not in ENDS:
        raise ValueError(f"ends = {ends!r}: must be one of {ENDS}")
    ok = (
        _is_number(value)
        and (lo <= value if ends[0] == "[" else lo < value)
        and (value <= hi if ends[1] == "]" else value < hi)
    )
    if not ok:
        raise ValueError(
            f"{name} = {value!r}: must be in {ends[0]}{lo:g}, {hi:g}{ends[1]} {unit}".rstrip()
        )


def integer(name: str, value, lo: int, hi: int | None = None) -> None:
    """Refuse ``value`` unless it is an integer in [lo, hi] (``hi`` None: ≥ lo)."""
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool) and lo <= value
    if hi is None and not ok:
        raise ValueError(f"{name} = {value!r}: must be an integer ≥ {lo}")
    if hi is not None and not (ok and value <= hi):
        raise ValueError(f"{name} = {value!r}: must be an integer in [{lo}, {hi}]")


def finite(name: str, value, unit: str) -> None:
    """Refuse ``value`` unless it is a finite number (TOML allows nan and inf)."""
    if not (_is_number(value) and math.isfinite(value)):
        raise ValueError(f"{name} = {value!r}: must be a finite number ({unit}), in (-inf, inf)")


# --------------------------------------------------------------------------- declared keys


class Check(ABC):
    """What a key accepts: ``check(name, value, unit)`` raises ValueError naming the key, the
    value and the allowed range; :meth:`allowed` says it in words, for docs/files.md."""

    @abstractmethod
    def __call__(self, name: str, value, unit: str) -> None: ...

    @abstractmethod
    def allowed(self) -> str: ...


@dataclass(frozen=True)
class Positive(Check):
    """A finite number > 0."""

    def __call__(self, name, value, unit):
        positive(name, value, unit)

    def allowed(self) -> str:
        return "> 0"


@dataclass(frozen=True)
class Between(Check):
    """A number in an interval; ``ends`` says which ends belong to it (:data:`ENDS`)."""

    lo: float
    hi: float
    ends: str = "[]"

    def __call__(self, name, value, unit):
        in_range(name, value, self.lo, self.hi, unit, self.ends)

    def allowed(self) -> str:
        return f"{self.ends[0]}{self.lo:g}, {self.hi:g}{self.ends[1]}"


@dataclass(frozen=True)
class Integer(Check):
    """An integer ≥ ``lo`` (and ≤ ``hi`` when given)."""

    lo: int
    hi: int | None = None

    def __call__(self, name, value, unit):
        integer(name, value, self.lo, self.hi)

    def allowed(self) -> str:
        return f"integer ≥ {self.lo}" if self.hi is None else f"integer in [{self.lo}, {self.hi}]"


@dataclass(frozen=True)
class Finite(Check):
    """Any finite number."""

    def __call__(self, name, value, unit):
        finite(name, value, unit)

    def allowed(self) -> str:
        return "finite"


@dataclass(frozen=True)
class OneOf(Check):
    """One of ``choices``; ``spelled`` is how messages and docs list them (default: joined)."""

    choices: tuple
    spelled: str | None = None

    @property
    def text(self) -> str:
        return self.spelled or ", ".join(str(c) for c in self.choices)

    def __call__(self, name, value, unit):
        if value not in self.choices:
            raise ValueError(f"{name} = {value!r}: must be one of {self.text}")

    def allowed(self) -> str:
        return self.text


@dataclass(frozen=True)
class Vector(Check):
    """A fixed number of components (``layout``, e.g. ``"[x, y, z]"``), each passing
    ``each``."""

    layout: str
    each: Check
    #: name the whole value in a component's error (else the component)
    whole: bool = False

    def __call__(self, name, value, unit):
        n = self.layout.count(",") + 1
        if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != n:
            raise ValueError(f"{name} = {value!r}: must be {self.layout} in {unit}".rstrip())
        for v in value:
            try:
                self.each(name, v, unit)
            except ValueError:
                if not self.whole:
                    raise
                raise ValueError(
                    f"{name} = {value!r}: must be {self.allowed()} {unit}".rstrip()
                ) from None

    def allowed(self) -> str:
        return f"{self.layout}, each {self.each.allowed()}"


@dataclass(frozen=True)
class Key:
    """One key of a TOML table: what it means, its unit, what it accepts."""

    doc: str
    unit: str = ""
    check: Check | None = None


#: The field metadata entry that holds a :class:`Key`.
KEY = "sedtrack.key"


def key(doc: str, *, unit: str = "", check: Check | None = None, default: Any = MISSING):
    """A dataclass field declared as a TOML key (its meaning, unit and check)."""
    return field(default=default, metadata={KEY: Key(doc, unit, check)})


def declared(cls) -> list[tuple[str, Any, Key]]:
    """(name, default or MISSING, Key) of each declared key of the dataclass ``cls``."""
    return [(f.name, f.default, f.metadata[KEY]) for f in fields(cls) if KEY in f.metadata]


def check_keys(obj, where: str = "") -> None:
    """Run the check of every declared key of ``obj`` (a dataclass instance), naming each
    ``where + name``; an optional key left at None is not checked."""
    for f in fields(obj):
        spec = f.metadata.get(KEY)
        value = getattr(obj, f.name)
        if spec is None or spec.check is None or (value is None and f.default is None):
            continue
        spec.check(f"{where}{f.name}", value, spec.unit)


def load_toml(path: str | Path, missing: str | None = None) -> dict:
    """Parse a TOML file; a missing file (with ``missing`` as the message), one that is not
    a regular file (a folder, a device, a pipe), cannot be read (no permission) or is bad
    TOML raises ValueError naming the file."""
    path = Path(path)
    if path.exists() and not path.is_file():
        raise ValueError(f"{path}: not a regular file (a folder, a device or a pipe)")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(missing or f"{path}: no such file") from None
    except OSError as err:
        raise ValueError(f"{path}: cannot read it ({err.strerror or err})") from None
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a UTF-8 text file") from None
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{path}: not valid TOML: {err}") from None


def _check_type(where: str, key: str, value, annotation: str) -> None:
    """Refuse a value whose TOML type cannot be what the field's annotation says."""
    if value is None:
        return
    ann = annotation.replace(" ", "")
    number = isinstance(value, int | float) and not isinstance(value, bool)
    if ann.startswith(("float", "int")) and not number:
        raise ValueError(f"{where}: {key} = {value!r}: must be a number")
    if ann.startswith("str") and not isinstance(value, str):
        raise ValueError(f"{where}: {key} = {value!r}: must be a string")
    if ann.startswith("tuple") and not isinstance(value, list | tuple):
        raise ValueError(f"{where}: {key} = {value!r}: must be an array")


def _tuples(value):
    if isinstance(value, list | tuple):
        return tuple(_tuples(v) for v in value)
    return value


def build(cls, table, where: str, nested: dict | None = None, extra: dict | None = None):
    """Make the dataclass ``cls`` from a TOML table, naming ``where`` in every error.

    Unknown keys are refused with the list of valid ones; missing required keys are
    named; ``nested`` maps a key to a function (value, where) → value for sub-tables;
    ``extra`` supplies fields that are not read from the table (e.g. a camera's name).
    """
    if not isinstance(table, dict):
        raise ValueError(f"{where}: must be a table, got {table!r}")
    nested, extra = nested or {}, extra or {}
    hints = {f.name: f for f in fields(cls) if f.name not in extra}
    unknown = sorted(set(table) - set(hints))
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; valid keys: {sorted(hints)}")
    missing = [
        n
        for n, f in hints.items()
        if n not in table and f.default is MISSING and f.default_factory is MISSING
    ]
    if missing:
        raise ValueError(f"{where}: missing key(s) {missing}")
    kw = dict(extra)
    for key, value in table.items():
        if key in nested:
            kw[key] = nested[key](value, f"{where}.{key}")
        else:
            _check_type(where, key, value, str(hints[key].type))
            kw[key] = _tuples(value)
    try:
        return cls(**kw)
    except (ValueError, TypeError) as err:
        raise ValueError(f"{where}: {err}") from None


def list_of(parse):
    """A parser of an array of tables, each parsed by ``parse(value, where)``."""

    def run(value, where):
        if not isinstance(value, list):
            raise ValueError(f"{where}: must be an array of tables, got {value!r}")
        return tuple(parse(v, f"{where}[{i}]") for i, v in enumerate(value))

    return run


def drop_none(value):
    """``value`` (dicts and lists within) without the entries that are None: a TOML file
    leaves absent values out."""
    if isinstance(value, dict):
        return {k: drop_none(v) for k, v in value.items() if v is not None}
    if isinstance(value, list | tuple):
        return [drop_none(v) for v in value]
    return value
