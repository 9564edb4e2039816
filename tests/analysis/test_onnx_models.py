"""Tiny ONNX models built here with onnx.helper, loaded through their sidecars."""

import json
import logging

import numpy as np
import pytest

from analysis.faces import FaceTracker
from analysis.features import raw_features
from analysis.layouts import LAYOUTS, SEMANTIC_INDEX, semantic_points
from analysis.onnx_models import (
    FERPLUS_LABELS,
    ModelError,
    OnnxClassifier,
    OnnxLandmarker,
    load_model,
    load_models,
    sidecar_path,
)
from analysis.pipeline import Analyzer, Gate, analyze_image
from engine.files import FileFormatError
from tests.analysis.conftest import synthetic_face

onnx = pytest.importorskip("onnx")
from onnx import TensorProto, helper  # noqa: E402


def mean_linear_model(path, input_name, input_shape, output_name, weight, bias):
    """out = mean(input) * weight + bias: a model with known weights. weight, bias (K,)."""
    k = len(weight)
    nodes = [
        helper.make_node("ReduceMean", [input_name], ["m"], axes=[1, 2, 3], keepdims=1),
        helper.make_node("Reshape", ["m", "shape"], ["m2"]),
        helper.make_node("MatMul", ["m2", "W"], ["z"]),
        helper.make_node("Add", ["z", "B"], [output_name]),
    ]
    inits = [
        helper.make_tensor("shape", TensorProto.INT64, [2], [1, 1]),
        helper.make_tensor("W", TensorProto.FLOAT, [1, k], np.asarray(weight, np.float32).tolist()),
        helper.make_tensor("B", TensorProto.FLOAT, [k], np.asarray(bias, np.float32).tolist()),
    ]
    graph = helper.make_graph(
        nodes,
        "tiny",
        [helper.make_tensor_value_info(input_name, TensorProto.FLOAT, input_shape)],
        [helper.make_tensor_value_info(output_name, TensorProto.FLOAT, [1, k])],
        inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, str(path))
    return path


def wflw_template() -> np.ndarray:
    """98 points in [0, 1] of the crop (y down); the semantic ones form the synthetic face."""
    pts = np.full((98, 2), 0.5)
    face = synthetic_face(mouth_open=0.2, smile_L=0.05)
    unit = np.stack([0.5 + 0.4 * face[:, 0], 0.25 - 0.4 * face[:, 1]], axis=1)
    for name, idx in LAYOUTS["wflw98"][1].items():
        for i in idx:
            pts[i] = unit[SEMANTIC_INDEX[name]]
    return pts


SHIFT_X = 0.1  # the landmark model moves every x by 0.1 of the crop per unit of normalized mean


@pytest.fixture
def landmark_model(tmp_path):
    template = wflw_template()
    weight = np.zeros((98, 2))
    weight[:, 0] = SHIFT_X
    path = mean_linear_model(
        tmp_path / "pfld98.onnx", "input", [1, 3, 112, 112], "landmarks",
        weight.reshape(-1), template.reshape(-1),
    )  # fmt: skip
    sidecar = {
        "schema": "buildaface.onnx-model/1",
        "role": "landmarks",
        "name": "tiny PFLD-style 98-point model",
        "input": {
            "name": "input",
            "layout": "NCHW",
            "colour": "rgb",
            "size": [112, 112],
            "scale": 1 / 255,
            "mean": [0.5, 0.5, 0.5],
            "std": [0.5, 0.5, 0.5],
            "crop": 1.0,
        },
        "output": {"name": "landmarks", "kind": "points", "space": "crop_unit", "layout": "wflw98"},
    }
    sidecar_path(path).write_text(json.dumps(sidecar))
    return path, sidecar, template


CLASS_W = np.array([0.0, 3.0, -1.0, -2.0, 0.5, 0.0, 1.0, -0.5])
CLASS_B = np.array([0.2, -1.0, 0.0, 0.5, 0.0, -0.3, 0.1, 0.0])


@pytest.fixture
def classifier_model(tmp_path):
    path = mean_linear_model(tmp_path / "ferplus.onnx", "Input3", [1, 1, 64, 64], "Plus692",
                             CLASS_W, CLASS_B)  # fmt: skip
    sidecar = {
        "schema": "buildaface.onnx-model/1",
        "role": "classifier",
        "input": {"name": "Input3", "layout": "NCHW", "colour": "grey", "size": [64, 64],
                  "scale": 1 / 255, "crop": 1.0},
        "output": {"name": "Plus692", "kind": "logits"},
        "labels": list(FERPLUS_LABELS),
    }  # fmt: skip
    sidecar_path(path).write_text(json.dumps(sidecar))
    return path, sidecar


class FixedBox:
    """A detector that always finds one face at a known box."""

    def __init__(self, box):
        self.box = np.array([box], float)

    def detect(self, grey):
        return self.box.copy()


def test_landmark_model_outputs_are_mapped_into_the_frame(landmark_model):
    path, _, template = landmark_model
    model = load_model(path)
    assert isinstance(model, OnnxLandmarker) and model.layout == "wflw98"
    box = np.array([100.0, 60.0, 300.0, 260.0])
    for value, norm_mean in ((255, 1.0), (0, -1.0), (127.5, 0.0)):
        frame = np.full((400, 500, 3), value, np.uint8) if value != 127.5 else None
        if frame is None:
            frame = np.zeros((400, 500, 3), np.uint8)
            frame[::2] = 255  # alternate rows: mean 127.5
        lm = model.landmarks(frame, frame[..., 0], box)
        expected = template + np.array([SHIFT_X * norm_mean, 0.0])
        np.testing.assert_allclose(lm, box[:2] + expected * 200.0, atol=0.05)


def test_a_landmark_model_replaces_dlib_in_the_pipeline(landmark_model):
    path, _, template = landmark_model
    model = load_model(path)
    tracker = FaceTracker(FixedBox((100, 60, 300, 260)), model)
    frame = np.zeros((400, 500, 3), np.uint8)
    frame[::2] = 255
    result = Analyzer(tracker, smoothing=False).process(frame, 0.0)
    assert result.face.layout == "wflw98" and result.face.landmarks.shape == (98, 2)
    expected_points = semantic_points(np.array([100, 60]) + template * 200, "wflw98")
    np.testing.assert_allclose(result.face.points, expected_points, atol=0.05)
    np.testing.assert_allclose(
        result.raw, raw_features(synthetic_face(mouth_open=0.2, smile_L=0.05), y_down=False),
        atol=1e-3,
    )  # fmt: skip
    assert result.gate is Gate.OK


def test_classifier_gives_the_known_probabilities(classifier_model):
    path, _ = classifier_model
    model = load_model(path)
    assert isinstance(model, OnnxClassifier) and model.labels == FERPLUS_LABELS
    frame = np.full((200, 200, 3), 204, np.uint8)  # grey 204 -> mean 0.8
    probs = model.classify(frame, np.array([50.0, 50.0, 150.0, 150.0]))
    z = CLASS_W * 0.8 + CLASS_B
    expected = np.exp(z - z.max()) / np.exp(z - z.max()).sum()
    np.testing.assert_allclose([probs[k] for k in FERPLUS_LABELS], expected, atol=1e-5)
    assert max(probs, key=probs.get) == "happiness"


def test_classifier_probabilities_reach_the_frame_result(classifier_model, tracker, astronaut_bgr):
    path, _ = classifier_model
    result = analyze_image(astronaut_bgr, tracker, classifier=load_model(path))
    assert set(result.emotions) == set(FERPLUS_LABELS)
    assert sum(result.emotions.values()) == pytest.approx(1.0)
    assert result.as_dict()["emotions"]["happiness"] == pytest.approx(
        result.emotions["happiness"], abs=1e-4
    )


def test_wrong_input_shape_is_refused_with_what_was_expected(landmark_model):
    path, sidecar, _ = landmark_model
    sidecar["input"]["size"] = [96, 96]
    sidecar_path(path).write_text(json.dumps(sidecar))
    with pytest.raises(ModelError) as err:
        load_model(path)
    msg = str(err.value)
    assert "NCHW N×3×96×96" in msg and "[1, 3, 112, 112]" in msg


def test_wrong_point_layout_is_refused(landmark_model):
    path, sidecar, _ = landmark_model
    sidecar["output"]["layout"] = "ibug68"
    sidecar_path(path).write_text(json.dumps(sidecar))
    with pytest.raises(ModelError, match=r"ibug68 has 68 points.*136.*\[1, 196\]"):
        load_model(path)


def test_wrong_label_count_and_wrong_names_are_refused(classifier_model):
    path, sidecar = classifier_model
    sidecar["labels"] = ["happy", "sad"]
    sidecar_path(path).write_text(json.dumps(sidecar))
    with pytest.raises(ModelError, match="2 labels.*8 values"):
        load_model(path)
    sidecar["labels"] = list(FERPLUS_LABELS)
    sidecar["input"]["name"] = "image"
    sidecar_path(path).write_text(json.dumps(sidecar))
    with pytest.raises(ModelError, match="names input 'image' but the model has: Input3"):
        load_model(path)


@pytest.mark.parametrize(
    ("drop", "field"),
    [(("input", "colour"), "input.colour"), (("output", "layout"), "output.layout"),
     (("role",), "role"), (("input",), "input")],
)  # fmt: skip
def test_missing_sidecar_fields_are_named(landmark_model, drop, field):
    path, sidecar, _ = landmark_model
    d = sidecar
    for key in drop[:-1]:
        d = d[key]
    del d[drop[-1]]
    sidecar_path(path).write_text(json.dumps(sidecar))
    with pytest.raises(FileFormatError, match=f"field '{field}'.*missing"):
        load_model(path)


def test_missing_labels_and_bad_values_are_named(classifier_model):
    path, sidecar = classifier_model
    del sidecar["labels"]
    sidecar_path(path).write_text(json.dumps(sidecar))
    with pytest.raises(FileFormatError, match="field 'labels'"):
        load_model(path)
    sidecar["labels"] = list(FERPLUS_LABELS)
    sidecar["input"]["colour"] = "purple"
    sidecar_path(path).write_text(json.dumps(sidecar))
    with pytest.raises(FileFormatError, match="one of rgb, bgr, grey, found 'purple'"):
        load_model(path)
    sidecar_path(path).write_text("{not json")
    with pytest.raises(FileFormatError, match="valid JSON"):
        load_model(path)


def test_a_corrupt_model_file_is_refused(tmp_path):
    path = tmp_path / "broken.onnx"
    path.write_bytes(b"\x08\x01garbage that is not a protobuf model" * 10)
    with pytest.raises(ModelError, match="not a readable ONNX model"):
        load_model(path)
    with pytest.raises(ModelError, match="no such model file"):
        load_model(tmp_path / "absent.onnx")


def test_without_a_sidecar_shapes_are_guessed_with_a_warning(landmark_model, caplog):
    path, _, template = landmark_model
    sidecar_path(path).unlink()
    with caplog.at_level(logging.INFO):
        model = load_model(path)
    assert model.spec.guessed and model.layout == "wflw98"
    assert "no sidecar; guessed a wflw98 landmark model" in model.spec.note
    assert "no sidecar; guessed a wflw98 landmark model" in caplog.text


def test_an_ambiguous_model_without_sidecar_is_refused(tmp_path):
    path = mean_linear_model(
        tmp_path / "odd.onnx", "x", [1, 3, 32, 32], "y", np.ones(10), np.zeros(10)
    )
    with pytest.raises(ModelError, match=r"output of shape \[1, 10\] matches no known"):
        load_model(path)


def test_refused_models_leave_the_default_dlib_path_working(
    tmp_path, classifier_model, tracker, astronaut_bgr
):
    bad = tmp_path / "broken.onnx"
    bad.write_bytes(b"nonsense")
    good, _ = classifier_model
    landmarker, classifier, messages = load_models([bad, good])
    assert landmarker is None and isinstance(classifier, OnnxClassifier)
    assert len(messages) == 1 and "broken.onnx" in messages[0] and "built-in" in messages[0]
    result = analyze_image(astronaut_bgr, tracker, classifier=classifier)
    assert result.gate is Gate.OK and result.face.layout == "ibug68"


@pytest.mark.parametrize(
    ("space", "encode"),
    [("crop_pixels", lambda u: u * 64.0), ("crop_signed", lambda u: 2.0 * u - 1.0),
     ("crop_unit", lambda u: u)],
)  # fmt: skip
def test_nhwc_bgr_model_and_every_point_space(tmp_path, space, encode):
    template = wflw_template()[:68]  # reuse as a 68-point layout: only the mapping matters
    path = mean_linear_model(tmp_path / "m68.onnx", "img", [1, 64, 64, 3], "pts",
                             np.zeros(136), encode(template).reshape(-1))  # fmt: skip
    sidecar = {
        "schema": "buildaface.onnx-model/1",
        "role": "landmarks",
        "input": {"layout": "NHWC", "colour": "bgr", "size": [64, 64], "scale": 1, "crop": 1.5},
        "output": {"kind": "points", "space": space, "layout": "ibug68"},
    }
    sidecar_path(path).write_text(json.dumps(sidecar))
    model = load_model(path)
    box = np.array([40.0, 30.0, 120.0, 110.0])  # 80 px: the crop is 120 px around its centre
    frame = np.zeros((200, 200, 3), np.uint8)
    lm = model.landmarks(frame, frame[..., 0], box)
    np.testing.assert_allclose(lm, np.array([20.0, 10.0]) + template * 120.0, atol=1e-3)


def test_a_mediapipe_style_468_point_model_with_xyz_output(tmp_path):
    """468 (x, y, z) points in input pixels of a 192x192 crop, like MediaPipe's face mesh."""
    rng = np.random.default_rng(5)
    xyz = np.concatenate([rng.uniform(20, 170, (468, 2)), rng.normal(0, 5, (468, 1))], axis=1)
    path = mean_linear_model(tmp_path / "mesh.onnx", "input_1", [1, 192, 192, 3], "conv2d_21",
                             np.zeros(468 * 3), xyz.reshape(-1))  # fmt: skip
    sidecar = {
        "schema": "buildaface.onnx-model/1",
        "role": "landmarks",
        "input": {"layout": "NHWC", "colour": "rgb", "size": [192, 192], "scale": 1 / 127.5,
                  "mean": 1.0, "crop": 1.0},
        "output": {"kind": "points", "space": "crop_pixels", "layout": "mediapipe468"},
    }  # fmt: skip
    sidecar_path(path).write_text(json.dumps(sidecar))
    model = load_model(path)
    box = np.array([10.0, 20.0, 106.0, 116.0])  # 96 px crop: half the input size
    frame = np.zeros((150, 150, 3), np.uint8)
    lm = model.landmarks(frame, frame[..., 0], box)
    np.testing.assert_allclose(lm, box[:2] + xyz[:, :2] / 2.0, atol=1e-3)
    pts = semantic_points(lm, "mediapipe468")
    np.testing.assert_allclose(pts[SEMANTIC_INDEX["nose_tip"]], lm[1])
    np.testing.assert_allclose(pts[SEMANTIC_INDEX["chin"]], lm[152])


def constant_outputs_model(path, input_shape, outputs):
    """A model whose outputs are the given constants (+ 0 x mean(input), so the input is used):
    outputs is a list of (name, array)."""
    nodes = [
        helper.make_node("ReduceMean", ["img"], ["m"], axes=[1, 2, 3], keepdims=0),
        helper.make_node("Mul", ["m", "zero"], ["m0"]),
    ]
    inits = [helper.make_tensor("zero", TensorProto.FLOAT, [1], [0.0])]
    outs = []
    for name, value in outputs:
        value = np.asarray(value, np.float32)
        inits.append(helper.make_tensor(f"{name}_c", TensorProto.FLOAT, value.shape,
                                        value.reshape(-1).tolist()))  # fmt: skip
        nodes.append(helper.make_node("Add", [f"{name}_c", "m0"], [name]))
        outs.append(helper.make_tensor_value_info(name, TensorProto.FLOAT, list(value.shape)))
    graph = helper.make_graph(
        nodes, "const", [helper.make_tensor_value_info("img", TensorProto.FLOAT, input_shape)],
        outs, inits,
    )  # fmt: skip
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, str(path))
    return path


DETECTOR_SIDECAR = {
    "schema": "buildaface.onnx-model/1",
    "role": "detector",
    "input": {"layout": "NCHW", "colour": "bgr", "size": [32, 32], "scale": 1,
              "mean": [104, 117, 123]},
    "output": {"boxes": "loc", "scores": "conf"},
    "anchors": {"steps": [16], "min_sizes": [[16]]},
    "variances": [0.1, 0.2], "threshold": 0.5, "nms_iou": 0.4,
    "box": {"shift": [0.0, 0.25], "scale": [2.0, 1.0]},
}  # fmt: skip


@pytest.fixture
def detector_model(tmp_path):
    # 2x2 priors of 16 px on a 32 px input: centres (8, 8), (24, 8), (8, 24), (24, 24)
    loc = np.zeros((1, 4, 4))
    loc[0, 3] = [1.0, 0.0, 0.0, 0.0]  # prior 3 moved right by 0.1 x 16 px = 1.6 px
    conf = np.tile([[0.9, 0.1]], (1, 4, 1))
    conf[0, 3] = [0.2, 0.8]
    conf[0, 1] = [0.4, 0.6]
    path = constant_outputs_model(tmp_path / "ssd.onnx", [1, 3, 32, 32],
                                  [("loc", loc), ("conf", conf)])  # fmt: skip
    sidecar_path(path).write_text(json.dumps(DETECTOR_SIDECAR))
    return path


def test_a_detector_decodes_anchors_letterbox_and_box_convention(detector_model):
    from analysis.onnx_detector import OnnxDetector

    model = load_model(detector_model)
    assert isinstance(model, OnnxDetector) and model.wants_colour
    frame = np.zeros((48, 64, 3), np.uint8)  # letterboxed: scale 0.5, 64 px -> 32 px
    boxes = model.detect(frame)
    np.testing.assert_allclose(model.last_scores, [0.8, 0.6])
    # prior 3: centre (25.6, 24) size 16 in input px -> frame (51.2, 48) size 32; then the
    # convention: centre y + 0.25 x 32 = 56, width x 2 = 64
    np.testing.assert_allclose(boxes[0], [51.2 - 32, 56 - 16, 51.2 + 32, 56 + 16], atol=1e-4)
    np.testing.assert_allclose(boxes[1], [48 - 32, 16 - 16 + 8, 48 + 32, 16 + 16 + 8], atol=1e-4)


def test_a_detector_that_fails_falls_back_to_hog_with_one_warning(
    detector_model, astronaut_bgr, caplog
):
    model = load_model(detector_model)

    def broken(*args, **kwargs):
        raise RuntimeError("[ONNXRuntimeError] : 6 : RUNTIME_EXCEPTION : out of memory")

    model.session.run = broken
    with caplog.at_level(logging.WARNING):
        first = model.detect(astronaut_bgr)
        second = model.detect(astronaut_bgr)
    assert len(first) == 1 and len(second) == 1  # HOG finds the astronaut
    assert caplog.text.count("using dlib's HOG detector from now on") == 1
    assert "out of memory" in model.failed


def test_a_detector_with_the_wrong_anchors_is_refused(detector_model):
    bad = dict(DETECTOR_SIDECAR, anchors={"steps": [8], "min_sizes": [[16]]})
    sidecar_path(detector_model).write_text(json.dumps(bad))
    with pytest.raises(ModelError, match="give 16 prior boxes .* but output 'loc' has 4"):
        load_model(detector_model)
    bad = dict(DETECTOR_SIDECAR, anchors={"steps": [16]})
    sidecar_path(detector_model).write_text(json.dumps(bad))
    with pytest.raises(FileFormatError, match="anchors.min_sizes"):
        load_model(detector_model)


def test_a_guessed_classifier_reads_a_final_softmax_as_probabilities(tmp_path):
    """Logits through a Softmax node: without a sidecar they are not softmaxed again."""
    path = mean_linear_model(tmp_path / "fer7.onnx", "x", [1, 1, 48, 48], "probs",
                             np.zeros(7), np.log([0.7, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]))  # fmt: skip
    m = onnx.load(str(path))
    m.graph.node[-1].output[0] = "logits"
    m.graph.node.append(helper.make_node("Softmax", ["logits"], ["probs"], axis=1))
    onnx.save(m, str(path))
    model = load_model(path)
    assert model.spec.output.kind == "probabilities"
    assert "ends in a Softmax" in model.spec.note and "FER2013" in model.spec.note
    probs = model.classify(np.zeros((60, 60, 3), np.uint8), np.array([5.0, 5, 55, 55]))
    assert probs["anger"] == pytest.approx(0.7, abs=1e-5)
