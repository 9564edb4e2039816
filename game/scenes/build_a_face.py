"""Build-a-Face, free draw (thesis §4.5, Fig. 4.12): the avatar on the left, the sketch panel
on the right, tools between them, the timeline strip at the bottom.

The scene lays out and wires the widgets; each thing it wires lives in its own module: the
face being edited (face_editor.py: pose, history, effort log), the pointers on the sketch panel
and the avatar (sketch_pointers.py: strokes, edit points, eraser, orbit, strokes on the face),
the timeline (timeline_controller.py: keys, playback; timeline_store.py: its files), the export
flow (export.py) and the session's attempts (build_attempts.py)."""

from __future__ import annotations

import logging

import numpy as np
import pygame

from engine.pose import Pose
from engine.timeline import Timeline
from game.avatar_view import AvatarView
from game.input import CANCEL, DOWN, MOVE, UP, Pointer
from game.scenes.base import UIScene
from game.scenes.build_attempts import finish_pose_attempt, running_session
from game.scenes.character_select import load_characters, thumbnails
from game.scenes.face_editor import FaceEditor
from game.scenes.sketch_pointers import SketchPointers
from game.scenes.timeline_controller import TimelineController
from game.scenes.timeline_store import read_timeline_keys, save_timeline_file, timelines_dir
from game.widgets import theme
from game.widgets.base import Card
from game.widgets.icons import icon
from game.widgets.sketch_panel import (
    SketchPanel,
)
from game.widgets.slider import Slider
from game.widgets.timeline_strip import KeyEntry, TimelineStrip

log = logging.getLogger(__name__)

PRESET_ORDER = ("neutral", "joy", "sadness", "anger", "fear", "disgust", "surprise")
EASE_ICON = {"cosine": "ease_smooth", "linear": "ease_linear", "catmull-rom": "ease_smooth"}
THUMB = 112


class BuildAFaceScene(UIScene):
    name = "build_a_face"
    # During a therapist's session every saved pose is one attempt of this mode (its time to
    # create and its curves created/modified/deleted are the report's effort measures).
    attempt_mode: str | None = "build"
    # Build-a-Face keeps the child's face and timeline while they visit the menus; a mode built
    # on it (Mimic) starts from a fresh neutral face and keeps nothing.
    keeps_face = True

    # the timeline's state lives in its controller (game/scenes/timeline_controller.py)
    keys = property(lambda self: self.tl.keys, lambda self, v: setattr(self.tl, "keys", v))
    loop = property(lambda self: self.tl.loop, lambda self, v: setattr(self.tl, "loop", v))
    playing = property(lambda self: self.tl.playing, lambda self, v: setattr(self.tl, "playing", v))
    play_t = property(lambda self: self.tl.play_t, lambda self, v: setattr(self.tl, "play_t", v))
    anim_pose = property(
        lambda self: self.tl.anim_pose, lambda self, v: setattr(self.tl, "anim_pose", v)
    )

    # the pointers' state lives in game/scenes/sketch_pointers.py
    roles = property(lambda self: self.pointers.roles)
    hot = property(lambda self: self.pointers.hot, lambda self, v: setattr(self.pointers, "hot", v))

    def __init__(self, app, character_id: str | None = None) -> None:
        self.chars = load_characters(app)
        if not self.chars:
            raise RuntimeError("no characters to play with")
        cid = character_id or app.state.get("character") or next(iter(self.chars))
        if cid not in self.chars:
            cid = next(iter(self.chars))
        self.character = self.chars[cid]
        self.editor = FaceEditor(self.character, app.event_log, lambda: app.time)
        self.view = AvatarView(app, self.character, (512, 512))
        self.pointers = SketchPointers(self)
        self.selected: str | None = None
        self.eraser = False
        self.face_mode = False
        self.chooser_open = False
        self.tl = TimelineController()
        self.toasts: list[list] = []  # [icon, x, y, time left]
        saved = app.state.get("face") if self.keeps_face else None
        if saved:  # back from the mode select: the face and timeline are still there
            from engine.history import History
            from game.scenes.face_editor import fit_pose

            history = saved["history"]
            fitted = fit_pose(self.character.rig, history.pose)
            self.editor.history = history if fitted.same(history.pose) else History(fitted)
            self.keys.extend(saved["keys"])
            self.loop = saved["loop"]
            if saved.get("character") != self.character.id:
                for k in self.keys:
                    k.pose = fit_pose(self.character.rig, k.pose)
                    k.thumb = None
        super().__init__(app)
        for k in self.keys:
            if k.thumb is None:
                k.thumb = self._thumbnail(k.pose)

    # --- layout ----------------------------------------------------------------------------
    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        m = self.px(12)
        bar = self.px(84)
        strip_h = self.px(158)
        tools_w = self.px(92)
        self.thumb_px = self.px(THUMB)
        b = self.px(72)
        mid_top = bar + m
        mid_h = h - bar - strip_h - 3 * m
        side = int(min(mid_h, (w - tools_w - 5 * m) / 2))
        self.sketch_rect = pygame.Rect(w - m - side, mid_top + (mid_h - side) // 2, side, side)
        tools_x = self.sketch_rect.left - m - tools_w
        self.avatar_rect = pygame.Rect(m, mid_top, tools_x - 2 * m, mid_h)
        self.view.resize(self.avatar_rect.size)
        bg_fn = getattr(self.app.provider, "sketch_background", None)
        self.panel = SketchPanel(self.sketch_rect, bg_fn)

        # top bar
        y = (bar - b) // 2 + self.px(4)
        self.button(pygame.Rect(m, y, b, b), "back", self.back, name="back")
        self.char_button = self.button(
            pygame.Rect(m + b + m, y, b, b), None, self.toggle_chooser, name="character"
        )
        self.char_button.image = self._thumb_of(self.character.id)
        self.sound_button = self.button(
            pygame.Rect(w - m - b, y, b, b), self._sound_icon(), self.toggle_sound, name="sound"
        )
        self.redo_button = self.button(
            pygame.Rect(w - 2 * (m + b), y, b, b), "redo", self.redo, name="redo"
        )
        self.undo_button = self.button(
            pygame.Rect(w - 3 * (m + b), y, b, b), "undo", self.undo, name="undo"
        )
        presets = self._preset_names()
        left, right_edge = m + 2 * (b + m), w - 3 * (m + b) - m
        # the presets share the room between the character and undo buttons (never over them:
        # at 800x600 a 64 px floor pushed the surprise face onto the undo button)
        pb = min(b, (right_edge - left + m // 2) // max(1, len(presets)) - m // 2)
        pb = max(40, pb)
        total = len(presets) * (pb + m // 2) - m // 2
        x0 = max(left, min((w - total) // 2, right_edge - total))
        for i, name in enumerate(presets):
            r = pygame.Rect(x0 + i * (pb + m // 2), (bar - pb) // 2 + self.px(4), pb, pb)
            self.button(
                r,
                f"face_{name}",
                lambda n=name: self.use_preset(n),
                name=f"preset_{name}",
                icon_scale=0.8,
                radius=pb // 2,
                sound="preset",
            )

        # avatar overlays
        ar = self.avatar_rect
        self.front_button = self.button(
            pygame.Rect(ar.right - m - b, ar.y + m, b, b),
            "face_front",
            self.face_front,
            name="face_front",
        )
        self.mode_button = self.button(
            pygame.Rect(ar.x + m, ar.y + m, b, b),
            "draw_on_face",
            self.toggle_face_mode,
            name="draw_on_face",
        )

        # tools column: eraser, reset, the exaggeration slider
        tx = tools_x + (tools_w - b) // 2
        ty = mid_top
        gap = self.px(10)
        self.eraser_button = self.button(
            pygame.Rect(tx, ty, b, b), "eraser", self.toggle_eraser, name="eraser"
        )
        self.reset_button = self.button(
            pygame.Rect(tx, ty + b + gap, b, b), "reset", self.reset, name="reset", sound="erase"
        )
        icon_h = self.px(40)
        sy = ty + 2 * (b + gap) + icon_h
        self.slider = Slider(
            pygame.Rect(tx, sy, b, max(b * 2, mid_top + mid_h - sy - icon_h)),
            0.3,
            3.0,
            1.0,
            self.d_preview,
            self.d_commit,
        )
        self.ui.add(self.slider)

        # timeline strip
        sy = h - m - strip_h
        self.save_pose_button = self.button(
            pygame.Rect(m, sy + (strip_h - self.px(96)) // 2, self.px(96), self.px(96)),
            "save_pose",
            self.save_pose,
            name="save_pose",
            fill=theme.PEACH_SOFT,
            sound="save",
        )
        right = [
            ("play", self.toggle_play, "play"),
            ("loop", self.toggle_loop, "loop"),
            ("disk", self.save_timeline, "save_timeline"),
            ("folder", self.open_timeline, "open_timeline"),
            ("film", self.open_export, "export"),
        ]
        bx = w - m - len(right) * (b + m // 2)
        for i, (ic, fn, name) in enumerate(right):
            r = pygame.Rect(bx + i * (b + m // 2), sy + (strip_h - b) // 2, b, b)
            btn = self.button(r, ic, fn, name=name)
            if name == "play":
                self.play_button = btn
            if name == "loop":
                self.loop_button = btn
        self.loop_button.toggled = self.loop
        strip_x = self.save_pose_button.rect.right + m
        self.strip = TimelineStrip(
            pygame.Rect(strip_x, sy, bx - m - strip_x, strip_h),
            on_tap=self.tap_key,
            on_reorder=self.reorder_keys,
            on_remove=self.remove_key,
            on_scrub=self.scrub,
        )
        self.strip.keys = self.keys
        self.ui.add(self.strip)

        # key popover (duration, easing) above the selected key
        self.key_buttons = [
            self.button(
                pygame.Rect(0, 0, b, b),
                "minus",
                lambda: self.change_duration(-0.25),
                name="duration_minus",
            ),
            self.button(
                pygame.Rect(0, 0, b, b),
                "plus",
                lambda: self.change_duration(0.25),
                name="duration_plus",
            ),
            self.button(pygame.Rect(0, 0, b, b), "ease_smooth", self.cycle_ease, name="ease"),
        ]
        # character chooser popup (a card with one tile per character)
        self.chooser_buttons = []
        cx = self.char_button.rect.x
        tile = self.px(120)
        self.chooser_card = Card(
            pygame.Rect(cx - m, bar, len(self.chars) * (tile + m) + m, tile + 2 * m)
        )
        self.ui.add(self.chooser_card)
        for i, cid in enumerate(self.chars):
            r = pygame.Rect(cx + i * (self.px(120) + m), bar + m, self.px(120), self.px(120))
            btn = self.button(
                r,
                None,
                lambda c=cid: self.switch_character(c),
                name=f"switch_{cid}",
                label=self.chars[cid].name,
                radius=24,
            )
            btn.image = self._thumb_of(cid)
            self.chooser_buttons.append(btn)
        self._sync_widgets()

    def _preset_names(self) -> list[str]:
        """Presets that load (cached on the App): a missing one never shows a dead button."""
        cache = self.app.state.setdefault("presets", {})
        if "_names" not in cache:
            try:
                names = list(self.app.provider.presets())
            except Exception as exc:
                log.info("no presets: %s", exc)
                names = []
            ok = []
            for n in names:
                try:
                    cache[n] = self.app.provider.preset(n)
                    ok.append(n)
                except Exception as exc:
                    log.info("preset %s unavailable: %s", n, exc)
            cache["_names"] = [p for p in PRESET_ORDER if p in ok] + [
                p for p in ok if p not in PRESET_ORDER
            ]
        return cache["_names"]

    def _thumb_of(self, cid: str):
        try:
            return thumbnails(self.app, self.thumb_px).get(cid)
        except Exception as exc:
            log.info("no thumbnail: %s", exc)
            return None

    def _sound_icon(self) -> str:
        return "sound_on" if self.app.sounds.enabled else "sound_off"

    def _sync_widgets(self) -> None:
        self.eraser_button.toggled = self.eraser
        self.mode_button.toggled = self.face_mode
        self.undo_button.enabled = self.editor.history.can_undo
        self.redo_button.enabled = self.editor.history.can_redo
        self.front_button.enabled = not self.view.is_front
        self.play_button.icon_name = "pause" if self.playing else "play"
        self.play_button.enabled = len(self.keys) >= 2
        self.loop_button.toggled = self.loop
        self.save_pose_button.enabled = len(self.keys) < self.strip.capacity()
        for name in ("save_timeline", "export"):
            self.find_button(name).enabled = len(self.keys) >= 1
        self.slider.enabled = self.selected is not None
        if self.selected is not None and not self.slider._owner:
            self.slider.value = self.editor.pose.d_factor(self.selected)
        sel = self.strip.selected
        show = sel is not None and sel < len(self.keys)
        for btn in self.key_buttons:
            btn.visible = show
        if show:
            tile = self.strip.tile_rect(sel)
            b = self.key_buttons[0].rect.w
            gap = self.px(6)
            total = 3 * b + 2 * gap + self.px(70)
            x = max(
                self.strip.rect.x, min(tile.centerx - total // 2, self.strip.rect.right - total)
            )
            y = self.strip.rect.top - b - self.px(10)
            self.key_buttons[0].rect.topleft = (x, y)
            self.key_buttons[1].rect.topleft = (x + b + gap + self.px(70), y)
            self.key_buttons[2].rect.topleft = (x + 2 * (b + gap) + self.px(70), y)
            self.key_buttons[2].icon_name = EASE_ICON[self.keys[sel].ease]
            self.key_buttons[2].toggled = self.keys[sel].ease == "catmull-rom"
            self.popover_rect = pygame.Rect(x - gap, y - gap, total + 2 * gap, b + 2 * gap)
        for btn in self.chooser_buttons:
            btn.visible = self.chooser_open
        self.chooser_card.visible = self.chooser_open
        self.char_button.toggled = self.chooser_open

    # --- tools -------------------------------------------------------------------------------
    def back(self) -> None:
        runner = self._session()
        if runner is not None and runner.attempt is not None:
            runner.end_attempt(success=False, status="abandoned")  # a pose left unsaved
        # the face and its timeline wait for the child's return (App.forget_child clears them)
        if not self.keeps_face:
            self.app.pop()
            return
        self.app.state["face"] = {
            "history": self.editor.history,
            "keys": list(self.keys),
            "loop": self.loop,
            "character": self.character.id,
        }
        self.app.pop()

    def toggle_sound(self) -> None:
        self.app.set_sound(not self.app.sounds.enabled)
        self.sound_button.icon_name = self._sound_icon()

    def toggle_chooser(self) -> None:
        self.chooser_open = not self.chooser_open
        self._sync_widgets()

    def _popover_open(self) -> bool:
        return self.strip.selected is not None and self.key_buttons[0].visible

    def close_popovers(self) -> None:
        """Close the key popover (duration, easing) and the character chooser."""
        self.strip.selected = None
        self.chooser_open = False
        self._sync_widgets()

    def switch_character(self, cid: str) -> None:
        self.chooser_open = False
        self.strip.selected = None  # the key popover does not follow into another character
        if cid != self.character.id and cid in self.chars:
            self.character = self.chars[cid]
            self.editor.set_character(self.character)
            self.view.set_character(self.character)
            self.app.state["character"] = cid
            self.char_button.image = self._thumb_of(cid)
            for k in self.keys:
                k.thumb = self._thumbnail(k.pose)
            self.app.sounds.play("swap")
        self._sync_widgets()

    def toggle_eraser(self) -> None:
        self.eraser = not self.eraser
        self._sync_widgets()

    def toggle_face_mode(self) -> None:
        self.face_mode = not self.face_mode
        self._sync_widgets()

    def face_front(self) -> None:
        self.view.face_front()
        self._sync_widgets()

    def undo(self) -> None:
        self.stop()
        self.editor.undo()
        self._sync_widgets()

    def redo(self) -> None:
        self.stop()
        self.editor.redo()
        self._sync_widgets()

    def reset(self) -> None:
        self.stop()
        self.editor.reset()
        self.selected = None
        self._sync_widgets()

    def use_preset(self, name: str) -> None:
        self.stop()
        pose = self.app.state.get("presets", {}).get(name)
        if pose is None:
            return
        self.editor.load_preset(name, pose)
        self._sync_widgets()

    def d_preview(self, value: float) -> None:
        if self.selected is not None:
            self.editor.preview(self.editor.d_pose(self.selected, value))

    def d_commit(self, value: float) -> None:
        if self.selected is not None:
            self.editor.set_d(self.selected, value)
        self._sync_widgets()

    # --- timeline ---------------------------------------------------------------------------
    def _thumbnail(self, pose: Pose):
        try:
            return self.view.thumbnail(self.editor.joints_for(pose), (self.thumb_px, self.thumb_px))
        except Exception as exc:
            log.info("thumbnail failed: %s", exc)
            return None

    def _session(self):
        return running_session(self.app, self.attempt_mode)

    def enter(self) -> None:
        super().enter()
        runner = self._session()
        if runner is not None and runner.attempt is None:
            runner.begin_attempt(self.attempt_mode)

    def save_pose(self) -> None:
        if len(self.keys) >= self.strip.capacity():
            return
        pose = self.editor.pose
        self.keys.append(KeyEntry(pose, 1.0, "cosine", self._thumbnail(pose)))
        self.editor.pose_saved(len(self.keys) - 1)
        runner = self._session()
        if runner is not None:  # this pose is done; the next one starts now
            self._finish_attempt(runner)
            runner.begin_attempt(self.attempt_mode)
        self.strip.selected = None
        r = self.strip.tile_rect(len(self.keys) - 1)
        self.toast("check", r.center)
        self._sync_widgets()

    def _finish_attempt(self, runner) -> None:
        finish_pose_attempt(
            self.app, runner, self.character, self.editor.joints, self.editor.preset_tap
        )

    def tap_key(self, i: int) -> None:
        self.stop()
        self.editor.load_pose(self.keys[i].pose)
        self.strip.selected = None if self.strip.selected == i else i
        self.app.sounds.play("tap")
        self._sync_widgets()

    def reorder_keys(self, i: int, j: int) -> None:
        self.tl.reorder(i, j)
        self.strip.selected = j if self.strip.selected is not None else None
        self.app.event_log.record("timeline_reordered", source=i, target=j)
        self.app.sounds.play("edit")
        self._sync_widgets()

    def remove_key(self, i: int) -> None:
        self.tl.remove(i)
        self.strip.selected = None
        self.app.event_log.record("timeline_removed", index=i, remaining=len(self.keys))
        self.app.sounds.play("erase")
        if len(self.keys) < 2:
            self.stop()
        self._sync_widgets()

    def _selected_key(self) -> int | None:
        i = self.strip.selected
        return i if i is not None and i < len(self.keys) else None

    def change_duration(self, delta: float) -> None:
        i = self._selected_key()
        if i is not None:
            self.tl.change_duration(i, delta)

    def cycle_ease(self) -> None:
        i = self._selected_key()
        if i is not None:
            self.tl.cycle_ease(i)
            self._sync_widgets()

    def timeline(self) -> Timeline:
        return self.tl.timeline()

    def toggle_play(self) -> None:
        if self.playing:
            self.tl.pause()
        elif self.tl.play(self.strip.playhead):
            self.strip.selected = None  # nothing covers the avatar while it plays
            self.chooser_open = False
            self.app.event_log.record(
                "timeline_played",
                keys=len(self.keys),
                duration=self.timeline().duration,
                loop=self.loop,
            )
        self._sync_widgets()

    def stop(self) -> None:
        self.tl.stop()
        self.strip.playhead = None
        if hasattr(self, "play_button"):
            self._sync_widgets()

    def toggle_loop(self) -> None:
        self.loop = not self.loop
        self._sync_widgets()

    def scrub(self, f: float) -> None:
        if self.tl.scrub(f, self.editor.rig):
            self._sync_widgets()

    def timelines_dir(self):
        return timelines_dir(self.app)

    def save_timeline(self) -> None:
        if not self.keys:
            return
        path = save_timeline_file(self.app, self.timeline())
        if path is None:
            return
        self.app.event_log.record("timeline_saved", file=path.name, keys=len(self.keys))
        self.app.sounds.play("save")
        self.toast("check", self.find_button("save_timeline").rect.center)
        self.last_saved = path

    def open_timeline(self) -> None:
        from game.scenes.timeline_files import TimelineFilesScene

        self.app.push(
            TimelineFilesScene(
                self.app, self.timelines_dir(), self.load_timeline_file, self.view, self.editor
            )
        )

    def load_timeline_file(self, path) -> bool:
        read = read_timeline_keys(path, self.strip.capacity(), self._thumbnail)
        if read is None:
            return False
        self.stop()
        self.keys[:] = read[0]
        self.loop = read[1]
        self.strip.selected = None
        if self.keys:  # the face shows where the animation starts, ready to edit
            self.editor.load_pose(self.keys[0].pose, source="timeline_file")
        self.app.event_log.record(
            "timeline_opened", file=str(getattr(path, "name", path)), keys=len(self.keys)
        )
        self._sync_widgets()
        return True

    def open_export(self) -> None:
        from game.scenes.export import ExportScene

        if self.keys:
            self.stop()
            self.app.push(ExportScene(self.app, self))

    def toast(self, icon_name: str, pos) -> None:
        self.toasts.append([icon_name, pos[0], pos[1], 1.4])

    # --- pointers ---------------------------------------------------------------------------
    def pointer(self, ev: Pointer) -> None:
        if ev.kind == DOWN and self.chooser_open:
            if not any(b.hit(ev.x, ev.y) for b in self.chooser_buttons + [self.char_button]):
                self.chooser_open = False
                self._sync_widgets()
        if ev.kind == DOWN and self._popover_open():
            # a tap anywhere but the popover or the timeline closes the key popover
            if not self.popover_rect.collidepoint(ev.x, ev.y) and not self.strip.rect.collidepoint(
                ev.x, ev.y
            ):
                self.close_popovers()
        if self.ui.pointer(ev):
            if ev.kind in (UP, CANCEL):
                self._sync_widgets()
            return
        if ev.kind == DOWN:
            self.pointers.down(ev)
        elif ev.kind == MOVE:
            self.pointers.move(ev)
        elif ev.kind in (UP, CANCEL):
            self.pointers.up(ev)
            self._sync_widgets()

    # --- update / draw ----------------------------------------------------------------------
    def update(self, dt: float) -> None:
        super().update(dt)
        self.view.update(dt)
        self.pointers.update(dt)
        if self.playing:
            head, ended = self.tl.advance(dt, self.editor.rig)
            if head is not None:
                self.strip.playhead = head
            if ended:
                self._sync_widgets()
        for t in self.toasts:
            t[3] -= dt
        self.toasts = [t for t in self.toasts if t[3] > 0]
        self.front_button.enabled = not self.view.is_front

    def busy_rects(self):
        """Where overlays (the end-of-session badge) must not sit: the drawing areas."""
        return [self.sketch_rect, self.avatar_rect]

    def display_joints(self) -> np.ndarray:
        if self.anim_pose is not None:
            return self.editor.joints_for(self.anim_pose)
        return self.editor.joints

    def glow_region(self) -> str | None:
        if self.hot is not None:
            return self.hot
        if self.pointers.face_region() is not None:
            return self.pointers.face_region()
        if self.slider._owner is not None:
            return self.selected
        return None

    def draw(self, surface) -> None:
        surface.blit(self._static(surface), (0, 0))
        ar = self.avatar_rect
        img = self.view.surface(self.display_joints(), self.glow_region())
        surface.blit(img, ar)
        for px in self.pointers.face_strokes():
            theme.thick_polyline(surface, theme.PEACH, [(ar.x + x, ar.y + y) for x, y in px], 5)
        live, live_px = self.pointers.live_stroke()
        dragging = self.pointers.dragging()
        self.panel.draw(
            surface,
            self.editor.rig,
            self.anim_pose if self.anim_pose is not None else self.editor.shown_pose,
            hot=self.hot,
            selected=self.selected,
            live=live,
            live_px=live_px,
            dragging=dragging,
            eraser=self.eraser,
            show_points=self.anim_pose is None,  # the animation shows its curves, no handles
        )
        if self.strip.selected is not None and self.key_buttons[0].visible:
            theme.rounded(surface, self.popover_rect, theme.PANEL, 20, border=2, shadow=True)
        self.ui.draw(surface)
        if self.key_buttons[0].visible:
            k = self.keys[self.strip.selected]
            r0, r1 = self.key_buttons[0].rect, self.key_buttons[1].rect
            theme.text(
                surface, f"{k.duration:g}s", ((r0.right + r1.left) // 2, r0.centery), self.px(30)
            )
        self._draw_slider_icons(surface)
        for name, x, y, left in self.toasts:
            alpha = int(255 * min(1.0, left / 0.5))
            img = icon(name, self.px(48), theme.GREEN).copy()
            img.set_alpha(alpha)
            surface.blit(img, img.get_rect(center=(x, y - self.px(60) * (1.4 - left))))

    def _static(self, surface) -> pygame.Surface:
        """Background and the avatar panel's frame, opaque, cached per size and mode."""
        key = (surface.get_size(), self.face_mode, tuple(self.avatar_rect))
        if getattr(self, "_static_key", None) != key:
            img = pygame.Surface(surface.get_size())
            self.draw_background(img)
            ar = self.avatar_rect
            border = theme.GLOW if self.face_mode else theme.PANEL_EDGE
            theme.rounded(img, ar.inflate(8, 8), border, 26)
            theme.rounded(img, ar, theme.AVATAR_BG, 22)
            self._static_img = img.convert() if pygame.display.get_surface() else img
            self._static_key = key
        return self._static_img

    def _draw_slider_icons(self, surface) -> None:
        r = self.slider.rect
        col = theme.INK if self.slider.enabled else theme.PANEL_EDGE
        small = icon("face", self.px(26), col)
        big = icon("face_surprise", self.px(34), col)
        surface.blit(big, big.get_rect(midbottom=(r.centerx, r.top - 2)))
        surface.blit(small, small.get_rect(midtop=(r.centerx, r.bottom + 2)))
