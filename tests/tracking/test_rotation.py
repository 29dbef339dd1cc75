"""Marker angles (issue 6: rotation RMS <= 0.5 degrees) and their unwrapping."""

import numpy as np
import pytest

from sedtrack.tracking.locate import locate
from sedtrack.tracking.rotation import marker_angle, unwrap_angles
from tests.tracking.frames import Disc, draw


def _wrap(deg, period):
    return (deg + period / 2) % period - period / 2


@pytest.mark.parametrize("kind, period", [("stripe", 180.0), ("dot", 360.0)])
def test_marker_angle_rms_touching_discs_with_noise(rng, kind, period):
    errs = []
    for k in range(16):
        a1, a2 = rng.uniform(0, period), rng.uniform(0, period)
        x, y = 90 + rng.random(), 80 + rng.random()
        discs = [Disc(x, y, 30, 200, kind, a1), Disc(x + 60.5, y + 0.4, 30, 200, kind, a2)]
        frame = draw((170, 230), discs, 40, 5.0, k)
        df = locate(frame, 30.0).sort_values("x")
        for (_, row), a in zip(df.iterrows(), (a1, a2), strict=True):
            m = marker_angle(frame, row.x, row.y, row.r, row.level, kind, noise=5.0)
            errs.append(_wrap(np.degrees(m) - a, period))
    assert np.sqrt(np.mean(np.square(errs))) <= 0.5


def test_no_marker_gives_nan():
    frame = draw((100, 100), [Disc(50.2, 50.1, 30)], 40, 5.0)
    assert np.isnan(marker_angle(frame, 50.2, 50.1, 30.0, 200.0, "stripe", noise=5.0))
    with pytest.raises(ValueError, match="kind"):
        marker_angle(frame, 50.2, 50.1, 30.0, 200.0, "square")


def test_unwrap_resolves_the_stripe_ambiguity_by_continuity():
    true = np.arange(0.0, 400.0, 7.0)  # degrees, more than two half-turns
    seen = np.radians(true % 180.0)  # what a stripe shows
    seen[5] = np.nan
    got = np.degrees(unwrap_angles(seen, "stripe"))
    assert np.isnan(got[5])
    np.testing.assert_allclose(np.delete(got, 5), np.delete(true, 5), atol=1e-9)
    back = np.degrees(unwrap_angles(np.radians((-true) % 180.0), "stripe"))
    np.testing.assert_allclose(back, -true, atol=1e-9)


def test_unwrap_dot_and_all_nan():
    true = np.linspace(0, 720, 50)
    got = np.degrees(unwrap_angles(np.angle(np.exp(1j * np.radians(true))), "dot"))
    np.testing.assert_allclose(got, true, atol=1e-9)
    assert np.isnan(unwrap_angles([np.nan, np.nan])).all()
