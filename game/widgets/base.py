"""Widget base and a group that routes pointer events (each pointer is captured by the widget
it went down on, so two fingers on two widgets never disturb each other)."""

from __future__ import annotations

import pygame

from game.input import CANCEL, DOWN, UP, Pointer


class Widget:
    def __init__(self, rect=(0, 0, 64, 64)) -> None:
        self.rect = pygame.Rect(rect)
        self.visible = True
        self.enabled = True

    def hit(self, x: float, y: float) -> bool:
        return self.visible and self.enabled and self.rect.collidepoint(x, y)

    def pointer(self, ev: Pointer) -> bool:
        """Handle an event for a pointer this widget owns (or is asked about on DOWN).
        Return True to take ownership of the pointer on DOWN."""
        return False

    def update(self, dt: float) -> None: ...

    def draw(self, surface: pygame.Surface) -> None: ...


class Group:
    """Widgets in z order (last on top); routes pointer events with capture."""

    visible = True
    enabled = True

    def __init__(self, widgets=()) -> None:
        self.widgets: list[Widget] = list(widgets)
        self.owner: dict[str, Widget] = {}

    def hit(self, x: float, y: float) -> bool:
        """A group nests inside another group: it is hit where one of its widgets is."""
        return any(w.hit(x, y) for w in self.widgets)

    def add(self, *ws: Widget) -> None:
        self.widgets.extend(ws)

    def pointer(self, ev: Pointer) -> bool:
        """True when a widget handled the event."""
        if ev.kind == DOWN:
            for w in reversed(self.widgets):
                if w.hit(ev.x, ev.y) and w.pointer(ev):
                    self.owner[ev.id] = w
                    return True
            return False
        w = self.owner.get(ev.id)
        if w is None:
            return False
        w.pointer(ev)
        if ev.kind in (UP, CANCEL):
            self.owner.pop(ev.id, None)
        return True

    def owns(self, pointer_id: str) -> bool:
        return pointer_id in self.owner

    def update(self, dt: float) -> None:
        for w in self.widgets:
            if w.visible:
                w.update(dt)

    def draw(self, surface) -> None:
        for w in self.widgets:
            if w.visible:
                w.draw(surface)


class Card(Widget):
    """A soft panel behind a popup's widgets; it never takes a pointer."""

    def hit(self, x: float, y: float) -> bool:
        return False

    def draw(self, surface) -> None:
        from game.widgets import theme

        theme.rounded(surface, self.rect, theme.PANEL, 26, border=2, shadow=True)
