"""Docstrings and comments say what, in which units, from which equation: measured numbers
and history belong in reports/ (generated), not in the code's text.

The check reads every docstring (modules, classes, functions, the string after an
assignment, a command's ``DESCRIPTION``) and every comment of the theory (``model/``) and
of the stages listed in :data:`AREA`, and fails on the patterns of :data:`PATTERNS`: a
number called measured, an error or agreement quoted as a number, a timing, a machine, and
words of history. :data:`ALLOWED` lists the few statements that match a pattern but are
definitions (a requirement a test asserts, a property of floating point), each with its
reason.
"""

import ast
import io
import re
import tokenize
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: Where the rule holds (other stages follow as their docstrings are cleaned).
AREA = (
    "model",
    "sedtrack/files",
    "sedtrack/scenes",
    "sedtrack/pipeline",
    "sedtrack/cli",
    "sedtrack/api.py",
    "sedtrack/tracking",
    "sedtrack/estimators",
    "sedtrack/reporting",
    "sedtrack/calibration",
    "sedtrack/fits",
)

_NUM = r"\d+(?:\.\d+)?(?:e[-−]\d+)?"
_SCI = r"\d(?:\.\d+)?e[-−]\d+"
#: kind → pattern (case-insensitive).
PATTERNS = {
    "measured": (
        r"\(measured|\bmeasured(?::| at λ| against| best| once| with the| in one run)"
        r"|\bmeasured \d|; measured\)"
    ),
    "number quoted as an error": (
        rf"\b(?:errors?|errs|agrees?|agreed|agreement|leaves|left|off by|good to|typically"
        rf"|at worst|reproduces|came out)\b[^.;]{{0,40}}?(?:{_SCI}|{_NUM} ?%|{_NUM}°)"
        rf"|\b(?:errs|off|good|reads high|reads low) (?:by |to )?(?:about |up to |~)?[+−-]?\d"
        rf"|\babout [+−-]?{_NUM} ?%"
    ),
    "timing": (
        rf"\b{_NUM} ?(?:ms|µs|us|ns)\b|\b{_NUM} s (?:per|on|a|each|of one)\b"
        rf"|\babout {_NUM} s\b|\bbest of \d|\bin one run\b|\b(?:two|2) (?:shared )?cores\b"
    ),
    "history": (
        r"\bused to\b|\bthe old\b|\bpreviously\b|\bformerly\b|\bno longer (?:uses|needs)\b"
        r"|\bwave\b|\bissue \d+\b|\(issue\b|\bissue\)|\bbefore the fix\b|\bafter the fix\b"
        r"|\b(?:was|were) \d|\binstead of {_SCI}"
    ).replace("{_SCI}", _SCI),
}

#: (file, text the line contains): statements that match a pattern but define, not measure.
ALLOWED = {
    # a property of floating point, not a measurement: ξ ~ 1e-12 added to 2 keeps
    # about four digits
    ("model/hydrodynamics/fast.py", "rounds ξ ~ 1e-12 by 1e-4 relative"),
    # examples of the progress lines printed, not timings
    ("sedtrack/files/progress.py", "elapsed 40 s, about 53 s"),
    ("sedtrack/files/progress.py", "elapsed 10 s, about 40 s left"),
}


#: Module-level strings that are documentation too (the commands' --help text).
HELP_TEXTS = ("DESCRIPTION",)


def _docstring_lines(tree: ast.AST):
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if not isinstance(body, list):
            continue
        strings = []
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            strings.append(body[0] if body else None)
        strings += [
            cur
            for prev, cur in zip(body, body[1:], strict=False)
            if isinstance(prev, ast.Assign | ast.AnnAssign)
        ]
        strings += [  # a command's help text, DESCRIPTION = """..."""
            s
            for s in body
            if isinstance(s, ast.Assign)
            and any(isinstance(t, ast.Name) and t.id in HELP_TEXTS for t in s.targets)
        ]
        for s in strings:
            if (
                isinstance(s, ast.Expr | ast.Assign)
                and isinstance(s.value, ast.Constant)
                and isinstance(s.value.value, str)
            ):
                for i, line in enumerate(s.value.value.splitlines()):
                    yield s.value.lineno + i, line


def text_lines(source: str):
    """(line number, text) of every docstring line and comment of a Python source."""
    yield from _docstring_lines(ast.parse(source))
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            yield tok.start[0], tok.string


def offending(source: str, name: str) -> list[str]:
    """``name:line: [kind] text`` for each docstring or comment line matching a pattern."""
    out = []
    for n, line in sorted(set(text_lines(source))):
        if any(name == f and text in line for f, text in ALLOWED):
            continue
        for kind, pattern in PATTERNS.items():
            if re.search(pattern, line, re.IGNORECASE):
                out.append(f"{name}:{n}: [{kind}] {line.strip()}")
    return out


def _area_files():
    for entry in AREA:
        path = REPO / entry
        yield from [path] if path.is_file() else sorted(path.rglob("*.py"))


def test_no_measured_numbers_or_history_in_docstrings():
    files = list(_area_files())
    assert len(files) > 80
    found = [
        hit
        for f in files
        for hit in offending(f.read_text(encoding="utf-8"), str(f.relative_to(REPO)))
    ]
    assert found == [], "move these to a report (reports/, written by a generator):\n" + "\n".join(
        found
    )


def test_every_allowed_statement_still_exists():
    """An allowance for text that is gone is dead: remove it."""
    for name, text in ALLOWED:
        assert text in (REPO / name).read_text(encoding="utf-8"), (name, text)


PLANTED = '''"""A module.

Accurate to 1e-9 (measured against the exact solution at λ = 1).
"""

#: Nodes of the table: order 2 leaves 2e-8 at λ = 1, order 3 5e-11.
NODES = 24


def f():
    """Solve once (about 35 s on two shared cores); this used to take an hour."""
    return 1  # was 3 before the fix (issue 12)
'''


def test_the_check_finds_planted_statements():
    hits = offending(PLANTED, "planted.py")
    kinds = {h.split("[")[1].split("]")[0] for h in hits}
    assert kinds == set(PATTERNS), hits
    assert {int(h.split(":")[1]) for h in hits} == {3, 6, 11, 12}


def test_definitions_pass():
    """Equation numbers, units, constants and tolerances a test requires are not flagged."""
    clean = '''"""Stokes velocity u1⁰ = 2(ρ1 − ρ)g a1²/(9μ) (eq. 2.6), in m/s.

Below ξ = 1e-6 the lubrication forms are used; the tests require ≤ 1e-8 relative.
The frame interval is 1/30 s; a sphere as the lab measured it (radius in m).
"""
'''
    assert offending(clean, "clean.py") == []
