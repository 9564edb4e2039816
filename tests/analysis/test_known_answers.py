"""Known answers for the scoring and the features that a planted bug must not survive
(tests/mutants.py): each eye is its own, the overall score weighs the areas the *target*
moves, and a preset scores 100 against itself because the formula says so, not a shortcut."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.features import FEATURE_INDEX, FEATURES, raw_features
from analysis.scoring import ACTIVE_BASE, AREA_WEIGHTS, AREAS, HALF_SCORE_RMS, area_rms, compare
from tests.analysis.conftest import SEMANTIC_POINTS, synthetic_face

EYE_TOP = {side: SEMANTIC_POINTS.index(f"eye_top_{side}") for side in "RL"}
EYE_BOTTOM = {side: SEMANTIC_POINTS.index(f"eye_bottom_{side}") for side in "RL"}


def _wink(side: str) -> np.ndarray:
    """The synthetic face (y up) with the eye of the subject's ``side`` shut."""
    points = synthetic_face()
    points[EYE_TOP[side], 1] = points[EYE_BOTTOM[side], 1]
    return points


@pytest.mark.parametrize("shut, open_", [("L", "R"), ("R", "L")])
def test_a_wink_closes_one_eye_only(shut, open_):
    neutral = raw_features(synthetic_face(), y_down=False)
    wink = raw_features(_wink(shut), y_down=False)
    closed, other = FEATURE_INDEX[f"eye_open_{shut}"], FEATURE_INDEX[f"eye_open_{open_}"]
    assert wink[closed] == pytest.approx(0.0, abs=1e-12)  # top on bottom: no opening
    assert neutral[closed] > 0.05
    assert wink[other] == pytest.approx(neutral[other], abs=1e-12)
    changed = [FEATURES[i] for i in np.nonzero(np.abs(wink - neutral) > 1e-12)[0]]
    assert changed == [f"eye_open_{shut}"]


def _features(**values: float) -> np.ndarray:
    out = np.zeros(len(FEATURES))
    for name, v in values.items():
        out[FEATURE_INDEX[name]] = v
    return out


def test_the_overall_score_weighs_the_areas_the_target_moves():
    # the target opens the mouth (1 range: mouth_open, jaw_drop), brows and eyes at rest; the
    # face has the mouth exactly and both eyes off by HALF_SCORE_RMS ranges (eyes score 50).
    # weights AREA_WEIGHTS x (ACTIVE_BASE + min(rms of the target's area, 1)); with the
    # constants of this writing (brows 1.0, eyes 0.8, mouth 1.4, base 0.35) that is
    # (0.35·100 + 0.28·50 + 1.4·(0.35 + m)·100) / (0.35 + 0.28 + 1.4·(0.35 + m)) with m the
    # mouth area's RMS: about 94, where weights read from the difference give about 78
    target = _features(mouth_open=1.0, jaw_drop=1.0)
    face = target + _features(eye_open_R=HALF_SCORE_RMS, eye_open_L=HALF_SCORE_RMS)
    score = compare(face, target)
    assert score.areas["eyes"] == pytest.approx(50.0)
    assert score.areas["brows"] == score.areas["mouth"] == 100.0
    weights = {
        a: AREA_WEIGHTS[a] * (ACTIVE_BASE + min(area_rms(target, names), 1.0))
        for a, names in AREAS.items()
    }
    assert weights["mouth"] > 2 * weights["eyes"]  # the moved area counts more
    expected = sum(weights[a] * score.areas[a] for a in AREAS) / sum(weights.values())
    assert score.overall == pytest.approx(expected, abs=1e-9)
    # the same eye error against a target that moves the eyes instead costs more
    eyes_target = _features(eye_open_R=1.0, eye_open_L=1.0)
    eyes_face = eyes_target + _features(eye_open_R=HALF_SCORE_RMS, eye_open_L=HALF_SCORE_RMS)
    assert compare(eyes_face, eyes_target).overall < score.overall - 5


@pytest.fixture(scope="module")
def preset_targets():
    import content
    from analysis.avatar import AvatarFeatures

    boy = content.load_character("boy")
    presets = {name: content.load_preset(name) for name in content.PRESETS}
    avatar = AvatarFeatures(boy, presets)
    return {name: avatar.target(pose, name).relative for name, pose in presets.items()}


def test_every_preset_scores_100_against_itself_by_the_formula(preset_targets):
    # a difference of 1e-9 ranges is no difference to a child, and it steps around any
    # "identical features: 100" shortcut, so the formula itself must give 100
    rng = np.random.default_rng(3)
    assert len(preset_targets) >= 7
    for name, target in preset_targets.items():
        nudged = target + rng.uniform(-1e-9, 1e-9, len(target))
        score = compare(nudged, target)
        assert score.overall == pytest.approx(100.0, abs=1e-6), name
        assert all(s == pytest.approx(100.0, abs=1e-6) for s in score.areas.values()), name
        assert score.hint is None, name


def test_a_preset_is_nearest_to_itself(preset_targets):
    # every preset scores best against its own target (the match table in docs/analysis.md)
    for name, target in preset_targets.items():
        others = {o: compare(target, t).overall for o, t in preset_targets.items() if o != name}
        assert max(others.values()) < 100.0 - 1.0, (name, others)


def test_the_fitted_meter_weighs_the_areas_the_target_moves_too():
    # the game's meter (analysis.fitted) shares compare_weighted with its own fitted weights
    from analysis.fitted import load_model

    model = load_model()
    w = model.feature_weights
    target = _features(mouth_open=1.0, jaw_drop=1.0)
    face = target + _features(eye_open_R=model.half_score, eye_open_L=model.half_score)
    score = model.score(face, target)
    assert score.areas["eyes"] == pytest.approx(50.0)
    weights = {
        a: model.area_weights[a] * (model.active_base + min(area_rms(target, names, w), 1.0))
        for a, names in AREAS.items()
    }
    expected = sum(weights[a] * score.areas[a] for a in AREAS) / sum(weights.values())
    assert score.overall == pytest.approx(expected, abs=1e-9)


def test_every_fitted_preset_scores_100_against_itself_by_the_formula():
    from analysis.fitted import load_model

    model = load_model()
    rng = np.random.default_rng(4)
    assert len(model.presets) >= 7
    for name, target in model.presets.items():
        nudged = target + rng.uniform(-1e-9, 1e-9, len(target))
        assert model.score(nudged, target).overall == pytest.approx(100.0, abs=1e-6), name
        assert model.match(nudged)[0][0] == name
