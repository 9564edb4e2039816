"""A slider with a big round knob (vertical or horizontal); ``on_change(value)`` while dragging,
``on_release(value)`` once at the end (one log entry / one undo step per drag)."""

from __future__ import annotations

from collections.abc import Callable

from game.input import CANCEL, DOWN, MOVE, UP, Pointer
from game.widgets import theme
from game.widgets.base import Widget


class Slider(Widget):
    def __init__(
        self,
        rect,
        lo: float,
        hi: float,
        value: float,
        on_change: Callable[[float], None] | None = None,
        on_release: Callable[[float], None] | None = None,
        vertical: bool = True,
        knob_icon: str | None = None,
    ) -> None:
        super().__init__(rect)
        self.lo, self.hi, self.value = lo, hi, value
        self.on_change, self.on_release = on_change, on_release
        self.vertical = vertical
        self.knob_icon = knob_icon
        self._owner: str | None = None

    def fraction(self) -> float:
        return (self.value - self.lo) / (self.hi - self.lo)

    def _value_at(self, x: float, y: float) -> float:
        r = self.rect
        if self.vertical:
            span = max(1, r.h - r.w)
            f = 1.0 - (y - r.top - r.w / 2) / span
        else:
            span = max(1, r.w - r.h)
            f = (x - r.left - r.h / 2) / span
        f = min(1.0, max(0.0, f))
        return self.lo + f * (self.hi - self.lo)

    def knob_center(self) -> tuple[int, int]:
        r, f = self.rect, self.fraction()
        if self.vertical:
            return r.centerx, int(r.bottom - r.w / 2 - f * (r.h - r.w))
        return int(r.left + r.h / 2 + f * (r.w - r.h)), r.centery

    def pointer(self, ev: Pointer) -> bool:
        if ev.kind == DOWN:
            if self._owner is not None:
                return False
            self._owner = ev.id
        elif ev.id != self._owner:
            return False
        if ev.kind in (DOWN, MOVE):
            self.value = self._value_at(ev.x, ev.y)
            if self.on_change:
                self.on_change(self.value)
        elif ev.kind in (UP, CANCEL):
            self._owner = None
            if self.on_release:
                self.on_release(self.value)
        return True

    def draw(self, surface) -> None:
        r = self.rect
        track = (
            r.inflate(-(r.w - 16), -r.w + 8) if self.vertical else r.inflate(-r.h + 8, -(r.h - 16))
        )
        theme.rounded(surface, track, theme.ACCENT_SOFT, 8)
        kx, ky = self.knob_center()
        if self.vertical:
            fill = track.copy()
            fill.top = ky
            fill.height = track.bottom - ky
        else:
            fill = track.copy()
            fill.width = kx - track.left
        if fill.w > 0 and fill.h > 0:
            theme.rounded(surface, fill, theme.ACCENT, 8)
        rad = min(r.w, r.h) // 2 - 2
        theme.circle(surface, (kx, ky + 3), rad, (0, 0, 0, 30))
        theme.circle(surface, (kx, ky), rad, theme.WHITE, border=4, border_color=theme.ACCENT)
        if self.knob_icon:
            from game.widgets.icons import icon

            img = icon(self.knob_icon, int(rad * 1.2), theme.INK)
            surface.blit(img, img.get_rect(center=(kx, ky)))
