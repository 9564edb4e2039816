"""What the two camera modes share: opening the camera, analysing frames off the main thread,
one-off background jobs, the countdown, kind messages for camera and face states, drawing a
(mirrored) preview, and writing attempts through the event log (and the therapist's session
when one is running).

Registers the two modes' tiles in :mod:`game.scenes.mode_select` on import.

Threads: a :class:`~analysis.frames.WebcamSource` captures on its own thread; an
:class:`AnalysisWorker` reads it and runs the analyzer on a second thread, so the 60 fps UI
only copies the newest result. Tests pass ``threaded=False`` and call :meth:`AnalysisWorker.pump`
with the game time, which makes them deterministic. A frame is stamped with the monotonic
clock on the worker thread (the analyzer's smoothing needs capture times, not game time)."""

from __future__ import annotations

import atexit
import logging
import os
import threading
import time
import weakref
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pygame

from game.i18n import N_, _

log = logging.getLogger(__name__)

ENV_CAMERA = "BUILDAFACE_CAMERA"  # a camera index, or a video / image / folder standing in
DEFAULT_MATCH = 60.0  # the score that counts as a match without a therapist's session
HOLD_S = 1.0  # mirror: hold a match this long to celebrate

# preset pose names -> the storage layer's emotion names (game/storage/models.py EMOTIONS)
PRESET_EMOTION = {
    "joy": "happy",
    "sadness": "sad",
    "anger": "angry",
    "surprise": "surprised",
    "fear": "afraid",
    "disgust": "disgusted",
    "neutral": "neutral",
}
EMOTION_PRESET = {v: k for k, v in PRESET_EMOTION.items()}

# Kind texts (English source, translated where drawn). Keys are analysis.SourceState /
# analysis.Gate values, so this module does not need the analysis layer to import.
CAMERA_TEXT = {
    "starting": N_("Starting the camera..."),
    "no camera": N_("I can't find a camera. You can play with a photo!"),
    "camera busy": N_("The camera is busy with another program."),
    "camera lost": N_("The camera went away. Plug it back in and we carry on."),
    "ended": N_("The camera went away. Plug it back in and we carry on."),
    "closed": N_("The camera is off."),
}
FACE_TEXT = {
    "no face": N_("I can't see you. Come in front of the camera!"),
    "look at the camera": N_("Look at the camera"),
}


def camera_message(state) -> str:
    """The kind text for a SourceState ("" when the camera is fine)."""
    value = getattr(state, "value", state)
    text = CAMERA_TEXT.get(value)
    return _(text) if text else ""


def face_message(gate) -> str:
    value = getattr(gate, "value", gate)
    text = FACE_TEXT.get(value)
    return _(text) if text else ""


# Every hint sentence of analysis.scoring, as extractable literals (the child's own sides
# spelled out, so a translation can agree in gender). (feature, direction, gentle, side).
HINT_TEXTS = {
    ("eye_open", 1, False, None): N_("Open your eyes wide"),
    ("eye_open", 1, True, None): N_("Open your eyes a bit wider"),
    ("eye_open", 1, False, "left"): N_("Open your left eye wide"),
    ("eye_open", 1, True, "left"): N_("Open your left eye a bit wider"),
    ("eye_open", 1, False, "right"): N_("Open your right eye wide"),
    ("eye_open", 1, True, "right"): N_("Open your right eye a bit wider"),
    ("eye_open", -1, False, None): N_("Close your eyes"),
    ("eye_open", -1, True, None): N_("Close your eyes a little"),
    ("eye_open", -1, False, "left"): N_("Close your left eye"),
    ("eye_open", -1, True, "left"): N_("Close your left eye a little"),
    ("eye_open", -1, False, "right"): N_("Close your right eye"),
    ("eye_open", -1, True, "right"): N_("Close your right eye a little"),
    ("brow_raise", 1, False, None): N_("Raise your eyebrows"),
    ("brow_raise", 1, True, None): N_("Raise your eyebrows a bit more"),
    ("brow_raise", 1, False, "left"): N_("Raise your left eyebrow"),
    ("brow_raise", 1, True, "left"): N_("Raise your left eyebrow a bit more"),
    ("brow_raise", 1, False, "right"): N_("Raise your right eyebrow"),
    ("brow_raise", 1, True, "right"): N_("Raise your right eyebrow a bit more"),
    ("brow_raise", -1, False, None): N_("Lower your eyebrows"),
    ("brow_raise", -1, True, None): N_("Lower your eyebrows a little"),
    ("brow_raise", -1, False, "left"): N_("Lower your left eyebrow"),
    ("brow_raise", -1, True, "left"): N_("Lower your left eyebrow a little"),
    ("brow_raise", -1, False, "right"): N_("Lower your right eyebrow"),
    ("brow_raise", -1, True, "right"): N_("Lower your right eyebrow a little"),
    ("inner_brow_gap", 1, False, None): N_("Relax your eyebrows apart"),
    ("inner_brow_gap", 1, True, None): N_("Relax your eyebrows a little"),
    ("inner_brow_gap", -1, False, None): N_("Pull your eyebrows together"),
    ("inner_brow_gap", -1, True, None): N_("Pull your eyebrows together a little"),
    ("brow_tilt", 1, False, None): N_("Lift the inner ends of your eyebrows"),
    ("brow_tilt", 1, True, None): N_("Lift the inner ends of your eyebrows a little"),
    ("brow_tilt", -1, False, None): N_("Push the inner ends of your eyebrows down"),
    ("brow_tilt", -1, True, None): N_("Push the inner ends of your eyebrows down a little"),
    ("mouth_open", 1, False, None): N_("Open your mouth"),
    ("mouth_open", 1, True, None): N_("Open your mouth a bit more"),
    ("mouth_open", -1, False, None): N_("Close your mouth"),
    ("mouth_open", -1, True, None): N_("Close your mouth a little"),
    ("mouth_width", 1, False, None): N_("Stretch your lips wide"),
    ("mouth_width", 1, True, None): N_("Stretch your lips a bit wider"),
    ("mouth_width", -1, False, None): N_("Make your mouth small"),
    ("mouth_width", -1, True, None): N_("Make your mouth a bit smaller"),
    ("lip_corner_lift", 1, False, None): N_("Smile more"),
    ("lip_corner_lift", 1, True, None): N_("Smile a bit more"),
    ("lip_corner_lift", 1, False, "left"): N_("Lift the left corner of your mouth"),
    ("lip_corner_lift", 1, True, "left"): N_("Lift the left corner of your mouth a little"),
    ("lip_corner_lift", 1, False, "right"): N_("Lift the right corner of your mouth"),
    ("lip_corner_lift", 1, True, "right"): N_("Lift the right corner of your mouth a little"),
    ("lip_corner_lift", -1, False, None): N_("Turn the corners of your mouth down"),
    ("lip_corner_lift", -1, True, None): N_("Turn the corners of your mouth down a little"),
    ("lip_corner_lift", -1, False, "left"): N_("Lower the left corner of your mouth"),
    ("lip_corner_lift", -1, True, "left"): N_("Lower the left corner of your mouth a little"),
    ("lip_corner_lift", -1, False, "right"): N_("Lower the right corner of your mouth"),
    ("lip_corner_lift", -1, True, "right"): N_("Lower the right corner of your mouth a little"),
    ("jaw_drop", 1, False, None): N_("Drop your chin"),
    ("jaw_drop", 1, True, None): N_("Drop your chin a little"),
    ("jaw_drop", -1, False, None): N_("Close your jaw"),
    ("jaw_drop", -1, True, None): N_("Close your jaw a little"),
    ("mouth_roundness", 1, False, None): N_("Make your lips round, like an O"),
    ("mouth_roundness", 1, True, None): N_("Make your lips a bit rounder"),
    ("mouth_roundness", -1, False, None): N_("Relax your lips"),
    ("mouth_roundness", -1, True, None): N_("Relax your lips a little"),
}


def hint_text(hint) -> str:
    """A Score's hint in the child's language. The analysis layer words it in English
    (``hint.text``); the same sentence is looked up here as a translatable literal."""
    if hint is None:
        return ""
    from analysis.scoring import SMALL_CHANGE

    text = HINT_TEXTS.get((hint.feature, hint.direction, hint.amount < SMALL_CHANGE, hint.side))
    return _(text) if text is not None else hint.text


# --- the camera -------------------------------------------------------------------------------
def open_camera(app):
    """The frame source for a camera mode.

    ``app.state["camera_factory"]`` (a callable returning a FrameSource; tests and kiosks), else
    ``$BUILDAFACE_CAMERA`` (a camera index, or a video, image or folder that loops), else camera 0.
    Never raises: a missing camera is a state of the source."""
    from analysis.frames import WebcamSource, open_source

    factory = app.state.get("camera_factory")
    if factory is not None:
        return factory()
    spec = os.environ.get(ENV_CAMERA, "").strip()
    if spec:
        try:
            return open_source(spec, loop=True)
        except (OSError, ValueError) as exc:
            log.warning("%s=%s not usable (%s); using camera 0", ENV_CAMERA, spec, exc)
    return WebcamSource(device=0, width=640, height=480)


def source_ok(source_or_state) -> bool:
    """Is the camera delivering frames? (a FrameSource or its SourceState)"""
    state = getattr(source_or_state, "state", source_or_state)
    return getattr(state, "value", "ok") == "ok"


_TRACKER_LOCK = threading.Lock()
_TRACKER: list = []


def shared_tracker():
    """The dlib detect-then-track FaceTracker, made once per process (loading the 68-point
    model takes seconds: call this off the main thread). Raises the analysis layer's
    MissingDependency (a RuntimeError) when dlib or its model is not installed."""
    with _TRACKER_LOCK:
        if not _TRACKER:
            from analysis.faces import FaceTracker

            _TRACKER.append(FaceTracker())
        tracker = _TRACKER[0]
    tracker.reset()
    return tracker


def make_analyzer(mirrored: bool = True):
    """An Analyzer on the shared tracker (see :func:`shared_tracker`)."""
    from analysis.pipeline import Analyzer

    return Analyzer(tracker=shared_tracker(), mirrored=mirrored)


_LIVE: weakref.WeakSet = weakref.WeakSet()  # running workers, stopped at exit


@atexit.register
def _close_live_workers() -> None:
    """Stop analysis threads before the interpreter finalizes (a thread left inside dlib or
    OpenCV at exit can abort the process)."""
    for worker in list(_LIVE):
        worker.close()


def camera_threaded(app) -> bool:
    """Whether camera modes analyse on a thread (``app.state["camera_threaded"] = False`` in
    tests: frames are then pumped with the game time)."""
    return bool(app.state.get("camera_threaded", True))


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
        self._thread = None
        if threaded:
            self._thread = threading.Thread(target=self._run, name="analysis", daemon=True)
            _LIVE.add(self)
            self._thread.start()

    @property
    def state(self):
        return self.source.state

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
        """Read and analyse one frame (the caller's thread); True when one was analysed."""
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
        period = 1.0 / self.max_fps if self.max_fps else 0.0
        if not self._ensure():
            return
        while not self._stop.is_set():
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


@dataclass
class Countdown:
    """3-2-1: ``start()``, then ``update(dt)``; ``number`` is 3, 2, 1 while running and
    ``fired`` becomes True once when it reaches zero."""

    seconds: float = 3.0
    left: float = -1.0
    fired: bool = False

    @property
    def running(self) -> bool:
        return self.left > 0

    @property
    def number(self) -> int:
        return int(np.ceil(self.left)) if self.running else 0

    @property
    def fraction(self) -> float:
        """0..1 through the current second (drives a gentle ring)."""
        return 0.0 if not self.running else 1.0 - (self.left - np.floor(self.left - 1e-9))

    def start(self) -> None:
        self.left = self.seconds
        self.fired = False

    def cancel(self) -> None:
        self.left = -1.0

    def update(self, dt: float) -> bool:
        """True on the update where it reaches zero."""
        if not self.running:
            return False
        self.left -= dt
        if self.left <= 0:
            self.left = -1.0
            self.fired = True
            return True
        return False


# --- drawing ----------------------------------------------------------------------------------
def frame_surface(frame: np.ndarray, size: tuple[int, int], mirrored: bool) -> pygame.Surface:
    """A BGR frame (H, W, 3) as a Surface filling ``size`` (centre crop), flipped when
    ``mirrored`` (a mirror view of the child)."""
    import cv2

    w, h = int(size[0]), int(size[1])
    fh, fw = frame.shape[:2]
    scale = max(w / fw, h / fh)
    cw, ch = min(fw, int(round(w / scale))), min(fh, int(round(h / scale)))
    x0, y0 = (fw - cw) // 2, (fh - ch) // 2
    crop = frame[y0 : y0 + ch, x0 : x0 + cw]
    img = cv2.resize(crop, (w, h), interpolation=cv2.INTER_AREA)
    if mirrored:
        img = img[:, ::-1]
    rgb = np.ascontiguousarray(img[..., ::-1])
    return pygame.image.frombuffer(rgb.tobytes(), (w, h), "RGB").copy()


def draw_card(surface, rect, message: str, icon_name: str = "camera", s: float = 1.0) -> None:
    """A calm rounded card with an icon and a kind message (no camera, no face...)."""
    from game.widgets import theme
    from game.widgets.icons import icon

    rect = pygame.Rect(rect)
    theme.rounded(surface, rect, theme.PANEL, int(22 * s), border=2, shadow=True)
    isz = int(min(rect.h * 0.4, 96 * s))
    img = icon(icon_name, isz, theme.ACCENT)
    surface.blit(img, img.get_rect(center=(rect.centerx, rect.y + rect.h * 0.38)))
    draw_wrapped(surface, message, rect.inflate(-int(32 * s), 0), rect.y + rect.h * 0.72, s)


def draw_wrapped(surface, message: str, rect, cy: float, s: float = 1.0, size: int = 30) -> None:
    """``message`` in up to three centred lines inside ``rect``'s width, centred on ``cy``."""
    from game.widgets import theme

    size = int(size * s)
    f = theme.font(size)
    words, lines, cur = message.split(), [], ""
    for word in words:
        test = f"{cur} {word}".strip()
        if f.size(test)[0] <= rect.w or not cur:
            cur = test
        else:
            lines.append(cur)
            cur = word
    if cur:
        lines.append(cur)
    lh = int(size * 0.95)
    y0 = cy - (len(lines) - 1) * lh / 2
    for i, line in enumerate(lines[:3]):
        theme.text(surface, line, (rect.centerx, y0 + i * lh), size, theme.INK)


# --- attempts ---------------------------------------------------------------------------------
def match_threshold(app) -> float:
    runner = therapist_session(app)
    if runner is not None:
        try:
            return float(runner.config.difficulty)
        except (AttributeError, TypeError, ValueError):
            pass
    return DEFAULT_MATCH


def therapist_session(app):
    runner = app.state.get("therapist_session")
    return None if runner is None or getattr(runner, "ended", False) else runner


@dataclass
class AttemptLog:
    """One try at one target: ``attempt_start``, ``attempt_score`` (at most every
    ``score_every`` seconds), ``attempt_success`` (once), ``attempt_end``, all through
    ``app.event_log``; mirrored into the therapist's running session when there is one.

    Times: ``now`` is the game time (seconds); ``elapsed`` in the events is since the start."""

    app: object
    mode: str  # "mimic" | "mirror"
    target: str  # a preset name, "timeline:N" or "photo:<what>"
    emotion: str | None = None
    score_every: float = 0.25
    started: float = 0.0
    scores: list = field(default_factory=list)  # [(elapsed, overall, brows, eyes, mouth)]
    best: float | None = None
    time_to_success: float | None = None
    ended: bool = False
    _last_logged: float = -1e9

    def begin(self, now: float) -> AttemptLog:
        self.started = now
        self.app.event_log.record(
            "attempt_start", mode=self.mode, target=self.target, emotion=self.emotion
        )
        runner = therapist_session(self.app)
        if runner is not None:
            try:
                runner.begin_attempt(self.mode, self.emotion, self.target)
            except Exception as exc:  # the database must never stop the game
                log.warning("attempt not started in the session: %s", exc)
        return self

    def score(self, now: float, score, force: bool = False) -> None:
        if self.ended or score is None:
            return
        elapsed = now - self.started
        self.best = score.overall if self.best is None else max(self.best, score.overall)
        if not force and elapsed - self._last_logged < self.score_every:
            return
        self._last_logged = elapsed
        a = score.areas
        row = (round(elapsed, 3), round(score.overall, 2), *(round(a[k], 2) for k in AREA_KEYS))
        self.scores.append(row)
        self.app.event_log.record(
            "attempt_score",
            mode=self.mode,
            target=self.target,
            elapsed=row[0],
            overall=row[1],
            brows=row[2],
            eyes=row[3],
            mouth=row[4],
        )
        runner = therapist_session(self.app)
        if runner is not None:
            try:
                runner.score(row[1], row[2], row[3], row[4])
            except Exception as exc:
                log.warning("score not kept in the session: %s", exc)

    def success(self, now: float) -> None:
        if self.ended or self.time_to_success is not None:
            return
        self.time_to_success = round(now - self.started, 3)
        self.app.event_log.record(
            "attempt_success",
            mode=self.mode,
            target=self.target,
            time_to_success=self.time_to_success,
        )

    def end(self, now: float, status: str = "done") -> None:
        if self.ended:
            return
        self.ended = True
        ok = self.time_to_success is not None
        self.app.event_log.record(
            "attempt_end",
            mode=self.mode,
            target=self.target,
            emotion=self.emotion,
            success=ok,
            time_to_success=self.time_to_success,
            best=None if self.best is None else round(self.best, 2),
            duration=round(now - self.started, 3),
            samples=len(self.scores),
            status=status,
        )
        runner = therapist_session(self.app)
        if runner is not None:
            try:
                runner.end_attempt(success=ok, status=status)
            except Exception as exc:
                log.warning("attempt not finished in the session: %s", exc)


AREA_KEYS = ("brows", "eyes", "mouth")


# --- an icon the modes need (drawn in code, like game.widgets.icons) ---------------------------
def _draw_photo(g, s, c) -> None:
    w = max(2, int(s * 0.07))
    pygame.draw.rect(g, c, (s * 0.14, s * 0.2, s * 0.72, s * 0.6), w, border_radius=int(s * 0.08))
    pygame.draw.circle(g, c, (s * 0.66, s * 0.38), s * 0.07)
    pygame.draw.polygon(g, c, [(s * 0.2, s * 0.74), (s * 0.42, s * 0.46), (s * 0.58, s * 0.64),
                               (s * 0.66, s * 0.56), (s * 0.8, s * 0.74)])  # fmt: skip


def _register_icons() -> None:
    from game.widgets import icons

    icons._DRAW.setdefault("photo", _draw_photo)  # the icon registry (game/widgets/icons.py)


_register_icons()


# --- the mode tiles ---------------------------------------------------------------------------
def _mimic(app):
    from game.scenes.mimic import PhotoCaptureScene

    return PhotoCaptureScene(app, threaded=camera_threaded(app))


def _mirror(app):
    from game.scenes.mirror import MirrorScene

    return MirrorScene(app, threaded=camera_threaded(app))


def register_modes() -> None:
    from game.scenes.mode_select import ModeEntry, register_mode
    from game.widgets import theme

    register_mode(
        ModeEntry(
            "mimic",
            "face",
            N_("Mimic your picture"),
            _mimic,
            color=theme.PEACH_SOFT,
        )
    )
    register_mode(
        ModeEntry(
            "mirror",
            "camera",
            N_("Mirror"),
            _mirror,
            color=theme.ACCENT_SOFT,
        )
    )


register_modes()
