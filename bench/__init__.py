"""Benchmarks: each module in this package has ``run() -> dict[str, float]``.

They print numbers (``make bench``); they are never timed assertions in tests.

``BUILDAFACE_BENCH_QUICK=1`` makes every loop as short as it can be (a smoke run: the commands
work, the numbers mean nothing, and render measures only its smallest mesh); the docs check
(tests/test_docs.py) runs the documented ``buildaface bench`` lines so.
"""

from __future__ import annotations

import importlib
import logging
import os
import time

log = logging.getLogger(__name__)

GROUPS = ("engine", "render", "analysis", "validity", "user_models", "game", "become", "storage")
QUICK_ENV = "BUILDAFACE_BENCH_QUICK"


def quick() -> bool:
    return os.environ.get(QUICK_ENV) == "1"


def count(n: int, smallest: int = 2) -> int:
    """``n`` repetitions, or ``smallest`` in a quick (smoke) run."""
    return min(n, smallest) if quick() else n


def median_ms(fn, repeat: int = 30, warmup: int = 3) -> float:
    """Median wall time of ``fn()`` in milliseconds over ``repeat`` calls."""
    repeat, warmup = count(repeat), count(warmup, 1)
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1000.0)
    times.sort()
    return round(times[len(times) // 2], 3)


def run_all(groups: list[str] | None = None) -> dict[str, float | str]:
    figures: dict[str, float | str] = {}
    for group in groups or GROUPS:
        try:
            module = importlib.import_module(f"bench.{group}")
        except ModuleNotFoundError as exc:
            if exc.name != f"bench.{group}":
                raise
            continue
        try:
            figures.update(module.run())
        except Exception as exc:  # a broken group must not hide the others' numbers
            log.exception("benchmark group %s failed", group)
            figures[f"{group}.error"] = f"{type(exc).__name__}: {exc}"
    return figures
