"""Parts-aware auto weights (engine/weights.py) on meshes small enough to check by hand."""

import numpy as np

from engine.character import PART_ID, PARTS
from engine.weights import mouth_line, one_ring_centres, respect_parts


def test_one_ring_centre_is_the_mean_of_the_neighbours():
    # a square split into two triangles: 0-1-2 and 0-2-3; vertex 0 neighbours 1, 2, 3
    v = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [5, 5, 5]])
    f = np.array([[0, 1, 2], [0, 2, 3]])
    c = one_ring_centres(v, f)
    np.testing.assert_allclose(c[0], (v[1] + v[2] + v[3]) / 3)
    np.testing.assert_allclose(c[1], (v[0] + v[2]) / 2)
    np.testing.assert_allclose(c[4], v[4])  # no neighbours: itself


def test_static_parts_get_no_weights_and_rigid_pieces_move_as_one():
    # two separate tongue triangles, one pupil triangle, one skin triangle
    parts = np.array([PART_ID[p] for p in ["tongue"] * 6 + ["pupil"] * 3 + ["skin"] * 3], np.int32)
    faces = np.arange(12).reshape(4, 3)
    dense = np.random.default_rng(0).uniform(0, 0.25, (12, 4))
    before = dense.copy()
    respect_parts(dense, parts, faces, PARTS)
    assert np.all(dense[6:9] == 0.0)  # the pupil is static
    np.testing.assert_array_equal(dense[9:], before[9:])  # skin untouched
    for piece in (slice(0, 3), slice(3, 6)):  # each tongue piece: its own mean row
        np.testing.assert_allclose(dense[piece], np.tile(before[piece].mean(axis=0), (3, 1)))
    assert not np.allclose(dense[0], dense[3])


def test_the_mouth_line_runs_halfway_between_the_interior_rims():
    # lips vertices on an upper row (y = 0.1) and a lower row (y = -0.1); the interior's rim
    # copies them (same positions) and has a point deep inside that touches nothing
    xs = np.linspace(-1.0, 1.0, 9)
    upper = np.column_stack([xs, np.full(9, 0.1), np.zeros(9)])
    lower = np.column_stack([xs, np.full(9, -0.1), np.zeros(9)])
    v = np.concatenate([upper, lower, upper, lower, [[0.0, 0.0, -0.5]]])
    parts = np.array([PART_ID["lips"]] * 18 + [PART_ID["mouth_interior"]] * 19, np.int32)
    line = mouth_line(v, parts, PART_ID["mouth_interior"], bins=4)
    assert line is not None and len(line) == 4
    np.testing.assert_allclose(line[:, 1], 0.0, atol=1e-12)
    assert np.all(np.diff(line[:, 0]) > 0)
    assert mouth_line(v, np.full(len(v), PART_ID["skin"]), PART_ID["mouth_interior"]) is None
