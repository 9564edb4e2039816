"""Mode select: one big tile per game mode that exists. Data-driven: adding a mode is one
:class:`ModeEntry` appended to :data:`MODES` (or :func:`register_mode`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import pygame

from game.i18n import _
from game.scenes.base import UIScene
from game.widgets import theme


@dataclass(frozen=True)
class ModeEntry:
    id: str
    icon: str  # a game.widgets.icons name
    label: str  # English source string, translated when drawn
    factory: Callable  # factory(app) -> Scene
    available: Callable = lambda app: True  # noqa: E731
    color: tuple = theme.ACCENT_SOFT


def _build_a_face(app):
    from game.scenes.build_a_face import BuildAFaceScene

    return BuildAFaceScene(app)


def _has_characters(app) -> bool:
    from game.scenes.character_select import load_characters

    return bool(load_characters(app))


MODES: list[ModeEntry] = [
    ModeEntry(
        "build", "draw_on_panel", "Build a Face", _build_a_face, _has_characters, theme.GREEN_SOFT
    ),
]


def session_allows(app, mode_id: str) -> bool:
    """False for a mode the running therapist session did not pick (no session: every mode)."""
    runner = app.state.get("therapist_session")
    if runner is None or getattr(runner, "ended", False):
        return True
    try:
        return mode_id in tuple(runner.config.modes)
    except (AttributeError, TypeError):
        return True


def register_mode(entry: ModeEntry) -> None:
    """Add (or replace, by id) a mode tile."""
    for i, m in enumerate(MODES):
        if m.id == entry.id:
            MODES[i] = entry
            return
    MODES.append(entry)


class ModeSelectScene(UIScene):
    name = "mode_select"

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        m = self.px(24)
        b = self.px(80)
        self.back_button(m, b)
        modes = [e for e in MODES if e.available(self.app) and session_allows(self.app, e.id)]
        n = max(1, len(modes))
        side = int(min((w - 2 * m - (n - 1) * m) / n, h * 0.55, 360))
        x0 = w // 2 - (n * side + (n - 1) * m) // 2
        y = h // 2 - side // 2 + self.px(20)
        for i, e in enumerate(modes):
            r = pygame.Rect(x0 + i * (side + m), y, side, side)
            self.button(
                r,
                e.icon,
                lambda e=e: self.choose(e),
                label=_(e.label),
                fill=e.color,
                name=f"mode_{e.id}",
                radius=32,
                icon_scale=0.5,
            )

    def choose(self, entry: ModeEntry) -> None:
        self.app.push(entry.factory(self.app))


# The camera modes (mimic your picture, mirror) register their tiles on import.
import game.scenes.become_tile  # noqa: E402, F401
import game.scenes.camera_modes  # noqa: E402, F401
