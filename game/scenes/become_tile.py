"""The Become tile on the mode select screen (registered on import, from the end of
game/scenes/mode_select.py)."""

from __future__ import annotations

import math

import pygame

from game.camera.source import camera_threaded
from game.i18n import N_

REC_RED = (226, 104, 96)


def _become(app):
    from game.scenes.become import BecomeScene

    return BecomeScene(app, threaded=camera_threaded(app))


def register() -> None:
    from game.scenes.mode_select import ModeEntry, _has_characters, register_mode
    from game.widgets import theme

    register_mode(
        ModeEntry(
            "become",
            "become",
            N_("Become the character"),
            _become,
            _has_characters,
            color=theme.GREEN_SOFT,
        )  # fmt: skip
    )


# --- the tile's icon and the record icon (drawn in code, like game.widgets.icons) -------------
def _draw_record(g, s, c) -> None:
    pygame.draw.circle(g, REC_RED, (s * 0.5, s * 0.5), s * 0.3)


def _draw_become(g, s, c) -> None:
    """A face with a smaller face beside it: "the avatar is you"."""
    w = max(2, int(s * 0.06))
    pygame.draw.circle(g, c, (s * 0.58, s * 0.5), s * 0.33, w)
    for x in (0.47, 0.69):
        pygame.draw.circle(g, c, (s * x, s * 0.43), s * 0.045)
    pygame.draw.arc(g, c, (s * 0.42, s * 0.42, s * 0.32, s * 0.26), math.pi * 1.1,
                    math.pi * 1.9, w)  # fmt: skip
    pygame.draw.circle(g, c, (s * 0.2, s * 0.74), s * 0.13, w)
    for x in (0.16, 0.24):
        pygame.draw.circle(g, c, (s * x, s * 0.71), s * 0.02)


def _register_icons() -> None:
    from game.widgets import icons

    icons._DRAW.setdefault("record", _draw_record)
    icons._DRAW.setdefault("become", _draw_become)


_register_icons()


register()
