"""Taking the photo for Mimic your picture: a live (mirrored) preview, first the calm face
(game.camera.calibration), then a 3-2-1 countdown that takes the photo and a review (again /
use it); with no camera (or the camera busy or unplugged) a kind card and the photo picker."""

from __future__ import annotations

import logging

import numpy as np
import pygame

from game.camera.attempts import therapist_session
from game.camera.calibration import CalibrationStep
from game.camera.countdown import Countdown
from game.camera.photo import Photo, analyze_photo, load_photo, photo_png
from game.camera.source import make_analyzer, open_camera, source_ok
from game.camera.texts import camera_message, face_message
from game.camera.worker import AnalysisWorker, Job
from game.i18n import _
from game.scenes.base import UIScene
from game.widgets import theme
from game.widgets.camera_view import draw_card, draw_face_ring, draw_wrapped, frame_surface
from game.widgets.icons import icon

log = logging.getLogger(__name__)


def calm_avatar(app):
    """(AvatarView, joints) of the chosen character's calm face (its rest pose), or
    (None, None) without characters: shown while the child makes a calm face."""
    from engine.pose import Pose
    from engine.solve import solve
    from game.avatar_view import AvatarView
    from game.scenes.character_select import load_characters

    chars = load_characters(app)
    cid = app.state.get("character")
    ch = chars.get(cid) if cid in chars else next(iter(chars.values()), None)
    if ch is None:
        return None, None
    return AvatarView(app, ch, (512, 512)), solve(ch.rig, Pose())


class PhotoCaptureScene(UIScene):
    """Live preview + 3-2-1. ``on_photo(photo)``: what to do with the photo (default: open
    :class:`MimicScene` in this scene's place)."""

    name = "mimic_photo"

    def __init__(
        self, app, on_photo=None, *, threaded: bool = True, source=None, calibrate: bool = True
    ) -> None:
        self.on_photo = on_photo
        self.threaded = threaded
        self.worker = AnalysisWorker(
            source if source is not None else open_camera(app),
            lambda: make_analyzer(mirrored=True),
            threaded=threaded,
        )
        self.calibration = CalibrationStep(app, self.worker, "mimic", enabled=calibrate)
        self.countdown = Countdown()
        self.frame: np.ndarray | None = None
        self.result = None
        self.snap: np.ndarray | None = None
        self.job: Job | None = None
        self.problem = ""
        self._surf = None
        self._surf_id = None
        self._closed = False
        self._camera_state = None
        self.view, self._calm_joints = calm_avatar(app)
        self._avatar_img = None
        super().__init__(app)

    @property
    def calibrated(self) -> bool:
        return self.calibration.done

    @property
    def preview_rect(self) -> pygame.Rect:
        """Where the camera is shown: beside the calm avatar while calibrating, else big."""
        return self.calm_preview_rect if self.stage == "calibrate" else self.full_preview_rect

    @property
    def source(self):
        return self.worker.source

    @property
    def camera_ok(self) -> bool:
        return source_ok(self.source)

    @property
    def face_ok(self) -> bool:
        return self.result is not None and self.result.gate.value == "ok"

    @property
    def stage(self) -> str:
        if self.job is not None:
            return "working"
        if self.snap is not None:
            return "review"
        if self.countdown.running:
            return "countdown"
        if not self.camera_ok:
            return "no_camera"
        if self.frame is None:
            return "starting"
        return "live" if self.calibrated else "calibrate"

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        m = self.px(16)
        b = self.px(72)
        big = self.px(104)
        self.back_button(m, b)
        top = b + 2 * m
        ph = h - top - big - 3 * m
        pw = min(w - 2 * m, ph * 4 // 3)
        self.full_preview_rect = pygame.Rect((w - pw) // 2, top, pw, ph)
        # calibrating: the avatar's calm face (a square) beside a 4:3 preview
        side = min(ph, int((w - 3 * m) / (1 + 4 / 3)))
        x0 = (w - (side + m + side * 4 // 3)) // 2
        yc = top + (ph - side) // 2
        self.avatar_rect = pygame.Rect(x0, yc, side, side)
        self.calm_preview_rect = pygame.Rect(self.avatar_rect.right + m, yc, side * 4 // 3, side)
        if self.view is not None:
            self.view.resize(self.avatar_rect.size)
        self._avatar_img = None
        self._surf = None
        y = self.full_preview_rect.bottom + m + self.px(4)
        cx = w // 2
        self.shoot_button = self.button(
            pygame.Rect(cx - big - m, y, big, big), "camera", self.start_countdown,
            name="take_photo", fill=theme.PEACH_SOFT, radius=big // 2, sound="tap",
        )  # fmt: skip
        self.pick_button = self.button(
            pygame.Rect(cx + m, y, big, big), "folder", self.open_picker, name="choose_photo",
            radius=big // 2,
        )  # fmt: skip
        self.again_button = self.button(
            pygame.Rect(cx - big - m, y, big, big), "reset", self.again, name="again",
            radius=big // 2,
        )  # fmt: skip
        self.use_button = self.button(
            pygame.Rect(cx + m, y, big, big), "check", self.use_snap, name="use_photo",
            fill=theme.GREEN_SOFT, radius=big // 2, sound="save",
        )  # fmt: skip
        self.skip_button = self.button(
            pygame.Rect(cx - big // 2, y, big, big), "next", self.skip_calibration,
            name="skip_calibration", radius=big // 2,
        )  # fmt: skip
        rb = self.px(56)
        fr = self.full_preview_rect
        self.redo_button = self.button(  # a grown-up: make the calm face again
            pygame.Rect(fr.right - rb - self.px(10), fr.bottom - rb - self.px(10), rb, rb),
            "face_neutral", self.redo_calibration, name="redo_calibration", icon_scale=0.7,
            radius=rb // 2,
        )  # fmt: skip
        self._sync()

    def _sync(self) -> None:
        stage = self.stage
        review = stage in ("review", "working")
        self.skip_button.visible = stage == "calibrate"
        self.skip_button.toggled = self.calibration.refusals >= 2  # a grown-up may help
        self.redo_button.visible = stage == "live" and not self.calibration.skipped
        self.shoot_button.visible = not review and stage != "calibrate"
        self.pick_button.visible = not review and stage != "calibrate"
        self.again_button.visible = review
        self.use_button.visible = review
        self.shoot_button.enabled = stage == "live"
        self.pick_button.enabled = stage != "countdown"
        self.pick_button.toggled = stage == "no_camera"  # the way on without a camera
        self.use_button.enabled = stage == "review"
        self.again_button.enabled = stage == "review"

    # --- actions ----------------------------------------------------------------------------
    def start_countdown(self) -> None:
        if self.stage == "live":
            self.countdown.start()
            self.app.event_log.record("photo_countdown", mode="mimic")
            self._sync()

    def skip_calibration(self) -> None:
        self.calibration.skip()  # the fitted prior neutral is used
        self._sync()

    def redo_calibration(self) -> None:
        if self.stage == "live":
            self.calibration.redo()
            self._surf = None
            self._sync()

    def again(self) -> None:
        self.snap = None
        self.problem = ""
        self._sync()

    def use_snap(self) -> None:
        if self.snap is None or self.job is not None:
            return
        neutral = self.worker.neutral if self.calibrated else None
        self.job = Job(self.worker.call, analyze_photo, self.snap, True, "camera", neutral,
                       threaded=self.threaded)  # fmt: skip

    def open_picker(self) -> None:
        self.countdown.cancel()
        from game.scenes.photo_picker import PhotoPickerScene

        self.app.push(PhotoPickerScene(self.app, self.use_file, threaded=self.threaded))

    def use_file(self, path) -> None:
        """A photo file (or the sample) was chosen in the picker."""
        self.snap = None
        self.job = Job(self.worker.call, load_photo, path, threaded=self.threaded)
        self._sync()

    def deliver(self, photo: Photo) -> None:
        saved = False
        runner = therapist_session(self.app)
        if photo.source == "camera" and runner is not None and runner.may_save_photos:
            try:
                runner.save_photo(photo_png(photo.image), note="mimic")
                saved = True
            except Exception as exc:  # a refused or failed save never loses the game
                log.warning("photo not saved: %s", exc)
        self.app.event_log.record(
            "photo_taken", mode="mimic", source=photo.source, face=photo.has_face, saved=saved
        )
        self.close()
        if self.on_photo is not None:
            self.app.pop()
            self.on_photo(photo)
        else:
            from game.scenes.mimic import MimicScene

            self.app.replace(MimicScene(self.app, photo))

    # --- lifecycle --------------------------------------------------------------------------
    def leave(self) -> None:
        if self not in self.app.scenes:
            self.close()

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.worker.close()

    def update(self, dt: float) -> None:
        super().update(dt)
        state = self.source.state
        if state is not self._camera_state:
            self._camera_state = state
            self.app.event_log.record("camera_state", mode="mimic", state=state.value)
        if not self._closed:
            if not self.worker.threaded:
                self.worker.pump(self.app.time)
            _seq, frame, result = self.worker.latest()
            if frame is not None:
                self.frame, self.result = frame, result
            self.calibration.observe(result)
        if not self.camera_ok and self.countdown.running:
            self.countdown.cancel()
        if self.countdown.update(dt) and self.frame is not None:
            self.snap = self.frame.copy()
            self.app.sounds.play("save")
        if self.job is not None and self.job.done:
            job, self.job = self.job, None
            if job.error is not None or job.result is None:
                self.problem = _("I can't open this photo. Let's try another one!")
            elif not job.result.has_face and job.result.source == "camera":
                self.problem = _("I can't find a face in this photo. Let's try again!")
            else:
                self.deliver(job.result)
                return
        self._sync()

    # --- drawing ----------------------------------------------------------------------------
    def draw(self, surface) -> None:
        self.draw_background(surface)
        pr = self.preview_rect
        stage = self.stage
        theme.rounded(surface, pr.inflate(10, 10), theme.PANEL_EDGE, 26)
        shown = self.snap if self.snap is not None else self.frame
        if stage == "no_camera" and self.snap is None:
            draw_card(surface, pr, camera_message(self.source.state), "camera", self.s)
        elif shown is None:
            draw_card(surface, pr, _("Starting the camera..."), "camera", self.s)
        else:
            if self._surf is None or self._surf_id is not shown or self._surf.get_size() != pr.size:
                self._surf = frame_surface(shown, pr.size, mirrored=True)
                self._surf_id = shown
            surface.blit(self._surf, pr)
            if stage in ("live", "calibrate") and self.result is not None and not self.face_ok:
                veil = pygame.Surface(pr.size, pygame.SRCALPHA)
                veil.fill((251, 249, 243, 150))
                surface.blit(veil, pr)
                img = icon("person", self.px(96), theme.ACCENT)
                surface.blit(img, img.get_rect(center=(pr.centerx, pr.centery - self.px(30))))
                draw_wrapped(surface, face_message(self.result.gate), pr.inflate(-40, 0),
                             pr.centery + self.px(60), self.s, 34)  # fmt: skip
            if stage == "calibrate" and self.face_ok and self.result.face is not None:
                draw_face_ring(surface, pr, shown, self.result.face.box,
                               self.calibration.progress, self.px(9))  # fmt: skip
        if stage == "calibrate":
            self._draw_calm_avatar(surface)
        title = {
            "live": _("Make a face, then press the camera!"),
            "countdown": _("Hold your face..."),
            "review": _("Do you like this photo?"),
            "working": _("Looking at your photo..."),
            "no_camera": _("Choose a photo"),
            "starting": _("Starting the camera..."),
            "calibrate": self.calibration.message(),
        }[stage]
        if self.problem and stage == "review":
            title = self.problem
        if self.problem and stage in ("no_camera", "live"):
            title = self.problem
        draw_wrapped(surface, title, pygame.Rect(self.px(110), 0, self.size[0] - self.px(220), 10),
                     self.px(52), self.s, 36)  # fmt: skip
        if stage == "countdown":
            self._draw_count(surface)
        self.ui.draw(surface)

    def _draw_calm_avatar(self, surface) -> None:
        """The avatar's own calm face beside the camera: the face to make."""
        ar = self.avatar_rect
        theme.rounded(surface, ar.inflate(10, 10), theme.PANEL_EDGE, 26)
        theme.rounded(surface, ar, theme.AVATAR_BG, 22)
        if self.view is None or self._calm_joints is None:
            img = icon("face_neutral", int(ar.h * 0.6), theme.ACCENT)
            surface.blit(img, img.get_rect(center=ar.center))
            return
        if self._avatar_img is None:
            self._avatar_img = self.view.surface(self._calm_joints).copy()
        surface.blit(self._avatar_img, ar)

    def _draw_count(self, surface) -> None:
        import math

        pr = self.preview_rect
        r = self.px(86)
        c = pr.center
        disc = pygame.Surface((2 * r + 20, 2 * r + 20), pygame.SRCALPHA)
        pygame.draw.circle(disc, (251, 249, 243, 200), (r + 10, r + 10), r)
        a0 = math.pi / 2
        frac = self.countdown.fraction
        if frac > 0:
            pygame.draw.arc(disc, (*theme.ACCENT, 230), disc.get_rect().inflate(-8, -8),
                            a0, a0 + 2 * math.pi * frac, self.px(8))  # fmt: skip
        surface.blit(disc, disc.get_rect(center=c))
        theme.text(surface, str(self.countdown.number), c, self.px(130), theme.INK)
