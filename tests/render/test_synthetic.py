"""The benchmark meshes: subdividing a character keeps its parts, weights and look."""

from __future__ import annotations

import numpy as np

from engine.render.synthetic import scaled_character, synthetic_face
from tests.render.conftest import posed_joints


def test_scaled_character_hits_the_target_and_keeps_skinning():
    face = synthetic_face(subdivisions=3)
    big = scaled_character(face, 20_000)
    assert 20_000 <= len(big.mesh.faces) < 20_003
    v0 = len(face.mesh.vertices)
    assert np.array_equal(big.mesh.vertices[:v0], face.mesh.vertices)  # old vertices kept
    assert np.array_equal(big.parts[:v0], face.parts)
    # the old vertices skin exactly as before; new midpoints skin like their edge's average
    joints = posed_joints(face.rig, "mouth_lower", 0.5)
    assert np.allclose(big.posed_vertices(joints)[:v0], face.posed_vertices(joints), atol=1e-6)
    rows = np.asarray(big.rig.skin.matrix.sum(axis=1)).ravel()
    assert rows.max() <= 1.0 + 1e-5
    assert big.rig.skin.weights.shape == (len(big.mesh.vertices), 4)
    assert big.extra["scaled_from"] == len(face.mesh.faces)
    # a face split in four covers the same area
    assert np.isclose(big.mesh.area, face.mesh.area, rtol=1e-9)
    assert scaled_character(face, 10) is face  # already big enough


def test_scaled_character_keeps_neighbouring_triangles_together():
    """Children take their parent's place in the index order (llvmpipe's vertex cost)."""
    face = synthetic_face(subdivisions=2)
    big = scaled_character(face, 4 * len(face.mesh.faces))
    f = big.mesh.faces
    shared = [len(set(f[i]) & set(f[i + 1])) for i in range(0, len(f) - 1)]
    assert np.mean(np.array(shared) > 0) > 0.7
