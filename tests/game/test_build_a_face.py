import numpy as np
import pygame
import pytest

from engine.pose import Pose
from game import input as gi
from tests.game.helpers import DT, canvas_stroke_points, drag, line, tap, tap_button


def _box(scene, region, pad=30):
    """Pixel box (x0, y0, x1, y1) around a region's neutral joints in the avatar image."""
    p = scene.view.camera.project(scene.editor.rig.region_neutral(region))
    x0, y0 = p[:, :2].min(axis=0) - pad
    x1, y1 = p[:, :2].max(axis=0) + pad
    return int(x0), int(y0), int(x1), int(y1)


def _diff(a, b, box):
    x0, y0, x1, y1 = box
    return float(np.abs(a[y0:y1, x0:x1, :3].astype(int) - b[y0:y1, x0:x1, :3].astype(int)).mean())


def test_stroke_on_the_mouth_canvas_changes_the_mouth_pixels(face):
    app, scene = face
    before = scene.view.image(scene.editor.joints)
    # the lower lip pulled down opens the mouth onto its dark interior
    drag(app, canvas_stroke_points(scene, "mouth_lower", "smile"))
    assert "mouth_lower" in scene.editor.pose.curves
    after = scene.view.image(scene.editor.joints)
    mouth = _diff(before, after, _box(scene, "mouth_lower"))
    brow = _diff(before, after, _box(scene, "brow_R", pad=8))
    assert mouth > 2.0, mouth
    assert brow < mouth / 4, (brow, mouth)
    assert app.event_log.count("curve_created") == 1 and app.event_log.count("stroke") == 1


def test_the_region_follows_the_stroke_before_pointer_up(face):
    app, scene = face
    pts = canvas_stroke_points(scene, "mouth_upper", "frown")
    drag(app, pts[:14], release=False)
    assert scene.hot == "mouth_upper" and scene.glow_region() == "mouth_upper"
    assert "mouth_upper" not in scene.editor.pose.curves  # not committed yet
    rows = scene.editor.rig.region_joints["mouth_upper"]
    moved = np.abs(scene.editor.joints[rows] - scene.editor.rig.neutral[rows]).max()
    assert moved > 1e-3
    for p in pts[14:]:
        app.step(DT, [gi.mouse_move(*p)])
    app.step(DT, [gi.mouse_up(*pts[-1])])
    assert "mouth_upper" in scene.editor.pose.curves and scene.hot is None


def test_dragging_an_edit_point_changes_the_pose(face):
    app, scene = face
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    curve = scene.editor.pose.curves["mouth_upper"]
    canvas = scene.editor.rig.region("mouth_upper").canvas
    pts = scene.panel.canvas_points_px(canvas, curve.points)
    x, y = pts[2]
    joints_before = scene.editor.joints.copy()
    drag(app, line((x, y), (x, y + 40), 8))
    new = scene.editor.pose.curves["mouth_upper"]
    assert new.points[2, 1] > curve.points[2, 1] + 0.2
    np.testing.assert_allclose(np.delete(new.points, 2, axis=0), np.delete(curve.points, 2, axis=0))
    assert not np.allclose(scene.editor.joints, joints_before)
    assert app.event_log.count("curve_modified") == 1
    assert app.event_log.count("curve_created") == 1  # editing is not a new stroke


def test_eraser_undo_redo_reset_keep_state_consistent(face):
    app, scene = face
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    drag(app, canvas_stroke_points(scene, "brow_L", "raise"))
    assert set(scene.editor.pose.curves) == {"mouth_upper", "brow_L"}
    tap_button(app, scene, "eraser")
    assert scene.eraser
    cr = scene.panel.canvas_px(scene.editor.rig.region("brow_L").canvas)
    tap(app, *cr.center)
    assert set(scene.editor.pose.curves) == {"mouth_upper"}
    tap_button(app, scene, "eraser")
    tap_button(app, scene, "undo")
    assert set(scene.editor.pose.curves) == {"mouth_upper", "brow_L"}
    tap_button(app, scene, "redo")
    assert set(scene.editor.pose.curves) == {"mouth_upper"}
    assert not scene.find_button("redo").enabled
    tap_button(app, scene, "reset")
    assert not scene.editor.pose.curves
    np.testing.assert_allclose(scene.editor.joints, scene.editor.rig.neutral)
    tap_button(app, scene, "undo")
    assert set(scene.editor.pose.curves) == {"mouth_upper"}
    kinds = app.event_log.kinds()
    for k in ("curve_deleted", "undo", "redo", "pose_reset"):
        assert k in kinds


def test_preset_loads_editable_curves(face):
    app, scene = face
    tap_button(app, scene, "preset_joy")
    preset = app.provider.preset("joy")
    assert scene.editor.pose.same(preset.named(scene.editor.pose.name))
    assert app.event_log.events[-1]["kind"] == "preset_used"
    # its curve shows edit points that can be dragged
    curve = scene.editor.pose.curves["mouth_upper"]
    canvas = scene.editor.rig.region("mouth_upper").canvas
    x, y = scene.panel.canvas_points_px(canvas, curve.points)[0]
    drag(app, line((x, y), (x, y - 30), 6))
    assert scene.editor.pose.curves["mouth_upper"].points[0, 1] < curve.points[0, 1] - 0.1


def test_character_switch_keeps_the_pose(face):
    app, scene = face
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    pose = scene.editor.pose
    joints_a = scene.editor.joints.copy()
    tap_button(app, scene, "character")
    assert scene.chooser_open
    tap_button(app, scene, "switch_twin")
    assert scene.character.id == "twin" and scene.view.character.id == "twin"
    assert scene.editor.pose is pose
    # the same synthetic geometry: the retargeted pose solves to the same joints
    np.testing.assert_allclose(scene.editor.joints, joints_a, atol=1e-9)
    assert app.event_log.events[-1]["kind"] == "character_changed"
    tap_button(app, scene, "undo")  # history survives the switch
    assert not scene.editor.pose.curves


def test_exaggeration_slider_changes_the_regions_d(face):
    app, scene = face
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    assert scene.selected == "mouth_upper" and scene.slider.enabled
    joints = scene.editor.joints.copy()
    r = scene.slider.rect
    drag(app, line((r.centerx, r.bottom - r.w // 2), (r.centerx, r.top), 8))
    assert scene.editor.pose.d_factor("mouth_upper") > 2.5
    rows = scene.editor.rig.region_joints["mouth_upper"]
    assert np.abs(scene.editor.joints[rows] - joints[rows]).max() > 1e-3
    assert app.event_log.count("d_changed") == 1  # one entry per drag, not per move


def test_second_finger_never_corrupts_the_first_stroke(face):
    app, scene = face
    pts = canvas_stroke_points(scene, "mouth_upper", "smile")
    other = canvas_stroke_points(scene, "brow_R", "raise")
    size = app.size
    app.step(DT, [gi.finger(gi.DOWN, 1, *pts[0], size)])
    app.step(DT, [gi.finger(gi.DOWN, 2, *other[0], size)])
    for i in range(1, len(pts)):
        evs = [gi.finger(gi.MOVE, 1, *pts[i], size)]
        if i < len(other):
            evs.append(gi.finger(gi.MOVE, 2, *other[i], size))
        app.step(DT, evs)
    app.step(DT, [gi.finger(gi.UP, 2, *other[-1], size)])
    app.step(DT, [gi.finger(gi.UP, 1, *pts[-1], size)])
    # the mouth curve is exactly the one-finger stroke's curve
    alone = face_alone_curve(app, pts)
    np.testing.assert_allclose(scene.editor.pose.curves["mouth_upper"].points, alone.points)
    assert "brow_R" not in scene.editor.pose.curves


def face_alone_curve(app, pts):
    """The curve one finger alone draws along ``pts`` (same pixel → panel mapping)."""
    from engine.sketch import canvas_curve
    from engine.stroke import Stroke

    scene = app.top
    samples = [scene.panel.to_panel(x, y) for x, y in pts]
    return canvas_curve(scene.editor.rig, "mouth_upper", Stroke.from_points(np.array(samples)))


def test_draw_on_face_makes_a_mesh_curve(face):
    app, scene = face
    tap_button(app, scene, "draw_on_face")
    assert scene.face_mode
    cam = scene.view.camera
    p = cam.project(scene.editor.rig.region_neutral("mouth_upper"))[:, :2]
    ar = scene.avatar_rect
    pts = [(ar.x + x, ar.y + y - 6) for x, y in np.linspace(p[0], p[-1], 12)]
    drag(app, pts)
    curve = scene.editor.pose.curves.get("mouth_upper")
    assert curve is not None and curve.kind == "mesh"
    assert app.event_log.events[-1]["kind"] == "curve_created"


def test_stroke_leaving_the_face_uses_a_billboard(face):
    app, scene = face
    tap_button(app, scene, "draw_on_face")
    cam = scene.view.camera
    ar = scene.avatar_rect
    p = cam.project(scene.editor.rig.region_neutral("brow_L"))[:, :2]
    start = (ar.x + p[1][0], ar.y + p[1][1])
    pts = line(start, (ar.right - 20, ar.y + 20), 14)  # ends off the head
    drag(app, pts)
    curve = scene.editor.pose.curves.get("brow_L")
    assert curve is not None and curve.kind == "billboard"


def test_orbit_is_gentle_clamped_and_springs_back(face):
    """120 px of drag turns the head a little (it used to be ~60°), a long drag stops at the
    limits, two fingers tilt it, and on release it springs back to the front."""
    from game.avatar_view import PITCH_LIMIT, YAW_LIMIT

    app, scene = face
    ar = scene.avatar_rect
    c = ar.center
    drag(app, line(c, (c[0] + 120, c[1]), 6), button=3, release=False)
    assert 4 < abs(scene.view.yaw) < 20, scene.view.yaw
    for k in range(1, 30):  # on and on, far past the panel
        app.step(DT, [gi.mouse_move(c[0] + 120 + 60 * k, c[1], buttons=(1, 0, 0))])
    assert YAW_LIMIT * 0.9 < abs(scene.view.yaw) <= YAW_LIMIT
    app.step(DT, [gi.mouse_up(c[0] + 1800, c[1], button=3)])
    for _ in range(40):  # two thirds of a second
        app.step(DT, [])
    assert scene.view.is_front and scene.view.yaw == 0.0
    size = app.size
    app.step(
        DT,
        [
            gi.finger(gi.DOWN, 1, c[0] - 50, c[1], size),
            gi.finger(gi.DOWN, 2, c[0] + 50, c[1], size),
        ],
    )
    for k in range(1, 8):
        app.step(
            DT,
            [
                gi.finger(gi.MOVE, 1, c[0] - 50, c[1] + 30 * k, size),
                gi.finger(gi.MOVE, 2, c[0] + 50, c[1] + 30 * k, size),
            ],
        )
    assert 3 < abs(scene.view.pitch) <= PITCH_LIMIT and not scene.editor.pose.curves
    app.step(
        DT,
        [
            gi.finger(gi.UP, 1, c[0] - 50, c[1] + 210, size),
            gi.finger(gi.UP, 2, c[0] + 50, c[1] + 210, size),
        ],
    )
    for _ in range(40):
        app.step(DT, [])
    assert scene.view.is_front


def test_every_tap_is_logged(face):
    app, scene = face
    n = app.event_log.count("tap")
    tap(app, 5, 400)
    tap_button(app, scene, "eraser")
    assert app.event_log.count("tap") == n + 2


def test_pose_is_empty_on_entry(face):
    _app, scene = face
    assert scene.editor.pose.same(Pose())


def test_a_face_curve_can_be_edited_on_the_panel(face):
    app, scene = face
    tap_button(app, scene, "draw_on_face")
    cam = scene.view.camera
    p = cam.project(scene.editor.rig.region_neutral("mouth_upper"))[:, :2]
    ar = scene.avatar_rect
    drag(app, [(ar.x + x, ar.y + y - 6) for x, y in np.linspace(p[0], p[-1], 12)])
    assert scene.editor.pose.curves["mouth_upper"].kind != "canvas"
    before = scene.editor.canvas_points("mouth_upper")
    canvas = scene.editor.rig.region("mouth_upper").canvas
    x, y = scene.panel.canvas_points_px(canvas, before)[2]
    drag(app, line((x, y), (x, y + 30), 6))
    after = scene.editor.pose.curves["mouth_upper"]
    assert after.kind == "canvas" and after.points[2, 1] > before[2, 1] + 0.1
    np.testing.assert_allclose(after.points[[0, 1, 3, 4]], before[[0, 1, 3, 4]], atol=1e-9)


def test_without_gl_the_simple_preview_still_plays(make_app):
    from game.scenes.build_a_face import BuildAFaceScene

    app = make_app(gl="none")
    scene = app.push(BuildAFaceScene(app))
    assert scene.view.backend == "software"
    before = scene.view.image(scene.editor.joints)
    drag(app, canvas_stroke_points(scene, "mouth_lower", "smile"))
    after = scene.view.image(scene.editor.joints)
    assert _diff(before, after, _box(scene, "mouth_lower")) > 1.0
    assert before[..., 3].max() == 255  # something was drawn


def test_mode_select_lists_only_modes_that_exist(make_app):
    from game.scenes.mode_select import ModeSelectScene

    class NoCharacters:
        def list(self):
            return []

    app = make_app(provider=NoCharacters())
    scene = app.push(ModeSelectScene(app))
    names = [getattr(w, "name", "") for w in scene.ui.widgets]
    assert "mode_build" not in names and "back" in names


def test_back_and_in_again_keeps_the_face_and_timeline(face):
    from game.scenes.build_a_face import BuildAFaceScene

    app, scene = face
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    tap_button(app, scene, "save_pose")
    pose = scene.editor.pose
    tap_button(app, scene, "back")
    assert app.top is not scene
    again = app.push(BuildAFaceScene(app))
    assert again.editor.pose is pose and len(again.keys) == 1
    tap_button(app, again, "undo")  # the history came along
    assert not again.editor.pose.curves
    app.go_attract()  # the kiosk's idle reset forgets it
    fresh = BuildAFaceScene(app)
    assert not fresh.editor.pose.curves and not fresh.keys


def test_eyes_stay_inside_the_head_at_every_allowed_angle(face):
    """At the orbit's corners (and the front) every eye vertex seen by the game's camera lies
    inside the outline of the head's skin: the far eye never pokes out of the face."""
    from scipy.spatial import Delaunay

    import content
    from engine.character import PARTS
    from game.avatar_view import PITCH_LIMIT, YAW_LIMIT

    app, scene = face
    view = scene.view
    eye_parts = [PARTS.index(p) for p in ("eye_white", "iris", "pupil", "highlight")]
    for cid in content.shipped_ids():
        c = content.load_character(cid)
        view.set_character(c)
        v = np.asarray(c.mesh.vertices)
        eyes = np.isin(c.parts, eye_parts)
        skin = c.parts == PARTS.index("skin")
        for yaw in (-YAW_LIMIT, 0.0, YAW_LIMIT):
            for pitch in (-PITCH_LIMIT, 0.0, PITCH_LIMIT):
                view.yaw, view.pitch = yaw, pitch
                p = view.camera.project(v)[:, :2]
                hull = Delaunay(p[skin][::3])
                outside = hull.find_simplex(p[eyes]) < 0
                assert not outside.any(), (cid, yaw, pitch, int(outside.sum()))
    view.yaw, view.pitch = 0.0, 0.0


# --- stroke intent: a scripted "novice" stroke set -----------------------------------------


@pytest.fixture
def leo(make_app):
    """Build-a-Face with the real shipped characters (Leo first)."""
    from game.app import CharacterProvider
    from game.scenes.build_a_face import BuildAFaceScene

    app = make_app(provider=CharacterProvider())
    app.state["character"] = "boy"
    scene = app.push(BuildAFaceScene(app))
    app.step(1 / 60)
    assert scene.editor.character.id == "boy"
    return app, scene


def _u(rect, top, bottom, n=24, x0=0.06, x1=0.94):
    """A U across ``rect`` (pygame.Rect): from ``top`` (fraction of its height) at both ends
    down to ``bottom`` in the middle; fractions may pass the rect's edges."""
    pts = []
    for i in range(n):
        u = i / (n - 1)
        bend = (2 * u - 1) ** 2
        pts.append(
            (
                rect.x + rect.w * (x0 + (x1 - x0) * u),
                rect.y + rect.h * (bottom + (top - bottom) * bend),
            )
        )
    return pts


def _semantic(scene):
    return scene.editor.character.semantic_points(scene.editor.joints)


def _opening(s):
    return float(s["lip_inner_top"][1] - s["lip_inner_bottom"][1])


def _corner_lift(s):
    """How much higher the mouth corners are than the lips' middle (a smile > 0)."""
    mid = (s["lip_inner_top"][1] + s["lip_inner_bottom"][1]) / 2
    return float((s["mouth_corner_R"][1] + s["mouth_corner_L"][1]) / 2 - mid)


def _canvas(scene, region):
    return scene.panel.canvas_px(scene.editor.rig.region(region).canvas)


def test_novice_big_u_across_both_lips_is_a_smile(leo):
    app, scene = leo
    s0 = _semantic(scene)
    up, lo = _canvas(scene, "mouth_upper"), _canvas(scene, "mouth_lower")
    # from the top corners of the upper lip's canvas down through the lower lip's and back
    span = (lo.bottom - up.top) / up.h
    drag(app, _u(up, 0.15, span * 0.85))
    s1 = _semantic(scene)
    assert set(scene.editor.pose.curves) == {"mouth_upper"}
    assert _corner_lift(s1) > _corner_lift(s0) + 0.03  # the corners go up: a smile
    assert _opening(s1) >= -1e-6  # and the lips never cross


def test_novice_careful_lower_lip_u_is_a_clear_smile(leo):
    """A careful U drawn inside the lower lip's canvas only (not touching its edges), as a
    novice does, is a clear open smile: the shared mouth corners follow the U's bend (they go
    up about as far as with a smile drawn on the upper lip; before engine/mouth.py they stayed
    and the mouth only half-opened), the lower lip goes down, the mouth opens in proportion to
    how deep the U is drawn (d is symmetric, eq. 3.3) and the lips never cross."""
    app, scene = leo
    s0 = _semantic(scene)
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    upper_smile = _corner_lift(_semantic(scene)) - _corner_lift(s0)  # 0.065 on Leo
    tap_button(app, scene, "reset")
    lo = _canvas(scene, "mouth_lower")
    drag(app, _u(lo, 0.25, 0.8, x0=0.12, x1=0.88))
    assert set(scene.editor.pose.curves) == {"mouth_lower"}
    s1 = _semantic(scene)
    careful = _opening(s1)
    lift = _corner_lift(s1) - _corner_lift(s0)  # 0.051 on Leo (0.018 before)
    assert lift > 0.04 and lift > 0.6 * upper_smile, (lift, upper_smile)
    for side in "RL":  # the corners themselves go up
        assert s1[f"mouth_corner_{side}"][1] > s0[f"mouth_corner_{side}"][1] + 0.01, side
    assert s1["lip_inner_bottom"][1] < s0["lip_inner_bottom"][1] - 0.03
    tap_button(app, scene, "reset")
    drag(app, _u(lo, 0.1, 1.0, x0=0.02, x1=0.98))
    full = _opening(_semantic(scene))  # 0.090 on Leo
    assert careful > 0.04 and careful > 0.5 * full, (careful, full)  # 0.053


def test_novice_frown_and_raised_brows(leo):
    app, scene = leo
    s0 = _semantic(scene)
    drag(app, canvas_stroke_points(scene, "mouth_upper", "frown"))
    s1 = _semantic(scene)
    assert _corner_lift(s1) < _corner_lift(s0) - 0.02
    for side in "RL":
        drag(app, canvas_stroke_points(scene, f"brow_{side}", "raise"))
    s2 = _semantic(scene)
    for side in "RL":
        for k in ("inner", "mid", "outer"):
            assert s2[f"brow_{k}_{side}"][1] > s0[f"brow_{k}_{side}"][1] + 0.02, (side, k)


def test_novice_redo_near_an_edit_point_is_a_new_stroke(leo):
    """A child redrawing the mouth starts right next to an old edit point: the new stroke
    replaces the curve; the point is not grabbed (no garbled mouth)."""
    app, scene = leo
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    smile = _corner_lift(_semantic(scene))
    points = scene.panel.point_spots(scene.editor.rig, scene.editor.pose)["mouth_upper"]
    frown = canvas_stroke_points(scene, "mouth_upper", "frown")
    # start 20 px beside the first edit point (inside the old 34 px grab circle)
    start = (points[0][0] + 20, points[0][1])
    drag(app, [start, *frown])
    assert app.event_log.count("curve_created") == 2
    assert app.event_log.count("curve_modified") == 0
    assert _corner_lift(_semantic(scene)) < smile - 0.03


def test_a_held_touch_grabs_and_the_point_follows_the_finger(leo):
    app, scene = leo
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    before = scene.editor.pose.curves["mouth_upper"].points.copy()
    x, y = scene.panel.point_spots(scene.editor.rig, scene.editor.pose)["mouth_upper"][2]
    # 24 px above the dot (off it, inside the hold radius), held still, then 30 px down
    app.step(DT, [gi.mouse_down(x, y - 24)])
    for _ in range(int(0.4 / DT)):
        app.step(DT, [])
    for k in range(1, 7):
        app.step(DT, [gi.mouse_move(x, y - 24 + 5 * k, buttons=(1, 0, 0))])
    app.step(DT, [gi.mouse_up(x, y + 6)])
    after = scene.editor.pose.curves["mouth_upper"].points
    assert app.event_log.count("curve_modified") == 1, np.round(after - before, 3)
    assert np.abs(np.delete(after - before, 2, axis=0)).max() < 1e-9, np.round(after - before, 3)
    h = _canvas(scene, "mouth_upper").h
    # moved down by the finger's 30 px (no jump to where the finger is)
    assert after[2, 1] - before[2, 1] == pytest.approx(min(30 / h, 1.25 - before[2, 1]), abs=0.02)
    assert after[2, 0] == pytest.approx(before[2, 0], abs=0.02)


def test_dragging_a_middle_point_down_moves_it_down_even_between_canvases(leo):
    """The old bug: grabbing the lower lip's point from the upper lip's canvas and moving the
    finger down made the point jump up (absolute positions, clipped to the other canvas)."""
    app, scene = leo
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    drag(app, canvas_stroke_points(scene, "mouth_lower", "smile"))
    spots = scene.panel.point_spots(scene.editor.rig, scene.editor.pose)
    for region in ("mouth_upper", "mouth_lower"):
        before = scene.editor.pose.curves[region].points.copy()
        x, y = spots[region][len(before) // 2]
        drag(app, line((x, y), (x, y + 24), 8))
        after = scene.editor.pose.curves[region].points
        assert after[len(before) // 2, 1] > before[len(before) // 2, 1] + 0.1, region
        spots = scene.panel.point_spots(scene.editor.rig, scene.editor.pose)


def test_stacked_preset_points_are_fanned_out_and_each_can_be_grabbed(leo):
    from game.widgets.sketch_panel import FAN_GAP

    app, scene = leo
    for name in ("joy", "surprise", "disgust"):
        scene.editor.load_preset(name, __import__("content").load_preset(name))
        spots = np.vstack(
            list(scene.panel.point_spots(scene.editor.rig, scene.editor.pose).values())
        )
        d = np.hypot(*(spots[:, None] - spots[None]).transpose(2, 0, 1))
        d[np.eye(len(d), dtype=bool)] = np.inf
        assert d.min() >= FAN_GAP - 0.5, (name, d.min())
    for region, pts in scene.panel.point_spots(scene.editor.rig, scene.editor.pose).items():
        for i, (x, y) in enumerate(pts):
            hit = scene.pointers.edit_point_at(x, y)
            assert hit is not None and hit[:2] == (region, i), (region, i, hit)


def test_strokes_far_outside_the_window_stay_on_the_canvas(leo):
    """Issue 13 #10: pointer positions far outside the window never reach the stroke."""
    app, scene = leo
    r = _canvas(scene, "mouth_upper")
    pts = [(r.x + 10, r.centery), (r.centerx, r.centery + 90000), (r.right - 10, r.centery)]
    pts += [(-50000, -80000), (r.right - 5, r.centery)]
    drag(app, pts)
    curve = scene.editor.pose.curves["mouth_upper"]
    assert np.all(curve.points >= -0.25 - 1e-9) and np.all(curve.points <= 1.25 + 1e-9)
    assert np.isfinite(scene.editor.joints).all()
    assert np.abs(scene.editor.joints - scene.editor.rig.neutral).max() < 1.0  # head: 2 units


# --- session hygiene ----------------------------------------------------------------------


@pytest.fixture
def session_app(tmp_path, monkeypatch):
    """An App with real storage (SQLite), the therapist area installed and the shipped
    characters (the scorer measures them)."""
    from game.app import THERAPIST_AREA, App, CharacterProvider
    from game.eventlog import MemoryEventLog
    from game.scenes.therapist import install
    from game.storage import open_storage

    monkeypatch.setenv("BUILDAFACE_DATA_DIR", str(tmp_path / "data"))
    monkeypatch.delenv("BUILDAFACE_DB_URL", raising=False)
    app = App(
        (1280, 720),
        data_dir=tmp_path / "data",
        event_log=MemoryEventLog(),
        provider=CharacterProvider(),
        gl="none",
    )
    storage = open_storage(data_dir=tmp_path / "data")
    install(app, storage)
    yield app
    THERAPIST_AREA.clear()
    app.close()
    storage.close()


def test_ending_a_session_leaves_nothing_of_the_child_in_memory(tmp_path, monkeypatch):
    """A child plays Build-a-Face (a face, a timeline), goes back to the menus, the therapist
    ends the session: no scene under the grown-ups' area and no kept state holds the face or
    the timeline; Build-a-Face opens neutral and empty; so does a child switch."""
    from game.app import THERAPIST_AREA, App
    from game.eventlog import MemoryEventLog
    from game.scenes.build_a_face import BuildAFaceScene
    from game.scenes.therapist import install
    from game.storage import open_storage
    from game.storage.models import SessionConfig
    from game.storage.session import SessionRunner
    from tests.game.synthetic import SyntheticProvider

    monkeypatch.setenv("BUILDAFACE_DATA_DIR", str(tmp_path / "data"))
    monkeypatch.delenv("BUILDAFACE_DB_URL", raising=False)
    app = App(
        (1280, 720),
        data_dir=tmp_path / "data",
        event_log=MemoryEventLog(),
        provider=SyntheticProvider(subdivisions=2),
        gl="none",
    )
    storage = open_storage(data_dir=tmp_path / "data")
    try:
        install(app, storage)
        db = app.storage
        child = db.create_child("Ana", now=app.wall_clock())
        app.state["therapist_session"] = SessionRunner.start(
            db, child, SessionConfig(), app.event_log, app.wall_clock
        )
        app.go_start()
        scene = app.push(BuildAFaceScene(app))
        app.step(DT)
        drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
        tap_button(app, scene, "save_pose")
        assert scene.keys and scene.editor.pose.curves
        scene.back()  # to the menus: the face waits for the child
        assert "face" in app.state
        again = app.push(BuildAFaceScene(app))
        assert again.keys and again.editor.pose.curves  # (still there for the same child)
        app.open_therapist_area()
        home = app.top
        home.end_session()
        assert "face" not in app.state
        held = [s for s in app.scenes[:-1] if isinstance(s, BuildAFaceScene)]
        assert not held, "a scene under the grown-ups' area still holds the child's face"
        app.pop()  # the therapist closes the area: a fresh start screen
        assert app.top.name == "start"
        fresh = app.push(BuildAFaceScene(app))
        assert not fresh.keys and not fresh.editor.pose.curves
        np.testing.assert_allclose(fresh.editor.joints, fresh.editor.rig.neutral)
    finally:
        THERAPIST_AREA.clear()
        app.close()
        storage.close()


def test_mimic_starts_from_a_fresh_neutral_face(face):
    """Mimic is Build-a-Face over a photo: it must not open with the last Build-a-Face pose,
    nor overwrite the face Build-a-Face keeps."""
    from game.camera.photo import Photo
    from game.scenes.build_a_face import BuildAFaceScene
    from game.scenes.mimic import MimicScene

    app, scene = face
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    scene.back()
    kept = app.state["face"]["history"].pose
    img = np.full((240, 320, 3), 128, np.uint8)
    mimic = app.push(MimicScene(app, Photo(img, False, "sample")))
    app.step(DT)
    assert not mimic.editor.pose.curves
    np.testing.assert_allclose(mimic.editor.joints, mimic.editor.rig.neutral)
    mimic.back()
    assert app.state["face"]["history"].pose is kept
    assert app.push(BuildAFaceScene(app)).editor.pose.curves  # Build-a-Face's face is intact


def test_a_gentle_signal_when_the_planned_session_length_is_over(face):
    """A clock badge glows at the top of the screen (pixels change there, nothing else) and a
    soft note plays once, when the session's planned length has run out; play goes on."""
    from types import SimpleNamespace

    app, scene = face
    left = [60.0]
    runner = SimpleNamespace(
        ended=False,
        time_left=lambda: left[0],
        session=SimpleNamespace(id=7),
        config=SimpleNamespace(length_min=15.0),
        attempt=None,
        end_attempt=lambda **kw: None,
        begin_attempt=lambda *a, **kw: None,
    )
    app.state["therapist_session"] = runner
    app.step(DT)
    before = pygame.surfarray.array3d(app.screen).copy()
    assert app.event_log.count("session_time_over") == 0
    left[0] = -1.0
    app.step(DT)
    app.step(DT)
    after = pygame.surfarray.array3d(app.screen)
    changed = np.argwhere(np.abs(after.astype(int) - before.astype(int)).sum(axis=2) > 30)
    w, h = app.size
    assert len(changed) > 200
    assert changed[:, 1].max() < h * 0.16  # at the top
    # on no control: the top centre holds the preset faces, so it finds a free spot
    buttons = [b.rect for b in scene.ui.widgets if getattr(b, "visible", True) and b.rect.w]
    covered = [r for r in buttons if any(r.collidepoint(int(x), int(y)) for x, y in changed)]
    assert not covered, covered
    assert app.event_log.count("session_time_over") == 1  # once, not every frame
    assert app.sounds.played.count("soft") == 1
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))  # the game goes on
    assert "mouth_upper" in scene.editor.pose.curves
    app.state.pop("therapist_session")


def test_saved_poses_carry_their_emotion_presets_are_presets_sliders_modify(session_app):
    """Item 5: each saved Build-a-Face pose records the emotion it was built for (the nearest
    preset by the scorer, marked as estimated, with that score), a preset tap saved as it is
    counts as a preset (not a 2 s "created" pose), a slider change counts as a modification;
    the report then shows Build-a-Face per emotion."""
    from game import reports
    from game.scenes.build_a_face import BuildAFaceScene
    from game.storage.models import SessionConfig
    from game.storage.session import SessionRunner

    app = session_app
    db = app.storage
    clock = [1_765_000_000.0]
    app.wall_clock = lambda: clock[0]
    child = db.create_child("Rita", now=clock[0])
    runner = SessionRunner.start(db, child, SessionConfig(), app.event_log, lambda: clock[0])
    app.state["therapist_session"] = runner
    scene = app.push(BuildAFaceScene(app))
    app.step(DT)
    # 1. a preset tap, saved as it is
    tap_button(app, scene, "preset_joy")
    clock[0] += 2.3
    tap_button(app, scene, "save_pose")
    # 2. a pose the child makes from an empty face: a big smile, then the exaggeration slider
    tap_button(app, scene, "reset")
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    drag(app, canvas_stroke_points(scene, "mouth_lower", "smile"))
    scene.editor.set_d("mouth_upper", 1.6)
    clock[0] += 95.0
    tap_button(app, scene, "save_pose")
    runner.end()
    a1, a2, *_ = db.attempts(session_id=runner.session.id)
    assert a1.target_pose == "preset:joy" and a1.emotion == "happy"
    assert a2.target_pose.startswith("nearest:") and a2.emotion is not None
    assert a2.best_score is not None and 0 <= a2.best_score <= 100
    assert a2.curves_created == 2 and a2.curves_modified >= 1  # the slider counted
    progress = reports.child_progress(db, child.id)
    assert a2.emotion in progress.scores_per_emotion()  # Build-a-Face appears per emotion
    [(_, t)] = progress.time_to_pose()
    assert t == pytest.approx(95.0, abs=1.0)  # the preset's 2.3 s is not a created pose
    ids = [e[0] for e in progress.effort_per_pose()]
    assert a2.id in ids and a1.id not in ids  # (the abandoned third pose is listed too)
    assert progress.modified_per_pose() == [(1, a2.curves_modified)]


def test_report_curves_chart_has_integer_ticks_and_the_seed_reference():
    from game import reports

    def row(i, session, modified, target=""):
        return reports.AttemptRow(
            "Rita",
            session,
            "",
            i,
            "build",
            "happy",
            target,
            "",
            60.0,
            "done",
            True,
            100.0 + 10 * i,
            50.0,
            1,
            modified,
            0,
            3,
        )

    rows = (row(1, 1, 1), row(2, 1, 2), row(3, 2, 0), row(4, 2, 1, "preset:joy"))
    progress = reports.Progress("Rita", ((1, ""), (2, "")), rows)
    assert progress.modified_per_pose() == [(1, 1.5), (2, 0.0)]  # the preset is not a pose
    fig = reports.render_figure(progress)
    curves = fig.axes[2]
    ticks = [t for t in curves.get_yticks() if curves.get_ylim()[0] <= t <= curves.get_ylim()[1]]
    assert ticks and all(float(t).is_integer() for t in ticks), ticks
    time_ax = fig.axes[1]
    levels = sorted(round(line.get_ydata()[0], 1) for line in time_ax.get_lines()[1:3])
    assert levels == [round(reports.SEED_EXPERT_S, 1), round(reports.SEED_NOVICE_S, 1)]


def test_report_exports_name_the_child_by_id_never_by_name(session_app):
    from game.scenes.therapist_report import ReportScene

    app = session_app
    child = app.storage.create_child("Beatriz Sousa", now=app.wall_clock())
    report = app.push(ReportScene(app, child.id))
    for kind in ("png", "pdf", "csv"):
        report.export(kind)
    names = [p.name for p in report.exported]
    assert len(names) == 3 and all(n.startswith(f"child-{child.id}-report-") for n in names)
    assert not any("Beatriz" in n or "Sousa" in n for n in names), names
