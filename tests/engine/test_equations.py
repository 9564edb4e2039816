"""Known-answer tests for the thesis' equations, the arithmetic worked out in comments."""

import numpy as np
import pytest
import trimesh

from engine import surface
from engine.camera import front
from engine.canvas import Rect, box_map, canvas_to_model_xy, deformation_space, model_xy_to_canvas
from engine.curve import (
    Curve,
    edit_point_indices,
    edit_points,
    joint_edit_point_indices,
    joint_edit_points,
)
from engine.pose import Pose
from engine.sketch import Billboard, billboard_curve, canvas_curve, mesh_stroke
from engine.solve import neutral_curve, region_space, solve
from engine.stroke import Stroke


# --- eq. 3.1 -------------------------------------------------------------------------------
def test_eq_3_1_nine_samples_five_joints():
    # ep_i = S(i·(n−1)/(t−1)) with n = 9, t = 5: i·8/4 = 0, 2, 4, 6, 8
    assert edit_point_indices(9, 5).tolist() == [0, 2, 4, 6, 8]
    samples = np.arange(18, dtype=float).reshape(9, 2)
    assert edit_points(samples, 5)[:, 0].tolist() == [0.0, 4.0, 8.0, 12.0, 16.0]


def test_eq_3_1_rounds_to_nearest_sample():
    # n = 10, t = 4: i·9/3 = 0, 3, 6, 9 (exact); n = 8, t = 3: i·7/2 = 0, 3.5 → 4, 7
    assert edit_point_indices(10, 4).tolist() == [0, 3, 6, 9]
    assert edit_point_indices(8, 3).tolist() == [0, 4, 7]


def test_eq_3_1_one_joint_uses_the_middle_sample():
    # t = 1 still gets 3 edit points: i·8/2 = 0, 4, 8; the joint takes the middle one: sample 4
    samples = np.column_stack([np.arange(9.0), np.zeros(9)])
    eps = edit_points(samples, 1)
    assert eps[:, 0].tolist() == [0.0, 4.0, 8.0]
    assert joint_edit_points(eps, 1)[:, 0].tolist() == [4.0]


def test_eq_3_1_two_joints_use_first_and_middle():
    # t = 2: 3 edit points at samples 0, 4, 8; the joints take the first and the middle: 0 and 4
    samples = np.column_stack([np.arange(9.0), np.zeros(9)])
    assert joint_edit_point_indices(2).tolist() == [0, 1]
    assert joint_edit_points(edit_points(samples, 2), 2)[:, 0].tolist() == [0.0, 4.0]


def test_curve_interpolates_its_edit_points_with_three_points():
    pts = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    curve = Curve(pts)  # scipy's default end conditions fail with 3 points; natural works
    np.testing.assert_allclose(curve(curve.knots), pts, atol=1e-12)
    assert len(curve.knots) == 3  # a knot at every edit point
    assert curve.sample(50).shape == (50, 2)
    moved = curve.moved(1, [1.0, 2.0])
    np.testing.assert_allclose(moved(moved.knots)[1], [1.0, 2.0], atol=1e-12)
    assert curve.points[1].tolist() == [1.0, 1.0]  # the original is unchanged


def test_curve_through_five_points_and_duplicates():
    pts = np.array([[0, 0], [1, 2], [2, 2.5], [3, 2], [4, 0.0]])
    curve = Curve(pts)
    np.testing.assert_allclose(curve(curve.knots), pts, atol=1e-9)
    same = Curve(np.array([[0, 0], [0, 0], [1, 1.0]]))  # coincident edit points stay finite
    assert np.all(np.isfinite(same.sample(10)))


# --- eq. 3.3 -------------------------------------------------------------------------------
def test_eq_3_3_deformation_space():
    # r0 = (0, 0, 0), r1 = (1, 2, 0.5); d = 0.1 → b0 = r0 − d, b1 = r1 + d
    b0, b1 = deformation_space(np.array([[0, 0, 0], [1, 2, 0.5], [0.5, 1, 0.2]]), 0.1)
    np.testing.assert_allclose(b0, [-0.1, -0.1, -0.1])
    np.testing.assert_allclose(b1, [1.1, 2.1, 0.6])
    with pytest.raises(ValueError, match="positive"):
        deformation_space(np.zeros((2, 3)), 0.0)


# --- eqs. 3.4–3.5 --------------------------------------------------------------------------
def test_eq_3_4_canvas_to_model_with_y_flip():
    # canvas c0 = (0, 0), c1 = (100, 50); B: b0 = (−1, 0), b1 = (1, 2)
    # a = (b1 − b0)/(c1 − c0) = (2/100, 2/50) = (0.02, 0.04); f = b1 − c1·a = (1 − 2, 2 − 2) = (−1, 0)
    # ep = (25, 10): screen y down, so y' = c0.y + c1.y − y = 40 → j = (25·0.02 − 1, 40·0.04) = (−0.5, 1.6)
    canvas = Rect(0, 0, 100, 50)
    b0, b1 = np.array([-1.0, 0.0, 0.0]), np.array([1.0, 2.0, 0.0])
    j = canvas_to_model_xy([[25, 10], [0, 0], [100, 50]], canvas, b0, b1)
    np.testing.assert_allclose(j, [[-0.5, 1.6], [-1.0, 2.0], [1.0, 0.0]])
    # and back
    np.testing.assert_allclose(model_xy_to_canvas(j, canvas, b0, b1), [[25, 10], [0, 0], [100, 50]])


def test_box_map_3d_and_flat_axis():
    # C = [0, 2] × [0, 4] × {1} (flat in z); B = [−1, 1] × [0, 1] × [0, 2]
    # x: a = 2/2 = 1, f = 1 − 2 = −1; y: a = 1/4, f = 1 − 1 = 0; z flat: z − 1 + 1 (centres)
    out = box_map([[1.0, 2.0, 1.0], [2.0, 4.0, 1.5]], [0, 0, 1], [2, 4, 1], [-1, 0, 0], [1, 1, 2])
    np.testing.assert_allclose(out, [[0.0, 0.5, 1.0], [1.0, 1.0, 1.5]])


# --- eq. 3.6 -------------------------------------------------------------------------------
def test_eq_3_6_tangent_projection_onto_a_plane():
    # a flat box top at z = 0.5; j1 = (0.2, 0.3, 0.9), n = (0, 0, 1), |n| = 1:
    # p_aux = (0.2, 0.3, 1.9), ray along −n hits z = 0.5 → j2 = (0.2, 0.3, 0.5)
    box = trimesh.creation.box(extents=(2.0, 2.0, 1.0))
    j2 = surface.tangent_project(box, [[0.2, 0.3, 0.9]], [[0.0, 0.0, 1.0]], 1.0)
    np.testing.assert_allclose(j2, [[0.2, 0.3, 0.5]], atol=1e-12)


def test_eq_3_6_keeps_the_hit_nearest_to_j1():
    # inside the box, j1 = (0, 0, −0.4): the ray from p_aux = (0, 0, 0.6) downward crosses the top
    # (z = 0.5, distance 0.9) and the bottom (z = −0.5, distance 0.1): the bottom one is kept
    box = trimesh.creation.box(extents=(2.0, 2.0, 1.0))
    j2 = surface.tangent_project(box, [[0.0, 0.0, -0.4]], [[0.0, 0.0, 1.0]], 1.0)
    np.testing.assert_allclose(j2, [[0.0, 0.0, -0.5]], atol=1e-12)


def test_eq_3_6_nothing_beyond_p_aux_counts():
    # a wide slab (|x|, |y| ≤ 5, |z| ≤ 0.5); j1 = (0, 0, −3) under it, n = (0.6, 0, 0.8),
    # offset 1: p_aux = (0.6, 0, −2.2). The ray p_aux → −n hits nothing; the line through j1
    # meets the bottom at t = 2.5 / 0.8 = 3.125 beyond j1, past p_aux (t = 1), at x = 1.875:
    # that hit must not count, so j2 is the nearest surface point (0, 0, −0.5)
    slab = trimesh.creation.box(extents=(10.0, 10.0, 1.0))
    j2 = surface.tangent_project(slab, [[0.0, 0.0, -3.0]], [[0.6, 0.0, 0.8]], 1.0)
    np.testing.assert_allclose(j2, [[0.0, 0.0, -0.5]], atol=1e-9)
    # with p_aux past the slab (offset 4) the same hit is on the ray: j2 = (1.875, 0, −0.5)
    j2 = surface.tangent_project(slab, [[0.0, 0.0, -3.0]], [[0.6, 0.0, 0.8]], 4.0)
    np.testing.assert_allclose(j2, [[1.875, 0.0, -0.5]], atol=1e-9)


def test_eq_3_6_no_hit_keeps_nearest_surface_point():
    # j1 = (3, 0, 0.2) is beside the box (|x| ≤ 1): the vertical ray misses; nearest point is
    # on the side face x = 1: (1, 0, 0.2)
    box = trimesh.creation.box(extents=(2.0, 2.0, 1.0))
    j2 = surface.tangent_project(box, [[3.0, 0.0, 0.2]], [[0.0, 0.0, 1.0]], 1.0)
    np.testing.assert_allclose(j2, [[1.0, 0.0, 0.2]], atol=1e-9)
    assert np.all(np.isfinite(j2))


def test_solve_canvas_stroke_known_answer(rig):
    # brow: neutral x spans [−0.3, 0.3] (snapped to the mesh), d = 0.08 → b0.x ≈ −0.38, b1.x ≈ 0.38
    # a horizontal stroke across the middle of the canvas: u = 0, 0.5, 1 → x = b0.x, mid, b1.x
    region = rig.region("brow")
    c = region.canvas
    xs = np.linspace(c.x0, c.x1, 9)
    stroke = Stroke.from_points(np.column_stack([xs, np.full(9, (c.y0 + c.y1) / 2)]))
    joints = solve(rig, Pose().with_curve("brow", canvas_curve(rig, "brow", stroke)))
    b0, b1 = region_space(rig, "brow")
    brow = joints[rig.region_joints["brow"]]
    # stage 1 (eq. 3.4): j1 = (b0.x, mid.y), (mid.x, mid.y), (b1.x, mid.y), neutral z
    mid = (b0 + b1) / 2
    neutral = rig.region_neutral("brow")
    j1 = np.column_stack([[b0[0], mid[0], b1[0]], np.full(3, mid[1]), neutral[:, 2]])
    # stage 2 (eq. 3.6): j2 lies on the line j1 + s·n (n the neutral normal) ...
    n = rig.normals[rig.region_joints["brow"]]
    np.testing.assert_allclose(np.cross(brow - j1, n), 0.0, atol=1e-9)
    # ... and on the surface (the unit sphere, tessellated: within 1 %)
    np.testing.assert_allclose(np.linalg.norm(brow, axis=1), 1.0, atol=0.01)
    # untouched regions stay neutral
    others = np.setdiff1d(np.arange(len(rig.joints)), rig.region_joints["brow"])
    np.testing.assert_array_equal(joints[others], rig.neutral[others])


# --- eq. 3.2 -------------------------------------------------------------------------------
def test_eq_3_2_mesh_stroke_picks_region_of_nearest_joint(rig):
    cam = front(rig.surface.bounds, 400, 400)
    mouth = rig.neutral[rig.region_joints["mouth"]]
    # a stroke through the mouth joints, started exactly on mouth_0: dist to mouth_0 is 0
    px = cam.project(mouth)[:, :2]
    region, curve = mesh_stroke(rig, cam, px, Pose())
    assert region == "mouth" and curve.kind == "mesh"
    joints = solve(rig, Pose().with_curve(region, curve))
    # j_i = ep_i: 5 samples on a 5-joint region → each joint back on itself (re-projected)
    np.testing.assert_allclose(joints[rig.region_joints["mouth"]], mouth, atol=1e-6)
    # started on the brow instead → the brow region
    bpx = cam.project(rig.neutral[rig.region_joints["brow"]])[:, :2]
    assert mesh_stroke(rig, cam, bpx, Pose())[0] == "brow"


def test_mesh_stroke_that_leaves_the_face_makes_a_billboard(rig):
    cam = front(rig.surface.bounds, 400, 400)
    start = cam.project(rig.neutral[rig.region_joints["cheek"]][:1])[0, :2]
    px = np.array([start, start + [-60, 0], start + [-200, 0], start + [-260, 0]])
    region, curve = mesh_stroke(rig, cam, px, Pose())
    assert region == "cheek" and curve.kind == "billboard"
    np.testing.assert_allclose(curve.plane_normal, [0, 0, 1], atol=1e-9)
    joints = solve(rig, Pose().with_curve(region, curve))
    assert np.all(np.isfinite(joints))
    assert mesh_stroke(rig, cam, np.array([[1, 1], [5, 5.0]]), Pose()) is None  # off the face


# --- eqs. 3.7–3.8 --------------------------------------------------------------------------
def test_eq_3_7_3_8_billboard_displacement_moves_all_joints(rig):
    # the mouth has a curve (its neutral image); a billboard stroke whose middle edit point is
    # the neutral middle joint + (0, 0, 0.3) gives d = (0, 0, 0.3), added to all 5 joints
    pose = Pose().with_curve("mouth", neutral_curve(rig, "mouth"))
    before = solve(rig, pose)[rig.region_joints["mouth"]]
    b0, b1 = region_space(rig, "mouth")
    board = Billboard(np.zeros(3), np.array([1.0, 0, 0]), b0, b1)  # box = B: identity map
    samples = before + [0.0, 0.0, 0.3]  # 5 samples → edit points = samples
    curve = billboard_curve(rig, "mouth", samples, board, pose)
    after = solve(rig, pose.with_curve("mouth", curve))[rig.region_joints["mouth"]]
    np.testing.assert_allclose(after - before, np.tile([0.0, 0.0, 0.3], (5, 1)), atol=1e-6)
    # a second billboard stroke 0.1 further: displacements accumulate (0.4 in all)
    curve2 = billboard_curve(
        rig, "mouth", samples + [0, 0, 0.1], board, pose.with_curve("mouth", curve)
    )
    after2 = solve(rig, pose.with_curve("mouth", curve2))[rig.region_joints["mouth"]]
    np.testing.assert_allclose(after2 - before, np.tile([0.0, 0.0, 0.4], (5, 1)), atol=1e-6)


def test_first_billboard_stroke_moves_parallel_to_the_plane(rig):
    b0, b1 = region_space(rig, "brow")
    neutral = rig.region_neutral("brow")
    board = Billboard(np.zeros(3), np.array([0.0, 0, 1]), b0, b1)
    target = neutral + [0.0, 0.1, 0.5]  # the z part is out of the plane: dropped
    curve = billboard_curve(rig, "brow", target, board, Pose())
    got = solve(rig, Pose().with_curve("brow", curve))[rig.region_joints["brow"]]
    np.testing.assert_allclose(got, neutral + [0.0, 0.1, 0.0], atol=1e-9)


def test_eq_3_6_a_joint_pulled_deep_inside_comes_back_to_the_front(rig):
    # a stroke with a large d can put j1 well inside the head: j1 = (0, 0.3, 0.4) on the unit
    # sphere (0.5 deep), n = (0, 0, 1). The line j1 + s·n meets the sphere at z = ±sqrt(1 − 0.09)
    # = ±0.9539; the front hit (0.5539 away) is nearer than the back (1.3539): j2 = (0, 0.3, 0.9539)
    # (tessellated sphere: within 1 %). The default offset puts p_aux outside the head.
    j2 = surface.tangent_project(rig.surface, [[0.0, 0.3, 0.4]], [[0.0, 0.0, 1.0]], rig.ray_offset)
    np.testing.assert_allclose(j2, [[0.0, 0.3, np.sqrt(1 - 0.09)]], atol=0.01)
    assert rig.ray_offset == rig.size
