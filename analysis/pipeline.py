"""The live analysis pipeline: frame -> face -> semantic points -> features -> gate -> Score.

``Analyzer`` is what the game holds during a webcam session::

    analyzer = Analyzer(mirrored=True)              # dlib detect-then-track by default
    analyzer.set_target(avatar.target(pose))        # what the child should copy
    analyzer.start_calibration()                    # "make a calm face" (optional)
    result = analyzer.poll(source, t)               # None when the camera has no new frame
    result.gate        # Gate.NO_FACE / Gate.LOOK_AT_CAMERA / Gate.OK
    result.score       # a Score (only when gate is OK and a target is set)

Time ``t`` (seconds) is passed in; the analyzer never reads a clock."""

from __future__ import annotations

import enum
import logging
from dataclasses import dataclass

import cv2
import numpy as np

from analysis.avatar import Target
from analysis.blend import DEFAULT_BLEND, blend
from analysis.faces import Face, FaceTracker
from analysis.features import FEATURES, Calibration, Neutral, as_dict
from analysis.filters import OneEuroFilter
from analysis.fitted import descriptor
from analysis.frames import as_bgr
from analysis.headpose import HeadPose, head_pose
from analysis.layouts import point_confidence
from analysis.scoring import Score, compare

log = logging.getLogger(__name__)


class Gate(enum.Enum):
    NO_FACE = "no face"
    LOOK_AT_CAMERA = "look at the camera"
    UNCLEAR = "unclear face"  # a landmark model is unsure of its points: no score, not a wrong one
    OK = "ok"

    @property
    def message(self) -> str:
        return {
            Gate.NO_FACE: "I can't see your face yet. Come in front of the camera!",
            Gate.LOOK_AT_CAMERA: "Look at the camera",
            Gate.UNCLEAR: "I can't see your face clearly. Come closer to the light!",
            Gate.OK: "",
        }[self]


@dataclass(frozen=True)
class GateLimits:
    """Head pose limits (degrees) beyond which a frame is not scored."""

    yaw: float = 25.0
    pitch: float = 25.0
    roll: float = 30.0

    def allows(self, pose: HeadPose) -> bool:
        vals = (pose.yaw, pose.pitch, pose.roll)
        if not all(np.isfinite(vals)):
            return False
        return (
            abs(pose.yaw) <= self.yaw
            and abs(pose.pitch) <= self.pitch
            and abs(pose.roll) <= self.roll
        )


@dataclass(frozen=True, eq=False)
class FrameResult:
    """What one frame gave. ``raw`` and ``relative`` are features (F,) in FEATURES order (after
    smoothing), None without a face; ``emotions`` only with a classifier; ``score`` only when the
    gate is OK and a target is set; ``calibration`` the progress 0..1 while calibrating."""

    gate: Gate
    t: float
    face: Face | None = None
    head_pose: HeadPose | None = None
    raw: np.ndarray | None = None
    relative: np.ndarray | None = None
    emotions: dict[str, float] | None = None
    score: Score | None = None
    calibration: float | None = None
    descriptor: np.ndarray | None = None  # the human descriptor (D,) (analysis.fitted)
    # the fitted placement's own posterior over the preset emotions (analysis.fitted), or None
    posterior: dict[str, float] | None = None

    @property
    def landmarks(self) -> np.ndarray | None:
        return None if self.face is None else self.face.landmarks

    @property
    def points(self) -> np.ndarray | None:
        return None if self.face is None else self.face.points

    def as_dict(self) -> dict:
        out: dict = {"gate": self.gate.value, "t": round(self.t, 4)}
        if self.face is not None:
            out["face"] = {
                "box": [round(float(v), 1) for v in self.face.box],
                "layout": self.face.layout,
                "landmarks": np.round(self.face.landmarks, 1).tolist(),
            }
            if self.face.point_confidence is not None:
                out["face"]["point_confidence"] = np.round(self.face.point_confidence, 3).tolist()
        if self.head_pose is not None:
            out["head_pose"] = self.head_pose.as_dict()
        if self.raw is not None:
            out["features"] = as_dict(self.raw)
        if self.relative is not None:
            out["relative"] = as_dict(self.relative)
        if self.emotions is not None:
            out["emotions"] = {k: round(v, 4) for k, v in self.emotions.items()}
        if self.posterior is not None:
            out["posterior"] = {k: round(v, 4) for k, v in self.posterior.items()}
        if self.score is not None:
            out["score"] = self.score.as_dict()
        return out


class Analyzer:
    """Frames in, FrameResults out (see the module docstring).

    - ``tracker``: a FaceTracker (dlib by default; give it an OnnxLandmarker to swap models);
    - ``classifier``: an optional OnnxClassifier (emotion probabilities): it runs only on frames
      the gate accepts, at most every ``classify_every`` frames (the last probabilities are kept
      in between), and where the target shows an emotion its probability is blended into the
      overall score with weight ``blend_weight`` (the sidecar's ``blend``, else DEFAULT_BLEND);
    - ``neutral``: the subject's Neutral (prior by default; ``start_calibration`` replaces it);
    - ``mirrored``: how the preview is shown, which decides how sides are paired (scoring);
    - ``smoothing``: One Euro filtering of features and head pose over time (off for stills);
    - ``model``: the fitted scoring (analysis.fitted; the committed parameters by default):
      ``FrameResult.relative`` is the face *placed in the avatar's feature space* and scores
      use the fitted meter. ``model=False``: the unfitted features and ``compare``."""

    def __init__(
        self,
        tracker: FaceTracker | None = None,
        classifier=None,
        neutral: Neutral | None = None,
        mirrored: bool = True,
        smoothing: bool = True,
        limits: GateLimits | None = None,
        target: Target | None = None,
        min_cutoff: float = 1.5,
        beta: float = 2.0,
        fps_guess: float = 30.0,
        classify_every: int = 5,
        blend_weight: float | None = None,
        model=None,
    ):
        self.tracker = tracker or FaceTracker()
        self.classifier = classifier
        self.neutral = neutral or Neutral.prior()
        self.mirrored = mirrored
        self.smoothing = smoothing
        self.limits = limits or GateLimits()
        self.target = target
        self._feature_filter = OneEuroFilter(min_cutoff, beta)
        self._pose_filter = OneEuroFilter(min_cutoff, 0.05)
        self._calibration: Calibration | None = None
        self._frames = 0
        self._fps_guess = fps_guess
        self.classify_every = max(int(classify_every), 1)
        spec = getattr(classifier, "spec", None)
        sidecar = getattr(spec, "blend", None)
        self.blend_weight = float(
            blend_weight
            if blend_weight is not None
            else DEFAULT_BLEND
            if sidecar is None
            else sidecar
        )
        self._emotions: dict[str, float] | None = None
        self._since_classify = 0
        self.classifications = 0  # how many times the classifier ran (benchmarks, tests)
        self.model = _default_model() if model is None else (model or None)

    # --- settings -------------------------------------------------------------------------
    def set_target(self, target: Target | None) -> None:
        self.target = target

    def set_neutral(self, neutral: Neutral) -> None:
        self.neutral = neutral

    def start_calibration(self, frames: int = 30) -> None:
        """Collect ``frames`` good frames of a calm face; their median becomes the neutral."""
        self._calibration = Calibration(frames)

    @property
    def calibrating(self) -> bool:
        return self._calibration is not None

    def reset(self) -> None:
        self._emotions = None
        self.tracker.reset()
        self._feature_filter.reset()
        self._pose_filter.reset()

    # --- frames ---------------------------------------------------------------------------
    def poll(self, source, t: float | None = None) -> FrameResult | None:
        """Read the source; None when it has no new frame (check ``source.state``)."""
        frame = source.read()
        return None if frame is None else self.process(frame, t)

    def process(self, frame: np.ndarray, t: float | None = None) -> FrameResult:
        """Analyze one BGR (H, W, 3) frame taken at time ``t`` seconds (grey, BGRA and float
        images are converted first)."""
        self._frames += 1
        t = float(self._frames / self._fps_guess if t is None else t)
        if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
            frame = as_bgr(frame)
        grey = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        return self._analyze(frame, grey, self.tracker.update(frame, grey), t)

    def process_still(self, frame: np.ndarray, t: float = 0.0) -> FrameResult:
        """Analyze one still photo: the face is found by the still-photo search (padded,
        scaled up, a finer pass: ``FaceTracker.find``), no tracking state is used."""
        self._frames += 1
        frame = as_bgr(frame)
        grey = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        return self._analyze(frame, grey, self.tracker.find(frame), float(t))

    def _analyze(self, frame, grey, face: Face | None, t: float) -> FrameResult:
        if face is None:
            self._feature_filter.reset()
            self._pose_filter.reset()
            self._emotions = None
            return FrameResult(Gate.NO_FACE, t, calibration=self._progress())
        if not self._clear(face):
            self._emotions = None
            return FrameResult(Gate.UNCLEAR, t, face, calibration=self._progress())
        h, w = grey.shape[:2]
        pose = head_pose(face.points, w, h)
        desc = descriptor(face.points, image=grey)
        if self.smoothing:
            desc = self._feature_filter(desc, t)
            if all(np.isfinite((pose.yaw, pose.pitch, pose.roll))):
                yaw, pitch, roll = self._pose_filter(np.array([pose.yaw, pose.pitch, pose.roll]), t)
                pose = HeadPose(float(yaw), float(pitch), float(roll))
        raw = desc[-len(FEATURES) :]  # the descriptor ends with the raw features
        if not self.limits.allows(pose):
            return FrameResult(Gate.LOOK_AT_CAMERA, t, face, pose, raw, None, None,
                               calibration=self._progress(), descriptor=desc)  # fmt: skip
        emotions = self._classify(frame, face)
        if self._calibration is not None:
            self._calibration.add(raw, desc)
            if self._calibration.done:
                self.neutral = self._calibration.result()
                log.info("neutral calibrated from %d frames", self._calibration.frames)
                self._calibration = None
        if self.model is not None:
            calibrated = self.neutral.source != "prior" and self.neutral.descriptor is not None
            # a webcam calibration is this session's own calm face: it counts fully
            weight = 1.0 if self.neutral.source == "calibrated" else None
            own = self.neutral.descriptor if calibrated else None
            relative = self.model.place_descriptor(desc, own, weight)
            posterior = self.model.emotions_descriptor(desc, own, weight)
        else:
            relative = self.neutral.relative(raw)
            posterior = None
        score = None
        if self.target is not None and self._calibration is None:
            if self.model is not None:
                score = self.model.score(relative, self.target.relative, self.mirrored,
                                         posterior, getattr(self.target, "emotion", None))  # fmt: skip
            else:
                score = compare(relative, self.target.relative, self.mirrored)
            if emotions is not None:
                score = blend(score, getattr(self.target, "emotion", None),
                              self._emotion_probabilities(emotions), self.blend_weight)  # fmt: skip
        return FrameResult(Gate.OK, t, face, pose, raw, relative, emotions, score, self._progress(),
                           desc, posterior)  # fmt: skip

    def _clear(self, face: Face) -> bool:
        """False when the layout lacks semantic points or a heatmap model's confidence is below
        its ``min_confidence`` (the median over the semantic points, each the least confident
        of its landmarks)."""
        if not np.all(np.isfinite(face.points)):
            return False
        least = getattr(self.tracker.landmarker, "min_confidence", None)
        if least is None or face.point_confidence is None:
            return True
        return bool(np.nanmedian(point_confidence(face.point_confidence, face.layout)) >= least)

    def _classify(self, frame: np.ndarray, face: Face) -> dict[str, float] | None:
        if self.classifier is None:
            return None
        if self._emotions is None or self._since_classify + 1 >= self.classify_every:
            self._emotions = self.classifier.classify(frame, face.box)
            self._since_classify = 0
            self.classifications += 1
        else:
            self._since_classify += 1
        return self._emotions

    def _emotion_probabilities(self, emotions: dict[str, float]) -> dict[str, float]:
        mapping = getattr(self.classifier, "emotion_probabilities", None)
        return mapping(emotions) if mapping is not None else emotions

    def _progress(self) -> float | None:
        return None if self._calibration is None else self._calibration.progress


def analyze_image(
    image: np.ndarray,
    tracker: FaceTracker | None = None,
    neutral: Neutral | None = None,
    classifier=None,
    target: Target | None = None,
    mirrored: bool = False,
) -> FrameResult:
    """One still photo (BGR (H, W, 3) uint8): no smoothing, no tracking state kept. The face
    is found with the still-photo search (padded, scaled up: ``FaceTracker.find``)."""
    analyzer = Analyzer(tracker, classifier, neutral, mirrored, smoothing=False, target=target)
    analyzer.tracker.reset()
    try:
        return analyzer.process_still(image)
    finally:
        analyzer.tracker.reset()


def _default_model():
    """The committed fitted scoring, or None (the unfitted features) when it cannot be read."""
    from analysis.fitted import load_model

    try:
        return load_model()
    except ValueError as exc:
        log.warning("fitted scoring unavailable, using the unfitted features: %s", exc)
        return None
