"""Game benchmarks (docs/game.md):

- ``game.frame_ms_drawing``: median frame time (input + fixed update + draw, the avatar
  re-rendered every frame) in Build-a-Face at 1280×720 while a stroke is drawn on the mouth
  canvas, with the first shipped character (the demo face if none is shipped);
- ``game.startup_s``: wall time from starting ``python -m game play`` to its first interactive
  frame (the start screen drawn and flipped), measured by this process;
- ``game.build_a_face_ready_s``: in-process time to open Build-a-Face (character load, renderer,
  thumbnails) — the wait after tapping a character.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")


def _provider():
    try:
        import content

        if content.list_characters():
            return None
    except (ImportError, AttributeError):
        pass
    from game.avatar_view import DemoProvider

    return DemoProvider()


def frame_ms_drawing(frames: int = 90) -> tuple[float, str]:
    from game import input as gi
    from game.app import App
    from game.eventlog import MemoryEventLog
    from game.scenes.build_a_face import BuildAFaceScene

    with tempfile.TemporaryDirectory() as data:
        app = App(
            (1280, 720), data_dir=Path(data), event_log=MemoryEventLog(), provider=_provider()
        )
        t0 = time.perf_counter()
        scene = app.push(BuildAFaceScene(app))
        app.step(1 / 60)
        ready = time.perf_counter() - t0
        names = [r.name for r in scene.editor.rig.regions]
        region = "mouth_upper" if "mouth_upper" in names else names[-1]
        rect = scene.panel.canvas_px(scene.editor.rig.region(region).canvas)
        cx, cy = rect.center
        app.step(1 / 60, [gi.mouse_down(cx - rect.w * 0.4, cy)])
        times = []
        for i in range(frames):
            u = (i % 30) / 29
            x = cx - rect.w * 0.4 + rect.w * 0.8 * u
            y = cy + rect.h * 0.35 * (1 if (i // 30) % 2 else -1) * (1 - (2 * u - 1) ** 2)
            t = time.perf_counter()
            app.step(1 / 60, [gi.mouse_move(x, y, buttons=(1, 0, 0))])
            times.append((time.perf_counter() - t) * 1000.0)
        app.step(1 / 60, [gi.mouse_up(x, y)])
        backend = scene.view.backend
        app.close()
    times.sort()
    return round(times[len(times) // 2], 2), backend, round(ready, 3)


def startup_s(repeat: int = 3) -> float:
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy")
    best = []
    with tempfile.TemporaryDirectory() as data:
        env["BUILDAFACE_DATA_DIR"] = data
        for _ in range(repeat):
            t0 = time.perf_counter()
            proc = subprocess.Popen(
                [sys.executable, "-m", "game", "play", "--startup-probe"],
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                text=True,
                env=env,
            )
            elapsed = None
            for line in proc.stdout:
                if line.startswith("first_frame_s"):
                    elapsed = time.perf_counter() - t0
            proc.wait(timeout=60)
            if elapsed is not None:
                best.append(elapsed)
    best.sort()
    return round(best[len(best) // 2], 3) if best else float("nan")


def run() -> dict[str, float | str]:
    frame, backend, ready = frame_ms_drawing()
    return {
        "game.frame_ms_drawing": frame,
        "game.render_backend": backend,
        "game.build_a_face_ready_s": ready,
        "game.startup_s": startup_s(),
    }


if __name__ == "__main__":  # pragma: no cover
    print(run())
