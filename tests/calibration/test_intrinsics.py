"""Intrinsics from rendered chessboard views against the camera that drew them (conftest).

Tolerances are the issue's: focal length within 0.1 %, principal point within 0.5 px,
held-out reprojection RMS within 1.2× the training RMS; and each parameter within 4σ of
its reported uncertainty (a 1-in-16 000 miss for a Gaussian error: the σ's are honest).
"""

import cv2
import numpy as np
import pytest

from sedtrack.calibration import intrinsics, targets
from sedtrack.scenes.optics import Optics

TRAIN = 16


@pytest.fixture(scope="module")
def views(wall_folder):
    folder, camera = wall_folder
    images = targets.read_images(folder, "side/intrinsics_*.png")
    from tests.calibration.conftest import TARGET

    dets = [targets.detect(image, TARGET, name) for name, image in images]
    return dets, Optics(camera)


@pytest.fixture(scope="module")
def fitted(views):
    dets, _ = views
    return intrinsics.calibrate(dets[:TRAIN], (800, 600))


def test_recovers_the_intrinsics(views, fitted):
    _, truth = views
    K = fitted.K
    assert K[0, 0] == pytest.approx(truth.K[0, 0], rel=1e-3)
    assert K[1, 1] == pytest.approx(truth.K[1, 1], rel=1e-3)
    assert abs(K[0, 2] - truth.K[0, 2]) < 0.5
    assert abs(K[1, 2] - truth.K[1, 2]) < 0.5
    values = np.array([K[0, 0], K[1, 1], K[0, 2], K[1, 2], fitted.dist[0]])
    true = np.array([truth.K[0, 0], truth.K[1, 1], truth.K[0, 2], truth.K[1, 2], -0.12])
    assert np.all(np.abs(values - true) < 4 * fitted.sigma[:5])


def test_the_views_choose_the_distortion_model(fitted):
    """Only k1 drew the views: BIC keeps neither k3 nor the tangential terms (k1 and
    k1k2 are a near tie on these views, BIC −12506.2 against −12507.0), and every term it
    keeps is within 4σ of the truth."""
    assert fitted.model in ("k1", "k1k2")
    true = np.array([-0.12, 0.0, 0.0, 0.0, 0.0])
    assert np.all(np.abs(fitted.dist - true) <= 4 * fitted.sigma[4:])


def test_a_k3_term_enters_where_the_views_support_it(views):
    """Views drawn with a strong r⁶ term (their corners moved by the model, not re-rendered)
    make BIC add k3."""
    dets, truth = views
    k3 = np.array([-0.12, 0.0, 0.0, 0.0, 0.4])
    moved = []
    for d in dets[:TRAIN]:
        r, t, _ = intrinsics.view_pose(d, truth.K, truth.dist)
        img, _ = cv2.projectPoints(d.object_points, r, t, truth.K, k3)
        noise = np.random.default_rng(len(moved)).normal(0, 0.03, img[:, 0, :].shape)
        moved.append(targets.Detection(d.source, img[:, 0, :] + noise, d.object_points, d.ids))
    fit = intrinsics.calibrate(moved, (800, 600))
    assert "k3" in fit.model
    assert abs(fit.dist[4] - 0.4) < 4 * fit.sigma[8]


def test_held_out_views_reproject_as_well(views, fitted):
    dets, _ = views
    held = [intrinsics.view_pose(d, fitted.K, fitted.dist)[2] for d in dets[TRAIN:]]
    assert len(held) == 4
    assert np.sqrt(np.mean(np.square(held))) <= 1.2 * fitted.rms_px
    assert fitted.rms_px < 0.1  # px: 0.032 measured


def test_uncertainties_are_opencvs(views, fitted):
    """The diagonal of our covariance is OpenCV's stdDeviationsIntrinsics (same model)."""
    dets, _ = views
    out = cv2.calibrateCameraExtended(
        [d.object_points.astype(np.float32) for d in dets[:TRAIN]],
        [d.image_points.astype(np.float32) for d in dets[:TRAIN]],
        (800, 600),
        fitted.K.copy(),
        fitted.dist.copy(),
        flags=intrinsics.FLAGS[fitted.model] | cv2.CALIB_USE_INTRINSIC_GUESS,
        criteria=intrinsics.CRITERIA,
    )
    std = out[5].ravel()[:9]
    free = [0, 1, 2, 3, *(4 + k for k in intrinsics.FREE[fitted.model])]
    np.testing.assert_allclose(fitted.sigma[free], std[free], rtol=0.01)


def test_too_few_views_is_an_error(views):
    dets, _ = views
    with pytest.raises(ValueError, match="at least 4 views of the target, got 3"):
        intrinsics.calibrate(dets[:3], (800, 600))


def test_few_views_ask_for_more(views, fitted):
    """16 views leave the focal length to 0.026 % and the principal point to 0.2 px (1σ):
    no advice; 5 of them do not."""
    dets, _ = views
    assert fitted.advice() == []
    few = intrinsics.calibrate(dets[:5], (800, 600))
    assert any("take more views" in text for text in few.advice())
