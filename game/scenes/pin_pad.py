"""The PIN pad scene (kiosk): opened by a 3 s corner press; the right PIN opens the therapist
area, a wrong one just clears the dots (the game stays locked, nothing flashes)."""

from __future__ import annotations

import pygame

from game.scenes.base import Overlay
from game.widgets import theme
from game.widgets.icons import icon
from game.widgets.pinpad import PinPad


class PinPadScene(Overlay):
    name = "pin_pad"
    private_input = True  # tap positions would give the digits/letters away

    def __init__(self, app) -> None:
        self.attempts = 0
        super().__init__(app)

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        pw = min(self.px(420), w - 40)
        ph = min(self.px(560), h - 40)
        self.card = pygame.Rect(w // 2 - pw // 2, h // 2 - ph // 2, pw, ph)
        self.pad = PinPad(self.card, self.submit, app=self.app)
        self.ui.add(self.pad)
        b = self.px(72)
        self.button(
            pygame.Rect(self.card.right - b // 2, self.card.top - b // 2, b, b),
            "close",
            self.app.pop,
            name="close",
            radius=b // 2,
        )

    def submit(self, digits: str) -> None:
        if self.app.settings.check_pin(digits):
            self.app.pop()
            self.app.open_therapist_area()
        else:
            self.attempts += 1
            self.app.event_log.record("kiosk_locked_attempt", via="pin")
            self.app.sounds.play("soft")

    def draw(self, surface) -> None:
        super().draw(surface)
        img = icon("lock", self.px(36), theme.INK_SOFT)
        surface.blit(img, (self.card.x + self.px(22), self.card.y + self.px(22)))
