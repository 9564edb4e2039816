"""The App: pygame, the window (windowed, fullscreen, kiosk), the clock and a scene stack.

- ``push`` / ``pop`` / ``replace`` / ``reset`` manage the stack; an overlay scene (``opaque =
  False``) is drawn over the scenes beneath it, only the top scene gets input.
- ``step(dt)`` runs fixed-rate updates (``UPDATE_HZ``) for the time passed in and draws once:
  update and draw are separate, and time is always passed in (tests drive ``step`` directly).
- Kiosk: no exit by keys or window controls; a long press (3 s) on any screen corner opens the
  PIN pad; PIN success calls :meth:`App.open_therapist_area`, which pushes the scene factory
  registered in :data:`THERAPIST_AREA` (the storage layer registers the real one) or a small
  built-in fallback. Idle for ``settings.idle_minutes`` returns to the attract screen.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import pygame

from game import i18n, window
from game.eventlog import EventLog, JsonLinesEventLog
from game.i18n import _
from game.input import CANCEL, DOWN, MOVE, UP, InputAdapter, Key, Pointer, Wheel
from game.settings import (
    Settings,
    first_start_settings,
    load_settings,
    save_settings,
    settings_path,
    user_data_dir,
)
from game.sound import Sounds

if TYPE_CHECKING:
    from game.scenes.base import Scene

log = logging.getLogger(__name__)

UPDATE_HZ = 60
MAX_UPDATES_PER_STEP = 6
CORNER_PX = 88
CORNER_HOLD_S = 3.0
CHILD_STATE = ("face",)  # app.state entries that belong to the child playing

# name -> factory(app) -> Scene. The storage layer registers "therapist" here.
THERAPIST_AREA: dict[str, Callable] = {}

# The screens the App itself opens, by name -> factory(app) -> Scene: "start", "attract",
# "pin_pad", "grownups" (game/scenes/__init__.py registers the game's own). The App knows
# these names, never the scene classes, so scenes can import the App's module freely.
ROUTES: dict[str, Callable] = {}


def register_route(name: str, factory: Callable) -> None:
    ROUTES[name] = factory


def _route(name: str) -> Callable:
    if name not in ROUTES:
        import game.scenes  # noqa: F401  (registers the game's screens)
    return ROUTES[name]


def register_therapist_area(factory: Callable, name: str = "therapist") -> None:
    """Register the scene factory that a successful kiosk PIN opens."""
    THERAPIST_AREA[name] = factory


class CharacterProvider:
    """Where characters, presets and the sketch drawing come from (the content package).

    Tests pass their own provider with the same four methods."""

    def list(self) -> list[str]:
        import content

        return [getattr(c, "id", c) for c in content.list_characters()]

    def load(self, character_id: str):
        import content

        return content.load_character(character_id)

    def presets(self) -> list[str]:
        import content

        return list(content.PRESETS)

    def preset(self, name: str):
        import content

        return content.load_preset(name)

    def sketch_background(self, size: tuple[int, int]):
        import content

        return content.sketch_background(size)


class App:
    def __init__(
        self,
        size: tuple[int, int] = (1280, 720),
        *,
        fullscreen: bool = False,
        kiosk: bool = False,
        data_dir: Path | None = None,
        event_log: EventLog | None = None,
        settings: Settings | None = None,
        provider: CharacterProvider | None = None,
        wall_clock: Callable[[], float] = time.time,
        gl: str = "offscreen",
    ) -> None:
        changed = window.prepare()  # SDL settings that must precede SDL's video (game/window.py)
        if changed:
            log.debug("environment set for the window: %s", ", ".join(changed))
        # video and fonts only: the audio device opens on a thread once the window is up
        # (pygame.init() would open it first, and a stuck sound server kept the window away)
        window.check_x_server()  # a clear message in seconds, never a silent hang
        pygame.display.init()
        window.check_driver()
        pygame.font.init()
        self.kiosk = kiosk
        self.fullscreen = fullscreen or kiosk
        self.data_dir = Path(data_dir).absolute() if data_dir else user_data_dir()
        self.wall_clock = wall_clock
        self.settings_file = settings_path(self.data_dir)
        self.settings = settings or load_settings(self.settings_file)
        self.settings = first_start_settings(self.settings, self.data_dir)
        i18n.set_language(self.settings.language)
        self.provider = provider or CharacterProvider()
        self.gl_mode = gl
        self.windowed_size = tuple(size)
        self.screen = self._open_window(size)
        self.size = self.screen.get_size()
        self.input = InputAdapter(self.size)
        session = time.strftime("%Y%m%d-%H%M%S", time.localtime(wall_clock()))
        self.event_log: EventLog = event_log or JsonLinesEventLog(
            self.data_dir / "logs" / f"session-{session}.jsonl", wall_clock, session
        )
        self.sounds = Sounds(self.settings.sound)
        self.sounds.open_in_background()
        if self.settings.music:
            self.sounds.set_music(True)
        self.scenes: list[Scene] = []
        self.time = 0.0  # game time, advanced only by step(dt)
        self.last_input = 0.0
        self.running = True
        self.interrupted = False  # stopped by a signal (supervisor, systemd), not by a person
        self._closed = False
        self.frames = 0
        self._accum = 0.0
        self._corner: dict[str, tuple[float, float, float]] = {}  # pointer -> (x, y, t_down)
        self._gl_context = None
        self.gl_losses = 0
        self.visible = True  # False while the window is minimised or hidden: nothing is drawn
        self._views: dict = {}
        self.state: dict = {"character": self.settings.character}
        self.event_log.record("session_start", size=list(self.size), kiosk=kiosk)

    # --- window -----------------------------------------------------------------------------
    def _open_window(self, size) -> pygame.Surface:
        pygame.display.set_caption(_("Build a Face"))
        # resizable (the layouts adapt to any size from 1024×768 up); never an OpenGL window
        return window.open_window(size, self.fullscreen, self.kiosk)

    def resize(self, size: tuple[int, int] | None = None) -> None:
        """Follow the window's size (after SDL resized it) or set it (``size``)."""
        self.screen = window.current_surface(self.screen)
        if size is not None and not self.fullscreen and self.screen.get_size() != tuple(size):
            self.screen = pygame.display.set_mode(size, pygame.RESIZABLE)
        if self.screen.get_size() == self.size:
            return
        self.size = self.screen.get_size()
        if not self.fullscreen:
            self.windowed_size = self.size  # F11 comes back to the size the user chose
        self.input.size = self.size
        self.event_log.record("window", size=list(self.size))
        for s in self.scenes:
            s.layout(self.size)

    def toggle_fullscreen(self) -> None:
        """F11 outside the kiosk: fullscreen on/off, the layouts follow the new size."""
        window.set_fullscreen(not self.fullscreen, self.windowed_size)
        self.fullscreen = window.is_fullscreen(self.fullscreen)
        self.resize()

    # --- the GL context shared by every avatar view ----------------------------------------
    def gl_context(self):
        """The offscreen moderngl context (made once), or None when GL is unavailable.

        The one GL context of the process, current on the main thread from here on; the
        window never uses GL (game/window.py), so nothing else makes a context current."""
        if self._gl_context is None and self.gl_mode != "none":
            try:
                from engine.render import create_offscreen_context

                self._gl_context = create_offscreen_context()
            except Exception as exc:  # GLUnavailable or the renderer not installed yet
                log.warning("3D renderer unavailable, using the simple preview: %s", exc)
                self.gl_mode = "none"
        return self._gl_context

    def gl_lost(self, exc: BaseException, ctx=None) -> None:
        """A GL call on ``ctx`` failed (a lost or broken context): drop it so the next
        :meth:`gl_context` makes a new one; after three losses the simple preview stays.
        A failure on an older context than the current one changes nothing."""
        if ctx is not None and ctx is not self._gl_context:
            return
        self.gl_losses += 1
        log.warning("GL context lost (%d): %s", self.gl_losses, exc)
        ctx, self._gl_context = self._gl_context, None
        if ctx is not None:
            try:
                ctx.release()
            except Exception as err:  # a dead context may refuse even that
                log.debug("releasing the lost context: %s", err)
        if self.gl_losses >= 3:
            self.gl_mode = "none"

    # --- scene stack ---------------------------------------------------------------------------
    @property
    def top(self) -> Scene | None:
        return self.scenes[-1] if self.scenes else None

    def _cancel_pointers(self) -> None:
        top = self.top
        for ev in self.input.cancel_all(self.time):
            if top is not None:
                top.pointer(ev)
        self._corner.clear()

    def push(self, scene: Scene) -> Scene:
        if self.top is not None:
            self._cancel_pointers()
            self.top.leave()
        self.scenes.append(scene)
        scene.layout(self.size)
        scene.enter()
        self.event_log.record("scene", name=scene.name, action="push")
        return scene

    def pop(self) -> Scene | None:
        if not self.scenes:
            return None
        self._cancel_pointers()
        scene = self.scenes.pop()
        scene.leave()
        if self.top is not None:
            self.top.layout(self.size)
            self.top.enter()
            self.event_log.record("scene", name=self.top.name, action="back")
        return scene

    def replace(self, scene: Scene) -> Scene:
        if self.scenes:
            self._cancel_pointers()
            self.scenes.pop().leave()
        self.scenes.append(scene)
        scene.layout(self.size)
        scene.enter()
        self.event_log.record("scene", name=scene.name, action="replace")
        return scene

    def reset(self, scene: Scene) -> Scene:
        """Clear the whole stack and show ``scene``."""
        self._cancel_pointers()
        while self.scenes:
            self.scenes.pop().leave()
        return self.push(scene)

    def find(self, cls) -> Scene | None:
        return next((s for s in reversed(self.scenes) if isinstance(s, cls)), None)

    # --- navigation helpers used by scenes --------------------------------------------------
    def go_start(self) -> None:
        self.reset(_route("start")(self))

    def go_attract(self) -> None:
        self.forget_child()  # the face is cleared for the next child
        self.reset(_route("attract")(self))

    def forget_child(self) -> None:
        """Nothing of the child stays in memory (a session ends, the idle reset, another
        child): the face and timeline Build-a-Face keeps, and every scene under the top one
        (their faces, photos, timelines) make way for a fresh start screen."""
        for key in CHILD_STATE:
            self.state.pop(key, None)
        if len(self.scenes) > 1:
            top = self.scenes[-1]
            self.scenes[:] = [_route("start")(self), top]
        self.event_log.record("child_forgotten")

    def open_pin_pad(self) -> None:
        if getattr(self.top, "name", None) != "pin_pad":
            self.push(_route("pin_pad")(self))

    def open_therapist_area(self) -> Scene:
        """Push the registered therapist area (or the built-in grown-ups fallback)."""
        factory = THERAPIST_AREA.get("therapist") or _route("grownups")
        self.event_log.record("kiosk_unlock")
        return self.push(factory(self))

    def set_sound(self, on: bool) -> None:
        self.sounds.set_enabled(on)
        self.update_settings(sound=on)

    def set_music(self, on: bool) -> None:
        self.sounds.set_music(on)
        self.update_settings(music=on)

    def update_settings(self, **changes) -> None:
        from dataclasses import replace

        self.settings = replace(self.settings, **changes)
        try:
            save_settings(self.settings_file, self.settings)
        except OSError as exc:
            log.warning("settings not saved: %s", exc)

    def quit(self) -> None:
        """Leave the game (only from the grown-ups area in a kiosk)."""
        self.running = False

    # --- events -------------------------------------------------------------------------------
    def handle(self, ev: pygame.event.Event) -> None:
        if ev.type == pygame.QUIT:
            if self.kiosk:
                self.event_log.record("kiosk_locked_attempt", via="window")
            else:
                self.running = False
            return
        what = window.window_flags_event(ev)
        if what == "resized":  # a VIDEORESIZE says the size (tests send one of their own)
            self.resize((ev.w, ev.h) if ev.type == pygame.VIDEORESIZE else None)
            return
        if what is not None:
            self.visible = what == "shown"
            if what == "shown":
                self.resize()  # a restored window may come back at another size
            return
        for item in self.input.translate(ev, self.time):
            self.dispatch(item)

    def dispatch(self, item) -> None:
        """Deliver one adapted event to the top scene (kiosk gesture and idle bookkeeping)."""
        top = self.top
        if isinstance(item, Pointer):
            if item.kind != MOVE or item.pressed:
                self.last_input = self.time
            if item.kind == DOWN:
                where = (
                    {}
                    if getattr(top, "private_input", False)
                    else {
                        "x": round(item.x),
                        "y": round(item.y),
                    }
                )
                self.event_log.record("tap", **where, id=item.id, scene=top.name if top else "")
            self._track_corner(item)
            if top is not None:
                top.pointer(item)
        elif isinstance(item, Key):
            self.last_input = self.time
            if self._blocked_key(item):
                self.event_log.record("kiosk_locked_attempt", via="key", key=item.key)
                return
            if item.key == pygame.K_ESCAPE and top is not None:
                top.back()
                if not self.scenes:
                    self.running = False
                return
            if item.key == pygame.K_F11 and not self.kiosk:
                self.toggle_fullscreen()
                return
            if top is not None:
                top.key(item)
        elif isinstance(item, Wheel):
            self.last_input = self.time
            if top is not None:
                top.wheel(item)

    def _blocked_key(self, k: Key) -> bool:
        """In a kiosk no key leaves the game: Escape, Alt+F4, Ctrl+Q/W, F11 are swallowed."""
        if not self.kiosk:
            return False
        quitters = {
            pygame.K_ESCAPE,
            pygame.K_F4,
            pygame.K_q,
            pygame.K_w,
            pygame.K_F11,
            pygame.K_TAB,
        }
        return k.key in quitters or bool(
            k.mod & (pygame.KMOD_ALT | pygame.KMOD_CTRL | pygame.KMOD_GUI)
        )

    def _in_corner(self, x: float, y: float) -> bool:
        w, h = self.size
        c = CORNER_PX
        return (x < c or x > w - c) and (y < c or y > h - c)

    def _track_corner(self, p: Pointer) -> None:
        if p.kind == DOWN and self._in_corner(p.x, p.y):
            self._corner[p.id] = (p.x, p.y, self.time)
        elif p.kind == MOVE and p.id in self._corner and not self._in_corner(p.x, p.y):
            self._corner.pop(p.id, None)
        elif p.kind in (UP, CANCEL):
            self._corner.pop(p.id, None)

    def corner_progress(self) -> float:
        """0..1: how far a held corner press is towards opening the PIN pad (drawn softly)."""
        if not self._corner:
            return 0.0
        held = max(self.time - t for _x, _y, t in self._corner.values())
        return min(1.0, held / CORNER_HOLD_S)

    def _check_corner(self) -> None:
        for pid, (x, y, t) in list(self._corner.items()):
            if self.time - t >= CORNER_HOLD_S:
                self._corner.pop(pid, None)
                top = self.top
                if top is not None:  # the scene below never sees this press as a tap
                    top.pointer(Pointer(CANCEL, pid, x, y, self.time))
                self.open_pin_pad()

    # --- the loop -----------------------------------------------------------------------------
    def step(self, dt: float, events: list | None = None, draw: bool = True) -> None:
        """Handle ``events`` (pygame events), run fixed-rate updates for ``dt`` seconds, draw
        (``draw=False``: tests fast-forwarding game time)."""
        for ev in events or ():
            self.handle(ev)
        self._accum += max(0.0, dt)
        fixed = 1.0 / UPDATE_HZ
        steps = 0
        while self._accum >= fixed and steps < MAX_UPDATES_PER_STEP:
            self._accum -= fixed
            steps += 1
            self.time += fixed
            self._check_corner()
            self._check_idle()
            if self.top is not None:
                self.top.update(fixed)
        if steps == MAX_UPDATES_PER_STEP:
            self._accum = 0.0  # a long stall: drop the backlog rather than spiral
        if draw:
            self.draw()

    def _check_idle(self) -> None:
        if not self.kiosk:
            return
        idle_s = self.settings.idle_minutes * 60.0
        if self.time - self.last_input >= idle_s and getattr(self.top, "name", None) != "attract":
            self.event_log.record("idle_reset", idle_s=idle_s)
            self.last_input = self.time
            self.go_attract()

    def draw(self) -> None:
        first = len(self.scenes) - 1
        while first > 0 and not self.scenes[first].opaque:
            first -= 1
        for scene in self.scenes[max(first, 0) :]:
            scene.draw(self.screen)
        indicator = getattr(self, "storage_indicator", None)  # game/scenes/therapist.py
        if indicator is not None:
            indicator(self.screen)
        from game.widgets.session_end import draw_session_end

        draw_session_end(self, self.screen)  # the planned length is over: a gentle signal
        self._draw_corner_hint()
        self.frames += 1

    def _draw_corner_hint(self) -> None:
        prog = self.corner_progress()
        if prog <= 0.15 or not self._corner:
            return
        from game.widgets.theme import ACCENT

        x, y, _t = next(iter(self._corner.values()))
        ring = pygame.Surface((120, 120), pygame.SRCALPHA)
        import math

        rect = ring.get_rect().inflate(-20, -20)
        pygame.draw.arc(
            ring, (*ACCENT, 200), rect, math.pi / 2, math.pi / 2 + 2 * math.pi * prog, 8
        )
        w, h = self.size  # the ring stays whole on screen, next to the finger
        cx, cy = min(max(int(x), 60), w - 60), min(max(int(y), 60), h - 60)
        self.screen.blit(ring, (cx - 60, cy - 60))

    def show_splash(self, scene: Scene) -> None:
        """Put ``scene`` on screen once, before the slower set-up (the database) is done; it is
        not pushed (nothing is logged) — push it afterwards."""
        scene.layout(self.size)
        scene.draw(self.screen)
        pygame.display.flip()

    def run(self, max_frames: int | None = None, on_first_frame: Callable | None = None) -> None:
        """The real loop: 60 fps pacing with pygame's clock."""
        clock = pygame.time.Clock()
        if not self.scenes:
            self.go_start()
        last = time.perf_counter()
        try:
            while self.running and self.scenes:
                now = time.perf_counter()
                dt, last = now - last, now
                self.step(min(dt, 0.25), pygame.event.get(), draw=self.visible)
                if self.visible:
                    pygame.display.flip()
                if self.frames == 1 and on_first_frame is not None:
                    on_first_frame()
                if max_frames is not None and self.frames >= max_frames:
                    break
                clock.tick(60)
        except BaseException:  # a crash or a stop signal: the session in progress is saved
            self.interrupted = True
            raise
        finally:
            self.close()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        runner = self.state.pop("therapist_session", None)  # a therapist's session ends with us
        if runner is not None and not getattr(runner, "ended", True):
            try:
                runner.end("interrupted" if self.interrupted else "abandoned")
            except Exception as exc:  # closing must never fail on the database
                log.warning("therapist session not ended cleanly: %s", exc)
        for scene in reversed(self.scenes):  # a camera mode's analysis thread stops with us
            close = getattr(scene, "close", None)
            if close is not None:
                try:
                    close()
                except Exception as exc:  # closing must never fail
                    log.warning("scene %s not closed cleanly: %s", scene.name, exc)
        self.event_log.record("session_end", frames=self.frames, game_time=round(self.time, 2))
        self.event_log.close()
        self._views.clear()
        from game.widgets import icons, theme

        theme.font.cache_clear()  # fonts die with pygame.quit(); a later App makes new ones
        icons.icon.cache_clear()
        self.sounds.close()
        pygame.quit()

    # --- screenshots -------------------------------------------------------------------------
    def screenshot(self, path: Path) -> None:
        self.draw()
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        pygame.image.save(self.screen, str(path))
