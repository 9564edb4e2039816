"""Features from semantic points: invariances, directions, neutral, ranges, calibration."""

import numpy as np
import pytest

from analysis.features import (
    AVATAR_RANGE_FLOOR,
    FEATURE_INDEX,
    FEATURES,
    HUMAN_RANGE,
    Calibration,
    Neutral,
    face_frame,
    mirror_features,
    range_from_samples,
    raw_features,
    relative_features,
)
from analysis.layouts import LAYOUTS, SEMANTIC_INDEX, points_array, semantic_points
from engine.character import SEMANTIC_POINTS
from tests.analysis.conftest import synthetic_face, to_image

F = FEATURE_INDEX


def test_face_frame_unit_is_the_inter_ocular_distance():
    q = face_frame(synthetic_face(), y_down=False)
    eye_r = 0.5 * (q[SEMANTIC_INDEX["eye_inner_R"]] + q[SEMANTIC_INDEX["eye_outer_R"]])
    eye_l = 0.5 * (q[SEMANTIC_INDEX["eye_inner_L"]] + q[SEMANTIC_INDEX["eye_outer_L"]])
    np.testing.assert_allclose(eye_r, [-0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(eye_l, [0.5, 0.0], atol=1e-12)


@pytest.mark.parametrize("angle", [-25.0, 0.0, 17.0])
@pytest.mark.parametrize("scale", [40.0, 300.0])
def test_features_ignore_position_size_and_roll(angle, scale):
    face = synthetic_face(brow_L=0.1, mouth_open=0.2, smile_R=0.05)
    reference = raw_features(face, y_down=False)
    image = to_image(face, scale=scale, angle_deg=angle, offset=(123.0, 321.0))
    np.testing.assert_allclose(raw_features(image, y_down=True), reference, atol=1e-9)


def test_known_feature_values_of_the_synthetic_face():
    f = raw_features(synthetic_face(), y_down=False)
    assert f[F["eye_open_R"]] == pytest.approx(0.10)
    assert f[F["brow_raise_L"]] == pytest.approx((0.30 + 0.36 + 0.28) / 3)
    assert f[F["inner_brow_gap"]] == pytest.approx(0.46)
    assert f[F["brow_tilt"]] == pytest.approx(0.02)
    assert f[F["mouth_open"]] == 0.0
    assert f[F["mouth_width"]] == pytest.approx(0.84)
    assert f[F["lip_corner_lift_R"]] == pytest.approx(-1.0 + 0.68)
    assert f[F["jaw_drop"]] == pytest.approx(1.6 - 0.68)


def test_each_expression_moves_its_own_features():
    base = raw_features(synthetic_face(), y_down=False)
    d = raw_features(synthetic_face(brow_R=0.1), y_down=False) - base
    assert d[F["brow_raise_R"]] == pytest.approx(0.1) and d[F["brow_raise_L"]] == 0
    d = raw_features(synthetic_face(mouth_open=0.3), y_down=False) - base
    assert d[F["mouth_open"]] == pytest.approx(0.3)
    assert d[F["jaw_drop"]] == pytest.approx(0.18)
    assert d[F["mouth_roundness"]] > 0.3
    d = raw_features(synthetic_face(smile_L=0.08), y_down=False) - base
    assert d[F["lip_corner_lift_L"]] == pytest.approx(0.08) and d[F["lip_corner_lift_R"]] == 0
    d = raw_features(synthetic_face(eyes=-0.08), y_down=False) - base
    assert d[F["eye_open_R"]] == pytest.approx(-0.08)


def test_sides_are_the_subjects_own_in_an_unmirrored_image():
    # the subject's right eye is on the image's left: a raised R brow stays R after to_image
    raised = to_image(synthetic_face(brow_R=0.12))
    f = raw_features(raised)
    assert f[F["brow_raise_R"]] - f[F["brow_raise_L"]] == pytest.approx(0.12)
    # flipping the image (a mirrored frame) would swap the sides: mirror_features undoes that
    swapped = mirror_features(f)
    assert swapped[F["brow_raise_L"]] - swapped[F["brow_raise_R"]] == pytest.approx(0.12)
    assert swapped[F["mouth_open"]] == f[F["mouth_open"]]


def test_relative_features_are_zero_at_neutral_and_scaled_by_range():
    raw = raw_features(synthetic_face(), y_down=False)
    neutral = Neutral.from_raw(raw)
    np.testing.assert_allclose(neutral.relative(raw), 0.0, atol=1e-12)
    half_range = 0.5 * HUMAN_RANGE[F["mouth_open"]]
    open_raw = raw_features(synthetic_face(mouth_open=half_range), y_down=False)
    assert neutral.relative(open_raw)[F["mouth_open"]] == pytest.approx(0.5)
    # clipped at +-1.5
    assert relative_features(raw + 10, raw, HUMAN_RANGE).max() == 1.5


def test_a_neutral_with_parted_lips_keeps_a_closed_mouth_reference():
    raw = raw_features(synthetic_face(mouth_open=0.2), y_down=False)
    n = Neutral.from_raw(raw)
    assert n.values[F["mouth_open"]] == 0.05
    assert n.relative(raw)[F["mouth_open"]] > 0.3


def test_calibration_takes_the_median_and_ignores_extra_frames():
    cal = Calibration(frames=5)
    samples = [
        raw_features(synthetic_face(brow_R=b), y_down=False) for b in (0, 0.01, 0.02, 0.5, 0.0)
    ]
    for s in samples:
        cal.add(s)
    cal.add(raw_features(synthetic_face(brow_R=9.0), y_down=False))
    assert cal.done and cal.progress == 1.0
    result = cal.result()
    assert result.source == "calibrated"
    assert result.values[F["brow_raise_R"]] == pytest.approx(
        np.median([s[F["brow_raise_R"]] for s in samples])
    )
    assert Calibration(3).result().source == "prior"
    with pytest.raises(ValueError):
        Calibration(0)


def test_range_from_samples_uses_the_largest_deviation_with_a_floor():
    n = np.zeros(len(FEATURES))
    s1 = np.zeros(len(FEATURES))
    s1[F["mouth_open"]] = 2.0
    s2 = np.zeros(len(FEATURES))
    s2[F["mouth_open"]] = -3.0
    r = range_from_samples(n, [s1, s2])
    assert r[F["mouth_open"]] == 3.0
    assert r[F["eye_open_R"]] == pytest.approx(AVATAR_RANGE_FLOOR[F["eye_open_R"]])


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_every_layout_maps_every_semantic_point(layout):
    count, table = LAYOUTS[layout]
    assert set(table) == set(SEMANTIC_POINTS)
    assert all(0 <= i < count for idx in table.values() for i in idx)
    landmarks = np.arange(count * 2, dtype=float).reshape(count, 2)
    pts = semantic_points(landmarks, layout)
    assert pts.shape == (len(SEMANTIC_POINTS), 2)
    with pytest.raises(ValueError, match=str(count)):
        semantic_points(landmarks[:-1], layout)


def test_ibug68_mapping_picks_the_documented_points():
    lm = np.zeros((68, 2))
    lm[:, 0] = np.arange(68)
    pts = semantic_points(lm, "ibug68")
    assert pts[SEMANTIC_INDEX["chin"], 0] == 8
    assert pts[SEMANTIC_INDEX["eye_top_R"], 0] == 37.5
    assert pts[SEMANTIC_INDEX["mouth_corner_L"], 0] == 54


def test_points_array_names_what_is_missing():
    pts = dict(zip(SEMANTIC_POINTS, synthetic_face(), strict=True))
    np.testing.assert_array_equal(points_array(pts), synthetic_face())
    del pts["chin"]
    with pytest.raises(ValueError, match="chin"):
        points_array(pts)


def test_degenerate_face_is_refused():
    with pytest.raises(ValueError, match="eyes"):
        raw_features(np.zeros((len(SEMANTIC_POINTS), 2)))
