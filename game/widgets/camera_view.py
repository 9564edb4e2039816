"""Drawing for the camera modes: a camera frame as a (mirrored) Surface, a kind card with an
icon, wrapped centred text, and the photo icon (registered in game.widgets.icons on import)."""

from __future__ import annotations

import numpy as np
import pygame


def frame_surface(frame: np.ndarray, size: tuple[int, int], mirrored: bool) -> pygame.Surface:
    """A BGR frame (H, W, 3) as a Surface filling ``size`` (centre crop), flipped when
    ``mirrored`` (a mirror view of the child).

    Made for every new camera frame, so cheaply: halved with a Gaussian pyramid while it is
    at least twice the size, then resized bilinearly (0.6 ms for 640×480 → 300×225 against
    1.3 ms with INTER_AREA), and the Surface shares the array's pixels (no copy)."""
    import cv2

    w, h = int(size[0]), int(size[1])
    fh, fw = frame.shape[:2]
    scale = max(w / fw, h / fh)
    cw, ch = min(fw, int(round(w / scale))), min(fh, int(round(h / scale)))
    x0, y0 = (fw - cw) // 2, (fh - ch) // 2
    img = np.ascontiguousarray(frame[y0 : y0 + ch, x0 : x0 + cw])
    while img.shape[1] >= 2 * w and img.shape[0] >= 2 * h:
        img = cv2.pyrDown(img)
    img = cv2.resize(img, (w, h), interpolation=cv2.INTER_LINEAR)
    if mirrored:
        img = cv2.flip(img, 1)
    return pygame.image.frombuffer(np.ascontiguousarray(img), (w, h), "BGR")


def draw_card(surface, rect, message: str, icon_name: str = "camera", s: float = 1.0) -> None:
    """A calm rounded card with an icon and a kind message (no camera, no face...)."""
    from game.widgets import theme
    from game.widgets.icons import icon

    rect = pygame.Rect(rect)
    theme.rounded(surface, rect, theme.PANEL, int(22 * s), border=2, shadow=True)
    isz = int(min(rect.h * 0.4, 96 * s))
    img = icon(icon_name, isz, theme.ACCENT)
    surface.blit(img, img.get_rect(center=(rect.centerx, rect.y + rect.h * 0.38)))
    draw_wrapped(surface, message, rect.inflate(-int(32 * s), 0), rect.y + rect.h * 0.72, s)


def draw_wrapped(surface, message: str, rect, cy: float, s: float = 1.0, size: int = 30) -> None:
    """``message`` in up to three centred lines inside ``rect``'s width, centred on ``cy``."""
    from game.widgets import theme

    size = int(size * s)
    f = theme.font(size)
    words, lines, cur = message.split(), [], ""
    for word in words:
        test = f"{cur} {word}".strip()
        if f.size(test)[0] <= rect.w or not cur:
            cur = test
        else:
            lines.append(cur)
            cur = word
    if cur:
        lines.append(cur)
    lh = int(size * 0.95)
    y0 = cy - (len(lines) - 1) * lh / 2
    for i, line in enumerate(lines[:3]):
        theme.text(surface, line, (rect.centerx, y0 + i * lh), size, theme.INK)


# --- an icon the modes need (drawn in code, like game.widgets.icons) ---------------------------
def _draw_photo(g, s, c) -> None:
    w = max(2, int(s * 0.07))
    pygame.draw.rect(g, c, (s * 0.14, s * 0.2, s * 0.72, s * 0.6), w, border_radius=int(s * 0.08))
    pygame.draw.circle(g, c, (s * 0.66, s * 0.38), s * 0.07)
    pygame.draw.polygon(g, c, [(s * 0.2, s * 0.74), (s * 0.42, s * 0.46), (s * 0.58, s * 0.64),
                               (s * 0.66, s * 0.56), (s * 0.8, s * 0.74)])  # fmt: skip


def _register_icons() -> None:
    from game.widgets import icons

    icons._DRAW.setdefault("photo", _draw_photo)  # the icon registry (game/widgets/icons.py)


_register_icons()


def preview_point(point, frame_shape, size: tuple[int, int], mirrored: bool) -> tuple[float, float]:
    """Where a frame pixel ``point`` (x, y) lands in a preview of ``size`` made by
    :func:`frame_surface` (the same centre crop and flip)."""
    w, h = float(size[0]), float(size[1])
    fh, fw = frame_shape[:2]
    scale = max(w / fw, h / fh)
    cw, ch = min(fw, int(round(w / scale))), min(fh, int(round(h / scale)))
    x0, y0 = (fw - cw) // 2, (fh - ch) // 2
    x = (float(point[0]) - x0) * w / cw
    y = (float(point[1]) - y0) * h / ch
    return (w - x if mirrored else x), y


def draw_ring(surface, center, radius: float, progress: float, width: int,
              color=None, track=(222, 232, 230)) -> None:  # fmt: skip
    """A progress ring: a soft track circle and an arc that fills clockwise from the top."""
    import math

    from game.widgets import theme

    color = theme.ACCENT if color is None else color
    r = int(radius)
    size = 2 * (r + width)
    layer = pygame.Surface((size, size), pygame.SRCALPHA)
    box = pygame.Rect(width, width, 2 * r, 2 * r)
    pygame.draw.circle(layer, (*track, 210), box.center, r, width)
    p = float(min(1.0, max(0.0, progress)))
    if p >= 0.999:
        pygame.draw.circle(layer, (*color, 255), box.center, r, width)
    elif p > 0.0:
        top = math.pi / 2
        pygame.draw.arc(layer, (*color, 255), box, top - 2 * math.pi * p, top, width)
        for a in (top, top - 2 * math.pi * p):  # round ends
            end = (box.centerx + (r - width / 2) * math.cos(a),
                   box.centery - (r - width / 2) * math.sin(a))  # fmt: skip
            pygame.draw.circle(layer, (*color, 255), end, width / 2)
    surface.blit(layer, layer.get_rect(center=(int(center[0]), int(center[1]))))


def draw_face_ring(surface, rect, frame, box, progress: float, width: int) -> None:
    """A progress ring round the child's face on a mirrored preview in ``rect`` (the frame's
    face ``box`` x0, y0, x1, y1 in frame pixels)."""
    x0, y0, x1, y1 = (float(v) for v in box)
    cx, cy = preview_point(((x0 + x1) / 2, (y0 + y1) / 2), frame.shape, rect.size, True)
    ex, _ey = preview_point((x1, y1), frame.shape, rect.size, True)
    radius = max(abs(ex - cx) * 1.35, 24.0)
    clip = surface.get_clip()
    surface.set_clip(rect)
    draw_ring(surface, (rect.x + cx, rect.y + cy), radius, progress, width)
    surface.set_clip(clip)
