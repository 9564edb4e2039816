"""Analysing camera frames off the main thread, and one-off background jobs.

Threads: a :class:`~analysis.frames.WebcamSource` captures on its own thread; an
:class:`AnalysisWorker` reads it and runs the analyzer on a second thread, so the 60 fps UI
only copies the newest result. Tests pass ``threaded=False`` and call :meth:`AnalysisWorker.pump`
with the game time, which makes them deterministic. A frame is stamped with the monotonic
clock on the worker thread (the analyzer's smoothing needs capture times, not game time)."""

from __future__ import annotations

import atexit
import logging
import sys
import threading
import time
import weakref
from collections import deque
from collections.abc import Callable

import numpy as np

log = logging.getLogger(__name__)

_LIVE: weakref.WeakSet = weakref.WeakSet()  # running workers, stopped at exit

# CPython hands the GIL to a waiting thread only every 5 ms by default: while the analysis
# thread runs Python, each call of the UI thread that releases the GIL (a blit, a numpy or
# OpenCV call, the solve's sparse algebra) waited up to that long to get it back. While an
# analysis thread runs the interval is 1 ms (docs/become.md, Speed).
SWITCH_S = 0.001
_switch = {"threads": 0, "previous": None}
_switch_lock = threading.Lock()


def _fast_switch(on: bool) -> None:
    with _switch_lock:
        if on:
            if _switch["threads"] == 0:
                _switch["previous"] = sys.getswitchinterval()
                sys.setswitchinterval(min(SWITCH_S, _switch["previous"]))
            _switch["threads"] += 1
        elif _switch["threads"] > 0:
            _switch["threads"] -= 1
            if _switch["threads"] == 0 and _switch["previous"] is not None:
                sys.setswitchinterval(_switch["previous"])


@atexit.register
def _close_live_workers() -> None:
    """Stop analysis threads before the interpreter finalizes (a thread left inside dlib or
    OpenCV at exit can abort the process)."""
    for worker in list(_LIVE):
        worker.close()


class AnalysisWorker:
    """Reads ``source`` and runs the analyzer on each new frame, on its own thread.

    ``analyzer``: an Analyzer, or a factory that makes one (called on the worker thread, since
    loading the face model is slow; ``failed`` holds a message when it cannot be made).
    ``latest()`` -> (seq, frame, result): the newest frame and its FrameResult (None before the
    first); ``seq`` grows with each analysed frame. ``control(fn)`` runs ``fn(analyzer)`` between
    frames (set a target, start a calibration; queued until the analyzer exists). ``max_fps``
    paces file-backed sources, which would otherwise deliver frames as fast as they are read."""

    def __init__(
        self,
        source,
        analyzer,
        *,
        threaded: bool = True,
        max_fps: float = 30.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.source = source
        self._factory = None if hasattr(analyzer, "process") else analyzer
        self.analyzer = None if self._factory is not None else analyzer
        self.threaded = threaded
        self.max_fps = max_fps
        self.clock = clock
        self._lock = threading.Lock()
        self._control = threading.Lock()
        self._pending: list[Callable] = []
        self._stop = threading.Event()
        self.frame: np.ndarray | None = None
        self.result = None
        self.seq = 0
        self.process_ms: deque[float] = deque(maxlen=240)
        self.errors = 0
        self.failed: str | None = None
        self.trouble: str | None = None  # an unexpected error stopped the analysis
        self._thread = None
        self._switching = False
        if threaded:
            self._thread = threading.Thread(target=self._run, name="analysis", daemon=True)
            _LIVE.add(self)
            _fast_switch(True)
            self._switching = True
            self._thread.start()

    @property
    def state(self):
        """The source's state; ``SourceState.TROUBLE`` once an unexpected error stopped the
        analysis (the camera modes then say so kindly instead of freezing)."""
        if self.trouble is not None:
            from analysis.frames import SourceState

            return SourceState.TROUBLE
        return self.source.state

    def _stopped(self, exc: BaseException) -> None:
        log.error("face analysis stopped by an unexpected error", exc_info=exc)
        self.trouble = f"{type(exc).__name__}: {exc}"

    @property
    def ready(self) -> bool:
        return self.analyzer is not None

    def _ensure(self) -> bool:
        if self.analyzer is not None:
            return True
        if self.failed is not None:
            return False
        try:
            analyzer = self._factory()
        except (RuntimeError, OSError, ImportError) as exc:
            self.failed = str(exc)
            log.warning("face analysis unavailable: %s", exc)
            return False
        with self._control:
            for fn in self._pending:
                fn(analyzer)
            self._pending.clear()
            self.analyzer = analyzer
        return True

    def pump(self, t: float | None = None) -> bool:
        """Read and analyse one frame (the caller's thread); True when one was analysed.
        An unexpected error (a bug, a source raising something odd) is logged and stops the
        analysis: ``state`` is then ``SourceState.TROUBLE``."""
        if self.trouble is not None:
            return False
        try:
            return self._pump(t)
        except Exception as exc:  # never a frozen camera mode: logged, then said kindly
            self._stopped(exc)
            return False

    def _pump(self, t: float | None) -> bool:
        if not self._ensure():
            return False
        try:
            frame = self.source.read()
        except (OSError, ValueError, RuntimeError) as exc:  # a broken file behind a source
            log.info("frame source failed: %s", exc)
            frame = None
        if frame is None:
            return False
        start = time.perf_counter()
        with self._control:
            try:
                result = self.analyzer.process(frame, self.clock() if t is None else t)
            except (ValueError, RuntimeError, IndexError) as exc:  # never a dead camera mode
                self.errors += 1
                log.warning("frame not analysed: %s", exc)
                return False
        self.process_ms.append((time.perf_counter() - start) * 1000.0)
        with self._lock:
            self.frame, self.result = frame, result
            self.seq += 1
        return True

    def _run(self) -> None:
        try:
            self._loop()
        except Exception as exc:  # the thread must not die silently (a frozen avatar)
            self._stopped(exc)

    def _loop(self) -> None:
        period = 1.0 / self.max_fps if self.max_fps else 0.0
        if not self._ensure():
            return
        while not self._stop.is_set() and self.trouble is None:
            began = time.perf_counter()
            if not self.pump():
                self._stop.wait(0.004)
                continue
            rest = period - (time.perf_counter() - began)
            if rest > 0:
                self._stop.wait(rest)

    def latest(self):
        with self._lock:
            return self.seq, self.frame, self.result

    def control(self, fn: Callable) -> None:
        with self._control:
            if self.analyzer is None:
                self._pending.append(fn)
            else:
                fn(self.analyzer)

    def call(self, fn: Callable, *args):
        """``fn(*args)`` while no frame is being analysed (work that shares the tracker, such
        as analysing a photo, from any thread); returns its result."""
        with self._control:
            return fn(*args)

    @property
    def neutral(self):
        """The analyzer's neutral (calibrated or the prior), None before it exists."""
        return None if self.analyzer is None else self.analyzer.neutral

    def close(self) -> None:
        self._stop.set()
        _LIVE.discard(self)
        if self._switching:
            self._switching = False
            _fast_switch(False)
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        try:
            self.source.close()
        except (OSError, RuntimeError) as exc:
            log.info("closing the camera: %s", exc)


class Job:
    """One piece of slow work (load and analyse a photo) off the main thread; ``done``,
    ``result`` and ``error`` are read by the scene's update. ``threaded=False`` runs it at once."""

    def __init__(self, fn: Callable, *args, threaded: bool = True) -> None:
        self.result = None
        self.error: BaseException | None = None
        self.done = False
        self._fn, self._args = fn, args
        if threaded:
            threading.Thread(target=self._run, name="job", daemon=True).start()
        else:
            self._run()

    def _run(self) -> None:
        try:
            self.result = self._fn(*self._args)
        except Exception as exc:  # reported to the scene as a kind message, never raised
            log.warning("background job failed: %s", exc)
            self.error = exc
        self.done = True

    def wait(self, timeout: float = 10.0) -> bool:
        end = time.monotonic() + timeout
        while not self.done and time.monotonic() < end:
            time.sleep(0.005)
        return self.done
