"""Reading TOML tables into validated frozen dataclasses, with errors that name the key.

Shared by the scene file (:mod:`sedtrack.scenes.scene`) and ``experiment.toml``
(:mod:`sedtrack.files.experiment`): :func:`load_toml` parses a file, :func:`build` makes a
dataclass from a table (unknown keys refused with the valid ones, missing keys named,
TOML types checked against the field annotations), and :func:`positive`,
:func:`in_range` and :func:`integer` are the checks every validated dataclass runs on
construction (these files', :mod:`sedtrack.files.units`' and :mod:`sedtrack.fits.settings`'); each
error names the field, the value and the allowed range.  Standard library only, so reading a file
imports nothing else.
"""

from __future__ import annotations

import math
import numbers
import tomllib
from dataclasses import MISSING, fields
from pathlib import Path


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


def load_toml(path: str | Path, missing: str | None = None) -> dict:
    """Parse a TOML file; a missing file (with ``missing`` as the message), one that
    cannot be read (a folder, no permission) or bad TOML raises ValueError naming the file."""
    path = Path(path)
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
