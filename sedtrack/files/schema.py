"""The tables that pass between the steps of sedtrack (docs/architecture.md, "Tables").

Each table is a :class:`Table`: its columns in order, with unit, dtype and meaning.
Every step that writes a table checks it with :meth:`Table.validate`, so a column
that goes missing or changes type is caught where it is made, not three steps later.

Frames: world z up, gravity along -z; side camera looks along +y (column = +x,
row = -z); top camera looks along -z (column = +x, row = -y).  Pixel centres sit at
integer coordinates (OpenCV).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from sedtrack.files.columns import from_disk


@dataclass(frozen=True)
class Column:
    """One column: name, unit ("" for dimensionless, "px" for pixels), numpy dtype kind."""

    name: str
    unit: str
    dtype: str
    doc: str


@dataclass(frozen=True)
class Table:
    """A named table schema: its required columns, and the optional ones a writer may add
    after them (documented, not checked)."""

    name: str
    doc: str
    columns: tuple[Column, ...]
    optional: tuple[Column, ...] = ()

    @property
    def names(self) -> list[str]:
        """Column names in order."""
        return [c.name for c in self.columns]

    def empty(self) -> pd.DataFrame:
        """An empty DataFrame with the right columns and dtypes."""
        return pd.DataFrame({c.name: pd.Series(dtype=c.dtype) for c in self.columns})

    def validate(self, df: pd.DataFrame) -> pd.DataFrame:
        """Check columns and dtypes; return ``df`` with the columns in schema order.

        Raises ``ValueError`` naming the table and the first missing column or the
        first column whose dtype kind does not match.  Extra columns are kept after
        the schema's own.
        """
        missing = [n for n in self.names if n not in df.columns]
        if missing:
            raise ValueError(f"{self.name} table: missing column(s) {missing}")
        for c in self.columns:
            want = np.dtype(c.dtype).kind
            got = df[c.name].dtype
            ok = (
                got.kind == want
                or (want == "f" and got.kind in "iu")
                or (want == "O" and (got.kind in "OUS" or isinstance(got, pd.StringDtype)))
            )
            if not ok:
                raise ValueError(
                    f"{self.name} table: column {c.name!r} has dtype {got}, expected {c.dtype}"
                )
        extra = [n for n in df.columns if n not in self.names]
        return df[self.names + extra]


TRACKS = Table(
    "tracks",
    "Long format, one row per frame, camera and sphere, as measured in the image.",
    (
        Column("frame", "", "int64", "frame index in the camera's own stream (0-based)"),
        Column("t", "s", "float64", "time from the container's timestamps"),
        Column("camera", "", "object", "'side' or 'top'"),
        Column("sphere", "", "int64", "1 = heavy sphere, 2 = light sphere"),
        Column("x_px", "px", "float64", "image column of the centre"),
        Column("y_px", "px", "float64", "image row of the centre"),
        Column("r_px", "px", "float64", "fitted radius"),
        Column("angle", "rad", "float64", "marker angle about the view axis, unwrapped"),
        Column("quality", "", "int64", "bit flags, 0 = good (see sedtrack.tracking)"),
    ),
    optional=(
        Column("level", "grey levels", "float64", "the disc's fitted grey level"),
        Column("rim", "", "float64", "fraction of the rim visible, 0 to 1"),
        Column("rms", "grey levels", "float64", "RMS residual of the edge fit in its band"),
        Column(
            "x_sigma_px",
            "px",
            "float64",
            "standard error of x_px from the edge fit (σ² (JᵀJ)⁻¹, σ² the band's residual "
            "variance)",
        ),
        Column(
            "y_sigma_px",
            "px",
            "float64",
            "standard error of y_px from the edge fit (σ² (JᵀJ)⁻¹, σ² the band's residual "
            "variance)",
        ),
    ),
)

PAIR = Table(
    "pair",
    "One row per instant: both centres in the world frame and the derived pair geometry; "
    "with a calibration (experiment.toml's calibration) from the calibrated cameras, with "
    "1σ (sedtrack.calibration.positions.calibrated_pair).",
    (
        Column("t", "s", "float64", "time"),
        Column("x1", "m", "float64", "heavy sphere centre, x"),
        Column("y1", "m", "float64", "heavy sphere centre, y"),
        Column("z1", "m", "float64", "heavy sphere centre, z (up)"),
        Column("x2", "m", "float64", "light sphere centre, x"),
        Column("y2", "m", "float64", "light sphere centre, y"),
        Column("z2", "m", "float64", "light sphere centre, z (up)"),
        Column("theta", "rad", "float64", "angle of the line of centres from gravity"),
        Column("gap", "m", "float64", "|r1 - r2| - (a1 + a2), nominal surfaces"),
        Column("xi", "", "float64", "2 gap / (a1 + a2)"),
        Column("phi1", "rad", "float64", "rotation angle of sphere 1 about the plane normal"),
        Column("phi2", "rad", "float64", "rotation angle of sphere 2 about the plane normal"),
        Column("quality", "", "int64", "bit flags, 0 = good"),
    ),
    optional=(
        *(
            Column(f"{a}{k}_sigma", "m", "float64", f"1σ of {a}{k} (with a calibration)")
            for k in (1, 2)
            for a in "xyz"
        ),
        Column(
            "gap_sigma",
            "m",
            "float64",
            "1σ of gap (with a calibration; the centres' shared calibration error included)",
        ),
    ),
)

TRUTH_FRAMES = Table(
    "truth_frames",
    "One row per camera, frame and field of a synthetic experiment: its true instant.",
    (
        Column("camera", "", "object", "'side' or 'top'"),
        Column("frame", "", "int64", "frame index in the written video (0-based), -1 if dropped"),
        Column("field", "", "int64", "0, or 0 and 1 when interlaced"),
        Column("t", "s", "float64", "the scene time the frame or field shows"),
    ),
    optional=(
        Column("shake_dx_px", "px", "float64", "the camera shake's shift of the image, columns"),
        Column("shake_dy_px", "px", "float64", "the camera shake's shift of the image, rows"),
    ),
)

POSITIONS = Table(
    "positions",
    "One row per side frame and sphere: its centre in the world through the calibrated "
    "cameras (sedtrack.calibration.positions), with 1σ from the centre fits and the "
    "calibration.",
    (
        Column("t_s", "s", "float64", "time (the side camera's)"),
        Column("sphere", "", "int64", "1 = heavy sphere, 2 = light sphere"),
        Column("x_m", "m", "float64", "centre, x"),
        Column("y_m", "m", "float64", "centre, y (NaN when the top view does not see it)"),
        Column("z_m", "m", "float64", "centre, z (up)"),
        Column("x_sigma_m", "m", "float64", "1σ of x_m"),
        Column("y_sigma_m", "m", "float64", "1σ of y_m"),
        Column("z_sigma_m", "m", "float64", "1σ of z_m"),
        Column("views", "", "int64", "views the centre is from: 2 (side and top), 1, or 0"),
        Column("quality", "", "int64", "the side row's bit flags, 0 = good"),
    ),
)

TABLES = {t.name: t for t in (TRACKS, PAIR, TRUTH_FRAMES, POSITIONS)}


def load_pair(path: str | Path) -> pd.DataFrame:
    """Read a pair table CSV (:func:`sedtrack.files.columns.from_disk`: the columns on disk
    carry their units, ``theta_deg``…) and check its columns
    (:data:`sedtrack.files.schema.PAIR`, internal names and units)."""
    path = Path(path)
    try:
        df = from_disk(pd.read_csv(path), path)
    except FileNotFoundError:
        raise ValueError(f"{path}: no pair table (run the tracking step, or give --pair)") from None
    except OSError as err:  # a folder, no permission
        raise ValueError(f"{path}: cannot read the pair table ({err.strerror or err})") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: not a pair table CSV ({err})") from None
    try:
        return PAIR.validate(df)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None
