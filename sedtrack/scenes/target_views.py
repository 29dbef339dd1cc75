"""A scene's ``[calibration]`` table: the calibration target views it asks to be drawn.

Only a scene with this table gets a calibration folder: ``sedtrack simulate`` writes it to
``calibration/`` of the experiment folder
(:func:`sedtrack.scenes.targets.write_calibration_folder`); each camera named needs
``pinhole_distance_m``.  Written as::

    [calibration]
    views = 16
    [calibration.target]          # as calibration.toml's [target]
    kind = "chessboard"
    size = [9, 6]
    pitch_m = 1e-3
    [calibration.cameras.side]    # where the target lies in the vessel for its world view
    origin_m = [-4e-3, 0.0, 2.5e-3]
    nearer_m = [4e-3]             # optional: more world views, the target moved by these
"""

from __future__ import annotations

from dataclasses import dataclass

from sedtrack.files.calibration import Target
from sedtrack.files.experiment import camera_tables
from sedtrack.files.toml_schema import (
    Between,
    Finite,
    Integer,
    Vector,
    build,
    check_keys,
    finite,
    key,
)


@dataclass(frozen=True)
class WorldTarget:
    """Where the target lies in the vessel for one camera's world view."""

    name: str = key("'side' or 'top' (the table's name)")
    origin_m: tuple[float, float, float] = key(
        "world position of the target's origin", unit="m", check=Vector("[x, y, z]", Finite())
    )
    x_axis: tuple[float, float, float] | None = key(
        "world direction of the target's x axis (default: the camera's column axis)",
        check=Vector("[x, y, z]", Finite()),
        default=None,
    )
    y_axis: tuple[float, float, float] | None = key(
        "world direction of the target's y axis (default: the camera's row axis)",
        check=Vector("[x, y, z]", Finite()),
        default=None,
    )

    nearer_m: tuple[float, ...] = key(
        "further world views: the target moved towards the camera along its nominal view "
        "axis by each of these distances (negative: away), as on a translation stage",
        unit="m",
        default=(),
    )

    def __post_init__(self):
        check_keys(self, f"calibration.cameras.{self.name}.")
        for d in self.nearer_m:
            finite(f"calibration.cameras.{self.name}.nearer_m", d, "m")


@dataclass(frozen=True)
class CalibrationViews:
    """The target and the views :func:`sedtrack.scenes.targets.write_calibration_folder`
    draws of it."""

    target: Target = key("{ kind, size, pitch_m, … }: the target (as in calibration.toml)")
    cameras: tuple[WorldTarget, ...] = key(
        "[calibration.cameras.NAME]: where the target lies in the vessel for each camera's "
        "world view; a camera without a table gets no calibration views"
    )
    views: int = key("views of the target in air per camera", check=Integer(4, 200), default=16)
    tilt_deg: float = key(
        "largest tilt of the views in air", unit="degrees", check=Between(0, 70), default=35.0
    )
    fill: float = key(
        "fraction of the frame's smaller side the pattern spans in the views in air",
        check=Between(0.1, 1.0),
        default=0.6,
    )
    max_rms_px: float = key(
        "calibration.toml's max_rms_px", unit="px", check=Between(0, 100, "(]"), default=0.5
    )

    def __post_init__(self):
        check_keys(self, "calibration.")


def calibration_views_from_dict(table, where: str = "calibration") -> CalibrationViews:
    """Build and validate a :class:`CalibrationViews` from a parsed ``[calibration]`` table."""

    return build(
        CalibrationViews,
        table,
        where,
        nested={"target": lambda v, w: build(Target, v, w), "cameras": camera_tables(WorldTarget)},
    )
