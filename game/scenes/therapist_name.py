"""Typing a name without a keyboard: big on-screen keys (Portuguese letters included).

A physical keyboard works too (letters, space, backspace, Enter). Each word starts with a
capital letter by itself, so a therapist never needs a shift key."""

from __future__ import annotations

from collections.abc import Callable

import pygame

from game.i18n import _
from game.scenes.therapist import TherapistScene
from game.widgets import theme

ROWS = ("QWERTYUIOP", "ASDFGHJKLÇ", "ZXCVBNM-'.", "ÁÀÂÃÉÊÍÓÔÕÚ")
MAX_LEN = 40


def capitalise(text: str) -> str:
    """``'ana  sofia'`` -> ``'Ana  Sofia'`` (the first letter of each word upper-case)."""
    out, start = [], True
    for ch in text:
        out.append(ch.upper() if start else ch.lower())
        start = ch in " -'"
    return "".join(out)


class NameEntryScene(TherapistScene):
    name = "therapist_name"
    private_input = True  # tap positions would give the digits/letters away

    def __init__(self, app, prompt: str, initial: str, on_done: Callable[[str], None]) -> None:
        self.prompt = prompt
        self.value = initial
        self.on_done = on_done
        self.error = ""
        super().__init__(app)

    def heading(self) -> str:
        return self.prompt

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        self.top_bar()
        gap = self.px(8)
        key = min(self.px(84), (w - 40 - 10 * gap) // 11)
        key = max(theme.MIN_TARGET, key)
        top = self.px(200)
        for r, row in enumerate(ROWS):
            x0 = w // 2 - (len(row) * key + (len(row) - 1) * gap) // 2
            for i, ch in enumerate(row):
                rect = pygame.Rect(x0 + i * (key + gap), top + r * (key + gap), key, key)
                self.button(rect, None, lambda ch=ch: self.type(ch), label=ch, name=f"key_{ch}")
        y = top + len(ROWS) * (key + gap)
        space_w = key * 5
        self.button(
            pygame.Rect(w // 2 - space_w // 2, y, space_w, key),
            None,
            lambda: self.type(" "),
            label=_("space"),
            name="key_space",
        )
        self.button(
            pygame.Rect(w // 2 + space_w // 2 + gap, y, key * 2, key),
            "backspace",
            self.backspace,
            name="key_backspace",
        )
        self.button(
            pygame.Rect(w // 2 - space_w // 2 - gap - key * 2, y, key * 2, key),
            "check",
            self.done,
            name="ok",
            fill=theme.GREEN_SOFT,
        )

    def type(self, ch: str) -> None:
        if len(self.value) < MAX_LEN:
            self.value = capitalise(self.value + ch)
            self.error = ""

    def backspace(self) -> None:
        self.value = self.value[:-1]

    def key(self, ev) -> None:
        if ev.key == pygame.K_BACKSPACE:
            self.backspace()
        elif ev.key in (pygame.K_RETURN, pygame.K_KP_ENTER):
            self.done()
        elif ev.key == pygame.K_SPACE:
            self.type(" ")
        elif pygame.K_a <= ev.key <= pygame.K_z:
            self.type(chr(ev.key))

    def done(self) -> None:
        name = " ".join(self.value.split())
        if not name:
            self.error = _("Type a name or a pseudonym first")
            return
        try:
            self.on_done(name)
        except ValueError:
            self.error = _("That name cannot be used; try a shorter one")
            return
        self.app.pop()

    def draw(self, surface) -> None:
        super().draw(surface)
        w, _h = self.size
        box = pygame.Rect(w // 2 - self.px(330), self.px(104), self.px(660), self.px(72))
        theme.rounded(surface, box, theme.WHITE, 16, border=2)
        shown = self.value + "|"
        size = theme.fit_text(shown, box.w - 24, self.px(44))
        theme.text(surface, shown, box.center, size)
        if self.error:
            theme.text(surface, self.error, (w // 2, box.bottom + self.px(14)), self.px(22))
