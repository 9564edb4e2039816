"""The attract screen (kiosk idle): the first character gently cycles through the emotions;
a touch anywhere starts again. The previous child's face is already cleared."""

from __future__ import annotations

import logging
import math

from engine.pose import Pose
from engine.solve import solve
from engine.timeline import Timeline
from game.avatar_view import AvatarView
from game.input import DOWN, UP, Pointer
from game.scenes.base import UIScene
from game.scenes.character_select import load_characters
from game.scenes.start import draw_friendly_face
from game.widgets import theme
from game.widgets.icons import icon

log = logging.getLogger(__name__)

RENDER_EVERY = 4  # updates per avatar frame (15 fps is plenty for a calm loop)


class AttractScene(UIScene):
    name = "attract"

    def __init__(self, app) -> None:
        super().__init__(app)
        self.t = 0.0
        self.view = None
        self.timeline = None
        self._tick = 0
        self._image = None
        self._down = False
        chars = load_characters(app)
        if chars:
            ch = next(iter(chars.values()))
            try:
                names = [n for n in app.provider.presets() if n != "neutral"]
                poses = [Pose()]
                for n in names:
                    poses += [app.provider.preset(n), Pose()]
                self.timeline = Timeline.from_durations(poses, [1.6] * len(poses), loop=True)
                self.character = ch
            except Exception as exc:
                log.info("attract animation off: %s", exc)
                self.timeline = None

    def build(self) -> None:
        side = int(min(self.size) * 0.62)
        if self.timeline is not None:
            if self.view is None:
                self.view = AvatarView(self.app, self.character, (side, side))
            else:
                self.view.resize((side, side))

    def pointer(self, ev: Pointer) -> None:
        if ev.kind == DOWN:
            self._down = True
        elif ev.kind == UP and self._down:
            self._down = False
            self.app.go_start()

    def update(self, dt) -> None:
        self.t += dt
        self._tick += 1
        if self.view is not None and (self._image is None or self._tick % RENDER_EVERY == 0):
            pose = self.timeline.sample(self.t, self.character.rig)
            try:
                joints = solve(self.character.rig, pose)
            except ValueError:
                joints = self.character.rig.neutral
            self._image = self.view.surface(joints)

    def draw(self, surface) -> None:
        self.draw_background(surface)
        w, h = self.size
        if self._image is not None:
            r = self._image.get_rect(center=(w // 2, int(h * 0.42)))
            theme.circle(surface, r.center, int(r.w * 0.5), theme.PANEL)
            surface.blit(self._image, r)
        else:
            draw_friendly_face(
                surface,
                (w // 2, int(h * 0.45)),
                int(min(w, h) * 0.28),
                self.t,
                smile=math.sin(self.t),
            )
        pulse = 0.5 + 0.5 * math.sin(self.t * 1.6)
        size = int(self.px(90) + pulse * self.px(8))
        theme.circle(surface, (w // 2, int(h * 0.88)), size // 2 + self.px(14), theme.GREEN_SOFT)
        img = icon("play", size // 2 + self.px(10), theme.INK)
        surface.blit(img, img.get_rect(center=(w // 2 + self.px(4), int(h * 0.88))))
