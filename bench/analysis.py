"""Analysis benchmark: the whole live pipeline on a recorded 640x480 sequence, one thread.

The sequence is made from scikit-image's astronaut photo: her face crop moving on a smooth
path with small scale changes over a still background (300 frames, held in memory, so decoding
is excluded). Each frame goes through the same path as a webcam frame: FrameSource ->
detect-then-track (dlib) -> semantic points -> features -> gate -> Score against a target.

Figures: ``analysis.fps_640`` (frames per second), ``analysis.latency_ms_p95`` and
``analysis.latency_ms_median`` (per frame), ``analysis.full_detections`` (per 300 frames),
``analysis.detect_ms`` (one full-frame HOG detection, for reference)."""

from __future__ import annotations

import time

import cv2
import numpy as np

from bench import count


def recorded_sequence(frames: int = 300) -> list[np.ndarray]:
    from skimage import data

    photo = np.ascontiguousarray(data.astronaut()[:, :, ::-1])
    crop = photo[0:256, 150:406]
    background = cv2.resize(cv2.GaussianBlur(photo, (0, 0), 9), (640, 480))
    out = []
    for i in range(frames):
        t = i / 30.0
        scale = 1.0 + 0.08 * np.sin(2 * np.pi * t / 4.0)
        face = cv2.resize(crop, None, fx=scale, fy=scale, interpolation=cv2.INTER_LINEAR)
        h, w = face.shape[:2]
        x = int(200 + 90 * np.sin(2 * np.pi * t / 5.0) - w / 2 + 128)
        y = int(120 + 40 * np.sin(2 * np.pi * t / 3.0) - h / 2 + 128)
        frame = background.copy()
        frame[y : y + h, x : x + w] = face
        out.append(frame)
    return out


def _target():
    from analysis.avatar import AvatarFeatures, Target
    from analysis.features import FEATURES

    try:
        import content

        character = content.load_character("boy")
        return AvatarFeatures(character).target(content.load_preset("joy"), "joy")
    except Exception:  # content not available: a neutral target exercises the same code
        return Target(np.zeros(len(FEATURES)), "neutral")


def run() -> dict[str, float]:
    from analysis.frames import ArraySource
    from analysis.pipeline import Analyzer

    cv2.setNumThreads(1)
    frames = recorded_sequence(count(300, 12))
    analyzer = Analyzer(mirrored=True)
    analyzer.set_target(_target())
    # warm up (model load, first allocations) on a copy of the first frames
    for i, frame in enumerate(frames[:5]):
        analyzer.process(frame, i / 30)
    analyzer.reset()
    start_detections = analyzer.tracker.full_detections
    source = ArraySource(frames)
    times, scored = [], 0
    t_all = time.perf_counter()
    i = 0
    while (frame := source.read()) is not None:
        t0 = time.perf_counter()
        result = analyzer.process(frame, i / 30)
        times.append((time.perf_counter() - t0) * 1000.0)
        scored += result.score is not None
        i += 1
    total = time.perf_counter() - t_all
    grey = cv2.cvtColor(frames[0], cv2.COLOR_BGR2GRAY)
    t0 = time.perf_counter()
    for _ in range(5):
        analyzer.tracker.detector.detect(grey)
    detect_ms = (time.perf_counter() - t0) * 200.0
    return {
        "analysis.fps_640": round(len(frames) / total, 1),
        "analysis.latency_ms_p95": round(float(np.percentile(times, 95)), 2),
        "analysis.latency_ms_median": round(float(np.median(times)), 2),
        "analysis.full_detections": float(analyzer.tracker.full_detections - start_detections),
        "analysis.scored_fraction": round(scored / len(frames), 3),
        "analysis.detect_ms": round(detect_ms, 2),
    }


if __name__ == "__main__":  # pragma: no cover
    import json

    print(json.dumps(run(), indent=2))
