"""Scores, hints and the mirroring decision (see analysis/scoring.py's docstring)."""

import numpy as np
import pytest

from analysis.features import FEATURE_INDEX, FEATURES, Neutral, raw_features
from analysis.scoring import HINT_THRESHOLD, compare
from tests.analysis.conftest import synthetic_face

F = FEATURE_INDEX


def rel(**kw) -> np.ndarray:
    neutral = Neutral.from_raw(raw_features(synthetic_face(), y_down=False))
    return neutral.relative(raw_features(synthetic_face(**kw), y_down=False))


def test_identical_features_score_exactly_100_and_need_no_hint():
    target = rel(mouth_open=0.3, smile_R=0.05, smile_L=0.05)
    score = compare(target, target)
    assert score.overall == 100.0
    assert all(v == 100.0 for v in score.areas.values())
    assert set(score.areas) == {"brows", "eyes", "mouth"}
    assert score.hint is None


def test_a_clearly_different_expression_scores_low():
    surprise = rel(brow_R=0.1, brow_L=0.1, eyes=0.05, mouth_open=0.4)
    smile = rel(smile_R=0.14, smile_L=0.14)
    score = compare(smile, surprise)
    assert score.overall < 35
    assert score.areas["brows"] < 30 and score.areas["mouth"] < 50


def test_scores_fall_smoothly_with_the_difference():
    target = rel(mouth_open=0.3)
    scores = [compare(rel(mouth_open=m), target).overall for m in (0.3, 0.25, 0.2, 0.1, 0.0)]
    assert scores[0] == 100.0
    assert all(a > b for a, b in zip(scores, scores[1:], strict=False))


def test_only_the_area_that_differs_loses_points():
    target = rel(brow_R=0.1, brow_L=0.1)
    score = compare(rel(), target)
    assert score.areas["mouth"] == 100.0 and score.areas["eyes"] == 100.0
    assert score.areas["brows"] < 30


def test_mirrored_preview_pairs_the_childs_left_with_the_avatars_right():
    # the avatar raises its RIGHT brow (on the screen's left); in a mirrored preview the child's
    # LEFT brow is on the screen's left: copying it like a mirror must score 100
    avatar = rel(brow_R=0.1)
    child_left_raised = rel(brow_L=0.1)
    child_right_raised = rel(brow_R=0.1)
    assert compare(child_left_raised, avatar, mirrored=True).overall == pytest.approx(100.0)
    assert compare(child_right_raised, avatar, mirrored=True).areas["brows"] < 60
    # an unmirrored photo faces the viewer like the avatar: R goes with R
    assert compare(child_right_raised, avatar, mirrored=False).overall == pytest.approx(100.0)
    assert compare(child_left_raised, avatar, mirrored=False).areas["brows"] < 60


def test_hint_names_the_most_useful_change():
    target = rel(mouth_open=0.4)
    hint = compare(rel(), target).hint
    assert hint.key == "mouth_open.more" and hint.text == "Open your mouth"
    hint = compare(rel(mouth_open=0.3), target).hint
    assert hint.key == "mouth_open.more" and "a bit more" in hint.text
    hint = compare(target, rel()).hint
    assert hint.key == "mouth_open.less"


def test_hint_speaks_of_the_childs_own_side_in_a_mirror():
    avatar = rel(brow_R=0.1)  # avatar's right brow up: the child should raise their LEFT brow
    hint = compare(rel(), avatar, mirrored=True).hint
    assert hint.feature == "brow_raise" and hint.side == "left"
    assert hint.text == "Raise your left eyebrow"
    hint = compare(rel(), avatar, mirrored=False).hint
    assert hint.side == "right"
    both = compare(rel(), rel(brow_R=0.1, brow_L=0.1)).hint
    assert both.side is None and both.text == "Raise your eyebrows"


def test_smile_hint():
    hint = compare(rel(), rel(smile_R=0.14, smile_L=0.14)).hint
    assert hint.key == "lip_corner_lift.more" and hint.text == "Smile more"


def test_small_differences_get_no_hint():
    diff = np.zeros(len(FEATURES))
    diff[F["mouth_open"]] = HINT_THRESHOLD * 0.9
    assert compare(np.zeros(len(FEATURES)), diff).hint is None


def test_score_as_dict_is_json_ready():
    d = compare(rel(), rel(mouth_open=0.4)).as_dict()
    assert set(d) == {"overall", "areas", "hint"} and d["hint"]["key"] == "mouth_open.more"


def test_hold_timer_celebrates_a_match_held_for_a_second():
    from analysis.scoring import HoldTimer

    hold = HoldTimer(threshold=75, hold_s=1.0)
    assert not hold.update(80, 0.0)
    assert not hold.update(90, 0.5) and hold.progress == 0.5
    assert hold.update(76, 1.0) and hold.progress == 1.0
    assert not hold.update(None, 1.1) and hold.progress == 0.0  # face lost: start again
    assert not hold.update(80, 1.2)
    assert not hold.update(60, 1.9)
    assert not hold.update(80, 2.0) and not hold.update(80, 2.9)
    assert hold.update(80, 3.0)


def test_every_hint_is_one_of_the_listed_sentences():
    import itertools

    from analysis.scoring import hint_sentences

    sentences = set(hint_sentences())
    assert "Raise your left eyebrow" in sentences and "Smile a bit more" in sentences
    seen = set()
    for i, amount, other in itertools.product(
        range(len(FEATURES)), (-1.0, -0.3, 0.3, 1.0), (0.0, 1.0)
    ):
        diff = np.zeros(len(FEATURES))
        diff[i] = amount
        diff[(i + 1) % len(FEATURES)] = other * 0.1
        hint = compare(np.zeros(len(FEATURES)), diff).hint
        assert hint is not None and hint.text in sentences, hint
        seen.add(hint.text)
    assert len(seen) > 30


def test_a_squinting_target_asks_for_a_little_squint_not_closed_eyes():
    wide = rel(eyes=0.06)
    squint = rel(eyes=-0.04)  # eye_open -0.67 of the range: a smile's squint
    shut = rel(eyes=-0.09)  # -1.5: eyes closed
    assert compare(wide, squint).hint.text == "Close your eyes a little"
    assert compare(wide, shut).hint.text == "Close your eyes"
