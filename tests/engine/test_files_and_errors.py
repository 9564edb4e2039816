"""Bad input: strokes, pose and timeline files, layouts; atomic saves."""

import json
import os

import numpy as np
import pytest

from engine.files import FileFormatError
from engine.pose import Pose, RegionCurve, load_pose, save_pose
from engine.rig import LayoutMismatch, same_layout
from engine.sketch import curve_from_canvas_points
from engine.solve import neutral_curve, solve
from engine.stroke import Stroke
from engine.timeline import Keyframe, Timeline, load_timeline, save_timeline

from .conftest import LAYOUT, make_rig


@pytest.mark.parametrize(
    "samples, message",
    [
        (np.zeros((0, 2)), "at least 2 samples"),
        (np.array([[0.5, 0.5]]), "at least 2 samples"),
        (np.array([[0.1, 0.2], [np.nan, 0.3]]), "finite"),
        (np.array([[0.1, 0.2], [np.inf, 0.3]]), "finite"),
        (np.zeros((3, 4)), "shape"),
    ],
)
def test_bad_strokes_give_clear_errors(samples, message):
    with pytest.raises(ValueError, match=message):
        Stroke(samples)


def test_two_sample_stroke_still_makes_a_curve():
    curve = curve_from_canvas_points(5, np.array([[0.0, 0.5], [1.0, 0.5]]))
    assert curve.points.shape == (5, 2)


@pytest.fixture
def pose(rig):
    return (
        Pose(name="test")
        .with_curve("brow", neutral_curve(rig, "brow"))
        .with_curve("jaw", neutral_curve(rig, "jaw", "mesh"))
        .with_d("brow", 1.5)
    )


def write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "text, field, expected",
    [
        ("", "", "valid JSON"),
        ('{"schema": "buildaface.pose/1", "curves": {"brow": {"kind": "can', "", "valid JSON"),
        ("[1, 2]", "", "JSON object"),
        ('{"schema": "buildaface.timeline/1", "curves": {}}', "schema", "buildaface.pose/1"),
        ('{"schema": "buildaface.pose/1"}', "curves", "missing"),
        (
            '{"schema": "buildaface.pose/1", "curves": {"brow": {"kind": "crayon", "joints": 3,'
            ' "points": [[0,0],[0,0],[0,0]]}}}',
            "curves.brow.kind",
            "one of canvas",
        ),
        (
            '{"schema": "buildaface.pose/1", "curves": {"brow": {"kind": "canvas", "joints": 3,'
            ' "points": [[0,0],[0,0]]}}}',
            "curves.brow.points",
            "3 edit points of 2 numbers",
        ),
        (
            '{"schema": "buildaface.pose/1", "curves": {"brow": {"kind": "canvas", "joints": 3,'
            ' "points": [[0,0],[0,"x"],[0,0]]}}}',
            "curves.brow.points",
            "3 edit points",
        ),
        ('{"schema": "buildaface.pose/1", "curves": {}, "d": {"brow": 99}}', "d.brow", "in"),
        (
            '{"schema": "buildaface.pose/1", "curves": {"brow": {"kind": "canvas", "joints": "3",'
            ' "points": []}}}',
            "curves.brow.joints",
            "integer",
        ),
    ],
)
def test_corrupt_pose_files_name_file_field_and_expectation(tmp_path, text, field, expected):
    path = write(tmp_path / "bad.json", text)
    with pytest.raises(FileFormatError) as err:
        load_pose(path)
    assert err.value.field == field
    assert expected in str(err.value)
    assert str(path) in str(err.value)


def test_missing_pose_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_pose(tmp_path / "nope.json")


def test_failed_save_leaves_the_old_file_intact(tmp_path, pose, monkeypatch):
    path = tmp_path / "pose.json"
    save_pose(path, pose)
    good = path.read_text()

    def broken_fsync(fd):
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="disk full"):
        save_pose(path, pose.with_d("brow", 3.0))
    assert path.read_text() == good
    assert [p.name for p in tmp_path.iterdir()] == ["pose.json"]  # no temp file left behind


def test_pose_for_a_different_layout_names_the_difference(rig, pose):
    bad = Pose().with_curve("mouth", RegionCurve("canvas", 3, np.zeros((3, 2))))
    with pytest.raises(LayoutMismatch, match="'mouth' has 5 joints here but 3"):
        solve(rig, bad)
    alien = Pose().with_curve("tail", RegionCurve("canvas", 3, np.zeros((3, 2))))
    with pytest.raises(LayoutMismatch, match="'tail' does not exist"):
        solve(rig, alien)
    other = make_rig(layout={k: v for k, v in LAYOUT.items() if k != "jaw"})
    with pytest.raises(LayoutMismatch, match="'jaw' is missing"):
        same_layout(rig, other)


def test_retargeting_solves_the_same_pose_on_another_rig(rig, big_rig, pose):
    same_layout(rig, big_rig)
    small, big = solve(rig, pose), solve(big_rig, pose)
    # the same normalized curves on a head 3× the size: joints land ~3× as far out
    ratio = np.linalg.norm(big, axis=1) / np.linalg.norm(small, axis=1)
    np.testing.assert_allclose(ratio, 3.0, rtol=0.02)


def test_timeline_round_trip_and_errors(tmp_path, rig, pose):
    tl = Timeline((Keyframe(Pose(), 0.0), Keyframe(pose, 1.5, "linear")), loop=True)
    path = tmp_path / "anim.json"
    save_timeline(path, tl)
    back = load_timeline(path)
    assert back.loop and back.duration == 1.5 and back.keys[1].ease == "linear"
    assert back.keys[1].pose.same(pose, 1e-9)
    data = json.loads(path.read_text())
    data["keys"][1]["pose"]["curves"]["brow"]["points"] = [[0, 0]]
    bad = write(tmp_path / "bad.json", json.dumps(data))
    with pytest.raises(FileFormatError, match=r"keys\[1\]\.pose\.curves\.brow\.points"):
        load_timeline(bad)
    data["keys"][1] = {"time": -1, "pose": pose.to_dict()}
    with pytest.raises(FileFormatError, match=r"keys\[1\]\.time"):
        load_timeline(write(tmp_path / "bad2.json", json.dumps(data)))
    with pytest.raises(FileFormatError, match="schema"):
        load_timeline(write(tmp_path / "bad3.json", '{"schema": "buildaface.pose/1"}'))
