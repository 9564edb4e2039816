"""Big friendly buttons: a code-drawn icon first, an optional short word under it."""

from __future__ import annotations

from collections.abc import Callable

import pygame

from game.input import CANCEL, DOWN, MOVE, UP, Pointer
from game.widgets import theme
from game.widgets.base import Widget
from game.widgets.icons import icon


class Button(Widget):
    """Fires ``on_tap`` when a pointer goes down and up inside it (sliding off cancels, so a
    child can change their mind). ``toggled`` draws it as selected."""

    def __init__(
        self,
        rect,
        icon_name: str | None,
        on_tap: Callable[[], None] | None = None,
        label: str = "",
        *,
        fill=theme.PANEL,
        fill_on=theme.ACCENT_SOFT,
        ink=theme.INK,
        radius: int = 20,
        icon_scale: float = 0.62,
        name: str = "",
        sound: str = "tap",
        app=None,
    ) -> None:
        super().__init__(rect)
        self.icon_name = icon_name
        self.on_tap = on_tap
        self.label = label
        self.fill, self.fill_on, self.ink = fill, fill_on, ink
        self.radius = radius
        self.icon_scale = icon_scale
        self.toggled = False
        self.name = name or (icon_name or label)
        self.sound = sound
        self.app = app
        self._down: str | None = None
        self._inside = False
        self.image: pygame.Surface | None = None  # a picture instead of an icon (thumbnails)

    def pointer(self, ev: Pointer) -> bool:
        if ev.kind == DOWN:
            if self._down is not None:
                return False
            self._down, self._inside = ev.id, True
            return True
        if ev.id != self._down:
            return False
        if ev.kind == MOVE:
            self._inside = self.rect.inflate(24, 24).collidepoint(ev.x, ev.y)
        elif ev.kind == UP:
            fire = self._inside and self.rect.inflate(24, 24).collidepoint(ev.x, ev.y)
            self._down = None
            if fire:
                self.tap()
        elif ev.kind == CANCEL:
            self._down = None
        return True

    def tap(self) -> None:
        if self.app is not None and self.sound:
            self.app.sounds.play(self.sound)
        if self.on_tap is not None:
            self.on_tap()

    @property
    def pressed(self) -> bool:
        return self._down is not None and self._inside

    def draw(self, surface) -> None:
        """Drawn once per look (state, icon, size) into a cached surface, then one blit."""
        key = (
            self.rect.size,
            self.pressed,
            self.toggled,
            self.enabled,
            self.icon_name,
            self.label,
            id(self.image),
            self.fill,
            self.fill_on,
            self.ink,
        )
        if key != getattr(self, "_key", None):
            pad = 8
            img = pygame.Surface((self.rect.w + 2 * pad, self.rect.h + 2 * pad), pygame.SRCALPHA)
            self._paint(img, pygame.Rect(pad, pad, self.rect.w, self.rect.h))
            self._img, self._key, self._pad = img, key, pad
        surface.blit(self._img, (self.rect.x - self._pad, self.rect.y - self._pad))

    def _paint(self, surface, rect) -> None:
        r = rect.copy()
        if self.pressed:
            r = r.move(0, 2)
        fill = self.fill_on if self.toggled else self.fill
        if not self.enabled:
            fill = tuple(int(c * 0.5 + 235 * 0.5) for c in fill[:3])
        theme.rounded(
            surface,
            r,
            fill,
            self.radius,
            border=2,
            border_color=theme.ACCENT if self.toggled else theme.PANEL_EDGE,
            shadow=not self.pressed,
        )
        ink = self.ink if self.enabled else theme.INK_SOFT
        label_h = 0
        if self.label and r.h >= 80 and (self.icon_name or self.image is not None):
            label_h = max(18, int(r.h * 0.2))
        if self.image is not None:
            img = self.image
            box = r.inflate(-10, -10 - label_h)
            box.top = r.top + 5
            scale = min(box.w / img.get_width(), box.h / img.get_height())
            size = (max(1, int(img.get_width() * scale)), max(1, int(img.get_height() * scale)))
            pic = pygame.transform.smoothscale(img, size)
            surface.blit(pic, pic.get_rect(center=box.center))
        elif self.icon_name:
            s = int(min(r.w, r.h - label_h) * self.icon_scale)
            img = icon(self.icon_name, max(8, s), tuple(ink))
            cy = r.centery - label_h // 2
            surface.blit(img, img.get_rect(center=(r.centerx, cy)))
        if label_h:
            size = theme.fit_text(self.label, r.w - 12, label_h + 4)
            theme.text(surface, self.label, (r.centerx, r.bottom - label_h // 2 - 8), size, ink)
        elif self.label and not self.icon_name and self.image is None:
            size = theme.fit_text(self.label, r.w - 16, int(r.h * 0.45))
            theme.text(surface, self.label, r.center, size, ink)
