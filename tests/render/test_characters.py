"""The shipped characters through the renderer: every character, front and three-quarter."""

from __future__ import annotations

import numpy as np
import pytest

import content
from engine.pose import Pose
from engine.solve import neutral_curve, solve
from tests.render.conftest import changed, posed_joints

IDS = list(content.shipped_ids())
SIZE = (224, 224)
BG = (0.9, 0.94, 0.98, 1.0)


def test_content_ships_the_four_characters():
    # "no characters" is a failure (every test below would otherwise quietly run on none)
    assert set(IDS) == {"boy", "girl", "cat", "blu"}


@pytest.fixture(scope="module")
def shipped():
    return {i: content.load_character(i) for i in IDS}


@pytest.fixture(scope="module")
def crender(ctx, shipped):
    from engine.render import Renderer

    r = Renderer(ctx, shipped[IDS[0]], size=SIZE, samples=0)
    yield r
    r.release()


def _fg(img):
    ref = np.array([round(c * 255) for c in BG], np.int16)
    return (np.abs(img.astype(np.int16) - ref) > 8).any(axis=2)


def _y(camera, point) -> float:
    return float(camera.project(np.atleast_2d(point))[0, 1])


@pytest.mark.parametrize("cid", IDS)
def test_character_renders_centred_in_both_views(crender, shipped, cid):
    from engine.render import portrait_camera

    crender.set_character(shipped[cid])
    for view in ("front", "three-quarter"):
        cam = portrait_camera(crender.bounds, view, *SIZE, zoom=1.3)
        img = crender.render(None, cam, background=BG)
        fg = _fg(img)
        assert 0.2 < fg.mean() < 0.95, (view, fg.mean())
        ys, xs = np.nonzero(fg)
        assert abs(xs.mean() - SIZE[0] / 2) < 0.1 * SIZE[0]
        assert abs(ys.mean() - SIZE[1] / 2) < 0.1 * SIZE[1]
        assert np.array_equal(img, crender.render(None, cam, background=BG))


@pytest.mark.parametrize("cid", IDS)
def test_mouth_and_brow_poses_change_only_their_part_of_the_face(crender, shipped, cid):
    character = shipped[cid]
    crender.set_character(character)
    cam = crender.front_camera()
    neutral = crender.render(None, cam, background=BG)
    sem = character.semantic_points()
    opened = crender.render(posed_joints(character.rig, "mouth_lower", 0.45), cam, background=BG)
    diff = changed(neutral, opened)
    assert diff.sum() > 30
    assert np.nonzero(diff)[0].min() > _y(cam, sem["nose_tip"])
    raised = posed_joints(character.rig, "brow_L", -0.45)
    diff = changed(neutral, crender.render(raised, cam, background=BG))
    assert diff.sum() > 5  # Mia's fringe covers most of her brows: few pixels, but some
    eye_top = min(_y(cam, sem["eye_top_L"]), _y(cam, sem["eye_top_R"]))
    assert np.nonzero(diff)[0].max() < eye_top


@pytest.mark.parametrize("cid", IDS)
def test_pick_and_highlight_on_a_shipped_character(crender, shipped, cid):
    character = shipped[cid]
    crender.set_character(character)
    cam = crender.front_camera()
    crender.render(None, cam, background=BG)
    rig = character.rig
    for region in ("brow_L", "mouth_lower", "nose"):
        joint = rig.region_joints[region][len(rig.region_joints[region]) // 2]
        px, py = cam.project(np.atleast_2d(rig.neutral[joint]))[0, :2]
        hit = crender.pick(cam, px, py)
        assert hit is not None and hit.region == region, (region, hit)
    plain = crender.render(None, cam, background=BG)
    lit = crender.render(None, cam, highlight="mouth_lower", background=BG)
    ys, _ = np.nonzero(changed(plain, lit, 10))
    assert len(ys) > 20
    assert ys.min() > _y(cam, character.semantic_points()["nose_tip"])


@pytest.mark.parametrize("cid", IDS[:2])
def test_incremental_frames_equal_full_redraws_on_a_character(ctx, shipped, cid):
    from engine.render import Renderer

    character = shipped[cid]
    fast = Renderer(ctx, character, size=SIZE, samples=0, incremental=True)
    full = Renderer(ctx, character, size=SIZE, samples=0, incremental=False)
    try:
        cam = fast.front_camera()
        for region, dy in (
            ("mouth_lower", 0.2),
            ("mouth_lower", 0.6),
            ("lid_L", 0.8),
            ("cheek_R", -0.4),
            ("mouth_upper", -0.3),
        ):
            joints = posed_joints(character.rig, region, dy)
            assert np.array_equal(
                fast.render(joints, cam, background=BG), full.render(joints, cam, background=BG)
            )
    finally:
        fast.release()
        full.release()


def _mouth_specks(img, camera, character) -> int:
    """Small dark blobs (≤ 12 px: a "+" of ink is 5) wholly inside the box around the mouth."""
    from scipy import ndimage

    s = character.semantic_points()
    ends = camera.project(np.array([s["mouth_corner_R"], s["mouth_corner_L"]]))[:, :2]
    w, cy = ends[1, 0] - ends[0, 0], ends[:, 1].mean()
    x0, x1 = int(ends[0, 0] - 0.15 * w), int(ends[1, 0] + 0.15 * w)
    y0, y1 = int(cy - 0.3 * w), int(cy + 0.35 * w)
    dark = img[y0:y1, x0:x1, :3].astype(int).sum(axis=2) < 200
    lab, n = ndimage.label(dark)
    count = 0
    for k, sl in enumerate(ndimage.find_objects(lab), start=1):
        inside = sl[0].start > 0 and sl[1].start > 0
        inside &= sl[0].stop < dark.shape[0] and sl[1].stop < dark.shape[1]
        count += bool(inside and (lab[sl] == k).sum() <= 12)
    return count


@pytest.mark.parametrize("cid", IDS)
def test_nearly_closed_lips_show_no_ink_specks(ctx, shipped, cid):
    """docs/screenshots/06 and 07: nearly closed lips showed the mouth interior (or the teeth)
    through their seam at a few isolated pixel centres, and the ink pass drew a black "+" at
    each (Leo: 6 in the first pose below, 35 over these poses on all four). A sliver one
    pixel thin behind its rim now reads as the rim; a mouth that is open still gets its dark
    inside and its line."""
    from engine.render import Renderer

    c = shipped[cid]
    r = Renderer(ctx, c, size=(400, 400), samples=0)
    try:
        cam = r.front_camera()
        specks = []
        for region, dy in (("mouth_upper", 0.4), ("mouth_upper", 0.2), ("mouth_lower", -0.2)):
            curve = neutral_curve(c.rig, region)
            bend = 1 - np.linspace(-1, 1, len(curve.points)) ** 2
            pts = curve.points + np.column_stack([np.zeros(len(bend)), dy * bend])
            j = solve(c.rig, Pose().with_curve(region, curve.with_points(pts)))
            specks.append(_mouth_specks(r.render(j, cam, background=BG), cam, c))
        assert specks == [0, 0, 0], (cid, specks)
        opened = r.render(posed_joints(c.rig, "mouth_lower", 0.6), cam, background=BG)
        closed = r.render(None, cam, background=BG)
        dark = [(im[..., :3].astype(int).sum(axis=2) < 200).sum() for im in (opened, closed)]
        assert dark[0] > dark[1] + 150, (cid, dark)
    finally:
        r.release()


def _mouth_line_gaps(img, camera, character, joints) -> tuple[int, float]:
    """Along the middle of the mouth (halfway between the lips' posed edges, column by column
    from corner to corner): the longest run of columns with no dark pixel within a pixel of
    that middle, and the widest slit between the edges (pixels)."""
    from engine.render.lip_line import SLIT_GAP

    seam = character.rig.lip_seam
    v = np.asarray(character.mesh.vertices)
    slit = seam.gap <= SLIT_GAP * np.linalg.norm(np.ptp(v, axis=0))  # the slit's own pairs
    pv = character.posed_vertices(joints)
    up = camera.project(pv[seam.upper[slit]])[:, :2]
    lo = camera.project(pv[seam.lower[slit]])[:, :2]
    order = np.argsort(up[:, 0])
    up, lo = up[order], lo[order]
    dark = img[..., :3].astype(int).sum(axis=2) < 250
    run = worst = 0
    for x in range(int(np.ceil(up[0, 0])), int(np.floor(up[-1, 0])) + 1):
        mid = 0.5 * (np.interp(x, up[:, 0], up[:, 1]) + np.interp(x, lo[:, 0], lo[:, 1]))
        y = int(round(mid))
        run = 0 if dark[y - 1 : y + 2, x].any() else run + 1
        worst = max(worst, run)
    return worst, float(np.linalg.norm(up - lo, axis=1).max())


def test_a_nearly_closed_mouth_is_one_continuous_line(ctx, shipped):
    """The contact sheet's stills (220 px, 4× MSAA, 2× supersampled): a barely open mouth
    (anger on Leo and Blu, sadness on Blu) was a dashed line, the slit's dark interior caught
    by pixel centres at some columns only. engine/render/lip_line.py draws the lips' meeting
    line from corner to corner: along the middle of every nearly closed mouth (the slit under
    2.5 px), on
    every character and preset, no gap wider than one pixel between the seam's ends."""
    from content.presets import EMOTIONS, preset_pose
    from engine.render import Renderer, portrait_camera

    closed = []
    for cid in IDS:
        c = shipped[cid]
        r = Renderer(ctx, c, size=(220, 220), samples=4, supersample=2)
        try:
            cam = portrait_camera(r.bounds, "front", 220, 220, zoom=1.3)
            for name in ("neutral", *EMOTIONS):
                pose = Pose() if name == "neutral" else preset_pose(c.rig, name)
                j = solve(c.rig, pose)
                gaps, slit = _mouth_line_gaps(r.render(j, cam, background=BG), cam, c, j)
                if slit < 2.5:
                    closed.append((cid, name))
                    assert gaps <= 1, (cid, name, gaps)
            if cid == "boy":  # without the line, Leo's anger was dashed
                line, r._lip.count = r._lip.count, 0
                j = solve(c.rig, preset_pose(c.rig, "anger"))
                assert _mouth_line_gaps(r.render(j, cam, background=BG), cam, c, j)[0] > 1
                r._lip.count = line
        finally:
            r.release()
    assert {("boy", "anger"), ("blu", "anger"), ("blu", "sadness")} <= set(closed), closed
    assert len(closed) >= 10, closed


def _dark_under_the_lip(img, camera, character, joints) -> int:
    """Dark pixels between the posed lips' lowest point (a pixel above it) and halfway down to
    the chin, across the middle 60 % of the mouth: skin only, unless something shows
    through."""
    from engine.character import PARTS

    s = character.semantic_points(joints)
    p = camera.project(np.array([s[k] for k in ("mouth_corner_R", "mouth_corner_L", "chin")]))
    front = np.asarray(character.mesh.vertex_normals)[:, 2] > 0.3  # not the rolled-in rings
    lips = character.posed_vertices(joints)[(character.parts == PARTS.index("lips")) & front]
    a, b = p[:2, 0].min(), p[:2, 0].max()
    x0, x1 = int(a + 0.2 * (b - a)), int(b - 0.2 * (b - a))  # clear of the face's outline
    y0 = int(camera.project(lips)[:, 1].max()) - 1  # lips and skin: one ink group
    y1 = int((y0 + p[2, 1]) / 2)
    return int((img[y0:y1, x0:x1, :3].astype(int).sum(axis=2) < 250).sum())


def test_the_mouth_pouch_never_shows_through_under_the_lower_lip(ctx, shipped):
    """Surprise on Leo, Mia and Mimi showed a short dark dash under the lower lip: the mouth
    pouch follows the lower lip down and back, and where the chin's skin curves back it came
    through (35 µ-units behind the skin at rest, 4.5 after the drop). The pouch now lies at
    least POUCH_MARGIN (0.05) behind the skin. Every preset and jaw drops drawn with the lower
    lip, on every character: no dark pixel between the lower lip and the chin."""
    from content.authoring import sketch_pose, stroke_through
    from content.presets import EMOTIONS, preset_pose
    from engine.render import Renderer, portrait_camera

    drops = [
        {"mouth_lower": stroke_through([(0.1, y), (0.5, 1.1), (0.9, y)]), "jaw": stroke_through(
            [(0.1, 0.9), (0.5, 1.2), (0.9, 0.9)])}
        for y in (0.6, 0.9)
    ]  # fmt: skip
    for cid in IDS:
        c = shipped[cid]
        r = Renderer(ctx, c, size=(440, 440), samples=0)
        try:
            cam = portrait_camera(r.bounds, "front", 440, 440, zoom=1.3)
            poses = [(n, preset_pose(c.rig, n)) for n in EMOTIONS]
            poses += [(f"drop{k}", sketch_pose(c.rig, d)) for k, d in enumerate(drops)]
            for name, pose in poses:
                j = solve(c.rig, pose)
                dark = _dark_under_the_lip(r.render(j, cam, background=BG), cam, c, j)
                assert dark == 0, (cid, name, dark)
        finally:
            r.release()
