"""engine/weights.py: envelopes, partitions, region masks, the 4-influence cut."""

import numpy as np

from engine.weights import Group, group_weights, mouth_lowerness, top_influences


def test_envelope_and_partition():
    joints = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    v = np.array([[0.0, 0, 0], [0.5, 0, 0], [1.0, 0.0, 0], [0.5, 0.3, 0], [0.5, 2.0, 0]])
    g = Group("g", (0, 1), ((0, 1),), core=0.1, radius=1.0, spread=0.3)
    w = group_weights(v, joints, [g])
    sums = w.sum(axis=1)
    np.testing.assert_allclose(sums[:3], 1.0)  # on the chain: full envelope
    assert 0 < sums[3] < 1  # between core and radius: partial
    assert sums[4] == 0  # beyond the radius: the static head
    assert w[0, 0] > 0.99 and w[2, 1] > 0.99  # at a joint: that joint
    np.testing.assert_allclose(w[1], [0.5, 0.5])  # halfway: shared


def test_allow_mask_removes_joints_and_renormalizes():
    joints = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    v = np.array([[0.5, 0, 0]])
    g = Group("g", (0, 1), ((0, 1),), 0.1, 1.0, 0.3)
    w = group_weights(v, joints, [g], allow=np.array([[0.0, 1.0]]))
    np.testing.assert_allclose(w, [[0.0, 1.0]])
    w = group_weights(v, joints, [g], allow=np.zeros((1, 2)))
    np.testing.assert_allclose(w, 0.0)


def test_groups_add_and_rows_are_capped_at_one():
    joints = np.array([[0.0, 0, 0], [0.1, 0, 0]])
    v = np.array([[0.05, 0, 0]])
    a = Group("a", (0,), ((0,),), 0.2, 0.5, 0.1)
    b = Group("b", (1,), ((1,),), 0.2, 0.5, 0.1)
    w = group_weights(v, joints, [a, b])
    np.testing.assert_allclose(w.sum(), 1.0)
    np.testing.assert_allclose(w, [[0.5, 0.5]])


def test_top_influences_keeps_four_and_the_row_sum():
    dense = np.array([[0.3, 0.2, 0.1, 0.05, 0.05, 0.1], [0.0] * 6])
    sw = top_influences(dense)
    assert sw.indices.shape == (2, 4)
    np.testing.assert_allclose(sw.weights.sum(axis=1), [0.8, 0.0], atol=1e-6)
    assert set(sw.indices[0]) == {0, 1, 2, 5}


def test_mouth_lowerness_splits_at_the_line():
    cr, cl = np.array([-0.3, -0.5, 0]), np.array([0.3, -0.5, 0])
    v = np.array([[0, -0.45, 0], [0, -0.55, 0], [0.1, -0.499, 0], [0.1, -0.501, 0], [0.8, -0.5, 0]])
    low = mouth_lowerness(v, cr, cl, soft=0.1)
    assert low[0] == 0 and low[1] == 1
    assert low[2] < 0.5 < low[3]
    assert 0.3 < low[4] < 0.7  # far beyond a corner: soft
    mid = mouth_lowerness(np.array([[0, -0.45, 0]]), cr, cl, 0.1, middle=np.array([0, -0.4, 0]))
    assert mid[0] == 1  # a lower middle point bends the line
