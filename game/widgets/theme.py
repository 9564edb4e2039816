"""Colours, fonts and the drawing helpers every widget shares (calm palette, rounded shapes).

Antialiasing: shapes are drawn at 3× on a small surface and smooth-scaled down, cached by
(kind, size, colour), so icons and rounded buttons look soft without a graphics library."""

from __future__ import annotations

import functools

import pygame

SS = 3  # supersampling factor

BG = (226, 238, 236)
BG_TOP = (236, 244, 241)
PANEL = (251, 249, 243)
PANEL_EDGE = (207, 221, 216)
SHADOW = (0, 0, 0, 28)
INK = (66, 84, 99)
INK_SOFT = (128, 146, 156)
ACCENT = (104, 164, 196)
ACCENT_SOFT = (196, 224, 236)
PEACH = (243, 180, 132)
PEACH_SOFT = (250, 222, 198)
GREEN = (132, 190, 150)
GREEN_SOFT = (206, 234, 212)
LILAC = (180, 164, 214)
GLOW = (255, 208, 110)
CURVE = (72, 124, 168)
POINT = (243, 150, 108)
POINT_RING = (255, 255, 255)
CANVAS_FILL = (120, 176, 206, 34)
CANVAS_EDGE = (120, 168, 196)
CANVAS_HOT = (255, 208, 110, 90)
AVATAR_BG = (214, 231, 238)
WHITE = (255, 255, 255)

MIN_TARGET = 64  # px: the smallest touch target anywhere


@functools.lru_cache(maxsize=32)
def font(size: int, bold: bool = True) -> pygame.font.Font:
    f = pygame.font.Font(None, int(size))
    f.set_bold(False)
    return f


def text(surface, msg: str, pos, size=28, color=INK, anchor="center") -> pygame.Rect:
    img = font(size).render(msg, True, color)
    r = img.get_rect(**{anchor: (int(pos[0]), int(pos[1]))})
    surface.blit(img, r)
    return r


def fit_text(msg: str, max_width: int, size: int) -> int:
    while size > 14 and font(size).size(msg)[0] > max_width:
        size -= 2
    return size


@functools.lru_cache(maxsize=512)
def _rounded_cached(w: int, h: int, color: tuple, radius: int, border: int, border_color: tuple):
    big = pygame.Surface((w * SS, h * SS), pygame.SRCALPHA)
    r = big.get_rect()
    if border:
        pygame.draw.rect(big, border_color, r, border_radius=radius * SS)
        inner = r.inflate(-2 * border * SS, -2 * border * SS)
        pygame.draw.rect(big, color, inner, border_radius=max(0, radius - border) * SS)
    else:
        pygame.draw.rect(big, color, r, border_radius=radius * SS)
    return _solid_inside(pygame.transform.smoothscale(big, (w, h)), color, border_color, border)


def rounded(surface, rect, color, radius=18, border=0, border_color=PANEL_EDGE, shadow=False):
    """A soft rounded rectangle (antialiased), optionally with a faint drop shadow."""
    rect = pygame.Rect(rect)
    if rect.w <= 0 or rect.h <= 0:
        return
    radius = min(radius, rect.w // 2, rect.h // 2)
    if shadow:
        sh = _rounded_cached(rect.w, rect.h, SHADOW, radius, 0, (0, 0, 0))
        surface.blit(sh, rect.move(0, 4))
    img = _rounded_cached(rect.w, rect.h, tuple(color), radius, border, tuple(border_color))
    surface.blit(img, rect)


@functools.lru_cache(maxsize=256)
def _circle_cached(radius: int, color: tuple, border: int, border_color: tuple):
    d = radius * 2
    big = pygame.Surface((d * SS, d * SS), pygame.SRCALPHA)
    c = (radius * SS, radius * SS)
    if border:
        pygame.draw.circle(big, border_color, c, radius * SS)
        pygame.draw.circle(big, color, c, (radius - border) * SS)
    else:
        pygame.draw.circle(big, color, c, radius * SS)
    return _solid_inside(pygame.transform.smoothscale(big, (d, d)), color, border_color, border)


def _solid_inside(img, color, border_color, border):
    """Smooth-scaling leaves alpha 254 here and there inside an opaque shape, which lets what is
    beneath shimmer through a big card: make nearly-opaque pixels fully opaque."""
    opaque = len(color) == 3 or color[3] == 255
    if border:
        opaque = opaque and (len(border_color) == 3 or border_color[3] == 255)
    if opaque:
        a = pygame.surfarray.pixels_alpha(img)
        a[a >= 250] = 255
        del a
    return img


def circle(surface, center, radius, color, border=0, border_color=WHITE):
    radius = max(1, int(radius))
    img = _circle_cached(radius, tuple(color), border, tuple(border_color))
    surface.blit(img, (int(center[0]) - radius, int(center[1]) - radius))


def vertical_gradient(size, top, bottom) -> pygame.Surface:
    w, h = size
    strip = pygame.Surface((1, 2))
    strip.set_at((0, 0), top)
    strip.set_at((0, 1), bottom)
    return pygame.transform.smoothscale(strip, (max(1, w), max(1, h)))


def thick_polyline(surface, color, points, width):
    """A smooth wide line through ``points``: segments with round joints."""
    if len(points) < 2:
        return
    pts = [(int(round(x)), int(round(y))) for x, y in points]
    pygame.draw.lines(surface, color, False, pts, width)
    r = max(1, width // 2)
    for p in pts:
        pygame.draw.circle(surface, color, p, r)
