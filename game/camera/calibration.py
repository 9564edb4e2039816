"""The "make a calm face" step before a camera mode scores anything: a number of good frames
of the child's calm face become the neutral that every later frame (or photo) is measured
against. It can be skipped (the analysis layer's prior neutral then stays).

:class:`CalibrationStep` drives the analyzer through an :class:`~game.camera.worker.AnalysisWorker`
and is told each new FrameResult (:meth:`CalibrationStep.observe`); the scene draws it."""

from __future__ import annotations

import logging

log = logging.getLogger(__name__)

CALIBRATION_FRAMES = 30  # good frames of a calm face (about a second)


class CalibrationStep:
    """``done`` once the calm face is collected (or skipped, or when ``enabled`` is False)."""

    def __init__(self, app, worker, mode: str, *, enabled: bool = True,
                 frames: int = CALIBRATION_FRAMES) -> None:  # fmt: skip
        self.app = app
        self.worker = worker
        self.mode = mode
        self.frames = frames
        self.done = not enabled
        self.skipped = False
        if enabled:
            worker.control(lambda a: a.start_calibration(frames))

    def progress(self, result) -> float:
        """0..1: how much of the calm face is collected."""
        if self.done:
            return 1.0
        return 0.0 if result is None else float(result.calibration or 0.0)

    def observe(self, result) -> bool:
        """A new FrameResult; True on the one that completes the step."""
        if self.done or result is None:
            return False
        if result.calibration is None and result.gate.value == "ok":
            self.done = True
            self.app.event_log.record("calibrated", mode=self.mode, frames=self.frames)
            self.app.sounds.play("soft")
            return True
        return False

    def skip(self) -> None:
        """Play without a calm face: the prior neutral stays."""

        def stop(a):
            a._calibration = None

        self.worker.control(stop)
        self.done = True
        self.skipped = True
        self.app.event_log.record("calibration_skipped", mode=self.mode)
