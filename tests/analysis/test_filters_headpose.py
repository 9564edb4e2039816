"""One Euro smoothing and head pose."""

import numpy as np
import pytest

from analysis.filters import OneEuroFilter
from analysis.headpose import head_pose, project_model
from analysis.layouts import SEMANTIC_INDEX


def test_one_euro_reduces_jitter_of_a_still_signal():
    rng = np.random.default_rng(1)
    f = OneEuroFilter(min_cutoff=1.0, beta=0.0)
    noisy = 5.0 + rng.normal(0, 0.1, size=(300, 3))
    out = np.array([f(x, i / 30) for i, x in enumerate(noisy)])
    assert out[50:].std() < 0.35 * noisy[50:].std()
    assert np.abs(out[50:].mean() - 5.0) < 0.02


def test_one_euro_follows_a_fast_move_with_beta():
    def lag(beta):
        f = OneEuroFilter(min_cutoff=1.0, beta=beta)
        out = [f(np.array([0.0 if i < 10 else 1.0]), i / 30)[0] for i in range(16)]
        return 1.0 - out[-1]

    assert lag(5.0) < 0.5 * lag(0.0)
    assert lag(5.0) < 0.1


def test_one_euro_first_value_and_repeated_time():
    f = OneEuroFilter()
    np.testing.assert_array_equal(f(np.array([2.0, 3.0]), 0.0), [2.0, 3.0])
    v = f(np.array([4.0, 5.0]), 0.1)
    np.testing.assert_array_equal(f(np.array([100.0, 100.0]), 0.1), v)
    f.reset()
    np.testing.assert_array_equal(f(np.array([7.0]), 0.0), [7.0])
    with pytest.raises(ValueError):
        OneEuroFilter(min_cutoff=0)


@pytest.mark.parametrize("angles", [(0, 0, 0), (20, 0, 0), (-15, 10, 0), (5, -12, 8), (30, 5, -20)])
def test_head_pose_recovers_a_projected_generic_face(angles):
    uv, idx = project_model(*angles, 640, 480)
    pts = np.zeros((len(SEMANTIC_INDEX), 2))
    pts[idx] = uv
    pose = head_pose(pts, 640, 480)
    np.testing.assert_allclose((pose.yaw, pose.pitch, pose.roll), angles, atol=0.5)


def test_head_pose_signs_read_naturally():
    uv, idx = project_model(20, 0, 0, 640, 480)
    nose, eyes = uv[idx.index(SEMANTIC_INDEX["nose_tip"])], uv[:4].mean(axis=0)
    assert nose[0] > eyes[0]  # yaw > 0: the face turns toward the image's right
    uv, idx = project_model(0, 0, 15, 640, 480)
    right_of_image = uv[idx.index(SEMANTIC_INDEX["eye_outer_L"])]
    left_of_image = uv[idx.index(SEMANTIC_INDEX["eye_outer_R"])]
    assert right_of_image[1] > left_of_image[1]  # roll > 0: clockwise on screen
