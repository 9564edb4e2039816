"""The gentle end-of-session signal: when a therapist's session has run its planned length
(``SessionConfig.length_min``), a soft clock badge glows at the top of every screen and a quiet
note plays once. Nothing stops or changes: the therapist decides what happens then."""

from __future__ import annotations

import math

import pygame

from game.widgets import theme
from game.widgets.icons import icon

SIGNALLED = "session_end_signalled"  # app.state: the id of the session already signalled


def session_over(app) -> bool:
    runner = app.state.get("therapist_session")
    if runner is None or runner.ended:
        return False
    try:
        return runner.time_left() <= 0
    except (AttributeError, TypeError):  # a runner without a planned length
        return False


def draw_session_end(app, surface: pygame.Surface) -> bool:
    """Draw the badge while the planned length is over; True when drawn."""
    if not session_over(app):
        return False
    runner = app.state["therapist_session"]
    sid = getattr(runner.session, "id", None)
    if app.state.get(SIGNALLED) != sid:
        app.state[SIGNALLED] = sid
        app.event_log.record("session_time_over", minutes=runner.config.length_min)
        app.sounds.play("soft")
    w = surface.get_width()
    size = max(44, int(surface.get_height() * 0.07))
    pulse = 0.5 + 0.5 * math.sin(app.time * 2.0)  # a slow breath, never a flash
    centre = (w // 2, size // 2 + 8)
    halo = pygame.Surface((size * 2, size * 2), pygame.SRCALPHA)
    pygame.draw.circle(halo, (*theme.GLOW, int(60 + 60 * pulse)), (size, size), size)
    surface.blit(halo, halo.get_rect(center=centre))
    theme.circle(surface, centre, size * 0.55, theme.PANEL, border=3, border_color=theme.GLOW)
    img = icon("clock", int(size * 0.8), theme.INK)
    surface.blit(img, img.get_rect(center=centre))
    return True
