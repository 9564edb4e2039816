"""Frame times in the real window: ``buildaface play`` under Xvfb with SDL's default video
driver, input through XTEST, every time read off screenshots of the X server.

- ``window.first_content_s``: launch → the window shows something (median of 3 launches).
- ``window.ink_ms``: a pointer move during a stroke → the ink reaches the screen there.
- ``window.avatar_ms``: the same move → the avatar's mouth changes on screen.
- ``window.commit_ms``: releasing the stroke → the committed curve (its edit points) shows.

Run alone: ``python -m bench.window`` (prints the figures; not one of ``buildaface bench``'s
groups: it needs Xvfb, xdotool and python-xlib, which the Makefile installs).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from bench.xwindow import Game, XServer, changed_pixels, layout_at

LAUNCHES = 3


def _layout():
    return layout_at((1280, 720))


class _Pointer:
    """XTEST input straight through python-xlib (no xdotool process per event)."""

    def __init__(self, server: XServer, game: Game) -> None:
        from Xlib import X
        from Xlib.ext import xtest

        self.X, self.xtest, self.d = X, xtest, server.xlib
        g = game.geometry()
        self.ox, self.oy = g.x, g.y

    def move(self, x: float, y: float) -> None:
        self.xtest.fake_input(self.d, self.X.MotionNotify, x=int(self.ox + x), y=int(self.oy + y))
        self.d.sync()

    def button(self, down: bool) -> None:
        self.xtest.fake_input(self.d, self.X.ButtonPress if down else self.X.ButtonRelease, 1)
        self.d.sync()


def _wait_rects(server: XServer, game: Game, rects: dict, before: dict, timeout: float) -> dict:
    """Seconds until each of ``rects`` (screen x, y, w, h) differs from ``before``."""
    t0 = time.perf_counter()
    seen: dict = {}
    while len(seen) < len(rects) and time.perf_counter() - t0 < timeout:
        for name, r in rects.items():
            if name in seen:
                continue
            if changed_pixels(before[name], server.screenshot(r)) >= 6:
                seen[name] = time.perf_counter() - t0
    return seen


def _shift(rect, g):
    x, y, w, h = rect
    return (int(g.x + x), int(g.y + y), int(w), int(h))


def measure(launches: int = LAUNCHES) -> dict[str, float]:
    at = _layout()
    first = []
    ink, avatar, commit = [], [], []
    with XServer() as server:
        for n in range(launches):
            game = Game(server)
            try:
                game.wait_window(timeout=60)
                first.append(game.wait_content(timeout=60))
                if n:
                    continue  # the stroke timings from the first launch
                before = game.wait_still(0.4)
                for key in ("play", "character", "build"):
                    game.tap(*at[key])
                    before = game.wait_change(before, min_pixels=20_000, timeout=30)
                g = game.geometry()
                ptr = _Pointer(server, game)
                mouth = _shift(at["mouth"], g)
                stroke = at["stroke"]
                ptr.move(*stroke[0])
                ptr.button(True)
                time.sleep(0.15)
                for i in range(1, len(stroke)):
                    (x0, y0), (x1, y1) = stroke[i - 1], stroke[i]
                    box = (
                        min(x0, x1) - 6,
                        min(y0, y1) - 6,
                        abs(x1 - x0) + 12,
                        abs(y1 - y0) + 12,
                    )
                    rects = {"ink": _shift(box, g), "avatar": mouth}
                    shots = {k: server.screenshot(r) for k, r in rects.items()}
                    ptr.move(x1, y1)
                    seen = _wait_rects(server, game, rects, shots, timeout=1.5)
                    if "ink" in seen:
                        ink.append(seen["ink"])
                    if "avatar" in seen:
                        avatar.append(seen["avatar"])
                    time.sleep(0.05)
                sketch = _shift(at["sketch"], g)
                shot = server.screenshot(sketch)
                ptr.button(False)
                seen = _wait_rects(server, game, {"sketch": sketch}, {"sketch": shot}, 3.0)
                if "sketch" in seen:
                    commit.append(seen["sketch"])
            finally:
                game.cleanup()

    def ms(values, q=50):
        return round(float(np.percentile(values, q)) * 1000.0, 1) if values else float("nan")

    return {
        "window.first_content_s": round(statistics.median(first), 2),
        "window.first_content_max_s": round(max(first), 2),
        "window.ink_ms": ms(ink),
        "window.ink_p90_ms": ms(ink, 90),
        "window.avatar_ms": ms(avatar),
        "window.avatar_p90_ms": ms(avatar, 90),
        "window.commit_ms": ms(commit),
        "window.samples": float(len(ink)),
    }


def run() -> dict[str, float]:
    return measure()


if __name__ == "__main__":
    for key, value in sorted(measure().items()):
        print(f"{key:32s} {value}")
