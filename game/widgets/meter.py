"""A friendly per-area meter: how close a face is to its target, for brows, eyes and mouth.

One row per area: a little icon, a soft rounded bar that fills smoothly, and stars at
thresholds along the bar that turn golden once reached. Calm colours, no failure state: a low
score is a short bar, never red; when there is nothing to measure (no face, camera away) the
bars rest empty and dimmed and a kind message is shown instead (:meth:`Meter.wait`).

The displayed values ease towards the scores (``update(dt)``), so a jittery camera score does
not make the bars twitch, and nothing ever flashes."""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping

import pygame

from game.i18n import N_, _
from game.widgets import theme
from game.widgets.base import Widget
from game.widgets.icons import icon

AREAS = ("brows", "eyes", "mouth")
AREA_LABELS = {"brows": N_("Eyebrows"), "eyes": N_("Eyes"), "mouth": N_("Mouth")}
STARS = (40.0, 60.0, 80.0)  # a star at each of these scores (0-100)
EASE_PER_S = 5.0  # how fast the bars follow the score (1/s)
STAR_POP_S = 0.6  # a newly earned star grows gently for this long

TRACK = (222, 232, 230)
FILL = (124, 178, 206)
FILL_FULL = (132, 190, 150)
STAR_OFF = (205, 214, 214)
STAR_ON = (246, 196, 92)


def stars_for(value: float | None, thresholds=STARS) -> int:
    """How many stars a score earns (0 when there is no score)."""
    if value is None:
        return 0
    return sum(1 for t in thresholds if value >= t)


@functools.lru_cache(maxsize=64)
def area_icon(area: str, size: int, color: tuple) -> pygame.Surface:
    """A small drawing of the area: a brow arc, an eye, a smiling mouth."""
    s = size * theme.SS
    g = pygame.Surface((s, s), pygame.SRCALPHA)
    w = max(2, int(s * 0.09))
    if area == "brows":
        for cx in (0.3, 0.7):
            rect = pygame.Rect(0, 0, s * 0.34, s * 0.3)
            rect.center = (s * cx, s * 0.5)
            pygame.draw.arc(g, color, rect, math.radians(20), math.radians(160), w)
    elif area == "eyes":
        rect = pygame.Rect(0, 0, s * 0.78, s * 0.46)
        rect.center = (s * 0.5, s * 0.5)
        pygame.draw.ellipse(g, color, rect, w)
        pygame.draw.circle(g, color, (s * 0.5, s * 0.5), s * 0.13)
    elif area == "mouth":
        rect = pygame.Rect(0, 0, s * 0.7, s * 0.5)
        rect.center = (s * 0.5, s * 0.38)
        pygame.draw.arc(g, color, rect, math.radians(200), math.radians(340), w)
    else:
        pygame.draw.circle(g, color, (s * 0.5, s * 0.5), s * 0.3, w)
    return pygame.transform.smoothscale(g, (size, size))


class Meter(Widget):
    """Rows of bars for ``areas`` (and an ``overall`` row on top when ``show_overall``).

    ``set_scores(areas, overall)`` gives the new scores (0-100); ``wait(message)`` says there is
    nothing to measure right now (the bars rest, the message is shown); ``update(dt)`` eases."""

    def __init__(
        self,
        rect,
        areas=AREAS,
        *,
        show_overall: bool = False,
        stars=STARS,
        horizontal: bool = False,
    ) -> None:
        super().__init__(rect)
        self.areas = tuple(areas)
        self.show_overall = show_overall
        self.stars = tuple(stars)
        self.horizontal = horizontal
        self.rows = (("overall",) if show_overall else ()) + self.areas
        self.target: dict[str, float | None] = {a: None for a in self.rows}
        self.shown: dict[str, float] = {a: 0.0 for a in self.rows}
        self.earned: dict[str, int] = {a: 0 for a in self.rows}
        self.pop: dict[tuple[str, int], float] = {}  # (row, star index) -> time left
        self.message = ""
        self.waiting = True
        self.card = True  # draw its own card (False: the scene draws it in a cached layer)

    # --- values ---------------------------------------------------------------------------
    def set_scores(self, areas: Mapping[str, float] | None, overall: float | None = None) -> None:
        if areas is None:
            self.wait("")
            return
        self.waiting = False
        self.message = ""
        for a in self.areas:
            v = areas.get(a)
            self.target[a] = None if v is None else float(min(100.0, max(0.0, v)))
        if self.show_overall:
            self.target["overall"] = None if overall is None else float(overall)

    def wait(self, message: str = "") -> None:
        """Nothing to measure: the bars rest (never a low score) and ``message`` is shown."""
        self.waiting = True
        self.message = message
        for a in self.rows:
            self.target[a] = None

    def stars_earned(self, row: str) -> int:
        return self.earned.get(row, 0)

    @property
    def total_stars(self) -> int:
        return sum(self.earned[a] for a in self.areas)

    def update(self, dt: float) -> None:
        k = 1.0 - math.exp(-EASE_PER_S * max(0.0, dt))
        for a in self.rows:
            goal = self.target[a]
            if goal is None:
                continue  # resting: keep the last value, drawn dimmed
            self.shown[a] += (goal - self.shown[a]) * k
            # a star lights when the bar reaches it (and goes out when the score drops)
            n = stars_for(self.shown[a] + 0.5, self.stars)
            for i in range(self.earned[a], n):
                self.pop[(a, i)] = STAR_POP_S
            self.earned[a] = n
        for key in list(self.pop):
            self.pop[key] -= dt
            if self.pop[key] <= 0:
                del self.pop[key]

    def snap(self) -> None:
        """Show the targets at once (screenshots, a new photo)."""
        for a in self.rows:
            if self.target[a] is not None:
                self.shown[a] = self.target[a]
        self.update(0.0)

    # --- drawing --------------------------------------------------------------------------
    def row_rects(self) -> list[tuple[str, pygame.Rect]]:
        r = self.rect
        n = len(self.rows)
        if self.horizontal:
            gap = 12
            w = (r.w - gap * (n - 1)) // n
            return [
                (a, pygame.Rect(r.x + i * (w + gap), r.y, w, r.h)) for i, a in enumerate(self.rows)
            ]
        gap = 8
        heights = [1.25 if a == "overall" else 1.0 for a in self.rows]
        unit = (r.h - gap * (n - 1)) / sum(heights)
        out, y = [], r.y
        for a, hf in zip(self.rows, heights, strict=True):
            h = int(unit * hf)
            out.append((a, pygame.Rect(r.x, int(y), r.w, h)))
            y += h + gap
        return out

    def draw_card(self, surface) -> None:
        theme.rounded(surface, self.rect.inflate(16, 16), theme.PANEL, 22, shadow=True)

    def draw(self, surface) -> None:
        if self.card:
            self.draw_card(surface)
        for row, rr in self.row_rects():
            self._draw_row(surface, row, rr)
        if self.waiting and self.message:
            size = theme.fit_text(self.message, self.rect.w - 24, 26)
            box = pygame.Rect(
                0, 0, min(self.rect.w, theme.font(size).size(self.message)[0] + 32), 44
            )
            box.center = self.rect.center
            theme.rounded(surface, box, theme.PANEL, 20, border=2, border_color=theme.ACCENT_SOFT)
            theme.text(surface, self.message, box.center, size, theme.INK)

    def _draw_row(self, surface, row: str, rr: pygame.Rect) -> None:
        dim = self.waiting or self.target[row] is None
        ink = theme.INK_SOFT if dim else theme.INK
        isz = min(rr.h - 4, 56)
        if row == "overall":
            img = icon("star", isz, STAR_ON if not dim else STAR_OFF)
        else:
            img = area_icon(row, isz, tuple(ink))
        surface.blit(img, img.get_rect(midleft=(rr.x + 2, rr.centery)))
        bar_h = max(12, min(rr.h // (3 if self.horizontal else 2), 30))
        left = rr.x + isz + 12
        bar = pygame.Rect(left, rr.centery - bar_h // 2, max(10, rr.right - left - 6), bar_h)
        theme.rounded(surface, bar, TRACK, bar_h // 2)
        value = self.shown[row]
        if value > 0.5:
            fw = max(bar_h, int(bar.w * value / 100.0))
            full = value >= self.stars[-1]
            col = FILL_FULL if full else FILL
            if dim:
                col = tuple(int(c * 0.45 + 235 * 0.55) for c in col)
            theme.rounded(surface, pygame.Rect(bar.x, bar.y, fw, bar_h), col, bar_h // 2)
        star = max(18, int(bar_h * 1.35))
        for i, thr in enumerate(self.stars):
            x = bar.x + int(bar.w * thr / 100.0)
            on = (not dim) and self.earned[row] > i
            grow = self.pop.get((row, i), 0.0) / STAR_POP_S
            s = int(star * (1.0 + 0.35 * math.sin(math.pi * grow))) if on else star
            img = icon("star", s, STAR_ON if on else STAR_OFF)
            surface.blit(img, img.get_rect(center=(x, bar.centery)))

    def label(self, row: str) -> str:
        return _(AREA_LABELS[row]) if row in AREA_LABELS else _("All together")
