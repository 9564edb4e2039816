"""Become the character's speed in the real scene (docs/become.md), part of the game group.

The real Become scene (an App at 1280×720, the shipped boy, the GL renderer, the analysis on
its own thread as in play) fed by a file-backed source: scikit-image's astronaut moving over
640×480 frames (bench.analysis.recorded_sequence), delivered at up to 60 frames a second (a
60 Hz webcam; at 30 Hz the figure could never exceed 30). The loop runs as ``App.run`` does
(60 Hz pacing, a flip per frame):

- ``game.become_fps``: camera frames whose pose reached the screen, per second;
- ``game.become_latency_ms_p95`` (and ``_median``): from the frame's capture (the worker's
  monotonic stamp as it reads the frame) to the flip of the first screen showing its pose;
- ``game.become_source_fps``: frames analysed per second; ``game.become_renders_per_s``: avatar
  re-renders per second (the avatar is re-rendered for every new pose);
  ``game.become_cpu_ms_per_frame``: the CPU time the whole process (UI, analysis and renderer
  threads) spent per frame shown — what the pipeline costs whatever else the machine runs: at
  most 2 × 33 ms on two free cores sustains 30 fps, at most 33 ms even on one."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")


def speed(seconds: float = 10.0, warmup: float = 2.0, source_fps: float = 60.0) -> dict:
    import numpy as np
    import pygame

    from analysis.frames import ArraySource
    from bench import quick
    from bench.analysis import recorded_sequence
    from game.app import App
    from game.eventlog import MemoryEventLog
    from game.scenes.become import BecomeScene

    if quick():  # a smoke run
        seconds, warmup = 2.0, 1.0
    frames = recorded_sequence(300)
    with tempfile.TemporaryDirectory() as data:
        app = App((1280, 720), data_dir=Path(data), event_log=MemoryEventLog())
        try:
            app.state["character"] = "boy"
            scene = app.push(BecomeScene(app, calibrate=False, max_fps=source_fps,
                                         source=ArraySource(frames, loop=True)))  # fmt: skip
            clock = pygame.time.Clock()
            latencies, shown, last_seq = [], 0, 0
            renders0 = seq0 = None
            start = time.perf_counter()
            last = start
            measuring = False
            while True:
                now = time.perf_counter()
                if not measuring and now - start >= warmup:
                    measuring, t0, cpu0 = True, now, time.process_time()
                    renders0, seq0 = scene.view.renders, scene.worker.seq
                if measuring and now - t0 >= seconds:
                    break
                dt, last = now - last, now
                app.step(min(dt, 0.25), pygame.event.get())
                pygame.display.flip()
                flipped = time.monotonic()
                if scene.shown_seq != last_seq and scene.shown_t is not None:
                    last_seq = scene.shown_seq
                    if measuring:
                        shown += 1
                        latencies.append((flipped - scene.shown_t) * 1000.0)
                clock.tick(60)
            elapsed = time.perf_counter() - t0
            cpu = time.process_time() - cpu0
            renders = scene.view.renders - renders0
            analysed = scene.worker.seq - seq0
            backend = scene.view.backend
        finally:
            app.close()
    lat = np.array(latencies) if latencies else np.array([np.nan])
    return {
        "game.become_fps": round(shown / elapsed, 1),
        "game.become_latency_ms_p95": round(float(np.percentile(lat, 95)), 1),
        "game.become_latency_ms_median": round(float(np.median(lat)), 1),
        "game.become_source_fps": round(analysed / elapsed, 1),
        "game.become_renders_per_s": round(renders / elapsed, 1),
        "game.become_cpu_ms_per_frame": round(1000.0 * cpu / max(shown, 1), 1),
        "game.become_render_backend": backend,
    }


if __name__ == "__main__":  # pragma: no cover
    print(speed())
