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
(game.camera.attempts.AttemptLog). The scene wires widgets to its parts: the round (target,
attempt, held match, score and hint: mirror_round.py), the panels beside the avatar
(mirror_panels.py) and the celebration (game/widgets/stars.py)."""

from __future__ import annotations

import logging

import pygame

from game.avatar_view import AvatarView
from game.camera.attempts import match_threshold
from game.camera.calibration import CalibrationStep
from game.camera.match import avatar_features, preset_poses, star_thresholds
from game.camera.source import make_analyzer, open_camera, source_ok
from game.camera.targets import default_targets
from game.camera.texts import camera_message, choice_text, face_message
from game.camera.worker import AnalysisWorker
from game.i18n import _
from game.input import Pointer
from game.scenes.base import UIScene
from game.scenes.character_select import load_characters
from game.scenes.face_editor import fit_pose
from game.scenes.mirror_panels import Preview, draw_calm, draw_hint
from game.scenes.mirror_round import MirrorRound
from game.widgets import theme
from game.widgets.camera_view import draw_card
from game.widgets.meter import Meter
from game.widgets.stars import Stars

log = logging.getLogger(__name__)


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
        self.view = AvatarView(app, self.character, (512, 512)) if self.character else None
        self.features = self._avatar_features(app)
        self.calibrate = calibrate
        self.worker = AnalysisWorker(
            source if source is not None else open_camera(app),
            analyzer_factory or (lambda: make_analyzer(mirrored=True)),
            threaded=threaded,
        )
        self.calibration = CalibrationStep(app, self.worker, "mirror", enabled=calibrate)
        self.round = MirrorRound(
            app,
            self.character,
            self.features,
            self.worker,
            match_threshold(app) if threshold is None else threshold,
        )
        self.celebration = Stars()
        self.preview = Preview()
        self.result = None
        self._seen = 0
        self._camera_state = None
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
        return self._calm_joints if self.stage == "calibrate" else self.round.joints

    # the round's state, as the scene's (tests and the meter read it here)
    attempt = property(lambda self: self.round.attempt)
    score = property(lambda self: self.round.score)
    hint = property(lambda self: self.round.hint)
    target = property(lambda self: self.round.target)
    match = property(lambda self: self.round.match)
    _joints = property(lambda self: self.round.joints)
    celebrate = property(lambda self: self.celebration.left)

    @property
    def threshold(self) -> float:
        return self.round.match.threshold

    @threshold.setter
    def threshold(self, value: float) -> None:
        self.round.match.threshold = float(value)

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
        self.next_button.toggled = self.celebration.active or self.round.done

    # --- targets and attempts -------------------------------------------------------------
    @property
    def target_name(self) -> str:
        return self.targets[self.index][0] if self.targets else ""

    def select(self, i: int) -> None:
        if not self.targets:
            return
        self.index = int(i) % len(self.targets)
        name, pose = self.targets[self.index]
        # the attempt starts when the target appears (after the calm face)
        self.round.set_target(name, pose, started=self.calibrated)
        self.celebration.stop()
        self._sync()

    def redo_calibration(self) -> None:
        """A grown-up's button: make the calm face again; the target waits until it is done."""
        self.round.abandon()
        self.celebration.stop()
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
        if self.round.attempt is None:
            self.round.begin()
        self._sync()

    # --- lifecycle ------------------------------------------------------------------------
    def leave(self) -> None:
        if self not in self.app.scenes:  # removed (not merely covered by an overlay)
            self.close()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.round.end("abandoned")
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
        if self.celebration.active:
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
            face_ok = self.result is not None and self.result.gate.value == "ok"
            if self.round.hold(dt, face_ok):
                self.start_celebration()
        stage = self.stage
        if stage in ("play", "celebrate") and self.score is not None:
            self.meter.set_scores(self.score.areas, self.score.overall)
        elif not (
            stage in ("play", "celebrate") and self.attempt is not None and self.attempt.ended
        ):
            self.meter.wait("")  # nothing to measure: the bars rest, never a low score
        self.meter.update(dt)
        self.celebration.update(dt)
        self._sync()

    def _on_result(self, result) -> None:
        if not self.calibration.done:
            self.round.score = None
            if self.calibration.observe(result):
                self.round.begin()  # the target appears now: its attempt starts now
            return  # this frame was the calm face, not a try at the target
        self.round.observe(result)

    def start_celebration(self) -> None:
        self.app.sounds.play("save")
        self.celebration.start(self.avatar_rect, self.index, self.s)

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
        if stage == "celebrate" or self.round.done:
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
        stage, status = self.stage, self.status_text()
        self.preview.draw(
            surface,
            self.preview_rect,
            self.worker,
            stage,
            self.result,
            status,
            self.calibration,
            self.s,
        )
        if stage == "calibrate":
            draw_calm(surface, self.calm_rect, self.calibration, status,
                      self.skip_button.rect.left, self.s)  # fmt: skip
        else:
            self.meter.draw(surface)
            done = stage == "celebrate" or self.round.done
            line, ic = status, "face"
            if stage in ("camera", "unavailable"):  # the preview says why: name the way out
                line, ic = _("Mimic your picture"), "photo"
            w = self.next_button.rect.w
            draw_hint(surface, self.hint_rect, done, line, w, self.s, icon_name=ic)
        self.ui.draw(surface)
        self.celebration.draw(surface, self.s)
