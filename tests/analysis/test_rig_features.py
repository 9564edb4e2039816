"""Rig features on every shipped character with the preset poses (content/)."""

import numpy as np
import pytest

import content
from analysis.avatar import AvatarFeatures
from analysis.features import FEATURE_INDEX
from analysis.scoring import compare

F = FEATURE_INDEX
CHARACTERS = content.shipped_ids()


@pytest.fixture(scope="module")
def presets():
    return {name: content.load_preset(name) for name in content.PRESETS}


@pytest.fixture(scope="module", params=CHARACTERS)
def avatar(request, presets):
    return AvatarFeatures(content.load_character(request.param), presets)


def rel(avatar, presets, name):
    return avatar.target(presets[name], name).relative


def test_there_are_characters_and_the_seven_presets():
    assert len(CHARACTERS) >= 4
    assert set(content.PRESETS) == {
        "neutral",
        "joy",
        "sadness",
        "anger",
        "fear",
        "disgust",
        "surprise",
    }


def test_joy_lifts_the_lip_corners(avatar, presets):
    joy, neutral = rel(avatar, presets, "joy"), rel(avatar, presets, "neutral")
    for side in "RL":
        assert joy[F[f"lip_corner_lift_{side}"]] > neutral[F[f"lip_corner_lift_{side}"]] + 0.3


def test_surprise_raises_the_brows_and_opens_the_mouth(avatar, presets):
    surprise, neutral = rel(avatar, presets, "surprise"), rel(avatar, presets, "neutral")
    for side in "RL":
        assert surprise[F[f"brow_raise_{side}"]] > neutral[F[f"brow_raise_{side}"]] + 0.3
    assert surprise[F["mouth_open"]] > neutral[F["mouth_open"]] + 0.3


def test_sadness_lowers_the_lip_corners(avatar, presets):
    sadness, neutral = rel(avatar, presets, "sadness"), rel(avatar, presets, "neutral")
    for side in "RL":
        assert sadness[F[f"lip_corner_lift_{side}"]] < neutral[F[f"lip_corner_lift_{side}"]] - 0.3


def test_every_preset_scores_100_against_itself(avatar, presets):
    for name in presets:
        r = rel(avatar, presets, name)
        score = compare(r, r)
        assert score.overall == 100.0 and score.hint is None, name


def test_clearly_different_presets_score_low(avatar, presets):
    for a, b in (("joy", "surprise"), ("joy", "sadness"), ("surprise", "anger")):
        score = compare(rel(avatar, presets, a), rel(avatar, presets, b))
        assert score.overall < 50, (a, b, score.overall)


def test_each_preset_is_its_own_best_match(avatar, presets):
    for name in presets:
        r = rel(avatar, presets, name)
        ranking = sorted(
            presets, key=lambda other: -compare(r, rel(avatar, presets, other)).overall
        )
        assert ranking[0] == name


def test_the_neutral_preset_is_close_to_the_rest_pose(avatar, presets):
    assert np.abs(rel(avatar, presets, "neutral")).max() < 0.35


def test_a_real_smile_through_the_live_pipeline_matches_joy(presets, tracker, astronaut_bgr):
    """The astronaut's recorded frames through the mirrored live Analyzer: joy wins over
    surprise and sadness on the boy, and the hint for surprise asks for an open mouth or
    raised brows (what surprise has and her smile lacks)."""
    from analysis.pipeline import Analyzer, Gate
    from tests.analysis.conftest import moving_sequence

    avatar = AvatarFeatures(content.load_character("boy"), presets)
    frames, _, _ = moving_sequence(astronaut_bgr, steps=6)
    finals = {}
    for name in ("joy", "surprise", "sadness"):
        analyzer = Analyzer(tracker, mirrored=True)
        analyzer.set_target(avatar.target(presets[name], name))
        results = [analyzer.process(f, i / 30) for i, f in enumerate(frames)]
        assert all(r.gate is Gate.OK for r in results)
        finals[name] = results[-1].score
    assert finals["joy"].overall > finals["surprise"].overall + 25
    assert finals["joy"].overall > finals["sadness"].overall + 15
    # the hint goes the right way: surprise has raised brows, wide eyes, an open mouth and no
    # smile; sadness has lowered lip corners and no wide smile
    expected = {"mouth_open": 1, "brow_raise": 1, "eye_open": 1, "lip_corner_lift": -1,
                "mouth_width": -1, "jaw_drop": 1, "mouth_roundness": 1}  # fmt: skip
    hint = finals["surprise"].hint
    assert expected[hint.feature] == hint.direction, hint
    hint = finals["sadness"].hint
    assert hint.feature in ("lip_corner_lift", "mouth_width", "mouth_open") and hint.direction == -1
