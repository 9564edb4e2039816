"""Properties of the method, checked with hypothesis on the synthetic rig."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from engine import surface
from engine.pose import Pose, parse_pose
from engine.sketch import curve_from_canvas_points
from engine.solve import neutral_curve, solve
from engine.stroke import Stroke, canonical_order
from engine.timeline import Keyframe, Timeline

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

coord = st.floats(min_value=-0.2, max_value=1.2, allow_nan=False)
strokes = st.lists(st.tuples(coord, coord), min_size=2, max_size=40).map(np.array)


def stroke_pose(rig, data):
    pose = Pose()
    for region in rig.regions:
        pts = data.draw(strokes, label=region.name)
        pose = pose.with_curve(region.name, curve_from_canvas_points(len(region.joints), pts))
        factor = data.draw(st.floats(0.2, 3.0), label=f"d {region.name}")
        pose = pose.with_d(region.name, factor)
    return pose


@SETTINGS
@given(data=st.data())
def test_after_the_z_stage_every_joint_is_on_the_surface(rig, data):
    joints = solve(rig, stroke_pose(rig, data))
    _closest, _tri = surface.closest_points(rig.surface, joints)
    dist = np.linalg.norm(_closest - joints, axis=1)
    assert np.all(np.isfinite(joints))
    assert dist.max() < 1e-6 * rig.size


def test_the_canvas_image_of_the_neutral_joints_gives_back_the_neutral_joints(rig):
    pose = Pose()
    for region in rig.regions:
        curve = neutral_curve(rig, region.name)
        # drawn as a stroke through those points (the raw samples are the edit points)
        stroke = Stroke.from_points(curve.points)
        redrawn = curve_from_canvas_points(len(region.joints), stroke.xy)
        np.testing.assert_allclose(redrawn.points, curve.points)
        pose = pose.with_curve(region.name, redrawn)
    np.testing.assert_allclose(solve(rig, pose), rig.neutral, atol=1e-9 * rig.size)


@SETTINGS
@given(pts=strokes, joints=st.sampled_from([1, 2, 3, 5]))
def test_reversing_a_stroke_changes_nothing(pts, joints):
    a = curve_from_canvas_points(joints, pts)
    b = curve_from_canvas_points(joints, pts[::-1])
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(canonical_order(pts), canonical_order(pts[::-1]))


@SETTINGS
@given(data=st.data())
def test_save_load_solve_is_identical(rig, data, tmp_path_factory):
    pose = stroke_pose(rig, data)
    path = tmp_path_factory.mktemp("p") / "pose.json"
    from engine.pose import load_pose, save_pose

    save_pose(path, pose)
    back = load_pose(path)
    assert back.same(pose, tol=1e-9)
    np.testing.assert_allclose(solve(rig, back), solve(rig, pose), atol=1e-8 * rig.size)
    assert parse_pose(path.read_text()).same(back)


@SETTINGS
@given(data=st.data())
def test_timeline_at_a_keyframe_time_returns_that_keyframe(rig, data):
    count = data.draw(st.integers(2, 4))
    poses = [stroke_pose(rig, data) for _ in range(count)]
    eases = [data.draw(st.sampled_from(["linear", "cosine", "catmull-rom"])) for _ in poses]
    timeline = Timeline.from_durations(poses, [1.0] * count, eases)
    for key in timeline.keys:
        got = timeline.sample(key.time, rig)
        np.testing.assert_allclose(solve(rig, got), solve(rig, key.pose), atol=1e-9)
    assert isinstance(timeline.keys[0], Keyframe)
