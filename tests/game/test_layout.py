"""Every scene at 1024×768 (4:3 kiosk), 1280×720 and 1920×1080: touch targets ≥ 64 px, inside
the window, not overlapping each other."""

import itertools

import pytest

from game.scenes.base import UIScene
from game.widgets.base import Group
from game.widgets.button import Button
from game.widgets.slider import Slider
from game.widgets.theme import MIN_TARGET
from game.widgets.timeline_strip import TimelineStrip

SIZES = [(1024, 768), (1280, 720), (1920, 1080)]


def _targets(group):
    for w in group.widgets:
        if isinstance(w, Group):
            yield from _targets(w)
        elif w.visible and isinstance(w, Button | Slider | TimelineStrip):
            yield w


def _scenes(app):
    from game.scenes.attract import AttractScene
    from game.scenes.build_a_face import BuildAFaceScene
    from game.scenes.character_select import CharacterSelectScene
    from game.scenes.export import ExportScene
    from game.scenes.grownups import GrownUpsScene
    from game.scenes.mode_select import ModeSelectScene
    from game.scenes.pin_pad import PinPadScene
    from game.scenes.start import StartScene

    face = BuildAFaceScene(app)
    return [
        StartScene(app),
        CharacterSelectScene(app),
        ModeSelectScene(app),
        face,
        ExportScene(app, face),
        PinPadScene(app),
        GrownUpsScene(app),
        AttractScene(app),
    ]


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_touch_targets_are_big_inside_and_apart(make_app, size):
    app = make_app(size)
    for scene in _scenes(app):
        scene.layout(size)
        if not isinstance(scene, UIScene):
            continue
        targets = list(_targets(scene.ui))
        assert targets or scene.name == "attract", scene.name
        screen = app.screen.get_rect()
        for t in targets:
            assert min(t.rect.w, t.rect.h) >= MIN_TARGET, (scene.name, getattr(t, "name", t))
            assert screen.contains(t.rect), (scene.name, getattr(t, "name", t), t.rect)
        for a, b in itertools.combinations(targets, 2):
            assert not a.rect.colliderect(b.rect), (
                scene.name,
                getattr(a, "name", a),
                getattr(b, "name", b),
            )


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_build_a_face_panels_fit_and_sketch_panel_is_square(make_app, size):
    from game.scenes.build_a_face import BuildAFaceScene

    app = make_app(size)
    scene = app.push(BuildAFaceScene(app))
    screen = app.screen.get_rect()
    assert scene.sketch_rect.w == scene.sketch_rect.h >= 400
    assert screen.contains(scene.sketch_rect) and screen.contains(scene.avatar_rect)
    assert not scene.sketch_rect.colliderect(scene.avatar_rect)
    assert scene.avatar_rect.w >= 380 and scene.avatar_rect.h >= 400
    assert scene.strip.capacity() >= 5
    # the key popover, when open, stays on screen and off the strip
    for name in ("joy", "sadness"):
        scene.use_preset(name)
        scene.save_pose()
    scene.tap_key(1)
    for b in scene.key_buttons:
        assert b.visible and screen.contains(b.rect) and not b.rect.colliderect(scene.strip.rect)
