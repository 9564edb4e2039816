"""Shared scene base: a calm gradient background and a widget group that gets the pointers."""

from __future__ import annotations

from typing import TYPE_CHECKING

import pygame

from game.input import Key, Pointer, Wheel
from game.widgets import theme
from game.widgets.base import Group
from game.widgets.button import Button

if TYPE_CHECKING:
    from game.app import App


class Scene:
    """Base scene. Scenes get :class:`~game.input.Pointer`, ``Key`` and ``Wheel`` events from
    the App; they never read pygame events or the wall clock themselves."""

    opaque = True  # False: an overlay, the scene beneath is drawn first
    name = "scene"
    # True for scenes whose tap positions would give away what was typed (PIN pads, the name
    # keyboard): their taps are logged without coordinates.
    private_input = False

    def __init__(self, app: App) -> None:
        self.app = app
        self.size = app.size

    def enter(self) -> None:
        """Called when the scene becomes the top of the stack (also after the one above pops)."""

    def leave(self) -> None:
        """Called when another scene covers it or it is removed."""

    def layout(self, size: tuple[int, int]) -> None:
        self.size = size

    def pointer(self, ev: Pointer) -> None: ...

    def key(self, ev: Key) -> None: ...

    def wheel(self, ev: Wheel) -> None: ...

    def update(self, dt: float) -> None: ...

    def draw(self, surface: pygame.Surface) -> None: ...

    def back(self) -> None:
        """The child pressed "back" (or Escape outside the kiosk)."""
        self.app.pop()


def ui_scale(size: tuple[int, int]) -> float:
    """1.0 at 1280×720; grows to 1.5 at 1920×1080; never shrinks below 0.9 (touch targets)."""
    w, h = size
    return max(0.9, min(1.5, min(w / 1280, h / 720)))


class UIScene(Scene):
    def __init__(self, app) -> None:
        super().__init__(app)
        self.ui = Group()
        self._bg = None

    def layout(self, size) -> None:
        super().layout(size)
        self.s = ui_scale(size)
        self._bg = None
        self.build()

    def build(self) -> None:
        """Create the widgets for ``self.size`` (called on every layout)."""

    def px(self, v: float) -> int:
        return int(round(v * self.s))

    def button(self, rect, icon_name, on_tap=None, label="", **kw) -> Button:
        b = Button(rect, icon_name, on_tap, label, app=self.app, **kw)
        self.ui.add(b)
        return b

    def back_button(self, margin: int, side: int) -> Button:
        """The back arrow every page has in its top-left corner."""
        return self.button(pygame.Rect(margin, margin, side, side), "back", self.back, name="back")

    def find_button(self, name: str) -> Button:
        return next(w for w in self.ui.widgets if isinstance(w, Button) and w.name == name)

    def pointer(self, ev: Pointer) -> None:
        self.ui.pointer(ev)

    def update(self, dt) -> None:
        self.ui.update(dt)

    def draw_background(self, surface) -> None:
        if self._bg is None or self._bg.get_size() != surface.get_size():
            self._bg = theme.vertical_gradient(surface.get_size(), theme.BG_TOP, theme.BG)
            if pygame.display.get_surface() is not None:
                self._bg = self._bg.convert()  # a plain copy per frame, no blending
        surface.blit(self._bg, (0, 0))

    def draw(self, surface) -> None:
        self.draw_background(surface)
        self.ui.draw(surface)


class Overlay(UIScene):
    """A scene drawn over the one beneath it, which is dimmed softly."""

    opaque = False

    def draw(self, surface) -> None:
        veil = pygame.Surface(surface.get_size(), pygame.SRCALPHA)
        veil.fill((40, 60, 70, 110))
        surface.blit(veil, (0, 0))
        self.draw_card(surface)
        self.ui.draw(surface)

    def draw_card(self, surface) -> None: ...
