"""The command line: characters, pose sketch/solve, import."""

import json

import numpy as np
import pytest

import content
from game.cli import main


def test_characters_json(capsys):
    assert main(["characters", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    by_id = {r["id"]: r for r in rows}
    assert {"boy", "girl", "cat", "blu"} <= set(by_id)
    for r in rows[:4]:
        assert 8000 <= r["triangles"] <= 30000
        assert r["joints"] == 28 and len(r["regions"]) == 10
    assert main(["characters"]) == 0
    assert "triangles" in capsys.readouterr().out


def test_pose_sketch_then_solve(tmp_path, capsys):
    out = tmp_path / "open.json"
    rc = main(
        [
            "pose",
            "sketch",
            "--character",
            "girl",
            "--stroke",
            "mouth_lower: 0.1,0.55 0.3,0.8 0.5,0.95 0.7,0.8 0.9,0.55",
            "--stroke",
            "brow_R: 0.1,0.3 0.5,0.1 0.9,0.3",
            "--d",
            "mouth_lower=1.5",
            "--name",
            "open",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    pose = json.loads(out.read_text())
    assert pose["schema"] == "buildaface.pose/1" and pose["name"] == "open"
    assert pose["curves"]["mouth_lower"]["joints"] == 3
    # eq. 3.1 on 5 samples for 3 joints: samples 0, 2, 4
    assert pose["curves"]["mouth_lower"]["points"] == [[0.1, 0.55], [0.5, 0.95], [0.9, 0.55]]
    assert pose["d"] == {"mouth_lower": 1.5}
    capsys.readouterr()
    assert main(["pose", "solve", "--character", "girl", "--pose", str(out), "--json"]) == 0
    joints = json.loads(capsys.readouterr().out)
    girl = content.load_character("girl")
    n = {j.name: np.array(j.neutral) for j in girl.rig.joints}
    assert joints["lip_lower_mid"][1] < n["lip_lower_mid"][1] - 0.1
    assert joints["brow_R_mid"][1] > n["brow_R_mid"][1]
    assert joints["lip_upper_mid"] == pytest.approx(list(n["lip_upper_mid"]), abs=1e-5)


def test_pose_solve_preset_text(capsys):
    assert main(["pose", "solve", "--character", "cat", "--pose", "surprise"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 28 and lines[0].startswith("brow_R_outer")


def test_bad_input_is_one_line(tmp_path, capsys):
    out = str(tmp_path / "x.json")
    assert main(["pose", "sketch", "--stroke", "nose: 0.1,0.2", "--out", out]) == 2
    assert "at least 2 samples" in capsys.readouterr().err
    assert main(["pose", "sketch", "--stroke", "ears: 0,0 1,1", "--out", out]) == 2
    assert "no region 'ears'" in capsys.readouterr().err
    assert main(["pose", "solve", "--pose", str(tmp_path / "none.json")]) == 2
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "buildaface.pose/1", "curves": {"nose": {"kind": "canvas"}}}')
    assert main(["pose", "solve", "--pose", str(bad)]) == 2
    assert "curves.nose.joints" in capsys.readouterr().err


def test_import_command(tmp_path, capsys, characters):
    boy = characters["boy"]
    mesh = tmp_path / "face.obj"
    boy.rig.surface.export(mesh)
    setup = tmp_path / "setup.json"
    setup.write_text(
        json.dumps(
            {
                "schema": "buildaface.setup/1",
                "id": "cli_face",
                "joints": {j.name: list(j.neutral) for j in boy.rig.joints},
            }
        )
    )
    out = tmp_path / "pkg"
    assert main(["import", str(mesh), "--setup", str(setup), "--out", str(out)]) == 0
    assert "wrote character package" in capsys.readouterr().out
    assert content.load_character(out).id == "cli_face"
    assert main(["import", str(mesh), "--setup", str(setup), "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    setup.write_text("{broken")
    assert main(["import", str(mesh), "--setup", str(setup), "--out", str(tmp_path / "q")]) == 2
    assert "valid JSON" in capsys.readouterr().err
