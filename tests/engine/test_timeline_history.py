import numpy as np
import pytest

from engine.history import History
from engine.pose import Pose, RegionCurve
from engine.solve import neutral_curve, solve
from engine.timeline import Keyframe, Timeline, blend, catmull_rom_weights


def raised(rig, region, dy):
    curve = neutral_curve(rig, region)
    return RegionCurve("canvas", curve.joint_count, curve.points + [0.0, dy])


def test_linear_and_cosine_interpolate_edit_points(rig):
    a = Pose().with_curve("brow", raised(rig, "brow", 0.0))
    b = Pose().with_curve("brow", raised(rig, "brow", -0.4))
    lin = Timeline((Keyframe(a, 0.0, "linear"), Keyframe(b, 2.0)))
    # at t = 0.5 of 2 s, u = 0.25 → points = a + 0.25·(b − a): dy = −0.1
    np.testing.assert_allclose(
        lin.sample(0.5, rig).curves["brow"].points, a.curves["brow"].points + [0, -0.1]
    )
    cos = Timeline((Keyframe(a, 0.0, "cosine"), Keyframe(b, 2.0)))
    # cosine ease: w = (1 − cos(π·0.25))/2 = 0.1464466 → dy = −0.0585786
    np.testing.assert_allclose(
        cos.sample(0.5, rig).curves["brow"].points,
        a.curves["brow"].points + [0, -0.4 * (1 - np.cos(np.pi / 4)) / 2],
    )
    # clamped outside, wrapped when looping
    assert lin.sample(-3, rig).same(a) and lin.sample(9, rig).same(b)
    looped = Timeline(lin.keys, loop=True)
    assert looped.sample(2.5, rig).same(lin.sample(0.5, rig), 1e-12)


def test_catmull_rom_weights_and_missing_regions(rig):
    np.testing.assert_allclose(catmull_rom_weights(0.0), [0, 1, 0, 0])
    np.testing.assert_allclose(catmull_rom_weights(1.0), [0, 0, 1, 0])
    # u = 0.5: 0.5·(−0.125 + 0.5 − 0.5, 0.375 − 1.25 + 2, −0.375 + 1 + 0.5, 0.125 − 0.25)
    np.testing.assert_allclose(catmull_rom_weights(0.5), [-0.0625, 0.5625, 0.5625, -0.0625])
    assert catmull_rom_weights(0.3).sum() == pytest.approx(1.0)
    # a region in one pose only blends from its neutral curve: halfway = half the raise
    b = Pose().with_curve("brow", raised(rig, "brow", -0.4))
    half = blend(rig, Pose(), b, 0.5)
    np.testing.assert_allclose(
        half.curves["brow"].points, neutral_curve(rig, "brow").points + [0, -0.2], atol=1e-12
    )


def test_blending_curves_of_different_kinds_stays_on_the_surface(rig):
    a = Pose().with_curve("mouth", neutral_curve(rig, "mouth", "canvas"))
    b = Pose().with_curve("mouth", neutral_curve(rig, "mouth", "mesh"))
    mid = blend(rig, a, b, 0.5)
    assert mid.curves["mouth"].kind == "mesh"
    np.testing.assert_allclose(solve(rig, mid), rig.neutral, atol=1e-6)


def test_undo_redo_over_pose_edits(rig):
    h = History()
    p1 = h.pose.with_curve("brow", raised(rig, "brow", -0.2))
    h = h.apply("curve_set", p1, "brow")
    p2 = p1.with_curve("brow", p1.curves["brow"].moved(1, [0.5, 0.1]))
    h = h.apply("point_moved", p2, "brow")
    p3 = p2.with_d("brow", 2.0)
    h = h.apply("d_changed", p3, "brow")
    p4 = p3.without_curve("brow")
    h = h.apply("curve_deleted", p4, "brow")
    assert h.pose is p4 and h.can_undo and not h.can_redo
    h = h.undo().undo()
    assert h.pose is p2 and h.can_redo
    h = h.redo()
    assert h.pose is p3
    h2 = h.apply("curve_set", Pose(), None)  # a new edit clears the redo list
    assert not h2.can_redo and h2.undo().pose is p3
    assert History().undo().pose.curves == {} and History().redo().done == ()
    with pytest.raises(ValueError, match="edit kind"):
        h.apply("explode", Pose())
    bounded = History(limit=3)
    for i in range(10):
        bounded = bounded.apply("d_changed", Pose().with_d("brow", 1 + i / 10), "brow")
    assert len(bounded.done) == 3
