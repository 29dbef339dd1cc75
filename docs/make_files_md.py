"""Write docs/files.md from the code's own definitions: ``python docs/make_files_md.py``.

Every key of the input files (experiment.toml, a scene file, calibration.toml,
fit.toml) with its unit, default, allowed values and meaning comes from its dataclass field
(:func:`sedtrack.files.toml_schema.key`); every table's columns from
:mod:`sedtrack.files.schema`; every file name from :mod:`sedtrack.files.names` (its ``#:``
comments).  ``make docs`` runs it and tests/test_docs.py checks that the committed page is
what it writes, so the page cannot drift from the code.
"""

from __future__ import annotations

import ast
import inspect
import re
import sys
from dataclasses import MISSING
from pathlib import Path

from sedtrack.files import calibration, columns, experiment, names, schema
from sedtrack.files.toml_schema import declared
from sedtrack.fits import settings
from sedtrack.scenes import motion, scene, target_views

HERE = Path(__file__).resolve().parent

CONVENTION = """\
## Names and units

Column and key names carry their unit as a suffix: `t_s` (seconds), `x1_m`, `radius_m`,
`gap_sigma_m` (metres), `x_px` (pixels), `theta_deg` (degrees), `density_kg_m3`,
`viscosity_Pa_s`, `frame_rate_hz`; a name without a suffix is dimensionless (ξ, λ, γ, a
count) or a word, and is listed as such below. Angles a person reads are degrees (`*_deg`);
radians appear only inside the theory. Gaps in the fit settings are ξ = 2δ/(a1 + a2), as the
paper reports them.

Inside sedtrack (Python, `sedtrack.load_pair`) the tables keep short internal names in SI
with angles in radians (`t`, `x1`, `theta`); the names and units below are those on disk,
converted where a table is written and read (`sedtrack/files/columns.py`). A file written by
an older sedtrack, with the short names and radians, is still read, with a one-line notice.
"""


def plain(text: str) -> str:
    """Docstring markup as Markdown: ``:role:`x``` and ````x```` become `` `x` ``."""
    text = re.sub(r":\w+:`~?([^`]*)`", r"`\1`", text)
    return text.replace("``", "`")


def _type(annotation) -> str:
    """A TOML-minded name for a field's annotation."""
    text = str(annotation).replace(" ", "")
    optional = "|None" in text
    text = text.replace("|None", "")
    if text.startswith("tuple[tuple"):
        kind = "array of arrays"
    elif text.startswith("tuple"):
        kind = "array"
    elif text in ("float",):
        kind = "number"
    elif text == "int":
        kind = "integer"
    elif text == "str":
        kind = "string"
    else:
        kind = "table"
    return kind + (" (optional)" if optional else "")


def _default(value) -> str:
    if value is MISSING:
        return "required"
    if value is None:
        return "absent"
    if isinstance(value, tuple):
        return "[" + ", ".join(repr(v) for v in value) + "]" if value else "[]"
    if hasattr(value, "__dataclass_fields__"):
        return "(its defaults)"
    return repr(value)


def key_table(cls, skip=()) -> str:
    """A markdown table of the declared keys of the dataclass ``cls``."""
    rows = ["| key | type | unit | default | allowed | meaning |", "|---|---|---|---|---|---|"]
    annotations = {f: a for f, a in inspect.get_annotations(cls).items()}
    for name, default, spec in declared(cls):
        if name in skip:
            continue
        allowed = spec.check.allowed() if spec.check is not None else ""
        cells = [
            f"`{name}`",
            _type(annotations[name]),
            spec.unit,
            _default(default),
            allowed,
            plain(spec.doc),
        ]
        rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(rows) + "\n"


def column_table(table: schema.Table) -> str:
    """The columns of ``table`` as written to disk (:mod:`sedtrack.files.columns`)."""
    rows = ["| column | unit | dtype | meaning |", "|---|---|---|---|"]
    for col, note in [(c, "") for c in table.columns] + [
        (c, " (optional)") for c in table.optional
    ]:
        disk = columns.ON_DISK.get(col.name)
        name, unit = (disk.disk, disk.unit) if disk else (col.name, col.unit or "—")
        rows.append(f"| `{name}`{note} | {unit} | {col.dtype} | {col.doc} |")
    return "\n".join(rows) + "\n"


def summary_columns() -> str:
    """The unit suffixes and the columns that need none (the batch summary's among them)."""
    rows = ["| suffix | unit |", "|---|---|"]
    rows += [f"| `*{k}` | {v} |" for k, v in columns.SUFFIXES.items()]
    rows += ["", "| column without a unit | what it is |", "|---|---|"]
    rows += [f"| `{k}` | {v} |" for k, v in columns.UNITLESS.items()]
    return "\n".join(rows) + "\n"


def file_names() -> str:
    """The constants of sedtrack/files/names.py with their ``#:`` comments."""
    source = Path(inspect.getsourcefile(names)).read_text(encoding="utf-8")
    lines = source.splitlines()
    rows = ["| name | file | meaning |", "|---|---|---|"]
    for node in ast.parse(source).body:
        if not (isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name)):
            continue
        comment, k = [], node.lineno - 2
        while k >= 0 and lines[k].startswith("#:"):
            comment.insert(0, lines[k][2:].strip())
            k -= 1
        value = getattr(names, node.targets[0].id)
        shown = ", ".join(f"`{v}`" for v in value) if isinstance(value, tuple) else f"`{value}`"
        rows.append(f"| `{node.targets[0].id}` | {shown} | {plain(' '.join(comment))} |")
    return "\n".join(rows) + "\n"


def page() -> str:
    parts = [
        "# Files and tables\n",
        "Generated from the code by `python docs/make_files_md.py` (`make docs`); do not edit "
        "by hand. Every key below is checked where it is declared, the same way whether it comes "
        "from a file, the command line or Python; an unknown key is refused with the list of "
        "valid ones, a bad value with the key, the value and the allowed range.\n",
        CONVENTION,
        "## File names\n",
        file_names(),
        "## experiment.toml\n",
        "What a lab knows of one experiment, in SI units: the kind of experiment, the fluid, "
        "the spheres as measured and the cameras; never a model parameter.\n",
        key_table(experiment.Experiment),
        "### [fluid]\n",
        key_table(experiment.ExperimentFluid),
        "### [[spheres]]\n",
        key_table(experiment.ExperimentSphere),
        "### [cameras.side], [cameras.top]\n",
        key_table(experiment.ExperimentCamera, ("name",)),
        "## Scene files (`sedtrack simulate SCENE.toml`)\n",
        "A synthetic experiment, completely: what to render and how the spheres move. "
        "`data_samples/*.toml` are complete examples.\n",
        key_table(scene.Scene),
        "### [fluid]\n",
        key_table(scene.Fluid),
        "### viscosity_table\n",
        key_table(scene.ViscosityTable),
        "### [heavy], [light]\n",
        key_table(scene.Sphere),
        "### roughness (of [heavy])\n",
        key_table(scene.Roughness),
        "### [[heavy.markers]], [[light.markers]]\n",
        key_table(scene.Marker),
        "### [background]\n",
        key_table(scene.Background),
        "### [cameras.side], [cameras.top]\n",
        key_table(scene.CameraSpec, ("name",)),
    ]
    for name, cls in scene.EFFECTS.items():
        doc = plain(inspect.getdoc(cls).split("\n\n")[0])
        parts += [
            f"#### effect `{name}`\n",
            f'{doc} Written `{{ kind = "{name}", … }}`.\n',
            key_table(cls),
        ]
    motions = [
        ("kind pair, knots", motion.PrescribedPath),
        ('kind pair, model = "contact"', motion.ContactPath),
        ('kind pair, model = "encounter"', motion.EncounterPath),
        ("kind plane", motion.PlaneFall),
        ("kind inverted-pair", motion.InvertedPairFall),
    ]
    for title, cls in motions:
        doc = plain(inspect.getdoc(cls).split("\n\n")[0])
        parts += [f"### [motion], {title}\n", f"{doc}\n", key_table(cls)]
    calib = inspect.getdoc(target_views).split("\n\n")[1].split("  Written")[0]
    parts += [
        "### [calibration]\n",
        plain(calib) + "\n",
        key_table(target_views.CalibrationViews),
        "#### [calibration.target]: as calibration.toml's [target] below\n",
        "#### [calibration.cameras.side], [calibration.cameras.top]\n",
        key_table(target_views.WorldTarget, ("name",)),
    ]
    parts += [
        "## calibration.toml (`sedtrack calibrate FOLDER`)\n",
        plain(inspect.getdoc(calibration).split("\n\n")[1]) + "\n",
        key_table(calibration.CalibrationSetup),
        "### [target]\n",
        key_table(calibration.Target),
        "### [cameras.side], [cameras.top]\n",
        key_table(calibration.CalibrationCamera, ("name",)),
        "### [cameras.NAME.medium]\n",
        plain(inspect.getdoc(calibration.Medium).split("\n\n")[1]) + "\n",
        key_table(calibration.Medium),
        "### [[cameras.NAME.world_views]]\n",
        plain(inspect.getdoc(calibration.WorldView)) + "\n",
        key_table(calibration.WorldView),
        "## Fit settings (`fit.toml`, `--fit-settings FILE`)\n",
        "What figure 14's fit (b) and figure 15's fit (c) need and no single run can fit. "
        "`schema_version = 1`, then three sections, each optional (an absent section skips "
        "the fits that need it, saying why).\n",
        "### [contact]\n",
        key_table(settings.ContactSettings),
        "### [rotations]\n",
        key_table(settings.RotationSettings),
        "### [separations]\n",
        key_table(settings.SeparationSettings),
        "## Tables\n",
    ]
    for table in schema.TABLES.values():
        parts += [f"### {table.name}\n", f"{table.doc}\n", column_table(table)]
    parts += [
        "### batch summary (`batch-summary.csv`)\n",
        "One row per experiment folder: `folder, kind, status, reason, time_s` (the step's "
        "time), then the scalars of the folder's summary, each key written with its unit as "
        "a suffix (`beta0 (deg) lower` becomes `beta0_lower_deg`, `rms gap (µm)` "
        "`rms_gap_um`); an interval's ends are `NAME_lower`, `NAME_upper`.\n",
        "### Unit suffixes, and the columns without one\n",
        summary_columns(),
    ]
    return "\n".join(parts)


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else HERE / "files.md"
    out.write_text(page(), encoding="utf-8")
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
