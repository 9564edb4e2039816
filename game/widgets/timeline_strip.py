"""The timeline strip: pose thumbnails you drag to reorder, drag off to remove, tap to load;
a scrub bar above them. Holds plain data (:class:`KeyEntry`); the scene owns playback.

Gestures (per pointer, so a second finger never disturbs the first):
- tap a key: ``on_tap(index)``;
- drag a key sideways: it follows the finger and drops into the gap under it (``on_reorder``);
- drag a key up off the strip: it fades and is removed on release (``on_remove``);
- drag on the scrub bar: ``on_scrub(fraction)``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import pygame

from engine.pose import Pose
from game.input import CANCEL, DOWN, MOVE, UP, Pointer
from game.widgets import theme
from game.widgets.base import Widget

DRAG_START_PX = 12
DURATION_RANGE = (0.25, 5.0)


@dataclass
class KeyEntry:
    pose: Pose
    duration: float = 1.0  # seconds to reach the next key
    ease: str = "cosine"
    thumb: pygame.Surface | None = field(default=None, repr=False)


class TimelineStrip(Widget):
    def __init__(self, rect, *, on_tap=None, on_reorder=None, on_remove=None, on_scrub=None):
        super().__init__(rect)
        self.keys: list[KeyEntry] = []
        self.selected: int | None = None
        self.playhead: float | None = None  # 0..1 while playing / scrubbing
        self.on_tap: Callable[[int], None] | None = on_tap
        self.on_reorder: Callable[[int, int], None] | None = on_reorder
        self.on_remove: Callable[[int], None] | None = on_remove
        self.on_scrub: Callable[[float], None] | None = on_scrub
        self._press: dict[str, dict] = {}

    # --- geometry ------------------------------------------------------------------------------
    @property
    def scrub_rect(self) -> pygame.Rect:
        return pygame.Rect(self.rect.x + 8, self.rect.y + 4, self.rect.w - 16, 40)

    @property
    def keys_rect(self) -> pygame.Rect:
        return pygame.Rect(self.rect.x, self.rect.y + 46, self.rect.w, self.rect.h - 50)

    def tile_size(self, n: int | None = None) -> int:
        n = len(self.keys) if n is None else n
        kr = self.keys_rect
        side = kr.h - 8
        if n:
            side = min(side, (kr.w - 8) // n - 8)
        return max(64, side)

    def capacity(self) -> int:
        kr = self.keys_rect
        return max(1, (kr.w - 8) // (64 + 8))

    def tile_rect(self, i: int) -> pygame.Rect:
        side = self.tile_size()
        kr = self.keys_rect
        return pygame.Rect(kr.x + 8 + i * (side + 8), kr.y + (kr.h - side) // 2, side, side)

    def index_at(self, x: float) -> int:
        side = self.tile_size()
        i = int((x - self.keys_rect.x - 8 + (side + 8) / 2) // (side + 8))
        return max(0, min(len(self.keys), i))

    def key_at(self, x: float, y: float) -> int | None:
        for i in range(len(self.keys)):
            if self.tile_rect(i).collidepoint(x, y):
                return i
        return None

    # --- input ---------------------------------------------------------------------------------
    def hit(self, x, y) -> bool:
        return self.visible and self.rect.collidepoint(x, y)

    def pointer(self, ev: Pointer) -> bool:
        if ev.kind == DOWN:
            # the scrub bar's touch band is 64 px tall (it reaches a little above the strip)
            if self.scrub_rect.inflate(0, 24).collidepoint(ev.x, ev.y) and len(self.keys) >= 2:
                self._press[ev.id] = {"mode": "scrub"}
                self._scrub(ev.x)
                return True
            i = self.key_at(ev.x, ev.y)
            if i is None:
                return False
            self._press[ev.id] = {
                "mode": "key",
                "index": i,
                "x0": ev.x,
                "y0": ev.y,
                "x": ev.x,
                "y": ev.y,
                "drag": False,
            }
            return True
        press = self._press.get(ev.id)
        if press is None:
            return False
        if press["mode"] == "scrub":
            if ev.kind == MOVE:
                self._scrub(ev.x)
            elif ev.kind in (UP, CANCEL):
                self._press.pop(ev.id, None)
            return True
        if ev.kind == MOVE:
            press["x"], press["y"] = ev.x, ev.y
            if abs(ev.x - press["x0"]) + abs(ev.y - press["y0"]) > DRAG_START_PX:
                press["drag"] = True
        elif ev.kind == UP:
            self._press.pop(ev.id, None)
            i = press["index"]
            if i >= len(self.keys):
                return True
            if not press["drag"]:
                if self.on_tap:
                    self.on_tap(i)
            elif self.removing(press):
                if self.on_remove:
                    self.on_remove(i)
            else:
                j = self.index_at(ev.x)
                j = j - 1 if j > i else j
                j = max(0, min(len(self.keys) - 1, j))
                if j != i and self.on_reorder:
                    self.on_reorder(i, j)
        elif ev.kind == CANCEL:
            self._press.pop(ev.id, None)
        return True

    def removing(self, press) -> bool:
        return press["y"] < self.rect.top - 40 or press["y"] > self.rect.bottom + 40

    def _scrub(self, x: float) -> None:
        sr = self.scrub_rect
        f = min(1.0, max(0.0, (x - sr.x) / max(1, sr.w)))
        self.playhead = f
        if self.on_scrub:
            self.on_scrub(f)

    def dragging(self) -> dict | None:
        return next((p for p in self._press.values() if p.get("drag")), None)

    # --- drawing -------------------------------------------------------------------------------
    def draw(self, surface) -> None:
        theme.rounded(surface, self.rect, theme.PANEL, 22, border=2, border_color=theme.PANEL_EDGE)
        sr = self.scrub_rect
        track = pygame.Rect(sr.x, sr.centery - 5, sr.w, 10)
        theme.rounded(surface, track, theme.ACCENT_SOFT, 5)
        n = len(self.keys)
        if n >= 2:
            total = sum(k.duration for k in self.keys[:-1])
            acc = 0.0
            for k in self.keys:
                x = sr.x + (acc / total) * sr.w if total > 0 else sr.x
                theme.circle(surface, (x, sr.centery), 6, theme.ACCENT)
                acc += k.duration
            if self.playhead is not None:
                x = sr.x + self.playhead * sr.w
                theme.circle(
                    surface, (x, sr.centery), 13, theme.WHITE, border=4, border_color=theme.PEACH
                )
        drag = self.dragging()
        drag_i = drag["index"] if drag else None
        gap = self.index_at(drag["x"]) if drag and not self.removing(drag) else None
        for i, key in enumerate(self.keys):
            if i == drag_i:
                continue
            r = self.tile_rect(i)
            if gap is not None and drag_i is not None:
                shift = self.tile_size() // 3
                if i >= gap and i < drag_i or i < gap and i > drag_i:
                    r = r.move(shift if i >= gap else -shift, 0)
            self._draw_tile(surface, r, key, i == self.selected)
        if n == 0:  # an empty slot hints where saved poses go
            r = self.tile_rect(0)
            theme.rounded(surface, r, theme.BG, 16, border=2, border_color=theme.PANEL_EDGE)
            from game.widgets.icons import icon

            img = icon("face", r.w // 2, theme.PANEL_EDGE)
            surface.blit(img, img.get_rect(center=r.center))
        if drag is not None and drag_i is not None and drag_i < n:
            side = self.tile_size()
            r = pygame.Rect(0, 0, side, side)
            r.center = (int(drag["x"]), int(drag["y"]))
            ghost = pygame.Surface(r.size, pygame.SRCALPHA)
            self._draw_tile(ghost, ghost.get_rect(), self.keys[drag_i], True)
            if self.removing(drag):
                ghost.set_alpha(110)
                from game.widgets.icons import icon

                surface.blit(ghost, r)
                img = icon("trash", side // 2, theme.INK_SOFT)
                surface.blit(img, img.get_rect(center=r.center))
            else:
                surface.blit(ghost, r.move(0, -6))

    def _draw_tile(self, surface, r, key: KeyEntry, selected: bool) -> None:
        theme.rounded(
            surface,
            r,
            theme.AVATAR_BG,
            16,
            border=4 if selected else 2,
            border_color=theme.PEACH if selected else theme.PANEL_EDGE,
            shadow=True,
        )
        if key.thumb is not None:
            img = pygame.transform.smoothscale(key.thumb, (r.w - 10, r.h - 10))
            surface.blit(img, (r.x + 5, r.y + 5))
