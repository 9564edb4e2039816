import numpy as np
import pytest

from engine.camera import front, orbit, three_quarter
from engine.skinning import SkinWeights, skin, skin_dense


def test_translation_skinning_known_answer():
    # v' = v + Σ w_k (j_k − j_k,neutral): vertex 0 is 0.25·(1, 0, 0) + 0.75·(0, 2, 0) = (0.25, 1.5, 0)
    idx = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0]])
    w = np.array([[0.25, 0.75, 0, 0], [1.0, 0, 0, 0], [0, 0, 0, 0]])
    weights = SkinWeights(idx, w, 2)
    verts = np.zeros((3, 3))
    offsets = np.array([[1.0, 0, 0], [0, 2.0, 0]])
    expected = [[0.25, 1.5, 0], [0, 2, 0], [0, 0, 0]]  # the unweighted vertex never moves
    np.testing.assert_allclose(skin(verts, weights, offsets), expected)
    np.testing.assert_allclose(skin_dense(verts, weights, offsets), expected)


def test_sparse_and_dense_skinning_agree_and_from_dense_keeps_four():
    rng = np.random.default_rng(1)
    dense = rng.random((500, 9)) ** 4
    weights = SkinWeights.from_dense(dense)
    assert (np.count_nonzero(weights.weights, axis=1) <= 4).all()
    np.testing.assert_allclose(weights.weights.sum(axis=1), 1.0, rtol=1e-6)
    # the four kept are the four largest of each row
    np.testing.assert_array_equal(
        np.sort(weights.indices, axis=1), np.sort(np.argsort(-dense)[:, :4], axis=1)
    )
    verts = rng.standard_normal((500, 3))
    offsets = rng.standard_normal((9, 3))
    np.testing.assert_allclose(
        skin(verts, weights, offsets), skin_dense(verts, weights, offsets), atol=1e-6
    )


def test_bad_skin_weights():
    with pytest.raises(ValueError, match="out of range"):
        SkinWeights(np.full((2, 4), 5), np.ones((2, 4)) / 4, 3)
    with pytest.raises(ValueError, match=r"\(V, 4\)"):
        SkinWeights(np.zeros((2, 3)), np.ones((2, 3)), 3)
    with pytest.raises(ValueError, match="non-negative"):
        SkinWeights(np.zeros((1, 4)), -np.ones((1, 4)), 3)


def test_camera_projects_and_casts_consistent_rays():
    bounds = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])
    for cam in (
        front(bounds, 640, 480),
        three_quarter(bounds, 300, 300),
        orbit((0, 0, 0), 5, 60, -20),
    ):
        pts = np.array([[0.0, 0.0, 0.0], [0.5, -0.3, 0.8], [-0.9, 0.9, -0.2]])
        px = cam.project(pts)[:, :2]
        origins, dirs = cam.rays(px)
        # each point lies on the ray through its own pixel
        to_pt = pts - origins
        along = np.einsum("nc,nc->n", to_pt, dirs)
        np.testing.assert_allclose(origins + dirs * along[:, None], pts, atol=1e-9)
    cam = front(bounds, 640, 480)
    # the front view looks down −z at the centre: the origin projects to the middle pixel,
    # +x to the right and +y up (pixel y smaller)
    c, right, up = cam.project([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0]])[:, :2]
    np.testing.assert_allclose(c, [320, 240], atol=1e-9)
    assert right[0] > c[0] and up[1] < c[1]
    np.testing.assert_allclose(cam.forward, [0, 0, -1], atol=1e-12)
