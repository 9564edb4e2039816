"""Known answers for the user-model maths: heatmap decode, custom layouts, anchor decode, NMS,
the box convention, the classifier blend, and the live classifier's schedule (no model files)."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.blend import BlendedScore, blend, nearest_emotion
from analysis.detectors import BoxConvention, decode_boxes, decode_points, nms, priors
from analysis.faces import FaceTracker
from analysis.heatmaps import HeatmapDecode, decode
from analysis.layouts import (
    SEMANTIC_INDEX,
    custom_layout,
    point_confidence,
    register_layout,
    semantic_points,
)
from analysis.pipeline import Analyzer, Gate, GateLimits
from analysis.scoring import compare
from engine.character import SEMANTIC_POINTS

OSF_IBUG68 = list(range(48)) + [58, 48, 49, 50, 51, 52, 62, 53, 54, 55, 56, 57,
                                58, 59, 60, 61, 62, 63, 64, 65]  # fmt: skip


def test_heatmap_decode_with_logit_offsets_in_grid_spans():
    n, g = 3, 28
    out = np.full((1, 3 * n, g, g), 0.5, np.float32)  # offset 0.5 -> logit 0
    cells = [(4, 7), (20, 3), (27, 27)]  # (row, column)
    for k, (r, c) in enumerate(cells):
        out[0, k, r, c] = 0.9 - 0.1 * k
    p = 1.0 / (1.0 + np.exp(-16 * 0.01))  # logit(p) / 16 = 0.01
    out[0, n + 0, 4, 7] = p  # y offset of point 0
    out[0, 2 * n + 1, 20, 3] = 1.0 - p  # x offset of point 1: -0.01
    spec = HeatmapDecode(n, (g, g), "CHW", 0, 2 * n, n, "logit", 1 / 16, "span", (223, 223))
    pts, conf = decode(out, spec)
    np.testing.assert_allclose(conf, [0.9, 0.8, 0.7], atol=1e-6)
    want = 223 * np.array([[7 / 27, 4 / 27 + 0.01], [3 / 27 - 0.01, 20 / 27], [1.0, 1.0]])
    np.testing.assert_allclose(pts, want, atol=1e-4)


def test_heatmap_decode_hwc_cells_without_offsets():
    out = np.zeros((8, 4, 2))  # H=8, W=4, 2 points, channels last
    out[5, 1, 0] = 1.0
    out[0, 3, 1] = 0.4
    spec = HeatmapDecode(2, (4, 8), "HWC", grid_mapping="cells", resolution=(64, 128))
    pts, conf = decode(out, spec)
    np.testing.assert_allclose(pts, [[1.5 / 4 * 64, 5.5 / 8 * 128], [3.5 / 4 * 64, 0.5 / 8 * 128]])
    np.testing.assert_allclose(conf, [1.0, 0.4])
    with pytest.raises(ValueError, match="expected"):
        decode(np.zeros((2, 8, 8)), spec)


def test_an_ibug68_index_map_gives_the_same_semantic_points_as_ibug68():
    rng = np.random.default_rng(2)
    ibug = rng.uniform(0, 100, (68, 2))
    # the 66-point layout built from the 68: the inner mouth corners are the outer ones there
    ibug[60], ibug[64] = ibug[48], ibug[54]
    pts66 = np.empty((66, 2))
    for k, i in enumerate(OSF_IBUG68):
        pts66[i] = ibug[k]
    lay = register_layout(custom_layout("test_osf66", 66, OSF_IBUG68))
    assert lay.complete and lay.count == 66
    np.testing.assert_allclose(semantic_points(pts66, "test_osf66"),
                               semantic_points(ibug, "ibug68"))  # fmt: skip
    assert register_layout(custom_layout("test_osf66", 66, OSF_IBUG68)) is lay  # same map: fine
    with pytest.raises(ValueError, match="already used"):
        register_layout(custom_layout("test_osf66", 66, list(reversed(OSF_IBUG68[:66])) + [0, 1]))
    with pytest.raises(ValueError, match="already used"):
        register_layout(custom_layout("ibug68", 68, list(reversed(range(68)))))


def test_a_five_point_layout_covers_only_its_points_and_bad_maps_are_named():
    lay = custom_layout("test_five", 5, semantic={"eye_outer_R": 0, "eye_inner_R": 0,
                                                  "eye_outer_L": 1, "nose_tip": 2,
                                                  "mouth_corner_R": 3, "mouth_corner_L": 4})  # fmt: skip
    register_layout(lay)
    assert not lay.complete and int(lay.covered.sum()) == 6
    pts = semantic_points(np.arange(10.0).reshape(5, 2), "test_five")
    np.testing.assert_allclose(pts[SEMANTIC_INDEX["nose_tip"]], [4, 5])
    assert np.isnan(pts[SEMANTIC_INDEX["chin"]]).all()
    conf = point_confidence(np.array([0.9, 0.8, 0.7, 0.6, 0.5]), "test_five")
    assert conf[SEMANTIC_INDEX["mouth_corner_L"]] == 0.5 and np.isnan(conf[SEMANTIC_INDEX["chin"]])
    with pytest.raises(ValueError, match="index 7 is outside 0..4"):
        custom_layout("bad", 5, semantic={"chin": 7})
    with pytest.raises(ValueError, match="unknown semantic point 'nose'"):
        custom_layout("bad", 5, semantic={"nose": 1})
    with pytest.raises(ValueError, match="must list 68 entries, found 3"):
        custom_layout("bad", 5, ibug68=[0, 1, 2])


def test_retinaface_priors_and_the_box_and_point_decode():
    p = priors(640, 640, (8, 16, 32), ((16, 32), (64, 128), (256, 512)))
    assert p.shape == (16800, 4)
    np.testing.assert_allclose(p[0], [4 / 640, 4 / 640, 16 / 640, 16 / 640])
    np.testing.assert_allclose(p[1], [4 / 640, 4 / 640, 32 / 640, 32 / 640])
    np.testing.assert_allclose(p[2], [12 / 640, 4 / 640, 16 / 640, 16 / 640])
    np.testing.assert_allclose(p[12800], [8 / 640, 8 / 640, 64 / 640, 64 / 640])
    prior = np.array([[0.5, 0.5, 0.2, 0.1]])
    loc = np.array([[1.0, -2.0, np.log(2) / 0.2, 0.0]])
    box = decode_boxes(loc, prior, (0.1, 0.2))[0]
    # centre (0.5 + 0.1*0.2, 0.5 - 0.2*0.1) = (0.52, 0.48); size (0.4, 0.1)
    np.testing.assert_allclose(box, [0.32, 0.43, 0.72, 0.53], atol=1e-12)
    pts = decode_points(np.array([[1.0, 0.0, 0.0, -1.0]]), prior, (0.1, 0.2))
    np.testing.assert_allclose(pts[0], [[0.52, 0.5], [0.5, 0.49]])


def test_nms_keeps_the_best_of_overlapping_boxes():
    boxes = np.array([[0, 0, 10, 10], [1, 1, 11, 11], [20, 20, 30, 30], [0, 0, 10, 9.0]])
    scores = np.array([0.8, 0.9, 0.7, 0.6])
    assert nms(boxes, scores, 0.4).tolist() == [1, 2]
    assert nms(boxes, scores, 0.95).tolist() == [1, 0, 2, 3]


def test_the_box_convention_moves_and_scales_about_the_centre():
    conv = BoxConvention(shift=(0.1, -0.2), scale=(2.0, 0.5))
    out = conv.apply(np.array([[10.0, 20.0, 30.0, 60.0]]))  # 20 x 40, centre (20, 40)
    np.testing.assert_allclose(out, [[2.0, 22.0, 42.0, 42.0]])  # centre (22, 32), 40 x 20


def test_the_blend_changes_only_the_overall_where_the_target_is_an_emotion():
    rng = np.random.default_rng(1)
    face, target = rng.normal(0, 0.5, 12), rng.normal(0, 0.5, 12)
    geo = compare(face, target)
    out = blend(geo, "joy", {"joy": 0.9, "neutral": 0.1}, 0.4)
    assert isinstance(out, BlendedScore)
    assert out.overall == pytest.approx(0.6 * geo.overall + 0.4 * 90.0)
    assert out.areas == geo.areas and out.hint == geo.hint and out.geometry == geo.overall
    assert out.as_dict()["blend"] == {"geometry": round(geo.overall, 2), "emotion": "joy",
                                      "probability": 0.9, "weight": 0.4}  # fmt: skip
    assert blend(geo, None, {"joy": 0.9}, 0.4) is geo  # a pose that shows no clear emotion
    assert blend(geo, "fear", {"joy": 0.9}, 0.4) is geo  # the classifier has no such label
    presets = {"joy": np.full(12, 0.8), "neutral": np.zeros(12), "sadness": np.full(12, -0.8)}
    assert nearest_emotion(np.full(12, 0.75), presets) == "joy"
    assert nearest_emotion(np.full(12, 0.4), presets) is None  # between joy and neutral


class CountingClassifier:
    labels = ("happiness", "neutral")

    def __init__(self):
        self.calls = 0

    def classify(self, frame, box):
        self.calls += 1
        return {"happiness": 0.7, "neutral": 0.3}

    def emotion_probabilities(self, probs):
        return {"joy": probs["happiness"], "neutral": probs["neutral"]}


def test_the_live_classifier_runs_every_n_gate_accepted_frames(tracker, astronaut_bgr):
    from analysis.avatar import Target

    classifier = CountingClassifier()
    analyzer = Analyzer(tracker, classifier, mirrored=False, classify_every=5)
    analyzer.set_target(Target(np.zeros(12), "joy", emotion="joy"))
    results = [analyzer.process(astronaut_bgr, i / 30) for i in range(12)]
    assert all(r.gate is Gate.OK for r in results)
    assert classifier.calls == 3  # frames 0, 5 and 10
    assert all(r.emotions == {"happiness": 0.7, "neutral": 0.3} for r in results)
    s = results[-1].score
    assert s.overall == pytest.approx(0.6 * s.geometry + 0.4 * 70.0)  # DEFAULT_BLEND
    # a head pose the gate turns away: never classified
    strict = Analyzer(tracker, CountingClassifier(), limits=GateLimits(0.01, 0.01, 0.01))
    result = strict.process(astronaut_bgr, 0.0)
    assert result.gate is Gate.LOOK_AT_CAMERA and strict.classifier.calls == 0
    assert result.emotions is None


class LowConfidence:
    """A landmarker that returns dlib's points but says it is unsure of them."""

    def __init__(self, inner, confidence):
        self.inner, self.layout, self.min_confidence = inner, inner.layout, 0.6
        self.confidence = confidence

    def landmarks(self, frame, grey, box):
        self.last_confidence = np.full(68, self.confidence)
        return self.inner.landmarks(frame, grey, box)


@pytest.mark.parametrize(("confidence", "gate"), [(0.3, Gate.UNCLEAR), (0.9, Gate.OK)])
def test_low_point_confidence_gives_no_score(tracker, astronaut_bgr, confidence, gate):
    from analysis.avatar import Target

    unsure = FaceTracker(tracker.detector, LowConfidence(tracker.landmarker, confidence))
    analyzer = Analyzer(unsure, smoothing=False, target=Target(np.zeros(12), "neutral"))
    result = analyzer.process(astronaut_bgr, 0.0)
    assert result.gate is gate and (result.score is None) == (gate is Gate.UNCLEAR)
    assert result.face.point_confidence.shape == (68,)


def test_semantic_points_order_is_unchanged():
    assert len(SEMANTIC_POINTS) == 23
