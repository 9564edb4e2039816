"""The performance mapping (analysis.performance): face landmarks → canvas curves → SKC."""

import json

import numpy as np
import pytest

import content
from analysis.layouts import SEMANTIC_INDEX
from analysis.performance import (
    SCHEMA,
    HumanModel,
    Performance,
    face_shape,
    joint_displacements,
    load_human_model,
    mirror_shape,
    neutral_shape,
)
from engine.files import FileFormatError
from engine.solve import solve

from .conftest import synthetic_face, to_image

CHARACTERS = content.shipped_ids()


@pytest.fixture(scope="module")
def presets():
    return {name: content.load_preset(name) for name in content.PRESETS}


@pytest.fixture(scope="module", params=CHARACTERS)
def perf(request, presets):
    return Performance(content.load_character(request.param).rig, presets)


def shape_of(**kw):
    """A synthetic face seen by a camera (pixels, y down) → its face-frame shape."""
    return face_shape(to_image(synthetic_face(**kw), scale=110, angle_deg=8))


def moved(perf, joints, name):
    rig = perf.rig
    return joints[rig.joint_index[name]] - rig.neutral[rig.joint_index[name]]


def test_the_face_frame_removes_position_scale_and_roll():
    a = face_shape(to_image(synthetic_face(smile_R=0.1), scale=80, angle_deg=-12, offset=(100, 90)))
    b = face_shape(to_image(synthetic_face(smile_R=0.1), scale=150, angle_deg=15))
    assert np.allclose(a, b, atol=1e-9)


def test_the_neutral_shape_gives_the_neutral_joints(perf):
    neutral = shape_of()
    joints = solve(perf.rig, perf.pose(neutral, neutral))
    assert np.abs(joints - perf.rig.neutral).max() < 1e-9
    assert np.abs(solve(perf.rig, perf.neutral_pose()) - perf.rig.neutral).max() < 1e-9


def test_a_pose_is_canvas_curves_for_every_region(perf):
    pose = perf.pose(shape_of(smile_R=0.1, smile_L=0.1), shape_of())
    assert set(pose.curves) == {r.name for r in perf.rig.regions}
    for curve in pose.curves.values():
        assert curve.kind == "canvas"
        assert curve.points.min() >= 0.0 and curve.points.max() <= 1.0


def test_a_smile_lifts_both_mouth_corners(perf):
    joints = solve(perf.rig, perf.pose(shape_of(smile_R=0.12, smile_L=0.12), shape_of()))
    for name in ("mouth_corner_R", "mouth_corner_L"):
        assert moved(perf, joints, name)[1] > 0.02 * perf.rig.size
    assert abs(moved(perf, joints, "brow_R_mid")[1]) < 1e-9


def test_surprise_opens_the_mouth_and_raises_the_brows(perf):
    joints = solve(
        perf.rig, perf.pose(shape_of(brow_R=0.1, brow_L=0.1, mouth_open=0.4), shape_of())
    )
    assert moved(perf, joints, "lip_lower_mid")[1] < -0.02 * perf.rig.size
    assert moved(perf, joints, "chin")[1] < -0.01 * perf.rig.size  # blu's chin moves least
    for name in ("brow_R_mid", "brow_L_mid"):
        assert moved(perf, joints, name)[1] > 0.005 * perf.rig.size


def test_a_mirror_pairs_sides_as_a_mirror_does(perf):
    """The subject raises their LEFT brow. Face to face (a photo) the avatar's left brow
    rises; in a mirror the brow on the same side of the screen, the avatar's RIGHT."""
    neutral, face = shape_of(), shape_of(brow_L=0.12)
    plain = solve(perf.rig, perf.pose(face, neutral, mirrored=False))
    mirror = solve(perf.rig, perf.pose(face, neutral, mirrored=True))
    assert moved(perf, plain, "brow_L_mid")[1] > 0.005 * perf.rig.size
    assert abs(moved(perf, plain, "brow_R_mid")[1]) < 1e-9
    assert moved(perf, mirror, "brow_R_mid")[1] > 0.005 * perf.rig.size
    assert abs(moved(perf, mirror, "brow_L_mid")[1]) < 1e-9


def test_mirror_shape_swaps_sides_and_flips_x():
    s = shape_of(smile_R=0.2)
    m = mirror_shape(s)
    right, left = SEMANTIC_INDEX["mouth_corner_R"], SEMANTIC_INDEX["mouth_corner_L"]
    assert np.allclose(m[left], s[right] * [-1, 1])
    assert np.allclose(mirror_shape(m), s)


def test_displacements_are_clipped_to_the_presets_reach(perf):
    wild = shape_of(mouth_open=5.0, brow_R=3.0)
    moves = perf.displacements(wild, shape_of())
    assert np.all(moves <= perf.high + 1e-12) and np.all(moves >= perf.low - 1e-12)
    assert np.all(np.isfinite(solve(perf.rig, perf.pose(wild, shape_of()))))


def test_joint_displacements_known_answer():
    neutral = shape_of()
    face = neutral.copy()
    face[SEMANTIC_INDEX["eye_top_R"], 1] += 0.05  # the right eye opens by 0.05
    face[SEMANTIC_INDEX["chin"]] += (0.3, -0.2)  # the chin drops (and slides: x is not used)
    names = ("lid_R_mid", "lid_R_outer", "chin", "brow_R_mid")
    d = joint_displacements(face, neutral, names)
    # canvas directions: y down, so "up" is negative
    assert np.allclose(d, [[0, -0.05], [0, -0.02], [0, 0.2], [0, 0]], atol=1e-12)


def test_the_committed_statistics_load_and_fit_sensible_gains(presets):
    human = load_human_model()
    assert human.count["happiness"] > 100 and human.count["neutral"] > 100
    joy = human.mean["happiness"][human.joints.index("mouth_corner_R")]
    assert joy[1] < -0.05  # real smiles lift the corners (canvas y down)
    perf = Performance(content.load_character("boy").rig, presets, human)
    table = perf.gain_table()
    assert all(g[1] > 0 for g in table.values())
    assert table["lid"][0] == 0.0  # lids follow the eye's opening only


def test_a_broken_statistics_file_is_a_clear_error(tmp_path):
    p = tmp_path / "p.json"
    p.write_text("{not json", encoding="utf-8")
    with pytest.raises(FileFormatError):
        load_human_model(p)
    p.write_text(json.dumps({"schema": SCHEMA, "joints": ["chin"]}), encoding="utf-8")
    with pytest.raises(FileFormatError, match="emotions"):
        load_human_model(p)
    p.write_text(json.dumps({"schema": "other"}), encoding="utf-8")
    with pytest.raises(FileFormatError, match="schema"):
        load_human_model(p)


def test_statistics_round_trip(tmp_path):
    human = load_human_model()
    again = HumanModel.from_dict(json.loads(json.dumps(human.to_dict())))
    assert again.joints == human.joints
    assert np.allclose(again.neutral, human.neutral, atol=1e-5)
    assert np.allclose(again.mean["surprise"], human.mean["surprise"], atol=1e-6)


def test_neutral_shape_is_the_median():
    a, b, c = shape_of(), shape_of(smile_R=0.1), shape_of(smile_R=0.3)
    assert np.allclose(neutral_shape([a, b, c]), b)
    with pytest.raises(ValueError):
        neutral_shape([])
