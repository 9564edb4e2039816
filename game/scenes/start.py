"""The start screen: a big friendly face that blinks, one big play button."""

from __future__ import annotations

import math

import pygame

from game.i18n import _
from game.scenes.base import UIScene
from game.widgets import theme
from game.widgets.icons import icon


def draw_friendly_face(surface, center, radius, t: float, smile: float = 1.0) -> None:
    """A soft code-drawn face that blinks every few seconds (start and attract screens)."""
    cx, cy = center
    theme.circle(surface, (cx, cy + radius * 0.06), radius, (0, 0, 0, 25))
    theme.circle(
        surface,
        (cx, cy),
        radius,
        (255, 228, 196),
        border=max(3, radius // 28),
        border_color=(226, 180, 140),
    )
    blink = (t % 4.2) > 4.05
    for side in (-1, 1):
        ex, ey = cx + side * radius * 0.36, cy - radius * 0.12
        if blink:
            pygame.draw.line(
                surface,
                theme.INK,
                (ex - radius * 0.1, ey),
                (ex + radius * 0.1, ey),
                max(3, radius // 22),
            )
        else:
            theme.circle(surface, (ex, ey), radius * 0.11, theme.INK)
            theme.circle(
                surface, (ex + radius * 0.03, ey - radius * 0.04), radius * 0.035, theme.WHITE
            )
        theme.circle(
            surface, (cx + side * radius * 0.58, cy + radius * 0.22), radius * 0.12, (250, 190, 170)
        )
    pts = []
    for i in range(25):
        u = i / 24 * 2 - 1
        pts.append(
            (cx + u * radius * 0.38, cy + radius * 0.3 + smile * radius * 0.18 * (1 - u * u))
        )
    theme.thick_polyline(surface, theme.INK, pts, max(4, radius // 16))


class StartScene(UIScene):
    name = "start"

    def __init__(self, app) -> None:
        super().__init__(app)
        self.t = 0.0

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        side = self.px(150)
        self.play = self.button(
            pygame.Rect(w // 2 - side // 2, int(h * 0.66), side, side),
            "play",
            self.start,
            fill=theme.GREEN_SOFT,
            radius=side // 2,
            name="play",
            icon_scale=0.5,
        )
        m = self.px(20)
        b = self.px(76)
        self.sound = self.button(
            pygame.Rect(w - m - b, h - m - b, b, b),
            self._sound_icon(),
            self.toggle_sound,
            name="sound",
        )
        self.music = self.button(
            pygame.Rect(w - 2 * (m + b), h - m - b, b, b),
            "music_on" if self.app.sounds.music else "music_off",
            self.toggle_music,
            name="music",
        )
        self.lang = self.button(
            pygame.Rect(m, h - m - b, b, b),
            None,
            self.toggle_language,
            label=self.app.settings.language.upper(),
            name="language",
        )

    def _sound_icon(self) -> str:
        return "sound_on" if self.app.sounds.enabled else "sound_off"

    def start(self) -> None:
        from game.scenes.character_select import CharacterSelectScene

        self.app.push(CharacterSelectScene(self.app))

    def toggle_sound(self) -> None:
        self.app.set_sound(not self.app.sounds.enabled)
        self.sound.icon_name = self._sound_icon()

    def toggle_music(self) -> None:
        self.app.set_music(not self.app.sounds.music)
        self.music.icon_name = "music_on" if self.app.sounds.music else "music_off"

    def toggle_language(self) -> None:
        from game import i18n

        code = "pt" if i18n.language() == "en" else "en"
        i18n.set_language(code)
        self.app.update_settings(language=code)
        self.build()

    def update(self, dt) -> None:
        self.t += dt
        if self.t > 0.2 and not getattr(self, "_preloaded", False):
            from game.scenes.character_select import preload_step

            self._preloaded = preload_step(self.app)  # one character per update

    def draw(self, surface) -> None:
        self.draw_background(surface)
        w, h = self.size
        r = int(min(w, h) * 0.2)
        bob = math.sin(self.t * 1.3) * r * 0.03
        draw_friendly_face(surface, (w // 2, int(h * 0.36 + bob)), r, self.t)
        theme.text(surface, _("Build a Face"), (w // 2, int(h * 0.08)), self.px(64), theme.INK)
        self.ui.draw(surface)
        img = icon("pencil", self.px(56), theme.PEACH)
        surface.blit(img, (w // 2 + r * 0.8, int(h * 0.36) - r * 0.9))
