"""Build-a-Face, free draw (thesis §4.5, Fig. 4.12): the avatar on the left, the sketch panel
on the right, tools between them, the timeline strip at the bottom.

Pointer roles (one per pointer id, so fingers never disturb each other):
``stroke`` (drawing on a canvas; one at a time), ``edit`` (dragging an edit point), ``erase``
(rubbing canvases with the eraser), ``orbit`` (right button, two fingers, or one finger on the
avatar outside draw-on-face mode), ``face`` (a stroke drawn on the 3D avatar)."""

from __future__ import annotations

import logging

import numpy as np
import pygame

from engine.pose import Pose
from engine.sketch import canvas_curve, mesh_stroke
from engine.stroke import Stroke
from engine.timeline import Timeline, load_timeline, save_timeline
from game.avatar_view import AvatarView
from game.input import CANCEL, DOWN, MOVE, UP, Pointer
from game.scenes.base import UIScene
from game.scenes.character_select import load_characters, thumbnails
from game.scenes.face_editor import FaceEditor
from game.scenes.timeline_controller import TimelineController
from game.widgets import theme
from game.widgets.base import Card
from game.widgets.icons import icon
from game.widgets.sketch_panel import (
    GRAB_CANVAS,
    GRAB_NOW,
    HOLD_S,
    POINT_HIT,
    POINT_RADIUS,
    STILL_PX,
    SketchPanel,
)
from game.widgets.slider import Slider
from game.widgets.timeline_strip import DURATION_RANGE, KeyEntry, TimelineStrip

log = logging.getLogger(__name__)

PRESET_ORDER = ("neutral", "joy", "sadness", "anger", "fear", "disgust", "surprise")
EASE_ICON = {"cosine": "ease_smooth", "linear": "ease_linear", "catmull-rom": "ease_smooth"}
THUMB = 112
FACE_PREVIEW_EVERY = 4  # updates between live previews of a stroke drawn on the face
EDGE_MARGIN = 0.25  # strokes and point drags may reach a quarter canvas past its edges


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
        self.roles: dict[str, dict] = {}
        self.hot: str | None = None
        self.selected: str | None = None
        self.eraser = False
        self.face_mode = False
        self.chooser_open = False
        self.tl = TimelineController()
        self.toasts: list[list] = []  # [icon, x, y, time left]
        self._face_tick = 0
        self._stroke_dirty = False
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
        pb = min(b, (right_edge - left) // max(1, len(presets)) - m // 2)
        pb = max(64, pb)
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
        """The therapist's running session, when this scene records attempts into one."""
        runner = self.app.state.get("therapist_session")
        if self.attempt_mode and runner is not None and not getattr(runner, "ended", False):
            return runner
        return None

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
        """The saved pose's attempt, with the emotion it was built for (game.pose_emotion):
        the target, else the nearest preset (marked), a preset tap marked as a preset."""
        from game.camera.match import preset_poses
        from game.pose_emotion import pose_emotion

        target = getattr(runner.attempt, "emotion", None)
        pe = pose_emotion(
            self.character,
            self.editor.joints,
            preset_poses(self.app),
            target=target,
            preset_tap=self.editor.preset_tap,
        )
        if pe.score is not None:
            runner.score(pe.score)
        runner.end_attempt(success=True, emotion=pe.emotion, target_pose=pe.target_pose)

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
        """The child's own folder during a therapist's session (deleted with the child),
        else the shared one (game/storage/files.py)."""
        from game.storage.files import child_folder

        runner = self.app.state.get("therapist_session")
        child = runner.child.id if runner is not None and not runner.ended else None
        return child_folder(self.app.data_dir, "timelines", child)

    def save_timeline(self) -> None:
        import time as _time

        if not self.keys:
            return
        stamp = _time.strftime("%Y%m%d-%H%M%S", _time.localtime(self.app.wall_clock()))
        path = self.timelines_dir() / f"timeline-{stamp}.json"
        n = 1
        while path.exists():
            n += 1
            path = self.timelines_dir() / f"timeline-{stamp}-{n}.json"
        try:
            save_timeline(path, self.timeline())
        except OSError as exc:
            log.warning("timeline not saved: %s", exc)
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
        try:
            tl = load_timeline(path)
        except (OSError, ValueError) as exc:
            log.warning("timeline %s not opened: %s", path, exc)
            return False
        self.stop()
        keys = list(tl.keys)
        self.keys.clear()
        for i, k in enumerate(keys):
            dur = keys[i + 1].time - k.time if i + 1 < len(keys) else 1.0
            self.keys.append(
                KeyEntry(
                    k.pose, float(np.clip(dur, *DURATION_RANGE)), k.ease, self._thumbnail(k.pose)
                )
            )
        del self.keys[self.strip.capacity() :]
        self.loop = tl.loop
        self.strip.selected = None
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
            self._down(ev)
        elif ev.kind == MOVE:
            self._move(ev)
        elif ev.kind in (UP, CANCEL):
            self._up(ev)
            self._sync_widgets()

    def _edit_point_at(self, x: float, y: float):
        """(region, index, distance px) of the edit point dot nearest (x, y) within POINT_HIT,
        or None. A point of the canvas under the finger wins over a nearer one of the canvas
        next door (the lip canvases touch) unless that one is under the finger itself."""
        under = self.editor.rig.region_at(*self.panel.to_panel(x, y))
        best, best_d = None, float(POINT_HIT)
        for region, pts in self.panel.point_spots(self.editor.rig, self.editor.pose).items():
            d = np.hypot(pts[:, 0] - x, pts[:, 1] - y)
            i = int(np.argmin(d))
            cost = float(d[i]) + (POINT_RADIUS if under and region != under else 0.0)
            if cost < best_d:
                best, best_d = (region, i, float(d[i])), cost
        return best

    def _grab_now(self, hit, region_under) -> bool:
        """Grab at once (on the dot, or a touch off every canvas) or wait for a hold."""
        name, _, dist = hit
        h = self.panel.canvas_px(self.editor.rig.region(name).canvas).h
        return region_under is None or dist <= min(GRAB_NOW, GRAB_CANVAS * h)

    def _start_edit(self, pid, region: str, index: int, at) -> None:
        origin = self.editor.canvas_points(region)[index]
        self.roles[pid] = {
            "role": "edit",
            "region": region,
            "index": index,
            "moved": False,
            "point": None,
            "anchor": at,  # the finger moves the point by its own motion: no jump
            "origin": np.asarray(origin, np.float64),
        }
        self.hot = region

    def _clamped_sample(self, region: str, x: float, y: float):
        """A stroke sample at (x, y) px, clamped to the region's canvas with the margin edit
        point drags have (a quarter canvas each side): a pointer far outside the window never
        reaches the stroke. Returns (panel-normalized xy, window px)."""
        canvas = self.editor.rig.region(region).canvas
        c = np.clip(self.panel.px_to_canvas(canvas, x, y), -EDGE_MARGIN, 1 + EDGE_MARGIN)
        xy = canvas.denormalize(c[None])[0]
        px = self.panel.to_px(xy[None])[0]
        return (float(xy[0]), float(xy[1])), (float(px[0]), float(px[1]))

    def _start_stroke(self, pid, region: str, samples, px) -> bool:
        if any(r["role"] == "stroke" for r in self.roles.values()):
            return False
        self.roles[pid] = {"role": "stroke", "region": region, "samples": samples, "px": px}
        self.hot = region
        self.app.sounds.play("draw")
        return True

    def _region_at(self, x, y, margin: float = 0.0) -> str | None:
        """The canvas under (x, y); with ``margin`` px, the nearest canvas that close (a small
        finger that lands just outside a canvas still draws there)."""
        if not self.sketch_rect.collidepoint(x, y):
            return None
        region = self.editor.rig.region_at(*self.panel.to_panel(x, y))
        if region is not None or margin <= 0:
            return region
        best, best_d = None, margin
        for r in self.editor.rig.regions:
            cr = self.panel.canvas_px(r.canvas)
            dx = max(cr.left - x, 0, x - cr.right)
            dy = max(cr.top - y, 0, y - cr.bottom)
            d = float(np.hypot(dx, dy))
            if d <= best_d:
                best, best_d = r.name, d
        return best

    def _down(self, ev: Pointer) -> None:
        if self.sketch_rect.collidepoint(ev.x, ev.y):
            if ev.button != 1:
                return
            self.stop()
            if self.eraser:
                self.roles[ev.id] = {"role": "erase"}
                self._erase_at(ev.x, ev.y)
                return
            hit = self._edit_point_at(ev.x, ev.y)
            region = self._region_at(ev.x, ev.y, margin=self.px(24))
            if hit is not None and self._grab_now(hit, region):
                self._start_edit(ev.id, hit[0], hit[1], (ev.x, ev.y))
                return
            if region is None:
                return
            xy, px = self._clamped_sample(region, ev.x, ev.y)
            if hit is not None:  # near a point: a hold grabs it, a move draws a new stroke
                self.roles[ev.id] = {
                    "role": "pending",
                    "hit": hit[:2],
                    "region": region,
                    "start": (ev.x, ev.y),
                    "age": 0.0,
                    "samples": [(*xy, ev.t)],
                    "px": [px],
                }
                return
            self._start_stroke(ev.id, region, [(*xy, ev.t)], [px])
            return
        if self.avatar_rect.collidepoint(ev.x, ev.y):
            on_avatar = [p for p, r in self.roles.items() if r.get("avatar")]
            if ev.button == 3 or on_avatar:
                for p in on_avatar:  # a second finger turns the gesture into an orbit
                    if self.roles[p]["role"] == "face":
                        self.editor.preview(None)
                    self.roles[p] = {
                        "role": "orbit",
                        "avatar": True,
                        "last": self.roles[p].get("last", (ev.x, ev.y)),
                    }
                self.roles[ev.id] = {"role": "orbit", "avatar": True, "last": (ev.x, ev.y)}
                return
            local = (ev.x - self.avatar_rect.x, ev.y - self.avatar_rect.y)
            if self.eraser:
                region = self.view.pick_region(*local)
                if region is not None and self.editor.erase(region):
                    self.app.sounds.play("erase")
                return
            if self.face_mode and ev.button == 1:
                self.stop()
                self.roles[ev.id] = {
                    "role": "face",
                    "avatar": True,
                    "px": [local],
                    "last": (ev.x, ev.y),
                }
                return
            self.roles[ev.id] = {
                "role": "orbit",
                "avatar": True,
                "last": (ev.x, ev.y),
                "start": (ev.x, ev.y),
                "tap": True,
            }

    def _move(self, ev: Pointer) -> None:
        role = self.roles.get(ev.id)
        if role is None:
            if not ev.pressed:
                self.hot = self._region_at(ev.x, ev.y)
            return
        kind = role["role"]
        if kind == "pending":
            xy, px = self._clamped_sample(role["region"], ev.x, ev.y)
            role["samples"].append((*xy, ev.t))
            role["px"].append(px)
            if np.hypot(ev.x - role["start"][0], ev.y - role["start"][1]) > STILL_PX:
                self.roles.pop(ev.id)  # it moved before the hold: a new stroke
                if self._start_stroke(ev.id, role["region"], role["samples"], role["px"]):
                    self._stroke_dirty = True
            return
        if kind == "stroke":
            xy, px = self._clamped_sample(role["region"], ev.x, ev.y)
            if np.hypot(*(np.subtract(px, role["px"][-1]))) >= 1.0:
                role["samples"].append((*xy, ev.t))
                role["px"].append(px)
                self._stroke_dirty = True
        elif kind == "edit":
            canvas = self.editor.rig.region(role["region"]).canvas
            moved = self.panel.px_to_canvas(canvas, ev.x, ev.y) - self.panel.px_to_canvas(
                canvas, *role["anchor"]
            )
            p = np.clip(role["origin"] + moved, -EDGE_MARGIN, 1 + EDGE_MARGIN)
            role["point"], role["moved"] = p, True
            self.editor.preview(self.editor.moved_point_pose(role["region"], role["index"], p))
        elif kind == "erase":
            self._erase_at(ev.x, ev.y)
        elif kind == "orbit":
            lx, ly = role["last"]
            n = max(1, sum(1 for r in self.roles.values() if r["role"] == "orbit"))
            self.view.orbit((ev.x - lx) / n, (ev.y - ly) / n)
            role["last"] = (ev.x, ev.y)
            if role.get("tap") and np.hypot(ev.x - role["start"][0], ev.y - role["start"][1]) > 10:
                role["tap"] = False
        elif kind == "face":
            ar = self.avatar_rect
            local = (
                min(max(ev.x, ar.left), ar.right) - ar.x,
                min(max(ev.y, ar.top), ar.bottom) - ar.y,
            )
            if np.hypot(*(np.subtract(local, role["px"][-1]))) >= 1.0:
                role["px"].append(local)
                role["dirty"] = True

    def _up(self, ev: Pointer) -> None:
        role = self.roles.pop(ev.id, None)
        if role is None:
            return
        kind = role["role"]
        cancelled = ev.kind == CANCEL
        if kind == "pending":  # a quick still tap next to a point: it just picks the region
            self.selected = role["hit"][0]
            return
        if kind == "stroke":
            self.hot = None
            self._stroke_dirty = False
            samples = np.array(role["samples"], np.float64)
            if cancelled:
                self.editor.preview(None)
                return
            if len(samples) >= 2 and np.ptp(samples[:, :2], axis=0).max() > 0.004:
                curve = canvas_curve(self.editor.rig, role["region"], Stroke(samples))
                self.editor.set_curve(role["region"], curve, "canvas", len(samples))
                self.app.sounds.play("curve")
            else:
                self.editor.preview(None)
            self.selected = role["region"]
        elif kind == "edit":
            self.hot = None
            if role["moved"] and not cancelled:
                self.editor.move_point(role["region"], role["index"], role["point"])
                self.app.sounds.play("edit")
            else:
                self.editor.preview(None)
            self.selected = role["region"]
        elif kind == "orbit":
            if not any(r["role"] == "orbit" for r in self.roles.values()):
                self.view.release()  # the head springs back to the front
            if role.get("tap") and not cancelled:
                local = (ev.x - self.avatar_rect.x, ev.y - self.avatar_rect.y)
                region = self.view.pick_region(*local)
                if region is not None:
                    self.selected = region
        elif kind == "face":
            self.editor.preview(None)
            if cancelled or len(role["px"]) < 2:
                return
            result = self._face_curve(role["px"])
            if result is not None:
                region, curve = result
                self.editor.set_curve(region, curve, curve.kind, len(role["px"]))
                self.selected = region
                self.app.sounds.play("curve")

    def _face_curve(self, px):
        try:
            return mesh_stroke(
                self.editor.rig,
                self.view.camera,
                np.asarray(px, np.float64),
                self.editor.pose,
                self.editor.joints,
                whole_stroke=True,
            )
        except ValueError as exc:
            log.debug("face stroke ignored: %s", exc)
            return None

    def _erase_at(self, x, y) -> None:
        region = self._region_at(x, y)
        if region is not None and self.editor.erase(region):
            self.app.sounds.play("erase")
            if self.selected == region:
                self.selected = None
            self._sync_widgets()

    # --- update / draw ----------------------------------------------------------------------
    def update(self, dt: float) -> None:
        super().update(dt)
        self.view.update(dt)
        for pid, role in list(self.roles.items()):
            if role["role"] == "pending":
                role["age"] += dt
                if role["age"] >= HOLD_S:  # held still: grab the point
                    self._start_edit(pid, *role["hit"], role["start"])
        if self._stroke_dirty:  # the region follows the stroke live
            self._stroke_dirty = False
            for role in self.roles.values():
                if role["role"] == "stroke" and len(role["samples"]) >= 2:
                    samples = np.array(role["samples"], np.float64)
                    if np.ptp(samples[:, :2], axis=0).max() > 0.002:
                        curve = canvas_curve(self.editor.rig, role["region"], Stroke(samples))
                        self.editor.preview(self.editor.pose.with_curve(role["region"], curve))
        self._face_tick += 1
        if self._face_tick % FACE_PREVIEW_EVERY == 0:
            for role in self.roles.values():
                if role["role"] == "face" and role.get("dirty") and len(role["px"]) >= 2:
                    role["dirty"] = False
                    result = self._face_curve(role["px"])
                    if result is not None:
                        self.editor.preview(self.editor.pose.with_curve(*result))
                        role["region"] = result[0]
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

    def display_joints(self) -> np.ndarray:
        if self.anim_pose is not None:
            return self.editor.joints_for(self.anim_pose)
        return self.editor.joints

    def glow_region(self) -> str | None:
        if self.hot is not None:
            return self.hot
        for role in self.roles.values():
            if role["role"] == "face" and role.get("region"):
                return role["region"]
        if self.slider._owner is not None:
            return self.selected
        return None

    def draw(self, surface) -> None:
        surface.blit(self._static(surface), (0, 0))
        ar = self.avatar_rect
        img = self.view.surface(self.display_joints(), self.glow_region())
        surface.blit(img, ar)
        for role in self.roles.values():
            if role["role"] == "face" and len(role["px"]) >= 2:
                pts = [(ar.x + x, ar.y + y) for x, y in role["px"]]
                theme.thick_polyline(surface, theme.PEACH, pts, 5)
        live = None
        live_px = None
        for role in self.roles.values():
            if role["role"] == "stroke":
                live, live_px = role["region"], role["px"]
        dragging = next(
            ((r["region"], r["index"]) for r in self.roles.values() if r["role"] == "edit"), None
        )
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
