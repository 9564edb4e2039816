"""The real dlib model on a real photo, and detect-then-track on recorded sequences."""

import numpy as np
import pytest

from analysis.faces import FaceTracker, iou, pick_face
from analysis.features import FEATURE_INDEX, HUMAN_NEUTRAL, Neutral
from analysis.pipeline import Analyzer, Gate, GateLimits, analyze_image
from tests.analysis.conftest import moving_sequence, paste

F = FEATURE_INDEX


def test_dlib_finds_the_astronauts_face_with_68_points_inside_it(tracker, astronaut_bgr):
    faces = tracker.detect_all(astronaut_bgr)
    assert len(faces) == 1
    face = faces[0]
    assert face.layout == "ibug68" and face.landmarks.shape == (68, 2)
    x0, y0, x1, y1 = face.box
    assert 150 < x0 < x1 < 300 and 60 < y0 < y1 < 200  # her face, not the flag or the suit
    margin = 0.15 * (x1 - x0)
    inside = (
        (face.landmarks[:, 0] > x0 - margin)
        & (face.landmarks[:, 0] < x1 + margin)
        & (face.landmarks[:, 1] > y0 - margin)
        & (face.landmarks[:, 1] < y1 + margin)
    )
    assert inside.all()


def test_the_astronaut_is_roughly_frontal_and_smiling(tracker, astronaut_bgr):
    result = analyze_image(astronaut_bgr, tracker)
    assert result.gate is Gate.OK
    assert abs(result.head_pose.yaw) < 15 and abs(result.head_pose.pitch) < 22
    assert abs(result.head_pose.roll) < 8
    # a broad smile: lip corners lifted well above the neutral prior, mouth wider
    for side in ("R", "L"):
        assert (
            result.raw[F[f"lip_corner_lift_{side}"]] > HUMAN_NEUTRAL[F[f"lip_corner_lift_{side}"]]
        )
        assert result.relative[F[f"lip_corner_lift_{side}"]] > 0.8
    assert result.relative[F["mouth_width"]] > 0.3
    assert result.score is None  # no target set


def test_tracking_follows_a_moving_face_without_re_detecting(tracker, astronaut_bgr):
    frames, offsets, _ = moving_sequence(astronaut_bgr, steps=16, dx=8, dy=4)
    start = tracker.full_detections
    boxes = []
    for f in frames:
        face = tracker.update(f)
        assert face is not None
        boxes.append(face.box)
    assert tracker.full_detections - start == 1  # detect once, then track

    def centre(b):
        return 0.5 * (b[:2] + b[2:])

    first = centre(boxes[0]) - offsets[0]
    for box, offset in zip(boxes, offsets, strict=True):
        assert np.abs(centre(box) - offset - first).max() < 6, "the box must move with the face"
        assert abs((box[2] - box[0]) / (boxes[0][2] - boxes[0][0]) - 1) < 0.15
    # centre moved by the sequence's total shift
    c0 = 0.5 * (boxes[0][:2] + boxes[0][2:])
    c1 = 0.5 * (boxes[-1][:2] + boxes[-1][2:])
    np.testing.assert_allclose(c1 - c0, np.subtract(offsets[-1], offsets[0]), atol=6)


def test_losing_and_re_finding_the_face(tracker, astronaut_bgr):
    frames, _, background = moving_sequence(astronaut_bgr, steps=4)
    analyzer = Analyzer(tracker, smoothing=True)
    analyzer.set_target(analyzer_target())
    results = [analyzer.process(f, i / 30) for i, f in enumerate(frames)]
    assert all(r.gate is Gate.OK and r.score is not None for r in results)
    gone = [analyzer.process(background, (4 + i) / 30) for i in range(tracker.verify_every + 1)]
    assert gone[-1].gate is Gate.NO_FACE and gone[-1].score is None and gone[-1].face is None
    assert not tracker.tracking
    back = analyzer.process(frames[0], 1.0)
    assert back.gate is Gate.OK and back.face.detected and back.score is not None


def analyzer_target():
    from analysis.avatar import Target

    return Target(np.zeros(len(F)), "neutral")


def test_no_face_at_all_gives_no_score_and_no_crash(tracker):
    analyzer = Analyzer(tracker)
    analyzer.set_target(analyzer_target())
    for i, frame in enumerate(
        [np.zeros((480, 640, 3), np.uint8), np.full((480, 640, 3), 255, np.uint8),
         np.random.default_rng(3).integers(0, 255, (240, 320, 3), dtype=np.uint8),
         np.zeros((8, 8, 3), np.uint8)]
    ):  # fmt: skip
        r = analyzer.process(frame, i / 30)
        assert r.gate is Gate.NO_FACE and r.score is None and r.relative is None
        assert r.as_dict() == {"gate": "no face", "t": round(i / 30, 4)}


def test_a_turned_head_is_look_at_the_camera_not_a_low_score(tracker, astronaut_bgr):
    strict = Analyzer(tracker, smoothing=False, limits=GateLimits(pitch=5.0))
    strict.set_target(analyzer_target())
    r = strict.process(astronaut_bgr, 0.0)
    assert r.gate is Gate.LOOK_AT_CAMERA
    assert r.score is None and r.face is not None and r.raw is not None


def test_calibration_makes_the_calm_face_the_neutral(tracker, astronaut_bgr):
    analyzer = Analyzer(tracker, smoothing=False)
    analyzer.start_calibration(frames=3)
    progress = [analyzer.process(astronaut_bgr, i / 30).calibration for i in range(3)]
    assert progress[:2] == [pytest.approx(1 / 3), pytest.approx(2 / 3)]
    assert not analyzer.calibrating and analyzer.neutral.source == "calibrated"
    r = analyzer.process(astronaut_bgr, 0.2)
    # her smile is now her neutral: the lip corners read ~0
    assert abs(r.relative[F["lip_corner_lift_R"]]) < 0.1
    assert isinstance(analyzer.neutral, Neutral)


def test_the_largest_most_central_face_is_followed(tracker, astronaut_bgr):
    import cv2

    crop = astronaut_bgr[0:256, 150:406]
    big = cv2.resize(crop, None, fx=1.5, fy=1.5)
    canvas = np.full((480, 900, 3), 120, np.uint8)
    canvas = paste(canvas, crop, 20, 100)
    canvas = paste(canvas, big, 450, 40)
    face = FaceTracker(tracker.detector, tracker.landmarker).update(canvas)
    assert face is not None and face.box[0] > 450
    boxes = np.array([[0, 0, 100, 100], [270, 190, 370, 290], [500, 0, 610, 110]], float)
    assert pick_face(boxes, 640, 480) == 1  # same size: the central one
    boxes[0] = [0, 0, 200, 200]
    assert pick_face(boxes, 640, 480) == 0  # much larger wins
    # ...unless the detector is barely sure of it (a pattern on a shirt)
    assert pick_face(boxes, 640, 480, scores=np.array([0.05, 1.4, 1.2])) == 1
    assert iou(boxes[1], boxes[1]) == 1.0 and iou(boxes[1], boxes[2]) == 0.0


def test_a_webcam_stand_in_through_the_live_pipeline(tracker, astronaut_bgr):
    """A fake capture device delivering the recorded sequence, read on the webcam's thread and
    polled by the Analyzer like the game does."""
    import time

    from analysis.frames import SourceState, WebcamSource

    frames, _, _ = moving_sequence(astronaut_bgr, steps=10)

    class Capture:
        def __init__(self, device):
            self.i = 0

        def isOpened(self):
            return True

        def set(self, prop, value):
            return True

        def read(self):
            time.sleep(0.01)
            self.i += 1
            return True, frames[self.i % len(frames)]

        def release(self):
            pass

    camera = WebcamSource(0, capture_factory=Capture)
    analyzer = Analyzer(tracker, mirrored=True)
    analyzer.set_target(analyzer_target())
    results = []
    try:
        end = time.monotonic() + 5.0
        while len(results) < 5 and time.monotonic() < end:
            r = analyzer.poll(camera, time.monotonic())
            if r is not None:
                results.append(r)
            else:
                time.sleep(0.002)
        assert camera.state is SourceState.OK
    finally:
        camera.close()
    assert len(results) == 5
    assert all(r.gate is Gate.OK and r.score is not None for r in results)
    assert 0 <= results[-1].score.overall <= 100


def test_float_and_grey_frames_are_accepted_and_weak_detections_lose(tracker, astronaut_bgr):
    grey = astronaut_bgr.mean(axis=2) / 255.0  # float in [0, 1]
    # in this grey version dlib also fires weakly (score ~0.06) on the patch of her suit,
    # a larger box than her face: the confident face must still be the one followed
    faces = tracker.detect_all(grey)
    assert len(faces) == 2 and faces[0].confidence > 1.0 > 0.5 > faces[1].confidence
    result = analyze_image(grey, tracker)
    assert result.gate is Gate.OK
    np.testing.assert_allclose(result.face.box, faces[0].box)
    assert result.face.box[1] < 150  # her face, not the suit
