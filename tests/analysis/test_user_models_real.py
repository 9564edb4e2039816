"""The three real public models of ../shared/models, each loaded through the sidecar that
docs/analysis.md's worked example gives (read from the docs by bench.user_models.doc_sidecar).
Skipped, with a message, where the models or the labelled photos are absent."""

from __future__ import annotations

import json
import shutil

import cv2
import numpy as np
import pytest

from analysis.faces import DlibDetector, DlibLandmarker, FaceTracker, iou
from analysis.frames import load_image
from analysis.layouts import SEMANTIC_INDEX, get_layout
from analysis.onnx_detector import OnnxDetector
from analysis.onnx_models import OnnxClassifier, OnnxLandmarker, load_model
from analysis.pipeline import Gate, analyze_image
from bench.user_models import MODEL_FILES, doc_sidecar, faces_dir, install, models_dir
from game.cli import main

pytestmark = pytest.mark.skipif(
    not all((models_dir() / f).is_file() for f in MODEL_FILES.values())
    or not (faces_dir() / "labels.csv").is_file(),
    reason=f"the real models ({models_dir()}) or labelled photos ({faces_dir()}) are absent",
)

SMILING = "Alexander_Downer_0003.jpg"  # a broad smile
# a smile that the (fitted) geometry alone ranks neutral first, joy second (pick another if a
# refit changes that: bench/user_models.py's photos, happiness label, fer sure of it)
SMILE_GEOMETRY_MISSES = "Angela_Merkel_0001.jpg"
# dlib's ibug68 indices of the semantic points (what buildaface uses of the landmarks)
SEMANTIC_IBUG = sorted({i for idx in get_layout("ibug68").matrix for i in np.flatnonzero(idx)})


def photo(name: str) -> str:
    return str(faces_dir() / "images" / name)


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    folder = tmp_path_factory.mktemp("user_models")
    return {key: install(key, folder) for key in MODEL_FILES}


def _match(capsys, *extra) -> dict:
    image = photo(SMILE_GEOMETRY_MISSES)
    assert main(["match", "--image", image, "--character", "boy", "--json", *extra]) == 0
    return json.loads(capsys.readouterr().out)


def test_the_docs_sidecars_load_each_model_in_its_role(models):
    assert isinstance(load_model(models["openseeface"]), OnnxLandmarker)
    assert isinstance(load_model(models["fer"]), OnnxClassifier)
    assert isinstance(load_model(models["retinaface"]), OnnxDetector)
    assert doc_sidecar("OpenSeeFace")["output"]["layout"]["points"] == 66


def test_the_classifier_moves_match_towards_joy_on_a_smiling_photo(models, capsys):
    without = _match(capsys)
    with_ = _match(capsys, "--model", str(models["fer"]))
    rank = [[e["pose"] for e in out["ranking"]] for out in (without, with_)]
    # geometry alone: joy first or second (refits of the geometry move this one photo)
    assert rank[0].index("joy") <= 1
    assert rank[1][0] == "joy"  # with the classifier's happiness, joy is on top
    assert with_["emotions"]["happiness"] > 0.9
    joy = next(e for e in with_["ranking"] if e["pose"] == "joy")
    joy0 = next(e for e in without["ranking"] if e["pose"] == "joy")
    b = joy["blend"]
    assert b["emotion"] == "joy" and b["weight"] == 0.4  # DEFAULT_BLEND
    assert b["geometry"] == pytest.approx(joy0["overall"], abs=0.01)
    assert joy["overall"] == pytest.approx(0.6 * b["geometry"] + 40 * b["probability"], abs=0.02)
    assert joy["areas"] == joy0["areas"] and joy["hint"] == joy0["hint"]  # stars stay geometry
    assert with_["models"] == [{"path": str(models["fer"]), "role": "classifier",
                                "status": "loaded", "message": ""}]  # fmt: skip
    assert without["models"] == [] and "emotions" not in without


def test_score_reports_the_blend_against_a_preset(models, capsys):
    args = ["score", "--image", photo(SMILING), "--character", "boy", "--pose", "joy", "--json"]
    assert main(args) == 0
    alone = json.loads(capsys.readouterr().out)
    assert main([*args, "--model", str(models["fer"])]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["target_emotion"] == "joy" and out["blend"]["geometry"] == alone["overall"]
    # the blend's formula, with the classifier sure of happiness it only raises the score
    b = out["blend"]
    w = b["weight"]
    expected = (1 - w) * b["geometry"] + 100 * w * b["probability"]
    assert out["overall"] == pytest.approx(expected, abs=0.02)
    assert b["probability"] > 0.9 and out["overall"] > alone["overall"]


def test_without_a_sidecar_fer_is_read_as_probabilities_and_says_so(models, tmp_path):
    bare = tmp_path / "fer.onnx"
    shutil.copyfile(models["fer"], bare)
    model = load_model(bare)
    assert model.spec.guessed and model.spec.output.kind == "probabilities"
    assert "FER2013" in model.spec.note and (
        "Softmax" in model.spec.note or "sum to 1" in model.spec.note
    )
    image = load_image(photo(SMILING))
    result = analyze_image(image, FaceTracker(), classifier=model)
    # one softmax (the guessed 1/255 scaling is not the model's [-1, 1], still clearly happy);
    # a second softmax would flatten it to ~0.3
    assert result.emotions["happiness"] > 0.6
    # a sidecar that wrongly says logits is warned about
    side = doc_sidecar("mini-Xception")
    side["output"]["kind"] = "logits"
    (tmp_path / "fer.onnx.json").write_text(json.dumps(side))
    assert "already sum to 1" in load_model(bare).spec.note


def test_openseeface_points_land_on_the_face(models):
    """On 12 photos, the median distance from OpenSeeFace's points to dlib's is under 5 % of the
    inter-ocular distance (300-W's: outer eye corners) on the points buildaface uses; the
    whole face (jaw included) under 7 %."""
    import csv

    osf = load_model(models["openseeface"])
    imap = np.array(doc_sidecar("OpenSeeFace")["output"]["layout"]["ibug68"])
    det, dl = DlibDetector(), DlibLandmarker()
    with open(faces_dir() / "labels.csv", encoding="utf-8") as fh:
        rows = [r for r in csv.DictReader(fh) if r["emotion"] in ("happiness", "neutral")]
    used, every, confidences = [], [], []
    for r in rows:
        img = load_image(photo(r["file"]))
        grey = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
        boxes = det.detect(grey)
        if len(boxes) != 1 or boxes[0][2] - boxes[0][0] < 150:
            continue
        ref = dl.landmarks(img, grey, boxes[0])
        pts = osf.landmarks(img, grey, boxes[0])
        confidences.append(np.median(osf.last_confidence))
        iod = np.linalg.norm(ref[36] - ref[45])
        d = np.linalg.norm(pts[imap] - ref, axis=1) / iod
        used.append(d[SEMANTIC_IBUG])
        every.append(d)
        if len(used) == 12:
            break
    assert len(used) == 12
    assert np.median(used) < 0.05, np.median(used)
    assert np.median(every) < 0.07
    assert min(confidences) > 0.6


def test_openseeface_in_the_pipeline_and_unclear_when_off_the_face(models):
    osf = load_model(models["openseeface"])
    tracker = FaceTracker(landmarker=osf)
    image = load_image(photo(SMILING))
    result = analyze_image(image, tracker)
    assert result.gate is Gate.OK and result.face.layout == "openseeface66"
    assert result.face.point_confidence.shape == (66,)
    mouth = result.face.points[SEMANTIC_INDEX["mouth_corner_L"]]
    assert result.face.box[0] < mouth[0] < result.face.box[2]
    # a box of the same size moved beside the face: the model is unsure -> no score
    box = result.face.box
    beside = box + np.array([1, 0, 1, 0]) * (box[2] - box[0]) * 1.1
    wide = cv2.copyMakeBorder(image, 0, 0, 0, 400, cv2.BORDER_REPLICATE)

    class Beside:
        def detect(self, grey):
            return beside[None].copy()

    result = analyze_image(wide, FaceTracker(detector=Beside(), landmarker=osf))
    assert result.gate is Gate.UNCLEAR and result.score is None


def test_retinaface_finds_a_small_face_that_hog_misses(models, capsys, tmp_path):
    image = load_image(photo(SMILING))
    grey = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    hog = DlibDetector()
    big = hog.detect(grey)
    assert len(big) == 1
    scale = 36.0 / (big[0][2] - big[0][0])  # the face 36 px wide: below HOG's ~80 px
    small = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    small = cv2.copyMakeBorder(small, 40, 40, 40, 40, cv2.BORDER_CONSTANT, value=(128, 128, 128))
    assert len(hog.detect(cv2.cvtColor(small, cv2.COLOR_BGR2GRAY))) == 0
    retina = load_model(models["retinaface"])
    boxes = retina.detect(small)
    assert len(boxes) == 1 and retina.last_scores[0] > 0.9
    # the box convention gives a dlib-like box (where dlib's box on the big photo lands)
    assert iou(boxes[0], big[0] * scale + 40) > 0.65
    path = tmp_path / "small.png"
    cv2.imwrite(str(path), small)
    args = ["analyze", str(path), "--json"]
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["faces"] == 0
    assert main([*args, "--detector", str(models["retinaface"])]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["faces"] == 1 and out["gate"] != "no face"
    assert out["models"][0]["role"] == "detector" and out["models"][0]["status"] == "loaded"


def test_a_refused_model_is_reported_once_and_strict_models_fails(models, capsys):
    args = ["match", "--image", photo(SMILING), "--character", "boy", "--json",
            "--detector", str(models["fer"])]  # fmt: skip
    assert main(args) == 0
    captured = capsys.readouterr()
    assert captured.err.count("not a detector") == 1
    out = json.loads(captured.out)
    assert out["models"][0]["status"] == "refused" and "HOG" in out["models"][0]["message"]
    assert main([*args, "--strict-models"]) == 2
    assert "refused (--strict-models)" in capsys.readouterr().err
