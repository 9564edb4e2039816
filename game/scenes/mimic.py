"""Mimic your picture (thesis §4.5): take a photo of your own face, then sketch the avatar
into the same expression. The photo is the sketch panel's background (the reference image of
§3.6.2), aligned so its brows and mouth sit on the brow and mouth canvases; a meter shows how
close the avatar is to the photo, per area, with stars.

The photo is taken in game/scenes/photo_capture.py (or chosen in photo_picker.py);
:class:`MimicScene` is Build-a-Face (the same sketch interface) with the photo as background
and the meter in the top bar instead of the preset buttons. The photo pipeline is in
game/camera/photo*.py, the scoring in game/camera/match.py.

Photos stay in memory. A photo is written only when a therapist's session allows it (the
session's "photos allowed" and the child's photo consent, ``SessionRunner.may_save_photos``)."""

from __future__ import annotations

import logging

import pygame

from game.camera.attempts import PRESET_EMOTION, AttemptLog, match_threshold
from game.camera.match import (
    avatar_features,
    closest_emotion,
    measure_photo,
    preset_poses,
    star_thresholds,
)
from game.camera.photo import Photo
from game.camera.photo_panel import photo_background
from game.camera.source import camera_threaded
from game.i18n import _
from game.scenes.build_a_face import BuildAFaceScene
from game.widgets import theme
from game.widgets.camera_view import draw_wrapped
from game.widgets.icons import icon
from game.widgets.meter import Meter
from game.widgets.sketch_panel import SketchPanel

log = logging.getLogger(__name__)


class MimicScene(BuildAFaceScene):
    """Build-a-Face over the photo, with a meter of how close the avatar is to it."""

    name = "mimic"
    attempt_mode = None  # mimic records its own attempts (game.camera.attempts)
    keeps_face = False  # a fresh neutral face, never the last Build-a-Face pose

    def __init__(self, app, photo: Photo, character_id: str | None = None) -> None:
        self.photo = photo
        self.meter: Meter | None = None
        self.features = None
        self.score = None
        self.attempt: AttemptLog | None = None
        self.celebrate = 0.0
        self._scored_for = None
        self._logged_for = None
        self._closed = False
        super().__init__(app, character_id)
        self.threshold = match_threshold(app, geometry=True)
        self.features = self._avatar_features()
        self.set_photo(photo)

    def _avatar_features(self):
        return avatar_features(self.character, self._presets())

    def _presets(self) -> dict:
        return preset_poses(self.app)

    def _preset_names(self) -> list[str]:
        return []  # no preset buttons: the child sketches the photo's expression

    def build(self) -> None:
        super().build()
        self.panel = SketchPanel(self.sketch_rect, self._background)
        m = self.px(12)
        b = self.px(72)
        bar = self.px(84)
        y = (bar - b) // 2 + self.px(4)
        x = self.char_button.rect.right + m
        self.photo_button = self.button(
            pygame.Rect(x, y, b, b), "photo", self.new_photo, name="new_photo",
            fill=theme.PEACH_SOFT,
        )  # fmt: skip
        left = self.photo_button.rect.right + 2 * m
        right = self.undo_button.rect.left - 2 * m
        rect = pygame.Rect(left + self.px(8), y + self.px(6), right - left - self.px(16),
                           b - self.px(12))  # fmt: skip
        if self.meter is None:
            self.meter = Meter(rect, horizontal=True, stars=star_thresholds(geometry=True))
        else:
            self.meter.rect = rect
        self._scored_for = None  # measure again for the new meter

    def _background(self, size):
        return photo_background(self.photo, self.editor.rig, size)

    # --- photo and attempts ---------------------------------------------------------------
    def set_photo(self, photo: Photo) -> None:
        self._end_attempt()
        self.photo = photo
        if hasattr(self, "sketch_rect"):
            self.panel = SketchPanel(self.sketch_rect, self._background)
        self._scored_for = None
        self._logged_for = None
        self._start_pose = self.editor.pose  # no success before the child's first stroke
        self.celebrate = 0.0
        emotion = closest_emotion(photo, self.features, self._presets())
        self.attempt = AttemptLog(
            self.app, "mimic", f"photo:{photo.source}", PRESET_EMOTION.get(emotion or "")
        ).begin(self.app.time)
        self._score_now()
        if self.meter is not None:
            self.meter.snap()

    def new_photo(self) -> None:
        from game.scenes.photo_capture import PhotoCaptureScene

        self.stop()
        self.app.push(
            PhotoCaptureScene(self.app, on_photo=self.set_photo, threaded=camera_threaded(self.app))
        )

    def _end_attempt(self) -> None:
        if self.attempt is not None and not self.attempt.ended:
            self.attempt.end(self.app.time, "done" if self.attempt.time_to_success else "abandoned")

    def leave(self) -> None:
        if self not in self.app.scenes and not self._closed:
            self._closed = True
            self._end_attempt()

    # --- the meter ------------------------------------------------------------------------
    def measure(self, joints):
        """The Score of the avatar posed with ``joints`` against the photo (None without a
        face in the photo or a measurable character)."""
        return measure_photo(self.features, self.photo, joints)

    def _score_now(self) -> None:
        key = self.anim_pose if self.anim_pose is not None else self.editor.shown_pose
        if key is self._scored_for:
            return
        self._scored_for = key
        self.score = self.measure(self.display_joints())
        if self.meter is not None:
            if self.score is None:
                msg = (
                    _("No face in this photo")
                    if not self.photo.has_face
                    else _("This character can't be measured")
                )
                self.meter.wait(msg)
            else:
                self.meter.set_scores(self.score.areas, self.score.overall)
        committed = self.editor.pose
        if self.attempt is None or self.score is None or committed is self._logged_for:
            return
        if key is not committed:  # a stroke in progress: shown, not logged
            return
        self._logged_for = committed
        self.attempt.score(self.app.time, self.score, force=True)
        if (
            self.score.overall >= self.threshold
            and self.attempt.time_to_success is None
            and committed is not self._start_pose
        ):
            self.attempt.success(self.app.time)
            self.celebrate = 2.5
            self.app.sounds.play("save")

    def update(self, dt: float) -> None:
        super().update(dt)
        self._score_now()
        if self.meter is not None:
            self.meter.update(dt)
        self.celebrate = max(0.0, self.celebrate - dt)

    def draw(self, surface) -> None:
        super().draw(surface)
        if self.meter is not None:
            self.meter.draw(surface)
        if self.celebrate > 0 and self.meter is not None:
            a = min(1.0, self.celebrate / 0.6)
            img = icon("star", self.px(56), (246, 196, 92)).copy()
            img.set_alpha(int(255 * a))
            rise = self.px(30) * (2.5 - self.celebrate)
            r = self.sketch_rect
            for dx in (-0.25, 0.0, 0.25):
                surface.blit(img, img.get_rect(center=(r.centerx + dx * r.w, r.top + self.px(60)
                                                       - rise * (1 + abs(dx)))))  # fmt: skip
            draw_wrapped(surface, _("What a match!"), r, r.top + self.px(110), self.s, 40)
