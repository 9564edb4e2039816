"""The game's camera modes run the user's ONNX models named by $BUILDAFACE_MODELS."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from game.camera import source


@pytest.fixture
def fresh(monkeypatch):
    monkeypatch.setattr(source, "_TRACKER", [])
    monkeypatch.setattr(source, "_MODELS", [])
    return monkeypatch


def test_a_refused_model_is_logged_once_and_dlib_stays(fresh, tmp_path, caplog):
    bad = tmp_path / "broken.onnx"
    bad.write_bytes(b"not a model")
    fresh.setenv(source.ENV_MODELS, str(bad))
    with caplog.at_level(logging.WARNING, logger="game.camera.source"):
        tracker = source.shared_tracker()
        analyzer = source.make_analyzer()
    assert tracker.landmarker.layout == "ibug68" and analyzer.classifier is None
    assert caplog.text.count("not a readable ONNX model") == 1


def test_the_users_models_drive_the_live_analyzer(fresh, tmp_path):
    import os

    from bench.user_models import MODEL_FILES, install, models_dir

    if not all((models_dir() / f).is_file() for f in MODEL_FILES.values()):
        pytest.skip(f"the real models ({models_dir()}) are absent")
    paths = [install(k, tmp_path) for k in ("openseeface", "fer", "retinaface")]
    fresh.setenv(source.ENV_MODELS, os.pathsep.join(map(str, paths)))
    analyzer = source.make_analyzer(mirrored=True)
    tracker = analyzer.tracker
    assert tracker.landmarker.layout == "openseeface66"
    assert tracker.detector.wants_colour and analyzer.classifier is not None
    from skimage import data

    frame = np.ascontiguousarray(data.astronaut()[:, :, ::-1])
    results = [analyzer.process(frame, i / 30) for i in range(6)]
    assert results[-1].gate.value == "ok" and results[-1].emotions["happiness"] > 0.9
    assert analyzer.classifications == 2  # frames 0 and 5 (every 5 gate-accepted frames)
