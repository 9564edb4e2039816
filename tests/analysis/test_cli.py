"""`buildaface analyze` on a real photo, a recorded video and bad input."""

import json

import cv2
import numpy as np
import pytest

from game.cli import main
from tests.analysis.conftest import moving_sequence


@pytest.fixture
def astronaut_png(tmp_path, astronaut_bgr):
    path = tmp_path / "astronaut.png"
    cv2.imwrite(str(path), astronaut_bgr)
    return path


def test_analyze_a_photo_as_json_with_an_annotated_copy(astronaut_png, tmp_path, capsys):
    out = tmp_path / "annotated.png"
    assert main(["analyze", str(astronaut_png), "--json", "--annotate", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["faces"] == 1 and data["gate"] == "ok"
    assert len(data["face"]["landmarks"]) == 68 and data["face"]["layout"] == "ibug68"
    assert data["relative"]["lip_corner_lift_R"] > 0.8
    assert set(data["head_pose"]) == {"yaw", "pitch", "roll"}
    drawn = cv2.imread(str(out))
    original = cv2.imread(str(astronaut_png))
    assert drawn.shape == original.shape
    changed = np.any(drawn != original, axis=2)
    ys, xs = np.nonzero(changed)
    assert 150 < xs.mean() < 300 and 60 < ys.mean() < 220  # drawn on her face


def test_analyze_a_photo_as_text(astronaut_png, capsys):
    assert main(["analyze", str(astronaut_png)]) == 0
    text = capsys.readouterr().out
    assert "1 face(s)" in text and "lip_corner_lift_L" in text and "head pose" in text


def test_analyze_a_recorded_video(tmp_path, astronaut_bgr, capsys):
    frames, _, background = moving_sequence(astronaut_bgr, steps=8)
    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30, (640, 480))
    for f in frames + [background] * 6:
        writer.write(f)
    writer.release()
    assert main(["analyze", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    gates = [f["gate"] for f in data["frames"]]
    assert len(gates) == 14 and gates[:8] == ["ok"] * 8 and gates[-1] == "no face"


def test_a_photo_without_a_face_and_a_missing_file(tmp_path, capsys):
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((200, 200, 3), 128, np.uint8))
    assert main(["analyze", str(blank), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["gate"] == "no face"
    assert main(["analyze", str(tmp_path / "nothing.png")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_a_refused_model_warns_and_the_dlib_path_answers(astronaut_png, tmp_path, capsys):
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"definitely not onnx")
    assert main(["analyze", str(astronaut_png), "--model", str(bad), "--json"]) == 0
    captured = capsys.readouterr()
    assert "not a readable ONNX model" in captured.err and "built-in" in captured.err
    assert json.loads(captured.out)["face"]["layout"] == "ibug68"


@pytest.fixture
def shipped_presets():
    import content

    return content


def test_match_ranks_joy_first_for_the_smiling_astronaut(shipped_presets, astronaut_png, capsys):
    assert main(["match", "--image", str(astronaut_png), "--character", "boy", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    ranking = [r["pose"] for r in data["ranking"]]
    assert ranking[0] == "joy" and set(ranking) == set(shipped_presets.PRESETS)
    scores = [r["overall"] for r in data["ranking"]]
    assert scores == sorted(scores, reverse=True) and data["neutral"] == "prior"


def test_score_against_a_preset_and_a_pose_file(
    monkeypatch, shipped_presets, astronaut_png, tmp_path, capsys
):
    from engine.pose import save_pose

    args = ["score", "--image", str(astronaut_png), "--character", "boy", "--json"]
    assert main([*args, "--pose", "joy"]) == 0
    joy = json.loads(capsys.readouterr().out)
    assert main([*args, "--pose", "surprise"]) == 0
    surprise = json.loads(capsys.readouterr().out)
    assert joy["overall"] > surprise["overall"] + 20
    assert set(joy["areas"]) == {"brows", "eyes", "mouth"}
    path = tmp_path / "mine.json"
    save_pose(path, shipped_presets.load_preset("joy"))
    assert main([*args, "--pose", str(path)]) == 0
    assert json.loads(capsys.readouterr().out)["overall"] == pytest.approx(joy["overall"])
    # the same photo as its own neutral: a calm photo's landmarks count at the fitted weight
    # (0 on real photo pairs: another day's photo told the placement nothing, docs/analysis.md),
    # its look not at all, so her scores are the prior's
    from analysis.fitted import load_model

    assert main([*args, "--pose", "neutral"]) == 0
    prior = json.loads(capsys.readouterr().out)
    assert load_model().calibration_weight == 0.0
    assert main([*args, "--pose", "neutral", "--neutral", str(astronaut_png)]) == 0
    calm = json.loads(capsys.readouterr().out)
    assert calm["neutral"] == "image"
    assert calm["overall"] == pytest.approx(prior["overall"])
    # at a weight of one half she is shrunk half way towards her own calm face: she moves
    # towards the neutral pose and away from joy
    monkeypatch.setattr(load_model(), "calibration_weight", 0.5)
    assert main([*args, "--pose", "neutral", "--neutral", str(astronaut_png)]) == 0
    calm = json.loads(capsys.readouterr().out)
    assert calm["blend"]["geometry"] > prior["blend"]["geometry"]
    assert calm["overall"] > prior["overall"]
    assert main([*args, "--pose", "joy", "--neutral", str(astronaut_png)]) == 0
    assert json.loads(capsys.readouterr().out)["overall"] < joy["overall"]
    assert main([*args, "--pose", "no-such-pose"]) == 2
    assert "neither a pose file nor a preset" in capsys.readouterr().err
    assert (
        main(["score", "--image", str(astronaut_png), "--character", "nobody", "--pose", "joy"])
        == 2
    )
    assert "no character" in capsys.readouterr().err


def test_analyze_with_a_classifier_prints_emotions(astronaut_png, tmp_path, capsys):
    from analysis.onnx_models import FERPLUS_LABELS, sidecar_path
    from tests.analysis.test_onnx_models import CLASS_B, CLASS_W, mean_linear_model

    path = mean_linear_model(tmp_path / "fer.onnx", "x", [1, 1, 64, 64], "y", CLASS_W, CLASS_B)
    sidecar_path(path).write_text(json.dumps({
        "schema": "buildaface.onnx-model/1", "role": "classifier",
        "input": {"layout": "NCHW", "colour": "grey", "size": [64, 64], "scale": 1 / 255},
        "output": {"kind": "logits"}, "labels": list(FERPLUS_LABELS),
    }))  # fmt: skip
    assert main(["analyze", str(astronaut_png), "--model", str(path)]) == 0
    text = capsys.readouterr().out
    assert "emotions: " in text and "happiness" in text
    assert main(["analyze", str(astronaut_png), "--model", str(path), "--json"]) == 0
    emotions = json.loads(capsys.readouterr().out)["emotions"]
    assert set(emotions) == set(FERPLUS_LABELS) and sum(emotions.values()) == pytest.approx(
        1, abs=1e-3
    )
