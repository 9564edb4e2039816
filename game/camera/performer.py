"""What "Become the character" does with each analysed camera frame, outside the scene.

:class:`Performer` turns the newest FrameResult into the avatar's pose: the frame's human
descriptor (``FrameResult.descriptor``, One Euro smoothed by the analysis pipeline, as in
Mirror) → :class:`analysis.performance.Performance` (the fitted placement's blend of preset
poses, canvas curves, read back on the character so the pose reads as what ``match`` reads
when the performance has a reading check) → ``engine.solve``. Its neutral is the fitted model's: the human neutral
until the calm-face step gives the child's own (``calibrate``: the step's median descriptor,
counted fully as a webcam calibration of this session is, as in analysis.pipeline). When the
face is lost it eases the pose back to neutral in pose space (the same blend the timeline uses).

:class:`Recorder` keeps one pose per frame for up to ``MAX_S`` seconds and reduces the take to
a few editable keys (``engine.keyreduce``)."""

from __future__ import annotations

import logging
import math

import numpy as np

from analysis.performance import Performance, face_descriptor
from engine.keyreduce import performance_timeline
from engine.solve import solve
from engine.timeline import Timeline, blend

log = logging.getLogger(__name__)

EASE_S = 0.25  # time constant of the ease back to neutral when the face is lost
REGAIN_S = 0.12  # time constant of the ease towards the face when it comes back
CALIBRATION_WEIGHT = 1.0  # a webcam calibration is this session's own calm face (pipeline)


class Performer:
    """The live pose of the avatar. ``observe(result)`` with each new FrameResult,
    ``update(dt)`` every game tick; ``pose`` and ``joints`` are what to show."""

    def __init__(self, performance: Performance, mirrored: bool = True) -> None:
        self.performance = performance
        self.rig = performance.rig
        self.mirrored = mirrored
        self.neutral: np.ndarray | None = None  # the child's calm descriptor (None: fitted)
        self.neutral_source = "prior"
        self.rest = performance.neutral_pose()
        self.pose = self.rest
        self.target = self.rest
        self.face_seen = False  # a face drives the avatar now
        self.frames = 0  # face frames used
        self.pull = 0.0  # how far the reading check pulled the last face's pose (Solved.pull)
        self._regain = 0.0
        self._joints = None
        self._joints_of = None

    # --- calibration --------------------------------------------------------------------
    def calibrate(self, neutral) -> bool:
        """The calm-face step's result (an ``analysis.features.Neutral``, or None when it was
        skipped): its descriptor becomes the neutral (True), or the fitted one stays (False)."""
        d = getattr(neutral, "descriptor", None)
        if d is None or getattr(neutral, "source", "prior") == "prior":
            self.neutral, self.neutral_source = None, "prior"
            return False
        self.neutral, self.neutral_source = np.asarray(d, np.float64), "calibrated"
        return True

    # --- frames ------------------------------------------------------------------------------
    @staticmethod
    def _descriptor(result):
        if result is None or result.gate.value != "ok" or result.points is None:
            return None
        d = getattr(result, "descriptor", None)
        if d is not None:
            return np.asarray(d, np.float64)
        try:
            return face_descriptor(result.points)
        except ValueError:  # a degenerate shape (both eyes on one point)
            return None

    def observe(self, result) -> None:
        """A new analysed frame: a face (gate ok) drives the pose; anything else lets it go."""
        d = self._descriptor(result)
        if d is None or not np.all(np.isfinite(d)):
            if self.face_seen:
                log.debug("face lost: easing back to neutral")
            self.face_seen = False
            self.target = self.rest
            return
        if not self.face_seen:
            self._regain = 3 * REGAIN_S
        self.face_seen = True
        self.frames += 1
        weight = CALIBRATION_WEIGHT if self.neutral is not None else None
        solved = self.performance.solved(d, self.neutral, weight, self.mirrored)
        self.target = solved.pose
        self.pull = solved.pull
        if self._regain <= 0:
            self.pose = self.target
            # solved already (the reading check solves every pose it shows)
            self._joints, self._joints_of = solved.joints, solved.pose

    def lose(self) -> None:
        """The camera went away (no frames at all): ease back to neutral."""
        self.observe(None)

    def update(self, dt: float) -> None:
        """Ease towards the target: back to neutral without a face, towards the face for a
        moment after it comes back (no jump); otherwise the pose is the face's."""
        if self.pose is self.target:
            return
        if self.face_seen and self._regain <= 0:
            self.pose = self.target
            return
        tau = REGAIN_S if self.face_seen else EASE_S
        self._regain = max(0.0, self._regain - dt)
        w = 1.0 - math.exp(-max(dt, 0.0) / tau)
        self.pose = blend(self.rig, self.pose, self.target, w)
        if not self.face_seen and self.pose_distance(self.pose, self.rest) < 5e-3:
            self.pose = self.rest

    @staticmethod
    def pose_distance(a, b) -> float:
        """The largest edit-point difference between two poses of the same curves."""
        worst = 0.0
        for region, c in a.curves.items():
            o = b.curves.get(region)
            if o is None or o.points.shape != c.points.shape:
                return math.inf
            worst = max(worst, float(np.max(np.abs(c.points - o.points))))
        return worst

    @property
    def at_rest(self) -> bool:
        return self.pose is self.rest

    @property
    def joints(self) -> np.ndarray:
        """The solved joints of the current pose (one solve per new pose)."""
        if self._joints_of is not self.pose:
            self._joints = solve(self.rig, self.pose)
            self._joints_of = self.pose
        return self._joints


MAX_S = 20.0  # the longest take
SAMPLE_HZ = 30.0  # poses kept per second while recording


class Recorder:
    """``start(t)``, then ``add(t, pose)`` every tick; ``running`` until ``stop()`` or MAX_S."""

    def __init__(self, max_s: float = MAX_S, sample_hz: float = SAMPLE_HZ) -> None:
        self.max_s = max_s
        self.period = 1.0 / sample_hz
        self.times: list[float] = []
        self.poses: list = []
        self.started: float | None = None

    @property
    def running(self) -> bool:
        return self.started is not None

    def start(self, t: float) -> None:
        self.times, self.poses, self.started = [], [], float(t)

    def elapsed(self, t: float) -> float:
        return 0.0 if self.started is None else max(0.0, t - self.started)

    def add(self, t: float, pose) -> bool:
        """Keep ``pose`` at time ``t`` (at most SAMPLE_HZ a second); False once the take is
        full (the caller then stops)."""
        if self.started is None:
            return False
        if self.elapsed(t) >= self.max_s:
            return False
        if not self.times or t - self.times[-1] >= self.period - 1e-9:
            self.times.append(float(t))
            self.poses.append(pose)
        return True

    def stop(self, max_keys: int | None = None) -> Timeline:
        """The take as a short timeline of editable keys (empty when nothing was kept)."""
        times, poses = self.times, self.poses
        self.started = None
        self.times, self.poses = [], []
        if len(poses) < 2:
            return Timeline()
        return performance_timeline(np.array(times), poses, max_keys=max_keys)
