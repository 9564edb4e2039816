"""Screenshots of the game in a real window: ``buildaface play`` under Xvfb with SDL's default
settings, driven by xdotool taps and strokes (XTEST), each picture read back from the X server
(never pygame's own surface). For looking at what a child sees, zoomed in:

    python -m bench.xshots OUT_DIR [--display 72]

Start → character → mode → Build-a-Face; a smile drawn on the upper lip; every preset; the
character chooser and every character with anger and sadness (the barely open mouths); play,
export, the timeline files; Mirror, Mimic and Become with no camera; the PIN pad from a held
corner. ``make screenshots`` makes the docs' pictures through the same rendering offscreen;
this is the check that a real window shows them the same. Needs xvfb, xdotool, python-xlib
(bench/xwindow.py)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from bench.xwindow import Game, XServer, layout_at, save_png

SIZE = (1280, 720)


def take(out_dir: Path, display: int | None = None) -> list[Path]:
    at = layout_at(SIZE)
    stroke = at["stroke"]
    b = at["buttons"]
    saved: list[Path] = []
    server = XServer(SIZE, number=display)
    game = Game(server)

    def snap(name: str, wait: float = 0.8) -> None:
        time.sleep(wait)
        path = out_dir / f"{name}.png"
        save_png(game.wait_still(0.4), path)
        saved.append(path)

    try:
        game.wait_window(timeout=60)
        game.wait_content(timeout=60)
        snap("01-start")
        game.tap(*at["play"])
        snap("02-character-select")
        game.tap(*at["character"])
        snap("03-mode-select")
        game.tap(*at["build"])
        snap("04-build-a-face", 1.5)
        game.drag(stroke, step_s=0.03)
        snap("05-smile-stroke")
        game.tap(*b["save_pose"])
        for name in [n for n in b if n.startswith("preset_")]:
            game.tap(*b[name])
            snap(f"06-{name}")
            game.tap(*b["save_pose"])
        game.tap(*b["play"])
        snap("07-playing", 1.2)
        game.tap(*b["play"])
        game.tap(*b["character"])
        snap("08-chooser")
        for name in [n for n in b if n.startswith("switch_")][1:]:
            game.tap(*b[name])
            snap(f"09-{name}", 1.5)
            for preset in ("preset_anger", "preset_sadness"):
                game.tap(*b[preset])
                snap(f"09-{name}-{preset}")
            game.tap(*b["character"])
            time.sleep(0.5)
        game.tap(*b["character"])  # closes the chooser
        game.tap(*b["export"])
        snap("10-export")
        server.xdotool("key", "Escape")  # Escape is the scene's own back
        game.tap(*b["open_timeline"])
        snap("11-open-timeline")
        server.xdotool("key", "Escape")
        time.sleep(0.5)
        game.tap(*b["back"])
        snap("12-mode-select-again")
        for mode in ("mode_mirror", "mode_mimic", "mode_become"):
            if mode in at["modes"]:
                game.tap(*at["modes"][mode])
                snap(f"13-{mode}", 3.0)
                server.xdotool("key", "Escape")
                time.sleep(1.0)
        w, h = SIZE  # a grown-up holds the top right corner for three seconds
        sx, sy = game.to_screen(w - 20, 20)
        server.xdotool("mousemove", sx, sy)
        server.xdotool("mousedown", 1)
        time.sleep(3.6)
        server.xdotool("mouseup", 1)
        snap("14-pin-pad")
    finally:
        game.cleanup()
        server.stop()
    return saved


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", type=Path)
    p.add_argument("--display", type=int, default=None, help="X display number (default: free)")
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for path in take(args.out, args.display):
        sys.stdout.write(f"{path}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
