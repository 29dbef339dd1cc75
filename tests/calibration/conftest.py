"""A calibration folder rendered through a known camera (tests never read data_samples/).

The side camera of the issue's checks: 800 × 600 px, focal length 1000 px, k1 = −0.12,
blur 0.6 px, noise σ 2 grey levels, tilted by 2°, looking through a 5 mm glass wall into
glycerine; 20 views of a 9 × 6 chessboard in air (16 to calibrate, 4 held out) and one of
it lying in the vessel.
"""

import pytest

from sedtrack.files.calibration import Target
from sedtrack.scenes.optics import FlatWall, LensDistortion, Tilt
from sedtrack.scenes.scene import Blur, CameraSpec, Noise
from sedtrack.scenes.targets import CalibrationViews, WorldTarget, write_calibration_folder

N_GLASS, N_LIQ = 1.52, 1.473
F_PX = 1000.0
#: The inner corners span 64 × 40 mm; the world view has the board centred on centre_m.
TARGET = Target("chessboard", (9, 6), 8e-3)
WORLD_ORIGIN = (-32e-3, 0.0, 20e-3)


def side_camera(*extra):
    effects = (
        LensDistortion(k1=-0.12),
        Tilt((2.0, 0.0, 0.0)),
        FlatWall(0.02, 5e-3, N_GLASS, N_LIQ),
        Blur(0.6),
        Noise(2.0),
        *extra,
    )
    return CameraSpec("side", (800, 600), 30.0, F_PX / 0.2, effects=effects, pinhole_distance_m=0.2)


@pytest.fixture(scope="session")
def wall_folder(tmp_path_factory):
    """The rendered calibration folder (module doc) and its camera."""
    spec = CalibrationViews(TARGET, (WorldTarget("side", WORLD_ORIGIN),), views=20)
    camera = side_camera()
    folder = tmp_path_factory.mktemp("calib") / "wall"
    write_calibration_folder(spec, {"side": camera}, folder, seed=5)
    return folder, camera
