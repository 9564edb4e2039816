import pygame
import pytest

from game import app as app_module
from game.app import CORNER_HOLD_S
from game.scenes.attract import AttractScene
from game.scenes.base import Scene
from game.scenes.grownups import GrownUpsScene
from game.scenes.pin_pad import PinPadScene
from game.scenes.start import StartScene
from tests.game.helpers import DT, tap


class Counting(Scene):
    def __init__(self, app, opaque=True):
        super().__init__(app)
        self.opaque = opaque
        self.updates = self.draws = 0
        self.dts = []

    def update(self, dt):
        self.updates += 1
        self.dts.append(dt)

    def draw(self, surface):
        self.draws += 1


def test_scene_stack_push_pop_replace_reset(app):
    a, b, c = Counting(app), Counting(app), Counting(app)
    app.push(a)
    app.push(b)
    assert app.top is b
    app.replace(c)
    assert app.scenes == [a, c]
    assert app.pop() is c and app.top is a
    app.reset(b)
    assert app.scenes == [b]


def test_fixed_rate_updates_are_separate_from_draw(app):
    s = app.push(Counting(app))
    app.step(0.1)  # 6 updates of 1/60 s, one draw
    assert s.updates == 6 and s.draws == 1
    assert all(abs(dt - 1 / 60) < 1e-12 for dt in s.dts)
    app.step(0.005)  # less than one update: drawn, not updated
    assert s.updates == 6 and s.draws == 2
    app.step(0.012)
    assert s.updates == 7
    assert app.time == pytest.approx(7 / 60)


def test_overlay_draws_over_the_scene_beneath(app):
    base = app.push(Counting(app))
    over = app.push(Counting(app, opaque=False))
    app.step(0)
    assert base.draws == 1 and over.draws == 1
    top = app.push(Counting(app))
    app.step(0)
    assert base.draws == 1 and top.draws == 1


def _quit_keys():
    return [
        pygame.event.Event(pygame.QUIT),
        pygame.event.Event(pygame.KEYDOWN, key=pygame.K_ESCAPE, mod=0),
        pygame.event.Event(pygame.KEYDOWN, key=pygame.K_F4, mod=pygame.KMOD_ALT),
        pygame.event.Event(pygame.KEYDOWN, key=pygame.K_q, mod=pygame.KMOD_CTRL),
        pygame.event.Event(pygame.KEYDOWN, key=pygame.K_w, mod=pygame.KMOD_CTRL),
    ]


def test_kiosk_keys_and_window_close_cannot_quit(make_app):
    app = make_app(kiosk=True)
    app.push(StartScene(app))
    app.step(DT, _quit_keys())
    assert app.running and isinstance(app.top, StartScene) and len(app.scenes) == 1
    assert app.event_log.count("kiosk_locked_attempt") == 5


def test_outside_the_kiosk_window_close_quits(app):
    app.push(StartScene(app))
    app.step(DT, [pygame.event.Event(pygame.QUIT)])
    assert not app.running


def _hold_corner(app, seconds, x=5, y=5, finger=3):
    from game import input as gi

    app.step(DT, [gi.finger(gi.DOWN, finger, x, y, app.size)])
    for _ in range(int(round(seconds * 60))):
        app.step(DT)
    return lambda: app.step(DT, [gi.finger(gi.UP, finger, x, y, app.size)])


def test_corner_long_press_opens_the_pin_pad_only_after_3_s(make_app):
    app = make_app(kiosk=True)
    app.push(StartScene(app))
    _hold_corner(app, CORNER_HOLD_S - 0.2)()
    assert not isinstance(app.top, PinPadScene)
    _hold_corner(app, CORNER_HOLD_S + 0.1, x=app.size[0] - 4, y=app.size[1] - 4)()
    assert isinstance(app.top, PinPadScene)


def test_sliding_out_of_the_corner_cancels_the_gesture(make_app):
    from game import input as gi

    app = make_app(kiosk=True)
    app.push(StartScene(app))
    app.step(DT, [gi.finger(gi.DOWN, 1, 5, 5, app.size)])
    app.step(DT, [gi.finger(gi.MOVE, 1, 300, 300, app.size)])
    for _ in range(240):
        app.step(DT)
    assert not isinstance(app.top, PinPadScene)


def _type_pin(app, digits):
    pad = app.top.pad
    for d in digits:
        tap(app, *pad.button(f"pin_{d}").rect.center)
    tap(app, *pad.button("pin_ok").rect.center)


def test_wrong_pin_keeps_it_locked_right_pin_opens_grownups(make_app):
    app = make_app(kiosk=True)
    app.push(StartScene(app))
    app.open_pin_pad()
    _type_pin(app, "9999")
    assert isinstance(app.top, PinPadScene) and app.top.pad.digits == ""
    assert app.top.attempts == 1
    _type_pin(app, "1234")  # the default PIN
    assert isinstance(app.top, GrownUpsScene)
    # the PIN pad's taps are logged without positions (they would give the PIN away)
    pad_taps = [e for e in app.event_log.events if e["kind"] == "tap" and e["scene"] == "pin_pad"]
    assert len(pad_taps) >= 8 and all("x" not in e and "y" not in e for e in pad_taps)
    assert all(
        "x" in e for e in app.event_log.events if e["kind"] == "tap" and e["scene"] == "start"
    )
    assert app.running
    tap(app, *app.top.find_button("quit").rect.center)
    assert not app.running


def test_pin_success_pushes_the_registered_therapist_area(make_app, monkeypatch):
    monkeypatch.setattr(app_module, "THERAPIST_AREA", {})
    made = []

    class Therapist(Scene):
        name = "therapist"

    app_module.register_therapist_area(lambda a: made.append(a) or Therapist(a))
    app = make_app(kiosk=True)
    app.push(StartScene(app))
    app.open_pin_pad()
    _type_pin(app, "1234")
    assert isinstance(app.top, Therapist) and made == [app]


def test_changed_pin_is_saved_and_checked(make_app, data_dir):
    app = make_app(kiosk=True)
    app.update_settings(pin_hash=app.settings.with_pin("2468").pin_hash)
    app2 = make_app(kiosk=True)
    assert app2.settings.check_pin("2468") and not app2.settings.check_pin("1234")


def test_idle_kiosk_returns_to_attract_and_clears_the_face(make_app):
    from game.scenes.build_a_face import BuildAFaceScene
    from tests.game.helpers import canvas_stroke_points, drag

    app = make_app(kiosk=True)
    app.update_settings(idle_minutes=1.0)
    app.push(StartScene(app))
    scene = app.push(BuildAFaceScene(app))
    drag(app, canvas_stroke_points(scene, "mouth_upper"))
    assert scene.editor.pose.curves
    for _ in range(59 * 10):
        app.step(0.1, draw=False)
    assert app.top is scene  # not yet
    for _ in range(2 * 10):
        app.step(0.1, draw=False)
    assert isinstance(app.top, AttractScene) and len(app.scenes) == 1
    tap(app, 400, 300)
    assert isinstance(app.top, StartScene)
    fresh = app.push(BuildAFaceScene(app))
    assert not fresh.editor.pose.curves


def test_window_resize_lays_every_scene_out_again(app):
    from game.scenes.build_a_face import BuildAFaceScene

    app.push(StartScene(app))
    scene = app.push(BuildAFaceScene(app))
    wide = scene.sketch_rect.copy()
    app.step(DT, [pygame.event.Event(pygame.VIDEORESIZE, w=1024, h=768, size=(1024, 768))])
    assert app.size == (1024, 768) and scene.size == (1024, 768)
    assert scene.sketch_rect != wide and app.screen.get_rect().contains(scene.sketch_rect)
    assert app.scenes[0].size == (1024, 768)


def test_the_corner_press_never_taps_the_button_beneath(make_app):
    from game.scenes.build_a_face import BuildAFaceScene

    app = make_app(kiosk=True)
    app.push(StartScene(app))
    scene = app.push(BuildAFaceScene(app))
    back = scene.find_button("back").rect
    assert back.left < 88 and back.top < 88  # the back button sits in a corner
    release = _hold_corner(app, CORNER_HOLD_S + 0.1, x=back.x + 10, y=back.y + 10)
    assert isinstance(app.top, PinPadScene)
    release()
    tap(app, *app.top.find_button("close").rect.center)
    assert app.top is scene  # still in the game: the long press was not a "back"


def test_start_screen_preloads_the_characters_one_per_update(app):
    scene = app.push(StartScene(app))
    for _ in range(20):
        app.step(DT)
    cache = app.state["characters"]
    assert {"testface", "twin"} <= set(cache) and cache.get("_listed")
    loads = app.provider.loads
    tap(app, *scene.play.rect.center)  # the character select opens without loading again
    assert app.top.name == "character_select" and app.provider.loads == loads == 2
