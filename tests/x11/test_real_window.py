"""`buildaface play` in a real X server (Xvfb) with SDL's default video driver, the way a
person runs it: taps and strokes through xdotool (XTEST), every check on screenshots read
back from the X server (never pygame's own surface).

These never skip: CI installs xvfb and xdotool (Makefile APT_PACKAGES) and python-xlib (the
test extra). A missing tool fails with the package to install.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest

from bench.xwindow import Game, XServer, changed_pixels, crop, layout_at, save_png

SHOTS = Path(os.environ["BUILDAFACE_X11_SHOTS"]) if os.environ.get("BUILDAFACE_X11_SHOTS") else None


def shot(img: np.ndarray, name: str) -> None:
    """Keep a screenshot when BUILDAFACE_X11_SHOTS names a folder (to look at them)."""
    if SHOTS is not None:
        save_png(img, SHOTS / f"{name}.png")


@pytest.fixture()
def xserver():
    server = XServer()
    yield server
    server.stop()


def test_play_in_a_real_window_taps_draws_and_resizes(xserver):
    game = Game(xserver)
    try:
        game.wait_window(timeout=30)
        g = game.geometry()
        assert (g.w, g.h) == (1280, 720)
        game.wait_content(timeout=30)
        start = game.wait_still(0.4)
        shot(start, "01-start")
        assert start.std() > 5, "the start screen is blank"

        at = layout_at((1280, 720))
        screens = [start]
        for name, (x, y) in (
            ("02-character", at["play"]),
            ("03-mode", at["character"]),
            ("04-build-a-face", at["build"]),
        ):
            game.tap(x, y)
            now = game.wait_change(screens[-1], min_pixels=20_000, timeout=20)
            shot(now, name)
            # a new screen each time, not one seen before (the frozen window showed the start
            # screen for ever)
            for seen in screens:
                assert changed_pixels(seen, now) > 20_000, f"{name}: the screen did not change"
            screens.append(now)
        assert game.alive()

        stroke, mouth, sketch = at["stroke"], at["mouth"], at["sketch"]
        before = screens[-1]
        game.drag(stroke, step_s=0.03, release=False)
        inked = game.wait_change(before, rect=sketch, min_pixels=150, timeout=10, settle_s=0.2)
        shot(inked, "05-ink")
        game.server.xdotool("mouseup", 1)
        after = game.wait_change(before, rect=mouth, min_pixels=80, timeout=10, settle_s=0.5)
        shot(after, "06-after-stroke")
        moved = changed_pixels(crop(before, mouth), crop(after, mouth))
        assert moved >= 80, f"the avatar's mouth did not move ({moved} pixels changed)"
        # only the mouth moved in the avatar: the eyes (above the mouth box) stayed
        eyes = (mouth[0], max(0, mouth[1] - mouth[3] * 3), mouth[2], mouth[3])
        assert changed_pixels(crop(before, eyes), crop(after, eyes)) < moved

        # resize: the window follows, the game keeps drawing (it used to crash in moderngl)
        game.server.xdotool("windowsize", game.window, 1024, 768)
        wait_size(game, (1024, 768))
        resized = game.wait_still(0.5)
        shot(resized, "07-resized-1024x768")
        assert resized.shape == (768, 1024, 3)
        at2 = layout_at((1024, 768))
        frown, mouth2 = at2["frown"], at2["mouth"]
        ax, ay, aw, ah = at2["avatar"]
        panel = resized[ay : ay + ah, ax : ax + aw]
        # the avatar panel is there at the new layout: its light background and the face
        assert panel.mean() > 120 and panel.std() > 20
        assert game.alive(), game.output()[-2000:]

        # and it still answers: a frown on the mouth at the new size changes the mouth again
        game.drag(frown, step_s=0.03)
        again = game.wait_change(resized, rect=mouth2, min_pixels=40, timeout=10, settle_s=0.5)
        shot(again, "08-resized-stroke")
        assert game.alive()
        out = game.output()
        assert "Fatal Python error" not in out and "Traceback" not in out, out[-2000:]
    finally:
        game.cleanup()


def wait_size(game: Game, size: tuple[int, int], timeout: float = 15.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end and (game.geometry().w, game.geometry().h) != size:
        time.sleep(0.1)
    assert (game.geometry().w, game.geometry().h) == size


def test_fullscreen_minimise_and_restore_keep_the_game_drawing(xserver):
    game = Game(xserver, "--fullscreen")
    try:
        game.wait_window(timeout=30)
        wait_size(game, xserver.size)  # fullscreen fills the X screen
        game.wait_content(timeout=30)
        full = game.wait_still(0.4)
        shot(full, "09-fullscreen")
        big = layout_at(xserver.size)
        px, py = big["play"]
        assert full[py, px, 1] > full[py, px, 0], "no green play button where the layout has it"

        # F11: back to a window; the layouts follow the new size
        game.server.xdotool("key", "--window", game.window, "F11")
        wait_size(game, (1280, 720))
        windowed = game.wait_still(0.4)
        shot(windowed, "10-windowed")
        at = layout_at((1280, 720))
        px, py = at["play"]
        assert windowed[py, px, 1] > windowed[py, px, 0]
        game.tap(*at["play"])
        chars = game.wait_change(windowed, min_pixels=20_000, timeout=20)

        # minimise/restore: without a window manager, unmapping and mapping the window is
        # what a minimise and a restore do to the game (SDL's hidden/shown events)
        game.server.xdotool("windowunmap", "--sync", game.window)
        time.sleep(0.5)
        assert game.alive()
        game.server.xdotool("windowmap", "--sync", game.window)
        restored = game.wait_still(0.4)
        shot(restored, "11-restored")
        assert changed_pixels(chars, restored) < 2_000, "the restored window lost its picture"

        # the game still answers after all that: back to the start screen
        game.tap(*at["back"])
        home = game.wait_change(restored, min_pixels=20_000, timeout=20)
        assert changed_pixels(home, chars) > 20_000
        # F11 once more (a window manager would make it fullscreen; Xvfb has none): no crash
        game.server.xdotool("key", "--window", game.window, "F11")
        time.sleep(1.0)
        game.wait_still(0.3)
        assert game.alive()
        out = game.output()
        assert "Fatal Python error" not in out and "Traceback" not in out, out[-2000:]
    finally:
        game.cleanup()
