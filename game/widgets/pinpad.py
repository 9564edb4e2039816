"""The grown-ups' PIN pad: big digit keys, dots for the digits typed, no words needed."""

from __future__ import annotations

from collections.abc import Callable

import pygame

from game.widgets import theme
from game.widgets.base import Group
from game.widgets.button import Button

MAX_DIGITS = 8


class PinPad(Group):
    def __init__(self, rect, on_submit: Callable[[str], None], app=None) -> None:
        super().__init__()
        self.rect = pygame.Rect(rect)
        self.on_submit = on_submit
        self.digits = ""
        self.app = app
        self.layout(self.rect)

    def layout(self, rect) -> None:
        self.rect = pygame.Rect(rect)
        self.widgets.clear()
        gap = 14
        pad = 24
        top = self.rect.y + 90
        cell = min(
            (self.rect.w - 2 * pad - 2 * gap) // 3, (self.rect.bottom - pad - top - 3 * gap) // 4
        )
        cell = max(64, cell)
        x0 = self.rect.centerx - (3 * cell + 2 * gap) // 2
        keys = ["1", "2", "3", "4", "5", "6", "7", "8", "9", "back", "0", "ok"]
        for i, k in enumerate(keys):
            r = pygame.Rect(x0 + (i % 3) * (cell + gap), top + (i // 3) * (cell + gap), cell, cell)
            if k == "back":
                b = Button(r, "backspace", self.backspace, app=self.app, name="pin_back")
            elif k == "ok":
                b = Button(
                    r, "check", self.submit, app=self.app, name="pin_ok", fill=theme.GREEN_SOFT
                )
            else:
                b = Button(
                    r, None, lambda k=k: self.press(k), label=k, app=self.app, name=f"pin_{k}"
                )
            self.add(b)

    def press(self, digit: str) -> None:
        if len(self.digits) < MAX_DIGITS:
            self.digits += digit

    def backspace(self) -> None:
        self.digits = self.digits[:-1]

    def submit(self) -> None:
        digits, self.digits = self.digits, ""
        self.on_submit(digits)

    def button(self, name: str) -> Button:
        return next(w for w in self.widgets if isinstance(w, Button) and w.name == name)

    def draw(self, surface) -> None:
        theme.rounded(surface, self.rect, theme.PANEL, 28, shadow=True)
        n = max(4, len(self.digits))
        cx, cy = self.rect.centerx, self.rect.y + 48
        for i in range(n):
            x = cx + (i - (n - 1) / 2) * 34
            if i < len(self.digits):
                theme.circle(surface, (x, cy), 11, theme.INK)
            else:
                theme.circle(surface, (x, cy), 11, theme.PANEL_EDGE)
        super().draw(surface)
