"""Icons drawn in code (no image files): ``icon(name, size, color) -> Surface``.

Each icon is drawn at 3× on a transparent square and smooth-scaled, cached. Emotion icons are
little faces (``face_joy``…), so preset buttons read without words."""

from __future__ import annotations

import functools
import math

import pygame

from game.widgets.theme import SS

_DRAW: dict = {}


def _icon(name):
    def deco(fn):
        _DRAW[name] = fn
        return fn

    return deco


def names() -> list[str]:
    return sorted(_DRAW)


@functools.lru_cache(maxsize=1024)
def icon(name: str, size: int, color: tuple = (66, 84, 99)) -> pygame.Surface:
    s = size * SS
    big = pygame.Surface((s, s), pygame.SRCALPHA)
    _DRAW.get(name, _draw_dot)(big, s, tuple(color))
    return pygame.transform.smoothscale(big, (size, size))


def _w(s, f=0.085):
    return max(2, int(s * f))


def _draw_dot(g, s, c):
    pygame.draw.circle(g, c, (s // 2, s // 2), s // 6)


def _arc(g, c, center, r, a0, a1, width, steps=40):
    pts = [
        (
            center[0] + r * math.cos(a0 + (a1 - a0) * i / steps),
            center[1] - r * math.sin(a0 + (a1 - a0) * i / steps),
        )
        for i in range(steps + 1)
    ]
    pygame.draw.lines(g, c, False, pts, width)
    for p in (pts[0], pts[-1]):
        pygame.draw.circle(g, c, p, width // 2)
    return pts


def _arrow_head(g, c, tip, angle, size):
    a = angle
    p1 = (tip[0] - size * math.cos(a - 0.5), tip[1] + size * math.sin(a - 0.5))
    p2 = (tip[0] - size * math.cos(a + 0.5), tip[1] + size * math.sin(a + 0.5))
    pygame.draw.polygon(g, c, [tip, p1, p2])


@_icon("play")
def _play(g, s, c):
    pygame.draw.polygon(g, c, [(s * 0.32, s * 0.2), (s * 0.32, s * 0.8), (s * 0.82, s * 0.5)])


@_icon("pause")
def _pause(g, s, c):
    for x in (0.28, 0.58):
        pygame.draw.rect(g, c, (s * x, s * 0.2, s * 0.16, s * 0.6), border_radius=int(s * 0.05))


@_icon("stop")
def _stop(g, s, c):
    pygame.draw.rect(g, c, (s * 0.25, s * 0.25, s * 0.5, s * 0.5), border_radius=int(s * 0.08))


@_icon("loop")
def _loop(g, s, c):
    w = _w(s)
    _arc(g, c, (s / 2, s / 2), s * 0.3, math.radians(110), math.radians(380), w)
    tip = (
        s / 2 + s * 0.3 * math.cos(math.radians(110)),
        s / 2 - s * 0.3 * math.sin(math.radians(110)),
    )
    _arrow_head(g, c, (tip[0] - s * 0.04, tip[1] - s * 0.02), math.radians(200), s * 0.17)


@_icon("undo")
def _undo(g, s, c):
    w = _w(s)
    _arc(g, c, (s * 0.52, s * 0.56), s * 0.26, math.radians(160), math.radians(-90), w)
    pygame.draw.line(g, c, (s * 0.52, s * 0.82), (s * 0.4, s * 0.82), w)
    tip = (s * 0.27, s * 0.47)
    _arrow_head(g, c, (tip[0] - s * 0.03, tip[1] + s * 0.06), math.radians(250), s * 0.2)


@_icon("redo")
def _redo(g, s, c):
    tmp = pygame.Surface((s, s), pygame.SRCALPHA)
    _undo(tmp, s, c)
    g.blit(pygame.transform.flip(tmp, True, False), (0, 0))


@_icon("reset")
def _reset(g, s, c):
    # a soft sponge wiping: a rounded block with bubbles
    pygame.draw.rect(g, c, (s * 0.2, s * 0.48, s * 0.6, s * 0.3), border_radius=int(s * 0.1))
    for x, y, r in ((0.3, 0.3, 0.07), (0.5, 0.22, 0.09), (0.7, 0.32, 0.06)):
        pygame.draw.circle(g, c, (s * x, s * y), s * r, _w(s, 0.04))


@_icon("eraser")
def _eraser(g, s, c):
    pts = [(0.18, 0.62), (0.5, 0.3), (0.82, 0.62), (0.5, 0.94)]
    body = [(s * x, s * (y - 0.08)) for x, y in pts]
    pygame.draw.polygon(g, c, body, _w(s))
    tip = [
        body[0],
        ((body[0][0] + body[1][0]) / 2, (body[0][1] + body[1][1]) / 2),
        ((body[3][0] + body[2][0]) / 2, (body[3][1] + body[2][1]) / 2),
        body[3],
    ]
    pygame.draw.polygon(g, c, tip)


@_icon("pencil")
def _pencil(g, s, c):
    w = s * 0.13
    a = math.radians(45)
    x0, y0, x1, y1 = s * 0.78, s * 0.22, s * 0.3, s * 0.7
    dx, dy = w * math.cos(a), w * math.sin(a)
    body = [(x0 - dx, y0 - dy), (x0 + dx, y0 + dy), (x1 + dx, y1 + dy), (x1 - dx, y1 - dy)]
    pygame.draw.polygon(g, c, body)
    pygame.draw.polygon(g, c, [(x1 - dx, y1 - dy), (x1 + dx, y1 + dy), (s * 0.16, s * 0.84)])


@_icon("face")
def _face(g, s, c):
    w = _w(s, 0.07)
    pygame.draw.ellipse(g, c, (s * 0.18, s * 0.12, s * 0.64, s * 0.76), w)
    pygame.draw.circle(g, c, (s * 0.4, s * 0.42), s * 0.045)
    pygame.draw.circle(g, c, (s * 0.6, s * 0.42), s * 0.045)
    _arc(g, c, (s * 0.5, s * 0.52), s * 0.16, math.radians(-150), math.radians(-30), w)


@_icon("face_front")
def _face_front(g, s, c):
    inner = pygame.Surface((s, s), pygame.SRCALPHA)
    _face(inner, s, c)
    small = pygame.transform.smoothscale(inner, (int(s * 0.7), int(s * 0.7)))
    g.blit(small, (s * 0.15, s * 0.15))
    w = _w(s, 0.06)
    for sign in (-1, 1):
        cx = s / 2 + sign * s * 0.42
        pygame.draw.line(g, c, (cx, s * 0.35), (cx, s * 0.65), w)


@_icon("draw_on_face")
def _draw_on_face(g, s, c):
    inner = pygame.Surface((s, s), pygame.SRCALPHA)
    _face(inner, s, c)
    g.blit(pygame.transform.smoothscale(inner, (int(s * 0.78), int(s * 0.78))), (0, s * 0.04))
    pen = pygame.Surface((s, s), pygame.SRCALPHA)
    _pencil(pen, s, c)
    g.blit(pygame.transform.smoothscale(pen, (int(s * 0.55), int(s * 0.55))), (s * 0.45, s * 0.45))


@_icon("draw_on_panel")
def _draw_on_panel(g, s, c):
    pygame.draw.rect(
        g, c, (s * 0.12, s * 0.18, s * 0.64, s * 0.56), _w(s, 0.06), border_radius=int(s * 0.08)
    )
    _arc(g, c, (s * 0.44, s * 0.34), s * 0.2, math.radians(-160), math.radians(-20), _w(s, 0.06))
    pen = pygame.Surface((s, s), pygame.SRCALPHA)
    _pencil(pen, s, c)
    g.blit(pygame.transform.smoothscale(pen, (int(s * 0.55), int(s * 0.55))), (s * 0.45, s * 0.45))


@_icon("plus")
def _plus(g, s, c):
    w = int(s * 0.14)
    pygame.draw.rect(g, c, (s / 2 - w / 2, s * 0.2, w, s * 0.6), border_radius=w // 2)
    pygame.draw.rect(g, c, (s * 0.2, s / 2 - w / 2, s * 0.6, w), border_radius=w // 2)


@_icon("minus")
def _minus(g, s, c):
    w = int(s * 0.14)
    pygame.draw.rect(g, c, (s * 0.2, s / 2 - w / 2, s * 0.6, w), border_radius=w // 2)


@_icon("camera")
def _camera(g, s, c):
    pygame.draw.rect(g, c, (s * 0.12, s * 0.3, s * 0.76, s * 0.5), border_radius=int(s * 0.1))
    pygame.draw.rect(g, c, (s * 0.36, s * 0.2, s * 0.28, s * 0.14), border_radius=int(s * 0.05))
    pygame.draw.circle(g, (0, 0, 0, 0), (s * 0.5, s * 0.55), s * 0.16)
    pygame.draw.circle(g, c, (s * 0.5, s * 0.55), s * 0.09)


@_icon("save_pose")
def _save_pose(g, s, c):
    _camera(g, s, c)


@_icon("folder")
def _folder(g, s, c):
    pygame.draw.rect(g, c, (s * 0.12, s * 0.26, s * 0.32, s * 0.16), border_radius=int(s * 0.05))
    pygame.draw.rect(g, c, (s * 0.12, s * 0.34, s * 0.76, s * 0.46), border_radius=int(s * 0.07))


@_icon("disk")
def _disk(g, s, c):
    pygame.draw.rect(g, c, (s * 0.18, s * 0.18, s * 0.64, s * 0.64), border_radius=int(s * 0.08))
    pygame.draw.rect(g, (0, 0, 0, 0), (s * 0.3, s * 0.18, s * 0.4, s * 0.2))
    pygame.draw.rect(
        g, (0, 0, 0, 0), (s * 0.3, s * 0.52, s * 0.4, s * 0.22), border_radius=int(s * 0.03)
    )


@_icon("film")
def _film(g, s, c):
    pygame.draw.rect(g, c, (s * 0.14, s * 0.22, s * 0.72, s * 0.56), border_radius=int(s * 0.06))
    for i in range(4):
        x = s * (0.2 + i * 0.17)
        pygame.draw.rect(g, (0, 0, 0, 0), (x, s * 0.26, s * 0.08, s * 0.07))
        pygame.draw.rect(g, (0, 0, 0, 0), (x, s * 0.67, s * 0.08, s * 0.07))
    pygame.draw.polygon(
        g, (0, 0, 0, 0), [(s * 0.42, s * 0.38), (s * 0.42, s * 0.62), (s * 0.62, s * 0.5)]
    )


def _speaker(g, s, c):
    """The loudspeaker both sound icons share."""
    pygame.draw.polygon(
        g,
        c,
        [
            (s * 0.14, s * 0.38),
            (s * 0.3, s * 0.38),
            (s * 0.5, s * 0.2),
            (s * 0.5, s * 0.8),
            (s * 0.3, s * 0.62),
            (s * 0.14, s * 0.62),
        ],
    )


@_icon("sound_on")
def _sound_on(g, s, c):
    _speaker(g, s, c)
    w = _w(s, 0.06)
    _arc(g, c, (s * 0.5, s * 0.5), s * 0.16, math.radians(-45), math.radians(45), w)
    _arc(g, c, (s * 0.5, s * 0.5), s * 0.3, math.radians(-45), math.radians(45), w)


@_icon("sound_off")
def _sound_off(g, s, c):
    _speaker(g, s, c)
    w = _w(s, 0.07)
    pygame.draw.line(g, c, (s * 0.62, s * 0.38), (s * 0.84, s * 0.62), w)
    pygame.draw.line(g, c, (s * 0.84, s * 0.38), (s * 0.62, s * 0.62), w)


@_icon("music_on")
def _music_on(g, s, c):
    w = _w(s, 0.07)
    for x in (0.3, 0.68):
        pygame.draw.ellipse(g, c, (s * (x - 0.13), s * 0.66, s * 0.22, s * 0.16))
        pygame.draw.line(g, c, (s * (x + 0.07), s * 0.72), (s * (x + 0.07), s * 0.22), w)
    pygame.draw.polygon(
        g,
        c,
        [(s * 0.37, s * 0.18), (s * 0.75, s * 0.12), (s * 0.75, s * 0.24), (s * 0.37, s * 0.3)],
    )


@_icon("music_off")
def _music_off(g, s, c):
    _music_on(g, s, c)
    pygame.draw.line(g, c, (s * 0.14, s * 0.14), (s * 0.86, s * 0.86), _w(s, 0.08))


@_icon("back")
def _back(g, s, c):
    w = _w(s, 0.11)
    pygame.draw.line(g, c, (s * 0.78, s * 0.5), (s * 0.3, s * 0.5), w)
    _arrow_head(g, c, (s * 0.16, s * 0.5), math.pi, s * 0.3)


@_icon("next")
def _next(g, s, c):
    tmp = pygame.Surface((s, s), pygame.SRCALPHA)
    _back(tmp, s, c)
    g.blit(pygame.transform.flip(tmp, True, False), (0, 0))


@_icon("home")
def _home(g, s, c):
    pygame.draw.polygon(g, c, [(s * 0.5, s * 0.14), (s * 0.88, s * 0.5), (s * 0.12, s * 0.5)])
    pygame.draw.rect(g, c, (s * 0.24, s * 0.46, s * 0.52, s * 0.38), border_radius=int(s * 0.04))
    pygame.draw.rect(g, (0, 0, 0, 0), (s * 0.43, s * 0.6, s * 0.14, s * 0.24))


@_icon("check")
def _check(g, s, c):
    w = _w(s, 0.12)
    pygame.draw.lines(
        g, c, False, [(s * 0.2, s * 0.52), (s * 0.42, s * 0.74), (s * 0.82, s * 0.3)], w
    )
    for p in ((s * 0.2, s * 0.52), (s * 0.42, s * 0.74), (s * 0.82, s * 0.3)):
        pygame.draw.circle(g, c, p, w // 2)


@_icon("close")
def _close(g, s, c):
    w = _w(s, 0.12)
    pygame.draw.line(g, c, (s * 0.26, s * 0.26), (s * 0.74, s * 0.74), w)
    pygame.draw.line(g, c, (s * 0.74, s * 0.26), (s * 0.26, s * 0.74), w)


@_icon("backspace")
def _backspace(g, s, c):
    pygame.draw.polygon(
        g,
        c,
        [
            (s * 0.1, s * 0.5),
            (s * 0.34, s * 0.24),
            (s * 0.88, s * 0.24),
            (s * 0.88, s * 0.76),
            (s * 0.34, s * 0.76),
        ],
    )
    w = _w(s, 0.07)
    z = (0, 0, 0, 0)
    pygame.draw.line(g, z, (s * 0.46, s * 0.38), (s * 0.7, s * 0.62), w)
    pygame.draw.line(g, z, (s * 0.7, s * 0.38), (s * 0.46, s * 0.62), w)


@_icon("lock")
def _lock(g, s, c):
    pygame.draw.rect(g, c, (s * 0.22, s * 0.44, s * 0.56, s * 0.42), border_radius=int(s * 0.07))
    _arc(g, c, (s * 0.5, s * 0.44), s * 0.18, 0, math.pi, _w(s, 0.09))


@_icon("gear")
def _gear(g, s, c):
    cx = cy = s / 2
    for i in range(8):
        a = i * math.pi / 4
        pygame.draw.line(
            g,
            c,
            (cx, cy),
            (cx + s * 0.38 * math.cos(a), cy + s * 0.38 * math.sin(a)),
            int(s * 0.14),
        )
    pygame.draw.circle(g, c, (cx, cy), s * 0.28)
    pygame.draw.circle(g, (0, 0, 0, 0), (cx, cy), s * 0.11)


@_icon("exit")
def _exit(g, s, c):
    w = _w(s, 0.08)
    pygame.draw.lines(
        g,
        c,
        False,
        [(s * 0.5, s * 0.2), (s * 0.2, s * 0.2), (s * 0.2, s * 0.8), (s * 0.5, s * 0.8)],
        w,
    )
    pygame.draw.line(g, c, (s * 0.4, s * 0.5), (s * 0.72, s * 0.5), w)
    _arrow_head(g, c, (s * 0.88, s * 0.5), 0.0, s * 0.22)


@_icon("ease_linear")
def _ease_linear(g, s, c):
    w = _w(s, 0.08)
    pygame.draw.line(g, c, (s * 0.18, s * 0.8), (s * 0.82, s * 0.2), w)
    for p in ((s * 0.18, s * 0.8), (s * 0.82, s * 0.2)):
        pygame.draw.circle(g, c, p, s * 0.08)


@_icon("ease_smooth")
def _ease_smooth(g, s, c):
    w = _w(s, 0.08)
    pts = []
    for i in range(31):
        u = i / 30
        e = 0.5 - 0.5 * math.cos(math.pi * u)
        pts.append((s * (0.18 + 0.64 * u), s * (0.8 - 0.6 * e)))
    pygame.draw.lines(g, c, False, pts, w)
    for p in (pts[0], pts[-1]):
        pygame.draw.circle(g, c, p, s * 0.08)


@_icon("clock")
def _clock(g, s, c):
    w = _w(s, 0.08)
    pygame.draw.circle(g, c, (s / 2, s / 2), s * 0.34, w)
    pygame.draw.line(g, c, (s / 2, s / 2), (s / 2, s * 0.28), w)
    pygame.draw.line(g, c, (s / 2, s / 2), (s * 0.66, s * 0.58), w)


@_icon("trash")
def _trash(g, s, c):
    pygame.draw.rect(g, c, (s * 0.26, s * 0.32, s * 0.48, s * 0.52), border_radius=int(s * 0.06))
    pygame.draw.rect(g, c, (s * 0.18, s * 0.22, s * 0.64, s * 0.08), border_radius=int(s * 0.03))
    pygame.draw.rect(g, c, (s * 0.42, s * 0.14, s * 0.16, s * 0.08))


@_icon("person")
def _person(g, s, c):
    pygame.draw.circle(g, c, (s * 0.5, s * 0.33), s * 0.16)
    pygame.draw.ellipse(g, c, (s * 0.22, s * 0.54, s * 0.56, s * 0.5))


@_icon("star")
def _star(g, s, c):
    pts = []
    for i in range(10):
        r = s * (0.38 if i % 2 == 0 else 0.16)
        a = -math.pi / 2 + i * math.pi / 5
        pts.append((s / 2 + r * math.cos(a), s / 2 + r * math.sin(a) + s * 0.03))
    pygame.draw.polygon(g, c, pts)


# --- emotion faces ------------------------------------------------------------------------
def _face_base(g, s, c, fill=(255, 231, 196)):
    pygame.draw.circle(g, fill, (s / 2, s / 2), s * 0.42)
    pygame.draw.circle(g, c, (s / 2, s / 2), s * 0.42, _w(s, 0.05))


def _eyes(g, s, c, r=0.05, y=0.42, dx=0.15, tall=1.0):
    for x in (0.5 - dx, 0.5 + dx):
        rect = pygame.Rect(0, 0, s * r * 2, s * r * 2 * tall)
        rect.center = (s * x, s * y)
        pygame.draw.ellipse(g, c, rect)


def _brows(g, s, c, inner_dy, outer_dy, y=0.3):
    w = _w(s, 0.045)
    for side in (-1, 1):
        inner = (s * (0.5 + side * 0.07), s * (y + inner_dy))
        outer = (s * (0.5 + side * 0.25), s * (y + outer_dy))
        pygame.draw.line(g, c, inner, outer, w)


def _mouth_arc(g, s, c, bend, y=0.64, width=0.2):
    """bend > 0: smile, < 0: frown."""
    w = _w(s, 0.05)
    pts = []
    for i in range(21):
        u = i / 20 * 2 - 1
        pts.append((s * (0.5 + u * width), s * (y + bend * (1 - u * u))))
    pygame.draw.lines(g, c, False, pts, w)


@_icon("face_neutral")
def _f_neutral(g, s, c):
    _face_base(g, s, c)
    _eyes(g, s, c)
    pygame.draw.line(g, c, (s * 0.38, s * 0.65), (s * 0.62, s * 0.65), _w(s, 0.05))


@_icon("face_joy")
def _f_joy(g, s, c):
    _face_base(g, s, c, (255, 226, 170))
    _eyes(g, s, c, tall=1.2)
    pts = [
        (s * (0.5 + 0.22 * math.cos(a)), s * (0.58 + 0.18 * math.sin(a)))
        for a in [i * math.pi / 20 for i in range(21)]
    ]
    pygame.draw.polygon(g, c, pts)


@_icon("face_sadness")
def _f_sad(g, s, c):
    _face_base(g, s, c, (214, 226, 244))
    _brows(g, s, c, -0.05, 0.03)
    _eyes(g, s, c, y=0.45)
    _mouth_arc(g, s, c, -0.08, y=0.72)


@_icon("face_anger")
def _f_anger(g, s, c):
    _face_base(g, s, c, (250, 208, 192))
    _brows(g, s, c, 0.06, -0.03, y=0.32)
    _eyes(g, s, c, y=0.46)
    _mouth_arc(g, s, c, -0.05, y=0.7, width=0.16)


@_icon("face_fear")
def _f_fear(g, s, c):
    _face_base(g, s, c, (226, 222, 244))
    _brows(g, s, c, -0.08, -0.02, y=0.3)
    _eyes(g, s, c, r=0.065, y=0.44)
    pygame.draw.ellipse(g, c, (s * 0.4, s * 0.6, s * 0.2, s * 0.14), _w(s, 0.05))


@_icon("face_disgust")
def _f_disgust(g, s, c):
    _face_base(g, s, c, (222, 236, 200))
    _brows(g, s, c, 0.04, 0.0, y=0.32)
    _eyes(g, s, c, y=0.44, tall=0.6)
    w = _w(s, 0.05)
    pygame.draw.lines(
        g,
        c,
        False,
        [(s * 0.34, s * 0.68), (s * 0.44, s * 0.63), (s * 0.54, s * 0.68), (s * 0.66, s * 0.62)],
        w,
    )


@_icon("face_surprise")
def _f_surprise(g, s, c):
    _face_base(g, s, c, (255, 236, 200))
    _brows(g, s, c, -0.06, -0.06, y=0.26)
    _eyes(g, s, c, r=0.06, y=0.42)
    pygame.draw.ellipse(g, c, (s * 0.41, s * 0.56, s * 0.18, s * 0.22))
