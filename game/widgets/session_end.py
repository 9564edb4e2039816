"""The gentle end-of-session signal: when a therapist's session has run its planned length
(``SessionConfig.length_min``), a soft clock badge glows at the top of every screen (where it
covers no control) and a quiet note plays once. Nothing stops or changes: the therapist decides what happens then."""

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
    size = max(44, int(surface.get_height() * 0.07))
    centre, size = badge_spot(app, surface.get_size(), size)
    pulse = 0.5 + 0.5 * math.sin(app.time * 2.0)  # a slow breath, never a flash
    halo = pygame.Surface((size * 2, size * 2), pygame.SRCALPHA)
    pygame.draw.circle(halo, (*theme.GLOW, int(60 + 60 * pulse)), (size, size), size)
    surface.blit(halo, halo.get_rect(center=centre))
    theme.circle(surface, centre, size * 0.55, theme.PANEL, border=3, border_color=theme.GLOW)
    img = icon("clock", int(size * 0.8), theme.INK)
    surface.blit(img, img.get_rect(center=centre))
    return True


def _widget_rects(group):
    for w in getattr(group, "widgets", ()):
        if not getattr(w, "visible", True):
            continue
        if hasattr(w, "widgets"):
            yield from _widget_rects(w)
        elif getattr(w, "rect", None) is not None:
            yield w.rect


def badge_spot(app, screen_size, size: int) -> tuple[tuple[int, int], int]:
    """(centre, size) of the badge: along the top edge (else the bottom one, else the highest
    free row), the free spot nearest the centre, so it never covers a control nor a drawing
    area (``scene.busy_rects()``; on Build-a-Face the top centre holds the preset faces, and
    covered, one looked broken); smaller when a small window has no room; the top centre when
    nothing is free."""
    w, h = screen_size
    top = app.top
    rects = list(_widget_rects(getattr(top, "ui", None))) if top is not None else []
    rects += list(getattr(top, "busy_rects", lambda: [])())
    for s in (size, int(size * 0.75), int(size * 0.55)):
        r = s  # the halo's radius
        rows = [s // 2 + 8, h - s // 2 - 8]
        rows += list(range(s // 2 + 8, h - s // 2, max(4, s // 2)))
        for y in rows:
            for step in range(0, w // 2, max(4, s // 4)):
                for x in (w // 2 - step, w // 2 + step):
                    if r <= x <= w - r:
                        spot = pygame.Rect(x - r, y - r, 2 * r, 2 * r)
                        if not any(spot.colliderect(rc) for rc in rects):
                            return (x, y), s
    return (w // 2, size // 2 + 8), size
