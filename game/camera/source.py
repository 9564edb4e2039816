"""Which camera a camera mode opens, and the face analysis it runs on it.

``open_camera(app)`` never raises (a missing camera is a state of the source);
``shared_tracker()`` loads dlib's 68-point model once per process (seconds: call it off the
main thread), or the user's ONNX models of ``$BUILDAFACE_MODELS``; ``make_analyzer()`` builds
an Analyzer on it (with the user's classifier, if any)."""

from __future__ import annotations

import logging
import os
import threading

log = logging.getLogger(__name__)

ENV_CAMERA = "BUILDAFACE_CAMERA"  # a camera index, or a video / image / folder standing in
ENV_MODELS = "BUILDAFACE_MODELS"  # user ONNX models (os.pathsep-separated), docs/analysis.md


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


def camera_threaded(app) -> bool:
    """Whether camera modes analyse on a thread (``app.state["camera_threaded"] = False`` in
    tests: frames are then pumped with the game time)."""
    return bool(app.state.get("camera_threaded", True))


_TRACKER_LOCK = threading.Lock()
_TRACKER: list = []
_MODELS: list = []


def user_models():
    """The user ONNX models named by ``$BUILDAFACE_MODELS`` (landmarks, classifier, detector),
    loaded once per process; a refused one is logged once and the built-in dlib path stays."""
    with _TRACKER_LOCK:
        if not _MODELS:
            from analysis.onnx_models import UserModels, load_user_models

            paths = [p for p in os.environ.get(ENV_MODELS, "").split(os.pathsep) if p.strip()]
            models = load_user_models(paths) if paths else UserModels()
            for r in models.reports:
                if r.status == "refused" or r.message:
                    log.warning("%s: %s", ENV_MODELS, r.message)
            _MODELS.append(models)
        return _MODELS[0]


def shared_tracker():
    """The dlib detect-then-track FaceTracker, made once per process (loading the 68-point
    model takes seconds: call this off the main thread). Raises the analysis layer's
    MissingDependency (a RuntimeError) when dlib or its model is not installed."""
    user_models()
    with _TRACKER_LOCK:
        if not _TRACKER:
            from analysis.faces import FaceTracker

            models = _MODELS[0] if _MODELS else None
            _TRACKER.append(FaceTracker(getattr(models, "detector", None),
                                        getattr(models, "landmarker", None)))  # fmt: skip
        tracker = _TRACKER[0]
    tracker.reset()
    return tracker


def make_analyzer(mirrored: bool = True):
    """An Analyzer on the shared tracker (see :func:`shared_tracker`)."""
    from analysis.pipeline import Analyzer

    classifier = user_models().classifier
    return Analyzer(tracker=shared_tracker(), classifier=classifier, mirrored=mirrored)
