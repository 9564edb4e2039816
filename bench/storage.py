"""Storage under faults (issue 13): the game's frame time while another process holds the
database's write lock, and how long the writer thread takes to catch up once it is released.

    storage.locked_step_ms_max / _median   game steps (a tap each) while the lock is held
    storage.unlocked_step_ms_median / _max the same steps with no lock (the baseline)
    storage.catch_up_ms                    from the lock's release to every write stored
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench import count, quick

HOLDER = Path(__file__).resolve().parents[1] / "tests" / "reliability" / "lock_holder.py"


def _steps(app, n: int) -> list[float]:
    from game import input as gi

    times = []
    for i in range(n):
        x, y = 200 + (i % 7) * 40, 300
        t0 = time.perf_counter()
        app.step(1 / 60, [gi.mouse_down(x, y)])
        app.step(1 / 60, [gi.mouse_up(x, y)])
        times.append((time.perf_counter() - t0) * 500.0)  # ms per step (two steps a tap)
    return sorted(times)


def run() -> dict[str, float]:
    os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
    os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
    from game.app import App
    from game.eventlog import MemoryEventLog
    from game.scenes.start import StartScene
    from game.scenes.therapist import install
    from game.storage import SessionConfig
    from game.storage.session import SessionRunner

    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "data"
        app = App((1024, 768), data_dir=data, event_log=MemoryEventLog(), gl="none")
        try:
            install(app)
            child = app.storage.create_child("Bench")
            app.state["therapist_session"] = SessionRunner.start(
                app.storage, child, SessionConfig(), app.event_log, app.wall_clock
            )
            app.push(StartScene(app))
            n = count(120, 4)
            free = _steps(app, n)
            holder = subprocess.Popen(
                [sys.executable, str(HOLDER), "sqlite", str(data / "buildaface.db")],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
            )
            holder.stdout.readline()
            locked = _steps(app, n)
            hold_until = time.perf_counter() + (0.2 if quick() else 3.0)
            while time.perf_counter() < hold_until:
                locked += _steps(app, 1)
            locked.sort()
            t0 = time.perf_counter()
            holder.stdin.close()
            holder.wait(timeout=30)
            app.event_log.writer.flush(60)
            catch_up = (time.perf_counter() - t0) * 1000.0
        finally:
            app.close()
            if getattr(app, "storage", None) is not None:
                app.storage.close()
    return {
        "storage.unlocked_step_ms_median": round(free[len(free) // 2], 3),
        "storage.unlocked_step_ms_max": round(free[-1], 3),
        "storage.locked_step_ms_median": round(locked[len(locked) // 2], 3),
        "storage.locked_step_ms_max": round(locked[-1], 3),
        "storage.catch_up_ms": round(catch_up, 1),
    }
