"""Become the character: the child's own face drives the avatar, live, through the stroke core.

- The avatar fills the middle of the screen and follows the child; the camera preview, mirrored,
  sits small in the bottom-right corner. Sides pair as in a mirror: the child raises their left
  eyebrow and the avatar's brow on the same side of the screen rises.
- First a calm face (as in Mirror: a visible step with a progress bar, skippable; skipping keeps
  the fitted human neutral).
- Each analysed frame becomes a Pose of canvas curves (``game.camera.performer`` →
  ``analysis.performance``), solved by ``engine.solve`` like a drawn stroke; the One Euro filter
  smooths; no face: the avatar eases back to neutral and a kind message shows.
- The record button counts 3-2-1 and records up to 20 s; the take is reduced to a few keys
  (``engine.keyreduce``), saved in ``<data dir>/timelines/`` and opened in Build-a-Face, every
  key a normal editable pose.

Analysis runs on its own thread (``game.camera.worker.AnalysisWorker``), as in Mirror; tests
pass ``threaded=False`` and pump frames with the game time."""

from __future__ import annotations

import logging
import math
import tempfile
from pathlib import Path

import pygame

from game.avatar_view import AvatarView
from game.camera.calibration import CalibrationStep
from game.camera.countdown import Countdown
from game.camera.match import preset_poses
from game.camera.performer import MAX_S, Performer, Recorder
from game.camera.source import make_analyzer, open_camera, source_ok
from game.camera.texts import camera_message, face_message
from game.camera.worker import AnalysisWorker
from game.i18n import _
from game.input import Pointer
from game.scenes.base import UIScene
from game.scenes.become_tile import REC_RED
from game.scenes.character_select import load_characters
from game.widgets import theme
from game.widgets.camera_view import (
    draw_card,
    draw_face_ring,
    draw_ring,
    draw_wrapped,
    frame_surface,
)
from game.widgets.icons import icon

log = logging.getLogger(__name__)


class BecomeView(AvatarView):
    """The avatar framed close (the head fills a smaller render: it is re-rendered for every
    camera frame, and llvmpipe's cost grows with the pixels)."""

    zoom = 0.62

    @property
    def camera(self):
        from engine import camera as cam

        target, distance = cam.framing(self.character.mesh.bounds)
        w, h = self.size
        return cam.orbit(target, distance * self.zoom * max(1.0, h / w), self.yaw, self.pitch, w, h)


VISIBLE_PX = 0.25  # a new pose moving no vertex further than this on screen is not re-rendered
RENDER_FRACTION = 0.7  # the avatar's render square, as a share of its panel's shorter side (Speed)


def make_performance(character, presets):
    """The character's face → pose mapping, or None (a character without the standard layout
    or presets cannot follow a face)."""
    from analysis.performance import Performance
    from analysis.reading import Reading

    if character is None or not presets:
        return None
    try:  # with the reading check: the avatar reads as what match reads (docs/become.md)
        return Performance(character.rig, presets, reading=Reading(character, presets))
    except (ValueError, KeyError, OSError) as exc:
        log.warning("%s cannot follow a face: %s", getattr(character, "id", "?"), exc)
        return None


class BecomeScene(UIScene):
    name = "become"

    def __init__(self, app, *, threaded: bool = True, calibrate: bool = True, source=None,
                 analyzer_factory=None, max_fps: float = 30.0) -> None:  # fmt: skip
        self.chars = load_characters(app)
        cid = app.state.get("character") or next(iter(self.chars), None)
        if cid not in self.chars:
            cid = next(iter(self.chars), None)
        self.character = self.chars.get(cid) if cid else None
        self.performance = make_performance(self.character, preset_poses(app))
        self.performer = Performer(self.performance) if self.performance else None
        self.view = BecomeView(app, self.character, (512, 512)) if self.performer else None
        self.worker = AnalysisWorker(
            source if source is not None else open_camera(app),
            analyzer_factory or (lambda: make_analyzer(mirrored=True)),
            threaded=threaded,
            max_fps=max_fps,
        )
        self.calibration = CalibrationStep(app, self.worker, "become", enabled=calibrate)
        if not calibrate:
            self.calibration.done = True
        self.recorder = Recorder()
        self.countdown = Countdown()
        self.result = None
        self._seen = 0
        self._camera_state = None
        self._preview: pygame.Surface | None = None
        self._preview_seq = -1
        self._static: pygame.Surface | None = None
        self._closed = False
        self.shown_seq = 0  # the analysed frame whose pose is on screen (bench: latency)
        self.shown_t: float | None = None  # that frame's capture stamp
        self.pose_seq = 0  # the analysed frame the performer's pose comes from
        self.pose_t: float | None = None
        self.take = None  # the last recording's Timeline
        self._drawn = None  # the joints of the avatar image on screen
        self._checked = (None, None, None, None)  # _joints_to_draw's last question, answer
        self._last_key = None  # what the screen shows (draw skips an unchanged screen)
        self._last_pointer = -1e9
        super().__init__(app)

    # --- layout ---------------------------------------------------------------------------
    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        m = self.px(16)
        b = self.px(72)
        top = b + 2 * m
        self.back_button(m, b)
        self.sound_button = self.button(
            pygame.Rect(w - m - b, m, b, b), self._sound_icon(), self.toggle_sound, name="sound"
        )
        side = min(h - top - m, int(w * 0.5))
        self.avatar_rect = pygame.Rect((w - side) // 2, top, side, h - top - m)
        rs = int(min(self.avatar_rect.size) * RENDER_FRACTION)
        self.render_rect = pygame.Rect(0, 0, rs, rs)
        self.render_rect.center = (
            self.avatar_rect.centerx,
            self.avatar_rect.y + self.avatar_rect.w // 2,
        )
        if self.view is not None:
            self.view.resize(self.render_rect.size)
        col_l = pygame.Rect(m, top, self.avatar_rect.x - 2 * m, h - top - m)
        col_r = pygame.Rect(self.avatar_rect.right + m, top, w - self.avatar_rect.right - 2 * m,
                            h - top - m)  # fmt: skip
        self.card_rect = pygame.Rect(col_l.x, col_l.y, col_l.w, min(col_l.h // 2, self.px(300)))
        rb = min(self.px(132), col_l.w - self.px(40))
        self.record_button = self.button(
            pygame.Rect(col_l.centerx - rb // 2, self.card_rect.bottom + self.px(56), rb, rb),
            "record",
            self.toggle_record,
            name="record",
            radius=rb // 2,
            icon_scale=0.5,
            fill=theme.PANEL,
        )
        pw = min(col_r.w, self.px(300))
        ph = pw * 3 // 4
        self.preview_rect = pygame.Rect(col_r.right - pw, col_r.bottom - ph, pw, ph)
        sb = self.px(72)
        self.skip_button = self.button(
            pygame.Rect(self.card_rect.centerx - sb // 2, self.card_rect.bottom - sb - m, sb, sb),
            "next",
            self.skip_calibration,
            name="skip_calibration",
        )
        rb = self.px(64)
        pr = self.preview_rect
        self.redo_button = self.button(  # a grown-up: make the calm face again
            pygame.Rect(pr.right - rb - self.px(8), pr.y - rb - self.px(12), rb, rb),
            "face_neutral",
            self.redo_calibration,
            name="redo_calibration",
            icon_scale=0.7,
            radius=rb // 2,
        )
        self._static = None
        self._sync()

    def _sound_icon(self) -> str:
        return "sound_on" if self.app.sounds.enabled else "sound_off"

    def toggle_sound(self) -> None:
        self.app.set_sound(not self.app.sounds.enabled)
        self.sound_button.icon_name = self._sound_icon()

    def _sync(self) -> None:
        if not hasattr(self, "record_button"):
            return
        stage = self.stage
        self.skip_button.visible = stage == "calibrate"
        self.skip_button.toggled = self.calibration.refusals >= 2  # a grown-up may help
        self.redo_button.visible = stage == "play"
        self.record_button.visible = stage in ("play", "countdown", "record")
        self.record_button.icon_name = "stop" if stage in ("countdown", "record") else "record"
        self.record_button.toggled = stage == "record"

    # --- state ----------------------------------------------------------------------------
    @property
    def stage(self) -> str:
        """unavailable | camera | starting | calibrate | play | countdown | record."""
        if self.performer is None or self.worker.failed is not None:
            return "unavailable"
        if not source_ok(self.worker.state):
            return "camera"
        if self.result is None:
            return "starting"
        if not self.calibration.done:
            return "calibrate"
        if self.countdown.running:
            return "countdown"
        if self.recorder.running:
            return "record"
        return "play"

    @property
    def face_ok(self) -> bool:
        return self.result is not None and self.result.gate.value == "ok"

    def update(self, dt: float) -> None:
        super().update(dt)
        if not self.worker.threaded:
            self.worker.pump(self.app.time)
        state = self.worker.state
        if state is not self._camera_state:
            self._camera_state = state
            self.app.event_log.record("camera_state", mode="become", state=state.value)
        if self.performer is None:
            return
        seq, _frame, result = self.worker.latest()
        if seq != self._seen and result is not None:
            self._seen = seq
            self.result = result
            self._on_result(result, seq)
        if not source_ok(state):
            self.performer.lose()  # the camera went away: back to neutral, kindly
        self.performer.update(dt)
        if self.countdown.update(dt):
            self.recorder.start(self.app.time)
            self.app.event_log.record("become_record_start")
        if self.recorder.running and not self.recorder.add(self.app.time, self.performer.pose):
            self.stop_record()  # 20 s: the take is full
        self._sync()

    def _on_result(self, result, seq: int) -> None:
        if not self.calibration.done:
            if self.calibration.observe(result):  # an accepted calm face: the child's neutral
                used = self.performer.calibrate(self.calibration.neutral)
                log.info("become: neutral %s", "calibrated" if used else "fitted")
            return
        self.performer.observe(result)
        self.pose_seq, self.pose_t = seq, result.t

    # --- actions --------------------------------------------------------------------------
    def skip_calibration(self) -> None:
        self.calibration.skip()  # the fitted human neutral stays
        self.performer.calibrate(None)
        self._sync()

    def redo_calibration(self) -> None:
        """A grown-up's button: make the calm face again (the avatar rests meanwhile)."""
        self.calibration.redo()
        self.performer.lose()
        self._sync()

    def toggle_record(self) -> None:
        if self.countdown.running:
            self.countdown.cancel()
        elif self.recorder.running:
            self.stop_record()
        elif self.stage == "play":
            self.countdown.start()
            self.app.sounds.play("soft")
        self._sync()

    def stop_record(self) -> None:
        """The take → a few keys → Build-a-Face (nothing kept when it was too short)."""
        from game.scenes.build_a_face import BuildAFaceScene

        elapsed = self.recorder.elapsed(self.app.time)
        if len(self.recorder.poses) < 2:  # stopped at once: nothing to keep
            self.take = self.recorder.stop()
            self._sync()
            return
        self.close()
        face = self.app.replace(BuildAFaceScene(self.app, self.character.id))
        self.take = self.recorder.stop(max_keys=face.strip.capacity())  # as many as it shows
        self.app.event_log.record("become_record_end", seconds=round(elapsed, 2),
                                  keys=len(self.take.keys))  # fmt: skip
        face.load_timeline_file(self._save_take(self.take, face.timelines_dir()))

    def _save_take(self, timeline, folder: Path) -> Path:
        """The take in Build-a-Face's timelines folder (the child's own during a therapist's
        session), so it is kept and listed with the child's other timelines."""
        from engine.timeline import save_timeline
        from game.scenes.timeline_store import new_timeline_path

        path = new_timeline_path(self.app, folder, "take")
        try:
            folder.mkdir(parents=True, exist_ok=True)
            save_timeline(path, timeline)
        except OSError as exc:  # a full disk: the take still opens, from a temporary file
            log.warning("take not saved (%s): opening it without keeping it", exc)
            path = Path(tempfile.mkdtemp(prefix="buildaface-take-")) / "take.json"
            save_timeline(path, timeline)
        return path

    # --- lifecycle ------------------------------------------------------------------------
    def leave(self) -> None:
        if self not in self.app.scenes:
            self.close()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.worker.close()

    def back(self) -> None:
        self.app.pop()

    def pointer(self, ev: Pointer) -> None:
        self._last_pointer = self.app.time
        self.ui.pointer(ev)

    # --- texts ----------------------------------------------------------------------------
    def status_text(self) -> str:
        stage = self.stage
        if stage == "unavailable":
            if self.performer is None:
                return _("This character can't follow a face.")
            return _("Face tracking is not available on this computer.")
        if stage == "camera":
            if getattr(self.worker.state, "value", None) == "no camera":
                # Mirror and Mimic can go on with a photo; copying a face live cannot
                return _("I need a camera to copy your face. Ask a grown-up to plug one in!")
            return camera_message(self.worker.state)
        if stage == "starting":
            return _("Getting ready...")
        if self.result is not None and self.result.gate.value != "ok":
            return face_message(self.result.gate)
        if stage == "calibrate":
            return self.calibration.message()
        if stage == "countdown":
            return _("Get ready...")
        if stage == "record":
            return _("Recording! Make faces!")
        return _("Make a face: I copy you!")

    # --- drawing --------------------------------------------------------------------------
    def _static_layer(self, size) -> pygame.Surface:
        if self._static is None or self._static.get_size() != tuple(size):
            layer = pygame.Surface(size)
            self.draw_background(layer)
            ar = self.avatar_rect
            theme.rounded(layer, ar.inflate(8, 8), theme.PANEL_EDGE, 30)
            theme.rounded(layer, ar, theme.AVATAR_BG, 26)
            theme.rounded(layer, self.card_rect, theme.PANEL, 22, border=2, shadow=True)
            theme.rounded(layer, self.preview_rect.inflate(8, 8), theme.PANEL_EDGE, 18)
            self._static = layer
        return self._static

    def _screen_key(self, surface) -> tuple:
        """Everything the screen shows; the same key as the last frame: nothing to redraw."""
        stage = self.stage
        return (
            id(surface),
            surface.get_size(),
            id(self.view.surface(self._joints_to_draw())) if self.view is not None else None,
            self.worker.latest()[0],
            stage,
            self.status_text(),
            self.countdown.number,
            round(self.countdown.fraction, 2) if stage == "countdown" else 0,
            round(self.calibration.progress, 2),
            round(self.recorder.elapsed(self.app.time), 1) if stage == "record" else 0,
            self.face_ok,
            tuple(
                (b.visible, b.icon_name, b.toggled)
                for b in self.ui.widgets
                if hasattr(b, "icon_name")
            ),
        )

    def draw(self, surface) -> None:
        # The camera brings at most 30-60 new poses a second while the game draws at 60 Hz: an
        # unchanged screen is left as it is (the display keeps it), which halves the drawing
        # on a 2-core machine. Only when this scene is alone on top and no press is showing.
        alone = self.app.top is self and self.app.corner_progress() <= 0.0
        recent = self.app.time - self._last_pointer < 0.6
        key = self._screen_key(surface)
        if alone and not recent and key == self._last_key:
            return
        self._last_key = key if alone else None
        static = self._static_layer(surface.get_size())
        surface.blit(static, (0, 0))
        ar = self.avatar_rect
        if self.view is not None:
            surface.blit(self.view.surface(self._joints_to_draw()), self.render_rect)
            self.shown_seq, self.shown_t = self.pose_seq, self.pose_t
        else:
            draw_card(surface, ar.inflate(-60, -220), self.status_text(), "face", self.s)
        stage = self.stage
        if stage == "record":  # a steady red frame while recording (no flashing)
            pygame.draw.rect(surface, REC_RED, ar.inflate(8, 8), width=5, border_radius=30)
        if stage == "countdown":
            self._draw_countdown(surface)
        self._draw_card(surface)
        self._draw_preview(surface)
        self.ui.draw(surface)
        if stage in ("record", "countdown"):
            self._draw_record_ring(surface)

    def _joints_to_draw(self):
        """The performer's joints, unless no vertex moves on screen by VISIBLE_PX or more
        since the last render (a cheap bound first, ``AvatarView.shift_bound_px``, then the
        vertices projected, ``shift_px``): a still face costs no render, and the avatar on
        screen is that pose within a quarter of a pixel."""
        joints, drawn, view = self.performer.joints, self._drawn, self.view
        camera = (view.yaw, view.pitch, view.size)
        last = self._checked  # asked every frame: the same question, the same answer
        if joints is last[0] and drawn is last[1] and camera == last[2]:
            return last[3]
        if drawn is not None and (view.shift_bound_px(joints, drawn) < VISIBLE_PX
                                  or view.shift_px(joints, drawn) < VISIBLE_PX):  # fmt: skip
            self._checked = (joints, drawn, camera, drawn)
            return drawn
        self._drawn = joints
        return joints

    def _draw_card(self, surface) -> None:
        cr = self.card_rect
        stage = self.stage
        if stage == "calibrate":
            self._draw_calm(surface)
            return
        ic = {"record": "record", "countdown": "clock"}.get(
            stage, "face" if self.face_ok or stage != "play" else "person"
        )
        isz = self.px(72)
        col = REC_RED if stage == "record" else theme.ACCENT
        img = icon(ic, isz, col)
        surface.blit(img, img.get_rect(center=(cr.centerx, cr.y + self.px(58))))
        draw_wrapped(surface, self.status_text(), cr.inflate(-self.px(28), 0),
                     cr.centery + self.px(36), self.s, 30)  # fmt: skip
        if stage == "record":
            left = max(0.0, MAX_S - self.recorder.elapsed(self.app.time))
            theme.text(surface, f"{int(math.ceil(left))} s", (cr.centerx, cr.bottom - self.px(34)),
                       self.px(34), REC_RED)  # fmt: skip

    def _draw_calm(self, surface) -> None:
        """The calm-face step, as in Mirror: a ring that fills while the child holds still
        (peach when a face was refused), the calm face icon in it, and what to do."""
        cr = self.card_rect
        step = self.calibration
        radius = min(cr.w * 0.22, self.px(62))
        centre = (cr.centerx, cr.y + self.px(24) + radius)
        color = theme.PEACH if step.state == "refused" else theme.ACCENT
        draw_ring(surface, centre, radius, step.progress, self.px(10), color=color)
        img = icon("face_neutral", int(radius * 1.1), theme.ACCENT)
        surface.blit(img, img.get_rect(center=centre))
        text = pygame.Rect(cr.x, cr.y, cr.w, cr.h).inflate(-self.px(28), 0)
        top = centre[1] + radius + self.px(12)
        bottom = self.skip_button.rect.top - self.px(8)
        draw_wrapped(surface, self.status_text(), text, (top + bottom) / 2, self.s, 28)

    def _draw_countdown(self, surface) -> None:
        ar = self.avatar_rect
        r = self.px(50)
        disc = pygame.Surface((2 * r, 2 * r), pygame.SRCALPHA)
        pygame.draw.circle(disc, (*theme.PANEL, 225), (r, r), r)
        pygame.draw.arc(disc, (*REC_RED, 255), disc.get_rect().inflate(-8, -8), math.pi / 2,
                        math.pi / 2 + 2 * math.pi * (1 - self.countdown.fraction), 8)  # fmt: skip
        centre = (ar.centerx, ar.bottom - r - self.px(8))  # under the chin, the face stays seen
        surface.blit(disc, disc.get_rect(center=centre))
        theme.text(surface, str(self.countdown.number), centre, self.px(68), REC_RED)

    def _draw_record_ring(self, surface) -> None:
        rect = self.record_button.rect.inflate(self.px(18), self.px(18))
        if self.recorder.running:
            frac = min(1.0, self.recorder.elapsed(self.app.time) / MAX_S)
            pygame.draw.arc(surface, REC_RED, rect, math.pi / 2, math.pi / 2 + 2 * math.pi * frac,
                            self.px(7))  # fmt: skip

    def _draw_preview(self, surface) -> None:
        pr = self.preview_rect
        seq, frame, _result = self.worker.latest()
        stage = self.stage
        if stage in ("camera", "unavailable") or frame is None:
            # the icon alone: the status card beside the avatar says what is wrong
            draw_card(surface, pr, "", "camera", self.s * 0.7)
            return
        if seq != self._preview_seq or self._preview is None:
            self._preview = frame_surface(frame, pr.size, mirrored=True)
            self._preview_seq = seq
        surface.blit(self._preview, pr)
        r = self.result
        if not self.face_ok:
            veil = pygame.Surface(pr.size, pygame.SRCALPHA)
            veil.fill((251, 249, 243, 150))
            surface.blit(veil, pr)
            img = icon("person", self.px(64), theme.ACCENT)
            surface.blit(img, img.get_rect(center=pr.center))
        elif stage == "calibrate" and r is not None and r.face is not None:
            draw_face_ring(surface, pr, frame, r.face.box, self.calibration.progress, self.px(6))
