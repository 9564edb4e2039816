"""One input adapter: mouse, touch (FINGER*) and pen → one :class:`Pointer` event type.

Scenes never call pygame's event functions: the App feeds them :class:`Pointer` and
:class:`Key` events made here, so tests can feed synthetic events the same way.

- Each finger keeps its own id (``"f<finger_id>"``), so a second finger never corrupts the
  stroke of the first; the mouse is ``"mouse"``.
- Mouse events that SDL synthesizes from touches (``event.touch``) are dropped: the touch is
  already reported as fingers.
- Pens: SDL2 delivers pen input as mouse events (or as touch where the driver does so), so pens
  take those two paths; ``source`` says which.
- Finger coordinates are normalized by SDL; they are scaled to window pixels here.
"""

from __future__ import annotations

from dataclasses import dataclass

import pygame

DOWN, MOVE, UP, CANCEL = "down", "move", "up", "cancel"
MOUSE = "mouse"


@dataclass(frozen=True)
class Pointer:
    """A pointer event in window pixels. ``button``: 1 primary, 2 middle, 3 secondary (right
    mouse button); fingers are always 1. ``buttons`` on a move: is the pointer pressed."""

    kind: str  # down | move | up | cancel
    id: str  # "mouse" or "f<finger id>"
    x: float
    y: float
    t: float
    button: int = 1
    pressed: bool = False
    source: str = MOUSE  # mouse | touch

    @property
    def pos(self) -> tuple[float, float]:
        return (self.x, self.y)


@dataclass(frozen=True)
class Key:
    key: int
    mod: int
    t: float


@dataclass(frozen=True)
class Wheel:
    dy: float
    x: float
    y: float
    t: float


class InputAdapter:
    """Turns pygame events into Pointer/Key/Wheel events for a window of ``size`` pixels."""

    def __init__(self, size: tuple[int, int]) -> None:
        self.size = size
        self._mouse_down: set[int] = set()
        self._fingers: set[str] = set()
        self._mouse_pos = (0.0, 0.0)

    def translate(self, ev: pygame.event.Event, t: float) -> list:
        w, h = self.size
        et = ev.type
        if et in (pygame.MOUSEBUTTONDOWN, pygame.MOUSEBUTTONUP, pygame.MOUSEMOTION):
            if getattr(ev, "touch", False):
                return []
            x, y = float(ev.pos[0]), float(ev.pos[1])
            self._mouse_pos = (x, y)
            if et == pygame.MOUSEMOTION:
                return [Pointer(MOVE, MOUSE, x, y, t, 0, bool(self._mouse_down))]
            if ev.button in (4, 5):  # old-style wheel buttons
                return []
            if et == pygame.MOUSEBUTTONDOWN:
                self._mouse_down.add(ev.button)
                return [Pointer(DOWN, MOUSE, x, y, t, ev.button, True)]
            self._mouse_down.discard(ev.button)
            return [Pointer(UP, MOUSE, x, y, t, ev.button, bool(self._mouse_down))]
        if et in (pygame.FINGERDOWN, pygame.FINGERMOTION, pygame.FINGERUP):
            fid = f"f{ev.finger_id}"
            x = min(max(float(ev.x), 0.0), 1.0) * w
            y = min(max(float(ev.y), 0.0), 1.0) * h
            if et == pygame.FINGERDOWN:
                self._fingers.add(fid)
                return [Pointer(DOWN, fid, x, y, t, 1, True, "touch")]
            if et == pygame.FINGERMOTION:
                if fid not in self._fingers:  # motion of a finger we never saw go down
                    return []
                return [Pointer(MOVE, fid, x, y, t, 1, True, "touch")]
            if fid not in self._fingers:
                return []
            self._fingers.discard(fid)
            return [Pointer(UP, fid, x, y, t, 1, False, "touch")]
        if et == pygame.MOUSEWHEEL:
            return [Wheel(float(ev.y), *self._mouse_pos, t)]
        if et == pygame.KEYDOWN:
            return [Key(ev.key, ev.mod, t)]
        if et == pygame.WINDOWFOCUSLOST:
            return self.cancel_all(t)
        return []

    def cancel_all(self, t: float) -> list[Pointer]:
        """Cancel every pressed pointer (focus lost, scene change)."""
        out = [Pointer(CANCEL, f, 0.0, 0.0, t, 1, False, "touch") for f in sorted(self._fingers)]
        if self._mouse_down:
            out.append(Pointer(CANCEL, MOUSE, *self._mouse_pos, t, 1, False))
        self._fingers.clear()
        self._mouse_down.clear()
        return out


# --- synthetic events for tests, screenshots and benchmarks -----------------------------------
def mouse_down(x, y, button=1) -> pygame.event.Event:
    return pygame.event.Event(pygame.MOUSEBUTTONDOWN, pos=(int(x), int(y)), button=button)


def mouse_up(x, y, button=1) -> pygame.event.Event:
    return pygame.event.Event(pygame.MOUSEBUTTONUP, pos=(int(x), int(y)), button=button)


def mouse_move(x, y, buttons=(0, 0, 0)) -> pygame.event.Event:
    return pygame.event.Event(pygame.MOUSEMOTION, pos=(int(x), int(y)), rel=(0, 0), buttons=buttons)


def finger(kind: str, finger_id: int, x: float, y: float, size: tuple[int, int]):
    """A FINGER* event at window pixel (x, y); ``kind`` is down | move | up."""
    et = {DOWN: pygame.FINGERDOWN, MOVE: pygame.FINGERMOTION, UP: pygame.FINGERUP}[kind]
    return pygame.event.Event(
        et,
        touch_id=1,
        finger_id=finger_id,
        x=x / size[0],
        y=y / size[1],
        dx=0.0,
        dy=0.0,
        pressure=1.0,
    )
