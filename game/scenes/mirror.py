"""Mirror (webcam mimic): the avatar shows a pose, the child copies it in front of the camera.

- The target is a preset emotion (the session's emotions when a therapist started one) or one
  of the poses on the Build-a-Face timeline (``MirrorScene(app, targets=[(name, pose)])``).
- A small live preview, mirrored, shows the child; a meter shows how close each area is and
  one line gives the single most useful hint.
- A webcam session starts with a short neutral calibration ("make a calm face"); it can be
  skipped (the built-in prior neutral is then used).
- Holding a match (overall >= the session's difficulty, default 60) for one second celebrates:
  stars rise gently around the avatar, a soft chime; no flashing.
- No face or a turned head: a kind prompt, never a low score. No camera, busy, unplugged: a
  kind card (the camera reconnects on its own); the photo mode stays one tap away.

Attempts (target, scores over time, time to success) go through ``app.event_log``
(game.camera.attempts.AttemptLog)."""

from __future__ import annotations

import logging
import math

import numpy as np
import pygame

from game.avatar_view import AvatarView
from game.camera.attempts import PRESET_EMOTION, AttemptLog, match_threshold
from game.camera.calibration import CalibrationStep
from game.camera.hints import choose_hint
from game.camera.match import HoldMatch, avatar_features, preset_poses, star_thresholds
from game.camera.source import make_analyzer, open_camera, source_ok
from game.camera.targets import default_targets
from game.camera.texts import camera_message, choice_text, face_message
from game.camera.worker import AnalysisWorker
from game.i18n import _
from game.input import Pointer
from game.scenes.base import UIScene
from game.scenes.character_select import load_characters
from game.scenes.face_editor import fit_pose
from game.widgets import theme
from game.widgets.camera_view import (
    draw_card,
    draw_face_ring,
    draw_ring,
    draw_wrapped,
    frame_surface,
)
from game.widgets.icons import icon
from game.widgets.meter import Meter

log = logging.getLogger(__name__)

CELEBRATE_S = 3.0


class MirrorScene(UIScene):
    name = "mirror"

    def __init__(
        self,
        app,
        targets: list[tuple[str, object]] | None = None,
        *,
        threaded: bool = True,
        calibrate: bool = True,
        source=None,
        threshold: float | None = None,
        analyzer_factory=None,
    ) -> None:
        self.chars = load_characters(app)
        cid = app.state.get("character") or next(iter(self.chars), None)
        if cid not in self.chars:
            cid = next(iter(self.chars), None)
        self.character = self.chars.get(cid) if cid else None
        self.targets = list(targets) if targets is not None else default_targets(app)
        self.index = 0
        self.match = HoldMatch(match_threshold(app) if threshold is None else threshold)
        self.view = AvatarView(app, self.character, (512, 512)) if self.character else None
        self.features = self._avatar_features(app)
        self.calibrate = calibrate
        self.worker = AnalysisWorker(
            source if source is not None else open_camera(app),
            analyzer_factory or (lambda: make_analyzer(mirrored=True)),
            threaded=threaded,
        )
        self.calibration = CalibrationStep(app, self.worker, "mirror", enabled=calibrate)
        self.celebrate = 0.0
        self.stars: list[list[float]] = []  # [x, y, speed, phase, size]
        self.attempt: AttemptLog | None = None
        self.score = None
        self.hint = None  # game.camera.hints.Hint: the one change that matters most now
        self.target = None  # analysis Target of the pose on screen
        self.result = None
        self._seen = 0
        self._preview: pygame.Surface | None = None
        self._preview_seq = -1
        self._camera_state = None
        self._joints = None
        self._calm_joints = None  # the avatar's calm face, shown while the child makes one
        self._closed = False
        self.message = ""
        self.meter = Meter((0, 0, 100, 100), show_overall=True, stars=star_thresholds())
        self.meter.card = False
        self._static: pygame.Surface | None = None
        self._thumbs: dict = {}
        self._avatar_src = None
        self._avatar_flat = None
        super().__init__(app)
        if self.character is not None:
            from engine.pose import Pose
            from engine.solve import solve

            self._calm_joints = solve(self.character.rig, Pose())
        self.select(0)

    def _avatar_features(self, app):
        if self.character is None:
            return None
        return avatar_features(self.character, preset_poses(app))

    @property
    def calibrated(self) -> bool:
        return self.calibration.done

    @property
    def shown_joints(self):
        """The avatar's pose on screen: its calm face while the child makes one, else the
        target."""
        return self._calm_joints if self.stage == "calibrate" else self._joints

    @property
    def threshold(self) -> float:
        return self.match.threshold

    @threshold.setter
    def threshold(self, value: float) -> None:
        self.match.threshold = float(value)

    # --- layout ---------------------------------------------------------------------------
    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        m = self.px(16)
        b = self.px(72)
        bar = b + 2 * m
        self.back_button(m, b)
        self.sound_button = self.button(
            pygame.Rect(w - m - b, m, b, b), self._sound_icon(), self.toggle_sound, name="sound"
        )
        self.target_buttons = []
        n = len(self.targets)
        if n:
            tb = min(b, max(64, (w - 4 * (b + m)) // n - m // 2))
            total = n * tb + (n - 1) * (m // 2)
            x0 = (w - total) // 2
            for i, (name, _pose) in enumerate(self.targets):
                r = pygame.Rect(x0 + i * (tb + m // 2), m + (b - tb) // 2, tb, tb)
                ic = f"face_{name}" if not name.startswith("timeline:") else "film"
                btn = self.button(
                    r,
                    ic,
                    lambda i=i: self.select(i),
                    name=f"target_{name}",
                    icon_scale=0.8,
                    radius=tb // 2,
                    sound="preset",
                )
                if name.startswith("timeline:"):
                    btn.image = self._thumbnail(i)
                self.target_buttons.append(btn)
        top = bar
        avail_h = h - top - m
        self.avatar_rect = pygame.Rect(m, top, int(w * 0.5) - m, avail_h)
        if self.view is not None:
            self.view.resize(self.avatar_rect.size)
        cx = self.avatar_rect.right + 2 * m
        cw = w - m - cx
        pw = min(cw, self.px(360))
        ph = pw * 3 // 4
        self.preview_rect = pygame.Rect(cx + (cw - pw) // 2, top, pw, ph)
        mh = self.px(200)
        self.meter_rect = pygame.Rect(cx + self.px(8), self.preview_rect.bottom + m + self.px(8),
                                      cw - self.px(16), mh - self.px(16))  # fmt: skip
        hint_top = self.meter_rect.bottom + m + self.px(8)
        self.hint_rect = pygame.Rect(cx, hint_top, cw, h - m - hint_top)
        nb = min(b, self.hint_rect.h - self.px(16))
        self.next_button = self.button(
            pygame.Rect(self.hint_rect.right - nb - self.px(8),
                        self.hint_rect.centery - nb // 2, nb, nb),
            "next",
            self.next_target,
            name="next",
            fill=theme.GREEN_SOFT,
        )  # fmt: skip
        self.skip_button = self.button(
            pygame.Rect(self.hint_rect.right - nb - self.px(8),
                        self.hint_rect.centery - nb // 2, nb, nb),
            "next",
            self.skip_calibration,
            name="skip_calibration",
        )  # fmt: skip
        self.photo_button = self.button(  # no camera: the photo mode, where "next" sits
            pygame.Rect(self.next_button.rect),
            "photo",
            self.play_with_photo,
            name="play_with_photo",
            fill=theme.PEACH_SOFT,
        )
        rb = self.px(56)
        pr = self.preview_rect
        self.redo_button = self.button(  # a grown-up: make the calm face again
            pygame.Rect(pr.right - rb - self.px(8), pr.bottom - rb - self.px(8), rb, rb),
            "face_neutral",
            self.redo_calibration,
            name="redo_calibration",
            icon_scale=0.7,
            radius=rb // 2,
        )
        self.calm_rect = self.meter_rect.inflate(16, 16).union(self.hint_rect)  # covers both cards
        self.meter.rect = pygame.Rect(self.meter_rect)
        self._static = None
        self._sync()

    def _thumbnail(self, i: int):
        """A small picture of target ``i``'s pose (timeline poses have no icon of their own)."""
        if i in self._thumbs or self.view is None:
            return self._thumbs.get(i)
        try:
            pose = fit_pose(self.character.rig, self.targets[i][1])
            from engine.solve import solve

            self._thumbs[i] = self.view.thumbnail(solve(self.character.rig, pose), (96, 96))
        except Exception as exc:  # a thumbnail is a nicety: the film icon stays
            log.info("no thumbnail: %s", exc)
            self._thumbs[i] = None
        return self._thumbs[i]

    def _sound_icon(self) -> str:
        return "sound_on" if self.app.sounds.enabled else "sound_off"

    def toggle_sound(self) -> None:
        self.app.set_sound(not self.app.sounds.enabled)
        self.sound_button.icon_name = self._sound_icon()

    def _sync(self) -> None:
        if not hasattr(self, "skip_button"):
            return  # not laid out yet
        for i, btn in enumerate(getattr(self, "target_buttons", [])):
            btn.toggled = i == self.index
        calibrating = self.stage == "calibrate"
        no_camera = self.stage in ("camera", "unavailable")
        for btn in getattr(self, "target_buttons", []):
            btn.visible = self.calibrated  # the target appears only after the calm face
        self.photo_button.visible = no_camera
        self.skip_button.visible = calibrating
        self.skip_button.toggled = self.calibration.refusals >= 2  # a grown-up may help
        self.redo_button.visible = self.stage in ("play", "celebrate")
        self.next_button.visible = not (calibrating or no_camera) and len(self.targets) > 1
        self.next_button.toggled = self.celebrate > 0 or (
            self.attempt is not None and self.attempt.time_to_success is not None
        )

    # --- targets and attempts -------------------------------------------------------------
    @property
    def target_name(self) -> str:
        return self.targets[self.index][0] if self.targets else ""

    def select(self, i: int) -> None:
        if not self.targets:
            return
        self.index = int(i) % len(self.targets)
        name, pose = self.targets[self.index]
        if self.character is not None:
            from engine.solve import solve

            self._joints = solve(self.character.rig, fit_pose(self.character.rig, pose))
        self.target = None
        if self.features is not None and self._joints is not None:
            target = self.features.target_joints(self._joints, name)
            self.target = target
            self.worker.control(lambda a: a.set_target(target))
        self._end_attempt("abandoned")
        self.attempt = None
        if self.calibrated:  # the attempt starts when the target appears
            self._begin_attempt()
        self.match.reset()
        self.celebrate = 0.0
        self.stars = []
        self._sync()

    def _begin_attempt(self) -> None:
        name = self.target_name
        self.attempt = AttemptLog(self.app, "mirror", name, PRESET_EMOTION.get(name)).begin(
            self.app.time
        )

    def redo_calibration(self) -> None:
        """A grown-up's button: make the calm face again; the target waits until it is done."""
        self._end_attempt("abandoned")
        self.attempt = None
        self.score = None
        self.celebrate = 0.0
        self.stars = []
        self.match.reset()
        self.calibration.redo()
        self._sync()

    def play_with_photo(self) -> None:
        """No camera: Mimic your picture from a photo file instead."""
        from game.scenes.photo_capture import PhotoCaptureScene

        self.close()
        self.app.replace(PhotoCaptureScene(self.app, threaded=self.worker.threaded))

    def next_target(self) -> None:
        self.select(self.index + 1)

    def skip_calibration(self) -> None:
        self.calibration.skip()  # the fitted prior neutral is used
        if self.attempt is None:
            self._begin_attempt()
        self._sync()

    def _end_attempt(self, status: str) -> None:
        if self.attempt is not None and not self.attempt.ended:
            self.attempt.end(
                self.app.time, status if self.attempt.time_to_success is None else "done"
            )

    # --- lifecycle ------------------------------------------------------------------------
    def leave(self) -> None:
        if self not in self.app.scenes:  # removed (not merely covered by an overlay)
            self.close()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._end_attempt("abandoned")
        self.worker.close()

    def back(self) -> None:
        self.app.pop()

    def pointer(self, ev: Pointer) -> None:
        self.ui.pointer(ev)

    # --- state ----------------------------------------------------------------------------
    @property
    def stage(self) -> str:
        """camera | starting | calibrate | play | celebrate (what the child sees now)."""
        if self.worker.failed is not None:
            return "unavailable"
        if not source_ok(self.worker.state):
            return "camera"
        if self.result is None:
            return "starting"
        if not self.calibrated:
            return "calibrate"
        if self.celebrate > 0:
            return "celebrate"
        return "play"

    def update(self, dt: float) -> None:
        super().update(dt)
        if not self.worker.threaded:
            self.worker.pump(self.app.time)
        state = self.worker.state
        if state is not self._camera_state:
            self._camera_state = state
            self.app.event_log.record("camera_state", mode="mirror", state=state.value)
        seq, _frame, result = self.worker.latest()
        fresh = seq != self._seen
        self._seen = seq
        if result is not None:
            self.result = result
        if fresh and result is not None:
            self._on_result(result)
        if self.stage in ("play", "celebrate"):
            self._hold(dt)
        stage = self.stage
        if stage in ("play", "celebrate") and self.score is not None:
            self.meter.set_scores(self.score.areas, self.score.overall)
        elif not (
            stage in ("play", "celebrate") and self.attempt is not None and self.attempt.ended
        ):
            self.meter.wait("")  # nothing to measure: the bars rest, never a low score
        self.meter.update(dt)
        if self.celebrate > 0:
            self.celebrate = max(0.0, self.celebrate - dt)
            for s in self.stars:
                s[1] -= s[2] * dt
                s[3] += dt
            self.stars = [s for s in self.stars if s[3] < CELEBRATE_S]
        self._sync()

    def _on_result(self, result) -> None:
        if not self.calibration.done:
            self.score = None
            if self.calibration.observe(result):
                self._begin_attempt()  # the target appears now: its attempt starts now
            return  # this frame was the calm face, not a try at the target
        if result.gate.value != "ok" or result.score is None:
            self.score = None
            self.hint = None
            return
        self.score = result.score
        self.hint = self._choose_hint(result.score)
        if self.attempt is not None:
            self.attempt.score(self.app.time, result.score)

    def _choose_hint(self, score):
        """The hint for ``score`` against the target on screen (game.camera.hints)."""
        from analysis.features import FEATURES, MIRROR

        if self.target is None:
            return None
        target = np.asarray(self.target.relative)[list(MIRROR)]  # the child's own sides
        return choose_hint(score.differences, dict(zip(FEATURES, target, strict=True)), mirror=True)

    def _hold(self, dt: float) -> None:
        face_ok = self.result is not None and self.result.gate.value == "ok"
        overall = None if self.score is None else self.score.overall
        reached = self.match.update(dt, overall, face_ok)
        done = self.attempt is not None and self.attempt.time_to_success is not None
        if reached and not done and self.attempt is not None:
            self.attempt.score(self.app.time, self.score, force=True)
            self.attempt.success(self.app.time)
            self.attempt.end(self.app.time)
            self.start_celebration()

    def start_celebration(self) -> None:
        self.celebrate = CELEBRATE_S
        self.app.sounds.play("save")
        rng = np.random.default_rng(self.index)
        r = self.avatar_rect
        self.stars = [
            [
                r.x + r.w * float(rng.uniform(0.08, 0.92)),
                r.bottom - r.h * float(rng.uniform(0.0, 0.25)),
                float(rng.uniform(60, 140)) * self.s,
                -float(rng.uniform(0.0, 0.8)),
                float(rng.uniform(26, 46)) * self.s,
            ]
            for _ in range(14)
        ]

    # --- texts ----------------------------------------------------------------------------
    def status_text(self) -> str:
        stage = self.stage
        if stage == "unavailable":
            return _("Face tracking is not available on this computer.")
        if stage == "camera":
            return camera_message(self.worker.state)
        if stage == "starting":
            return _("Getting ready...")
        r = self.result
        if r is not None and r.gate.value != "ok":
            return face_message(r.gate)
        if stage == "calibrate":
            return self.calibration.message()
        if stage == "celebrate" or (self.attempt is not None and self.attempt.time_to_success):
            return _("You did it!")
        if self.score is None:
            return _("Copy the face!")
        if self.score.overall >= self.threshold:
            return _("Great! Hold it...")
        text = choice_text(self.hint)
        return text or _("Copy the face!")

    # --- drawing --------------------------------------------------------------------------
    def _static_layer(self, size) -> pygame.Surface:
        """Everything that does not change while playing (background, panel frames, the
        meter's and the hint's cards), drawn once per layout: one opaque blit per frame."""
        if self._static is None or self._static.get_size() != tuple(size):
            layer = pygame.Surface(size)
            self.draw_background(layer)
            ar = self.avatar_rect
            theme.rounded(layer, ar.inflate(8, 8), theme.PANEL_EDGE, 26)
            theme.rounded(layer, ar, theme.AVATAR_BG, 22)
            theme.rounded(layer, self.preview_rect.inflate(8, 8), theme.PANEL_EDGE, 20)
            self.meter.draw_card(layer)
            theme.rounded(layer, self.hint_rect, theme.PANEL, 22, border=2, shadow=True)
            self._static = layer
            self._avatar_src = None
        return self._static

    def draw(self, surface) -> None:
        static = self._static_layer(surface.get_size())
        surface.blit(static, (0, 0))
        ar = self.avatar_rect
        joints = self.shown_joints
        if self.view is not None and joints is not None:
            img = self.view.surface(joints)
            if img is not self._avatar_src:  # flatten the avatar onto its panel once
                flat = static.subsurface(ar).copy()
                flat.blit(img, (0, 0))
                self._avatar_src, self._avatar_flat = img, flat
            surface.blit(self._avatar_flat, ar)
        else:
            draw_card(surface, ar.inflate(-40, -200), _("No characters to play with."), "face")
        if self.stage == "celebrate":  # a steady golden frame (no flashing)
            pygame.draw.rect(surface, theme.GLOW, ar.inflate(8, 8), width=5, border_radius=26)
        self._draw_preview(surface)
        if self.stage == "calibrate":
            self._draw_calm(surface)
        else:
            self.meter.draw(surface)
            self._draw_hint(surface)
        self.ui.draw(surface)
        for x, y, _speed, phase, size in self.stars if self.celebrate > 0 else ():
            if phase < 0:
                continue
            alpha = int(255 * max(0.0, min(1.0, phase / 0.4, (CELEBRATE_S - phase) / 0.8)))
            img = icon("star", int(size), (246, 196, 92)).copy()
            img.set_alpha(alpha)
            dx = math.sin(phase * 2.0 + x) * 10 * self.s
            surface.blit(img, img.get_rect(center=(x + dx, y)))

    def _draw_preview(self, surface) -> None:
        pr = self.preview_rect
        seq, frame, _result = self.worker.latest()
        stage = self.stage
        if stage in ("camera", "unavailable") or frame is None:
            icon_name = "camera" if stage != "unavailable" else "face"
            draw_card(surface, pr, self.status_text(), icon_name, self.s)
            return
        if seq != self._preview_seq or self._preview is None:
            self._preview = frame_surface(frame, pr.size, mirrored=True)
            self._preview_seq = seq
        surface.blit(self._preview, pr)
        r = self.result
        if r is not None and r.gate.value != "ok":
            veil = pygame.Surface(pr.size, pygame.SRCALPHA)
            veil.fill((251, 249, 243, 150))
            surface.blit(veil, pr)
            img = icon("person", self.px(84), theme.ACCENT)
            surface.blit(img, img.get_rect(center=(pr.centerx, pr.centery - self.px(24))))
            draw_wrapped(surface, face_message(r.gate), pr.inflate(-24, 0),
                         pr.centery + self.px(48), self.s, 28)  # fmt: skip
        elif stage == "calibrate" and r is not None and r.face is not None:
            draw_face_ring(surface, pr, frame, r.face.box, self.calibration.progress,
                           self.px(7))  # fmt: skip

    def _draw_calm(self, surface) -> None:
        """The calm-face step where the meter and the hint will be: a big ring that fills
        while the child holds still, and what to do, in a few words."""
        cr = self.calm_rect
        theme.rounded(surface, cr, theme.PANEL, 22, border=2, shadow=True)
        step = self.calibration
        radius = min(cr.h * 0.3, self.px(78))
        centre = (cr.x + self.px(24) + radius, cr.centery)
        refused = step.state == "refused"
        draw_ring(surface, centre, radius, step.progress, self.px(12),
                  color=theme.PEACH if refused else theme.ACCENT)  # fmt: skip
        img = icon("face_neutral", int(radius * 1.1), theme.ACCENT)
        surface.blit(img, img.get_rect(center=centre))
        left = int(centre[0] + radius + self.px(24))
        right = self.skip_button.rect.left - self.px(12)
        text_rect = pygame.Rect(left, cr.y, right - left, cr.h)
        draw_wrapped(surface, self.status_text(), text_rect, cr.centery, self.s, 34)

    def _draw_hint(self, surface) -> None:
        hr = self.hint_rect
        stage = self.stage
        done = stage == "celebrate" or (
            self.attempt is not None and self.attempt.time_to_success is not None
        )
        ic = "star" if done else "face"
        isz = min(hr.h - self.px(20), self.px(64))
        col = (246, 196, 92) if done else theme.ACCENT
        img = icon(ic, isz, col)
        surface.blit(img, img.get_rect(midleft=(hr.x + self.px(14), hr.centery)))
        right = hr.right - (self.next_button.rect.w + self.px(20))
        text_rect = pygame.Rect(
            hr.x + isz + self.px(24), hr.y, right - hr.x - isz - self.px(24), hr.h
        )
        draw_wrapped(surface, self.status_text(), text_rect, hr.centery, self.s, 32)
