"""The built-in grown-ups area, used when no therapist area is registered: sound, idle time,
back to the game, leave the game (the only way out of a kiosk)."""

from __future__ import annotations

import pygame

from game.i18n import _
from game.scenes.base import UIScene
from game.widgets import theme


class GrownUpsScene(UIScene):
    name = "grownups"

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        b = self.px(120)
        gap = self.px(30)
        items = [
            ("back", _("Back"), self.app.pop, "back", theme.GREEN_SOFT),
            (self._sound_icon(), _("Sound"), self.toggle_sound, "sound", theme.PANEL),
            (self._music_icon(), _("Music"), self.toggle_music, "music", theme.PANEL),
            ("clock", _("Idle"), self.cycle_idle, "idle", theme.PANEL),
            ("home", _("Start"), self.app.go_start, "start", theme.PANEL),
            ("exit", _("Leave"), self.app.quit, "quit", theme.PEACH_SOFT),
        ]
        x0 = w // 2 - (len(items) * b + (len(items) - 1) * gap) // 2
        for i, (ic, label, fn, name, fill) in enumerate(items):
            r = pygame.Rect(x0 + i * (b + gap), h // 2 - b // 2, b, b)
            self.button(r, ic, fn, label=label, name=name, fill=fill)

    def _sound_icon(self) -> str:
        return "sound_on" if self.app.sounds.enabled else "sound_off"

    def _music_icon(self) -> str:
        return "music_on" if self.app.sounds.music else "music_off"

    def toggle_music(self) -> None:
        self.app.set_music(not self.app.sounds.music)
        self.build()

    def toggle_sound(self) -> None:
        self.app.set_sound(not self.app.sounds.enabled)
        self.build()

    def cycle_idle(self) -> None:
        choices = [1.0, 3.0, 5.0, 10.0, 30.0]
        cur = self.app.settings.idle_minutes
        nxt = next((c for c in choices if c > cur + 1e-6), choices[0])
        self.app.update_settings(idle_minutes=nxt)

    def draw(self, surface) -> None:
        super().draw(surface)
        w, h = self.size
        theme.text(surface, _("Grown-ups"), (w // 2, self.px(90)), self.px(52))
        idle = self.app.settings.idle_minutes
        theme.text(
            surface,
            _("{minutes} min").format(minutes=f"{idle:g}"),
            (
                self.find_button("idle").rect.centerx,
                self.find_button("idle").rect.bottom + self.px(26),
            ),
            self.px(28),
            theme.INK_SOFT,
        )
