"""The analysis layer (DESIGN §5): frame sources, face detection and landmarks, features,
neutral calibration, head pose, smoothing, scores and hints. See docs/analysis.md.

Import the submodules (``analysis.pipeline``, ``analysis.frames``...) or the names below;
dlib and onnxruntime are only imported when a detector or a model is created."""

from analysis.avatar import AvatarFeatures, Target
from analysis.faces import DlibDetector, DlibLandmarker, Face, FaceTracker
from analysis.features import FEATURES, Calibration, Neutral, raw_features
from analysis.frames import (
    ArraySource,
    FolderSource,
    FrameSource,
    SourceState,
    StillSource,
    VideoSource,
    WebcamSource,
    mirror_frame,
    mirror_points,
    open_source,
)
from analysis.headpose import HeadPose, head_pose
from analysis.pipeline import Analyzer, FrameResult, Gate, GateLimits, analyze_image
from analysis.scoring import Hint, HoldTimer, Score, compare

__all__ = [
    "FEATURES",
    "Analyzer",
    "ArraySource",
    "AvatarFeatures",
    "Calibration",
    "DlibDetector",
    "DlibLandmarker",
    "Face",
    "FaceTracker",
    "FolderSource",
    "FrameResult",
    "FrameSource",
    "Gate",
    "GateLimits",
    "HeadPose",
    "Hint",
    "HoldTimer",
    "Neutral",
    "Score",
    "SourceState",
    "StillSource",
    "Target",
    "VideoSource",
    "WebcamSource",
    "analyze_image",
    "compare",
    "head_pose",
    "mirror_frame",
    "mirror_points",
    "open_source",
    "raw_features",
]
