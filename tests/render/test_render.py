"""Renderer pixel checks on the EGL offscreen context (DESIGN §7: tests/render)."""

from __future__ import annotations

import numpy as np
import pytest

from engine.camera import three_quarter
from engine.character import PART_ID
from tests.render.conftest import SIZE, changed, posed_joints

BG = (0.85, 0.92, 1.0, 1.0)


def _mask(img, bg=BG):
    ref = np.array([round(c * 255) for c in bg], np.int16)
    return (np.abs(img.astype(np.int16) - ref) > 8).any(axis=2)


def _screen_y(camera, point) -> float:
    return float(camera.project(np.atleast_2d(point))[0, 1])


def test_neutral_render_is_nonempty_centred_and_stable(renderer):
    a = renderer.render(background=BG)
    b = renderer.render(background=BG)
    assert a.shape == (SIZE[1], SIZE[0], 4) and a.dtype == np.uint8
    fg = _mask(a)
    coverage = fg.mean()
    assert 0.15 < coverage < 0.9, coverage
    ys, xs = np.nonzero(fg)
    assert abs(xs.mean() - SIZE[0] / 2) < 0.05 * SIZE[0]
    assert abs(ys.mean() - SIZE[1] / 2) < 0.05 * SIZE[1]
    # the same frame twice: identical pixel statistics (and here, identical pixels)
    assert np.array_equal(a, b)
    # shading has structure: several distinct skin tones (toon bands) plus dark ink
    assert len(np.unique(a[fg][:, :3], axis=0)) > 20
    assert (a[fg][:, :3].max(axis=1) < 80).mean() > 0.005  # outline / pupils / mouth


def test_top_row_first(renderer, face):
    """The brows (model +y) are in the upper half of the image, the mouth in the lower."""
    img = renderer.render(background=BG)
    cam = renderer.front_camera()
    brow = face.rig.region_neutral("brow_L").mean(axis=0)
    mouth = face.rig.region_neutral("mouth_lower").mean(axis=0)
    assert _screen_y(cam, brow) < SIZE[1] / 2 < _screen_y(cam, mouth)
    x, y = cam.project(np.atleast_2d(brow))[0, :2].astype(int)
    # the brow is dark brown where the camera says it is
    assert img[y, x, :3].astype(int).sum() < 450


def test_mouth_pose_changes_pixels_only_below_the_nose(renderer, face):
    cam = renderer.front_camera()
    neutral = renderer.render(background=BG)
    opened = renderer.render(posed_joints(face.rig, "mouth_lower", 0.45), cam, background=BG)
    diff = changed(neutral, opened)
    assert diff.sum() > 100, "opening the mouth must change the picture"
    nose_y = _screen_y(cam, face.semantic_points()["nose_tip"])
    ys, _ = np.nonzero(diff)
    assert ys.min() > nose_y, (ys.min(), nose_y)


def test_brow_pose_changes_pixels_only_above_the_eyes(renderer, face):
    cam = renderer.front_camera()
    neutral = renderer.render(background=BG)
    raised = renderer.render(posed_joints(face.rig, "brow_L", -0.4), cam, background=BG)
    diff = changed(neutral, raised)
    assert diff.sum() > 50
    eyes = face.mesh.vertices[face.parts == PART_ID["eye_white"]]
    eye_top = eyes[eyes[:, 1].argmax()]
    ys, xs = np.nonzero(diff)
    assert ys.max() < _screen_y(cam, eye_top), (ys.max(), _screen_y(cam, eye_top))
    # brow_L is the character's left: the right half of the front view
    assert xs.min() > SIZE[0] / 2 - 2


@pytest.mark.parametrize("mode", ["gpu", "cpu"])
def test_both_skinning_paths_give_the_same_picture(ctx, face, mode):
    from engine.render import Renderer

    joints = posed_joints(face.rig, "mouth_lower", 0.45)
    r = Renderer(ctx, face, size=SIZE, samples=4, skinning=mode)
    try:
        img = r.render(joints, background=BG)
        ref = Renderer(ctx, face, size=SIZE, samples=4, skinning="gpu" if mode == "cpu" else "cpu")
        try:
            other = ref.render(joints, background=BG)
        finally:
            ref.release()
    finally:
        r.release()
    assert changed(img, other, 40).mean() < 0.002


def test_gpu_and_numpy_skinning_agree(renderer, face):
    from engine.skinning import skin_dense

    rng = np.random.default_rng(4)
    size = face.rig.size
    for _ in range(3):
        joints = face.rig.neutral + rng.normal(0, 0.05 * size, face.rig.neutral.shape)
        ref = skin_dense(face.mesh.vertices, face.rig.skin, joints - face.rig.neutral)
        gpu = renderer.gpu_skinned_vertices(joints)
        cpu = renderer.cpu_skinned_vertices(joints)
        moved = np.abs(ref - face.mesh.vertices).max()
        assert moved > 0.01 * size  # the check is not vacuous
        assert np.abs(gpu - ref).max() < 1e-4 * size
        assert np.abs(cpu - ref).max() < 1e-4 * size


def test_pick_returns_the_region_under_a_known_point(renderer, face):
    cam = renderer.front_camera()
    renderer.render(background=BG)
    for region in ("brow_L", "brow_R", "mouth_upper"):
        joint = face.rig.region_joints[region][1]
        target = face.rig.neutral[joint]
        px, py = cam.project(np.atleast_2d(target))[0, :2]
        hit = renderer.pick(cam, px, py)
        assert hit is not None
        assert hit.region == region
        assert 0 <= hit.triangle < len(face.mesh.faces)
        assert np.linalg.norm(hit.point - target) < 0.06 * face.rig.size
    assert renderer.pick(cam, 2, 2) is None  # the background corner


def test_pick_follows_the_posed_mesh(renderer, face):
    """Pulled far down, the lower lip covers pixels that were chin before."""
    cam = renderer.front_camera()
    joints = posed_joints(face.rig, "mouth_lower", 0.9)
    lip = joints[face.rig.region_joints["mouth_lower"][1]]
    px, py = cam.project(np.atleast_2d(lip))[0, :2]
    renderer.render(joints, cam, background=BG)
    posed_hit = renderer.pick(cam, px, py)
    neutral_hit = renderer.pick(cam, px, py, joints=face.rig.neutral)
    assert posed_hit is not None and neutral_hit is not None
    assert posed_hit.region == "mouth_lower"
    assert posed_hit.point[1] < face.rig.neutral[face.rig.region_joints["mouth_lower"][1], 1]


def test_highlight_tints_that_region(renderer, face):
    cam = renderer.front_camera()
    plain = renderer.render(background=BG)
    lit = renderer.render(None, cam, highlight="mouth_lower", background=BG)
    diff = changed(plain, lit, 10)
    assert diff.sum() > 30
    ys, xs = np.nonzero(diff)
    centre = cam.project(face.rig.region_neutral("mouth_lower"))[:, :2].mean(axis=0)
    assert np.abs(np.median(xs) - centre[0]) < 0.06 * SIZE[0]
    assert np.abs(np.median(ys) - centre[1]) < 0.08 * SIZE[1]
    # the tint is warm: more red+green, less blue than before
    before, after = plain[diff].astype(int), lit[diff].astype(int)
    assert (after[:, 2] - before[:, 2]).mean() < 0
    nose_y = _screen_y(cam, face.semantic_points()["nose_tip"])
    assert ys.min() > nose_y  # the brows do not light up


def test_transparent_background_and_straight_alpha(ctx, face, renderer):
    from engine.render import Renderer

    img = renderer.render(background=(0, 0, 0, 0))
    assert img[0, 0, 3] == 0 and img[-1, -1, 3] == 0
    assert ((img[..., 3] == 0) | (img[..., 3] == 255)).all()  # ink lines cover the edges
    fine = Renderer(ctx, face, size=SIZE, samples=4, supersample=2)
    try:
        soft = fine.render(background=(0, 0, 0, 0))
        opaque = fine.render(background=BG)
    finally:
        fine.release()
    alpha = soft[..., 3]
    assert (alpha == 255).mean() > 0.15
    edge = (alpha > 0) & (alpha < 255)
    assert edge.sum() > 200, "supersampling gives soft edges"
    assert (alpha[_mask(opaque)] > 0).mean() > 0.97  # the same face, now on nothing
    # straight alpha: the soft outer edge keeps the ink's colour (about the opaque render's
    # colour there) instead of being darkened towards black by its coverage
    outer = edge & (alpha < 128)
    assert outer.sum() > 50
    ink = soft[outer][:, :3].astype(int).mean()
    premultiplied = (soft[outer][:, :3].astype(int) * alpha[outer, None] // 255).mean()
    assert ink > 1.5 * premultiplied


def test_three_quarter_view_and_resize(renderer, face):
    renderer.resize(200, 120)
    try:
        img = renderer.render(None, three_quarter(renderer.bounds, 200, 120), background=BG)
        assert img.shape == (120, 200, 4)
        ys, xs = np.nonzero(_mask(img))
        assert len(xs) > 1000
    finally:
        renderer.resize(*SIZE)
    assert renderer.render(background=BG).shape == (SIZE[1], SIZE[0], 4)


def test_thumbnail(renderer):
    thumb = renderer.thumbnail(None, size=(64, 48), background=BG)
    assert thumb.shape == (48, 64, 4)
    assert _mask(thumb).mean() > 0.15


def test_set_character_switches_mesh(ctx, face):
    from engine.render import Renderer
    from engine.render.synthetic import synthetic_face

    small = synthetic_face(subdivisions=3)
    r = Renderer(ctx, face, size=SIZE)
    try:
        a = r.render(background=BG)
        r.set_character(small)
        b = r.render(background=BG)
        assert r.character is small
        assert changed(a, b).any()  # the coarse head has a different silhouette
        r.set_character(face)
        assert np.array_equal(r.render(background=BG), a)
    finally:
        r.release()


def test_bad_joints_shape_is_a_clear_error(renderer):
    with pytest.raises(ValueError, match="joints must have shape"):
        renderer.render(np.zeros((3, 3)))


def test_broken_meshes_are_refused_with_a_message(ctx, face):
    import dataclasses

    import trimesh

    from engine.render import Renderer

    verts = np.array(face.mesh.vertices)
    verts[5] = np.nan
    broken = dataclasses.replace(face, mesh=trimesh.Trimesh(verts, face.mesh.faces, process=False))
    with pytest.raises(ValueError, match="1 mesh vertices are not finite"):
        Renderer(ctx, broken, size=(32, 32))
    parts = np.array(face.parts)
    parts[0] = 99
    with pytest.raises(ValueError, match="part ids"):
        Renderer(ctx, dataclasses.replace(face, parts=parts), size=(32, 32))


@pytest.mark.parametrize(
    ("samples", "supersample", "bg"), [(0, 1, BG), (4, 1, BG), (4, 2, (0, 0, 0, 0))]
)
def test_incremental_frames_equal_full_redraws(ctx, face, samples, supersample, bg):
    """While a stroke is drawn only joints change: the renderer redraws just the rectangle
    they can touch, and every frame must still be exactly the full redraw."""
    from engine.render import Renderer

    kw = dict(size=SIZE, samples=samples, supersample=supersample)
    fast = Renderer(ctx, face, incremental=True, **kw)
    full = Renderer(ctx, face, incremental=False, **kw)
    try:
        cam = fast.front_camera()
        frames = [None]
        frames += [posed_joints(face.rig, "mouth_lower", dy) for dy in (0.1, 0.3, 0.6, 0.2)]
        frames += [posed_joints(face.rig, "brow_R", dy) for dy in (-0.3, -0.6)]
        frames += [None, posed_joints(face.rig, "jaw", 0.5)]
        redrawn = 0
        for joints in frames:
            a = fast.render(joints, cam, background=bg)
            b = full.render(joints, cam, background=bg)
            assert np.array_equal(a, b)
            redrawn += fast._targets[("main",)].state is not None
        assert redrawn == len(frames)
        # a different camera or highlight is a full redraw, also identical
        for highlight in (None, "brow_L"):
            a = fast.render(frames[3], three_quarter(fast.bounds, *SIZE), highlight, BG)
            b = full.render(frames[3], three_quarter(full.bounds, *SIZE), highlight, BG)
            assert np.array_equal(a, b)
    finally:
        fast.release()
        full.release()


def test_incremental_redraw_is_smaller_than_the_frame(renderer, face):
    cam = renderer.front_camera()
    renderer.render(None, cam, background=BG)
    moved = np.zeros(len(face.rig.joints), bool)
    moved[face.rig.region_joints["mouth_lower"]] = True
    offsets = posed_joints(face.rig, "mouth_lower", 0.3) - face.rig.neutral
    rect = renderer._dirty_rect(moved, np.zeros_like(offsets), offsets, cam, SIZE)
    assert rect[2] * rect[3] < 0.25 * SIZE[0] * SIZE[1]
    # and it lies in the lower half of the picture (flipped target: y grows downwards)
    assert rect[1] > SIZE[1] * 0.5
