import numpy as np
import pytest

from engine.pose import Pose
from engine.timeline import load_timeline
from game import input as gi
from tests.game.helpers import DT, canvas_stroke_points, drag, line, tap, tap_button


def _three_keys(app, scene):
    for name in ("joy", "sadness", "surprise"):
        tap_button(app, scene, f"preset_{name}")
        tap_button(app, scene, "save_pose")
    return [app.provider.preset(n) for n in ("joy", "sadness", "surprise")]


def _same(a, b):
    return a.same(b.named(a.name), tol=1e-12)


def test_save_pose_adds_a_thumbnail_and_logs_it(face):
    app, scene = face
    drag(app, canvas_stroke_points(scene, "mouth_upper"))
    tap_button(app, scene, "save_pose")
    assert len(scene.keys) == 1
    thumb = scene.keys[0].thumb
    assert thumb is not None and thumb.get_width() > 60
    saved = [e for e in app.event_log.events if e["kind"] == "pose_saved"]
    assert saved and saved[0]["regions"] == ["mouth_upper"]


def test_drag_to_reorder_and_drag_off_to_remove(face):
    app, scene = face
    joy, sad, sur = _three_keys(app, scene)
    strip = scene.strip
    a, c = strip.tile_rect(0), strip.tile_rect(2)
    drag(app, line(a.center, (c.right + 4, c.centery), 10))  # first key to the end
    assert [_same(k.pose, p) for k, p in zip(scene.keys, (sad, sur, joy), strict=True)] == [
        True
    ] * 3
    b = strip.tile_rect(1)
    drag(app, line(b.center, (b.centerx, strip.rect.top - 120), 10))  # up off the strip
    assert len(scene.keys) == 2
    assert _same(scene.keys[0].pose, sad) and _same(scene.keys[1].pose, joy)
    kinds = app.event_log.kinds()
    assert "timeline_reordered" in kinds and "timeline_removed" in kinds


def test_small_wiggle_is_a_tap_that_loads_the_pose(face):
    app, scene = face
    joy, sad, _sur = _three_keys(app, scene)
    tap_button(app, scene, "reset")
    r = scene.strip.tile_rect(1)
    drag(app, [r.center, (r.centerx + 3, r.centery + 2)])
    assert _same(scene.editor.pose, sad) and scene.strip.selected == 1
    assert len(scene.keys) == 3
    # its duration and easing popover appears; both change the key
    tap_button(app, scene, "duration_plus")
    tap_button(app, scene, "duration_plus")
    assert scene.keys[1].duration == 1.5
    tap_button(app, scene, "ease")
    assert scene.keys[1].ease == "linear"
    tl = scene.timeline()
    assert [k.time for k in tl.keys] == [0.0, 1.0, 2.5]


def test_play_animates_between_keys_and_loops(face):
    app, scene = face
    joy, sad, _ = _three_keys(app, scene)
    scene.loop = False
    tap_button(app, scene, "play")
    assert scene.playing
    for _ in range(30):  # half-way between key 0 and key 1
        app.step(DT, draw=False)
    mid = scene.anim_pose
    assert mid is not None and not _same(mid, joy) and not _same(mid, sad)
    j_mid = scene.display_joints()
    assert not np.allclose(j_mid, scene.editor.joints_for(joy))
    for _ in range(200):
        app.step(DT, draw=False)
    assert not scene.playing
    end = scene.editor.joints_for(app.provider.preset("surprise"))
    np.testing.assert_allclose(scene.display_joints(), end, atol=1e-9)
    scene.loop = True
    tap_button(app, scene, "play")
    for _ in range(150):
        app.step(DT, draw=False)
    assert scene.playing  # looping keeps going past the end
    tap_button(app, scene, "play")
    assert not scene.playing
    assert app.event_log.count("timeline_played") == 2


def test_scrub_shows_the_pose_at_that_time(face):
    app, scene = face
    joy, sad, sur = _three_keys(app, scene)
    sr = scene.strip.scrub_rect
    tap(app, sr.right - 1, sr.centery)
    # gaps are filled with neutral curves when blending: compare what the face shows
    np.testing.assert_allclose(scene.display_joints(), scene.editor.joints_for(sur), atol=1e-3)
    drag(app, [(sr.x + 1, sr.centery), (sr.centerx, sr.centery)])
    np.testing.assert_allclose(scene.display_joints(), scene.editor.joints_for(sad), atol=1e-6)
    # touching the sketch panel returns to editing
    drag(app, canvas_stroke_points(scene, "brow_R", "raise"))
    assert scene.anim_pose is None


def test_save_and_open_timeline_files(face):
    app, scene = face
    _three_keys(app, scene)
    scene.keys[0].duration = 2.0
    tap_button(app, scene, "save_timeline")
    files = list(scene.timelines_dir().glob("*.json"))
    assert len(files) == 1
    tl = load_timeline(files[0])
    assert [k.time for k in tl.keys] == [0.0, 2.0, 3.0]
    scene.keys.clear()
    scene._sync_widgets()
    tap_button(app, scene, "open_timeline")
    from game.scenes.timeline_files import TimelineFilesScene

    assert isinstance(app.top, TimelineFilesScene)
    scene.editor.reset()
    tap_button(app, app.top, "file_0")
    assert app.top is scene and len(scene.keys) == 3
    assert scene.editor.pose.same(scene.keys[0].pose)  # the face shows the first key
    assert not scene.editor.pose.same(Pose())
    assert scene.keys[0].duration == 2.0
    assert app.event_log.count("timeline_opened") == 1


def test_with_nothing_saved_the_files_card_says_so(face):
    """An empty folder: the card shows the folder icon and a line of text under it (ink-soft
    pixels below the icon), not a blank card."""
    import pygame

    from game.widgets import theme

    app, scene = face
    tap_button(app, scene, "open_timeline")
    top = app.top
    assert top.shown == []
    surface = pygame.Surface(top.size)
    top.draw(surface)
    c = top.card
    band = pygame.surfarray.array3d(surface)[c.x : c.right, c.centery + top.px(40) : c.bottom]
    soft = np.all(np.abs(band.astype(int) - theme.INK_SOFT) <= 12, axis=-1)
    assert soft.sum() > 200  # the words
    cols = np.flatnonzero(soft.any(axis=1))
    assert abs((cols.min() + cols.max()) / 2 - c.w / 2) < top.px(10)  # centred


def test_a_corrupt_timeline_file_is_skipped_not_fatal(face):
    app, scene = face
    d = scene.timelines_dir()
    d.mkdir(parents=True)
    (d / "timeline-bad.json").write_text('{"schema": "buildaface.timeline/1", "keys": [1')
    tap_button(app, scene, "open_timeline")
    assert app.top.shown == []
    assert scene.load_timeline_file(d / "timeline-bad.json") is False


@pytest.mark.parametrize("fmt", ["gif", "mp4"])
def test_export(face, fmt):
    app, scene = face
    _three_keys(app, scene)
    for k in scene.keys:
        k.duration = 0.25
    tap_button(app, scene, "export")
    tap_button(app, app.top, fmt)
    card = app.top
    assert card.name == "export" and card.phase == "rendering" and card.total == 9
    seen = []
    for _ in range(20):  # a few frames per update: the progress is visible
        app.step(DT, [])
        seen.append(card.done)
        if card.phase != "rendering":
            break
    assert card.phase == "saved", card.phase
    assert 0 < seen[0] < 9 and seen[-1] == 9
    assert card.path == scene.last_export and card.path.parent.is_dir()
    assert not list(card.path.parent.glob(".*part*"))  # the temporary file was renamed
    tap_button(app, card, "ok")
    assert app.top is scene
    out = scene.last_export
    assert out.exists() and out.suffix == f".{fmt}"
    import imageio.v2 as iio

    frames = np.array(iio.mimread(out))
    assert frames.shape[0] == 9 and frames.shape[1:3] == (320, 320)
    diff = np.abs(frames[0, ..., :3].astype(int) - frames[-1, ..., :3].astype(int)).mean()
    assert diff > 0.5  # the face moved
    assert app.event_log.count("timeline_exported") == 1


def test_export_failure_is_a_calm_card_and_leaves_no_file(face, monkeypatch):
    from game.scenes import export as export_module

    app, scene = face
    _three_keys(app, scene)

    def broken(path, fps=15):
        raise OSError("No space left on device")

    monkeypatch.setattr(export_module, "open_writer", broken)
    tap_button(app, scene, "export")
    tap_button(app, app.top, "gif")
    card = app.top
    assert card.phase == "failed" and not card.path.exists()
    tap_button(app, card, "ok")
    assert app.top is scene


def test_two_fingers_on_two_keys_do_not_interfere(face):
    app, scene = face
    _three_keys(app, scene)
    a, c = scene.strip.tile_rect(0), scene.strip.tile_rect(2)
    size = app.size
    app.step(DT, [gi.finger(gi.DOWN, 1, *a.center, size), gi.finger(gi.DOWN, 2, *c.center, size)])
    app.step(DT, [gi.finger(gi.MOVE, 2, c.centerx, c.centery - 200, size)])
    app.step(DT, [gi.finger(gi.UP, 2, c.centerx, c.centery - 200, size)])  # removes key 2
    app.step(DT, [gi.finger(gi.UP, 1, *a.center, size)])  # a tap on key 0
    assert len(scene.keys) == 2 and scene.strip.selected == 0


def test_the_key_popover_closes_on_a_tap_elsewhere_on_play_and_on_a_character_switch(face):
    app, scene = face
    _three_keys(app, scene)

    def open_popover():
        tap(app, *scene.strip.tile_rect(1).center)
        assert scene.strip.selected == 1 and scene.find_button("duration_plus").visible

    open_popover()
    tap_button(app, scene, "duration_plus")  # inside the popover: it stays open
    assert scene.strip.selected == 1
    tap(app, *scene.avatar_rect.center)  # elsewhere: closed
    assert scene.strip.selected is None and not scene.find_button("duration_plus").visible
    open_popover()
    tap_button(app, scene, "play")
    assert scene.playing and scene.strip.selected is None
    tap_button(app, scene, "play")  # pause
    open_popover()
    other = next(c for c in scene.chars if c != scene.character.id)
    scene.switch_character(other)
    assert scene.strip.selected is None and not scene.find_button("duration_plus").visible
