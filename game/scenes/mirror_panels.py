"""Mirror's panels beside the avatar (game/scenes/mirror.py lays them out): the child's live
preview, the calm-face card of the calibration step, and the hint card."""

from __future__ import annotations

import pygame

from game.camera.texts import face_message
from game.widgets import theme
from game.widgets.camera_view import (
    draw_card,
    draw_face_ring,
    draw_ring,
    draw_wrapped,
    frame_surface,
)
from game.widgets.icons import icon
from game.widgets.stars import STAR_COLOR


def px(v: float, s: float) -> int:
    return int(round(v * s))


class Preview:
    """The mirrored camera picture (converted once per new frame), a kind card without one,
    a veil with what to do when no face is seen, the calm face's ring while it is made."""

    def __init__(self) -> None:
        self._image: pygame.Surface | None = None
        self._seq = -1

    def draw(self, surface, rect, worker, stage: str, result, status: str, calibration, s):
        seq, frame, _result = worker.latest()
        if stage in ("camera", "unavailable") or frame is None:
            draw_card(surface, rect, status, "camera" if stage != "unavailable" else "face", s)
            return
        if seq != self._seq or self._image is None:
            self._image = frame_surface(frame, rect.size, mirrored=True)
            self._seq = seq
        surface.blit(self._image, rect)
        if result is not None and result.gate.value != "ok":
            veil = pygame.Surface(rect.size, pygame.SRCALPHA)
            veil.fill((251, 249, 243, 150))
            surface.blit(veil, rect)
            img = icon("person", px(84, s), theme.ACCENT)
            surface.blit(img, img.get_rect(center=(rect.centerx, rect.centery - px(24, s))))
            draw_wrapped(surface, face_message(result.gate), rect.inflate(-24, 0),
                         rect.centery + px(48, s), s, 28)  # fmt: skip
        elif stage == "calibrate" and result is not None and result.face is not None:
            draw_face_ring(surface, rect, frame, result.face.box, calibration.progress,
                           px(7, s))  # fmt: skip


def draw_calm(surface, rect, step, status: str, right: int, s: float) -> None:
    """The calm-face step where the meter and the hint will be: a big ring that fills while
    the child holds still, and what to do, in a few words (up to x = ``right``)."""
    theme.rounded(surface, rect, theme.PANEL, 22, border=2, shadow=True)
    radius = min(rect.h * 0.3, px(78, s))
    centre = (rect.x + px(24, s) + radius, rect.centery)
    refused = step.state == "refused"
    draw_ring(surface, centre, radius, step.progress, px(12, s),
              color=theme.PEACH if refused else theme.ACCENT)  # fmt: skip
    img = icon("face_neutral", int(radius * 1.1), theme.ACCENT)
    surface.blit(img, img.get_rect(center=centre))
    left = int(centre[0] + radius + px(24, s))
    text_rect = pygame.Rect(left, rect.y, right - px(12, s) - left, rect.h)
    draw_wrapped(surface, status, text_rect, rect.centery, s, 34)


def draw_hint(
    surface, rect, done: bool, status: str, button_w: int, s: float, icon_name: str = "face"
) -> None:
    """The one line of what to do (a star once the target was matched), left of a button
    ``button_w`` wide."""
    isz = min(rect.h - px(20, s), px(64, s))
    img = icon("star" if done else icon_name, isz, STAR_COLOR if done else theme.ACCENT)
    surface.blit(img, img.get_rect(midleft=(rect.x + px(14, s), rect.centery)))
    right = rect.right - (button_w + px(20, s))
    left = rect.x + isz + px(24, s)
    draw_wrapped(surface, status, pygame.Rect(left, rect.y, right - left, rect.h),
                 rect.centery, s, 32)  # fmt: skip
