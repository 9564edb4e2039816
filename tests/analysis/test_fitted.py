"""The fitted scoring (analysis.fitted, analysis.fit): known answers on synthetic faces and on
the committed parameters, the maths of the fitting, and real labelled photos (skipped, with a
message, when ../shared/data/faces is absent)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from analysis.features import FEATURES, MIRROR
from analysis.fit import (
    SIX,
    _auc,
    _balanced_weights,
    basis_poses,
    fit_softmax,
    person_folds,
)
from analysis.fitted import (
    DESCRIPTOR,
    FittedModel,
    descriptor,
    load_model,
    mirror_descriptor,
)
from bench.validity import faces_dir
from tests.analysis.conftest import synthetic_face, to_image


@pytest.fixture
def astronaut_png(tmp_path, astronaut_bgr):
    import cv2

    path = tmp_path / "astronaut.png"
    cv2.imwrite(str(path), astronaut_bgr)
    return path


@pytest.fixture(scope="module")
def model() -> FittedModel:
    return load_model()


def image_points(wider: float = 0.0, **kw) -> np.ndarray:
    """A synthetic face in image pixels; ``wider`` moves each mouth corner outwards (IOD)."""
    from analysis.layouts import SEMANTIC_INDEX

    p = synthetic_face(**kw)
    p[SEMANTIC_INDEX["mouth_corner_R"], 0] -= wider
    p[SEMANTIC_INDEX["mouth_corner_L"], 0] += wider
    return to_image(p)


def test_the_descriptor_of_a_mirrored_face_is_the_mirrored_descriptor():
    pts = image_points(brow_R=0.12, smile_L=0.1, mouth_open=0.2)
    flipped = pts.copy()
    flipped[:, 0] = 640 - flipped[:, 0]  # the image mirrored: the subject's R and L swap
    from analysis.layouts import SEMANTIC_INDEX

    names = list(SEMANTIC_INDEX)
    swap = [names.index(n[:-1] + ("L" if n.endswith("R") else "R")) if n[-2:] in ("_R", "_L")
            else i for i, n in enumerate(names)]  # fmt: skip
    flipped = flipped[swap]
    # without an image the appearance entries are unknown (NaN) on both sides
    assert np.allclose(descriptor(flipped), mirror_descriptor(descriptor(pts)), atol=1e-9,
                       equal_nan=True)  # fmt: skip
    assert len(descriptor(pts)) == len(DESCRIPTOR)


def test_a_face_at_its_own_neutral_is_placed_on_the_avatars_neutral(model):
    calm = image_points()
    # a webcam calibration counts fully (weight 1): the calm face itself is placed at 0
    assert np.array_equal(model.place(calm, descriptor(calm), weight=1.0), np.zeros(len(FEATURES)))
    # the fitted human neutral itself is placed at 0 too
    assert np.allclose(model.place_descriptor(model.neutral), 0.0)
    # one calm photo is shrunk towards the fitted neutral by a weight (the fitted one by default)
    d = descriptor(calm)
    for w in (0.3, model.calibration_weight):
        between = model.place_descriptor(d - w * (d - model.neutral))
        assert np.allclose(model.place(calm, d, weight=w), between)
    assert np.array_equal(
        model.place(calm, d), model.place(calm, d, weight=model.calibration_weight)
    )
    assert 0 <= model.calibration_weight < 1


def test_a_smile_is_placed_towards_joy_and_matched_to_joy(model):
    calm = image_points()
    smile = image_points(wider=0.15, smile_R=0.12, smile_L=0.12, mouth_open=0.1)
    placed = model.place(smile, descriptor(calm), weight=1.0)
    joy = model.presets["joy"]
    lift = [FEATURES.index("lip_corner_lift_R"), FEATURES.index("lip_corner_lift_L")]
    assert np.all(placed[lift] > 0.3) and np.all(joy[lift] > 0.3)
    ranking = [name for name, _ in model.match(placed)]
    assert ranking[0] == "joy"
    s = dict(model.match(placed))
    assert s["joy"].overall > s["neutral"].overall + 15 and s["joy"].overall > 50
    assert s["surprise"].overall < s["joy"].overall - 30


def test_raised_brows_and_an_open_mouth_are_surprise_not_joy(model):
    calm = image_points()
    wow = image_points(brow_R=0.15, brow_L=0.15, eyes=0.06, mouth_open=0.55)
    ranked = dict(model.match(model.place(wow, descriptor(calm), weight=1.0)))
    assert max(ranked, key=lambda n: ranked[n].overall) in ("surprise", "fear")
    assert ranked["surprise"].overall > ranked["joy"].overall + 20


def test_a_one_sided_preset_matches_on_either_side(model):
    disgust = model.presets["disgust"]
    flipped = disgust[list(MIRROR)]
    assert not np.allclose(flipped, disgust)  # the sneer is one-sided
    assert dict(model.match(flipped))["disgust"].overall == 100.0
    assert model.score(flipped, disgust).overall < 100.0


def test_the_score_distribution_gives_thresholds_it_can_invert(model):
    d = model.distribution
    assert d.same[len(d.same) // 2] > d.other[len(d.other) // 2] + 20  # same pairs score higher
    for fraction in (0.3, 0.5, 0.7):
        t = d.threshold_for(fraction)
        assert d.fraction_same_reaching(t) == pytest.approx(fraction, abs=1e-6)
    assert d.fraction_other_reaching(d.threshold_for(0.5)) < 0.25


def test_calm_check_accepts_a_calm_face_and_refuses_a_broad_smile(model):
    # the fitted human neutral itself (landmarks and appearance) is calm
    assert model.calm_check_descriptor(model.neutral).ok
    # the same face with a broad grin (its landmarks moved; the appearance of a grin unknown)
    calm, grin = image_points(), image_points(wider=0.2, smile_R=0.15, smile_L=0.15, mouth_open=0.2)
    d = model.neutral + (descriptor(grin) - descriptor(calm))
    check = model.calm_check_descriptor(d)
    assert not check.ok and check.area == "mouth" and check.hint
    assert check.score < check.limit < model.calm_check_descriptor(model.neutral).score


def test_the_parameter_file_is_small_and_says_what_it_was_fitted_on(model):
    from analysis.fitted import PARAMS_PATH

    # 6,330 appearance entries x 9 basis poses of weights (the face window, the eye band and
    # the face's texture): ~610 kB, 1.5 % of the 41 MB of photos it was fitted on, which the
    # game never needs
    assert PARAMS_PATH.stat().st_size < 700_000
    on = model.params["fitted_on"]
    assert on["faces"] > 1800 and on["people"] > 1000
    with pytest.raises(ValueError, match="schema"):
        FittedModel({"schema": "something else"})


# --- the fitting's maths ------------------------------------------------------------------------
def test_auc_known_answers():
    assert _auc([3, 4], [1, 2]) == 1.0
    assert _auc([1, 2], [3, 4]) == 0.0
    assert _auc([1, 3], [2, 2]) == 0.5
    assert _auc([2], [2]) == 0.5  # a tie counts half


def test_person_folds_keep_each_person_in_one_fold_and_balance_sizes():
    persons = ["a"] * 10 + ["b"] * 6 + ["c"] * 5 + [f"p{i}" for i in range(29)]
    folds = person_folds(persons, 5)
    for p in set(persons):
        assert len({f for f, q in zip(folds, persons, strict=True) if q == p}) == 1
    sizes = np.bincount(folds, minlength=5)
    assert sizes.max() - sizes.min() <= 1 and sizes.sum() == 50


def test_balanced_weights_give_every_class_the_same_total():
    labels = np.array(["joy"] * 6 + ["anger"] * 2)
    w = _balanced_weights(labels, 1.0)
    assert w[:6].sum() == pytest.approx(w[6:].sum()) and w.mean() == pytest.approx(1.0)
    assert np.allclose(_balanced_weights(labels, 0.0), 1.0)


def test_balanced_weights_let_no_person_outweigh_a_class():
    """A person's n photos of a class weigh n ** -0.5 each (their total grows as sqrt(n)), and
    the classes then get the same total (power 1)."""
    labels = np.array(["joy"] * 6 + ["anger"] * 2)
    persons = np.array(["a"] * 4 + ["b"] * 2 + ["c"] * 2)
    w = _balanced_weights(labels, 1.0, persons)
    assert w.mean() == pytest.approx(1.0)
    assert w[:6].sum() == pytest.approx(w[6:].sum())  # joy and anger alike
    assert w[:4].sum() / w[4:6].sum() == pytest.approx(np.sqrt(2))  # 4 photos vs 2: sqrt(2)
    assert np.allclose(w[:4], w[0]) and w[0] / w[4] == pytest.approx(np.sqrt(0.5))
    # one person's photos of two classes count apart
    mixed = _balanced_weights(np.array(["joy", "joy", "anger"]), 0.0, np.array(["a", "a", "a"]))
    assert mixed[0] == pytest.approx(mixed[1]) and mixed[2] / mixed[0] == pytest.approx(np.sqrt(2))


def test_against_calm_weighs_an_emotion_against_a_calm_face_only():
    """Known answers of against_calm: p(e) / (p(e) + p(neutral)), other emotions not diluting
    it; for the neutral target, p(neutral) against the likeliest expression."""
    from analysis.fitted import against_calm

    post = {"joy": 0.5, "surprise": 0.4, "neutral": 0.1}
    assert against_calm(post, "joy") == pytest.approx(0.5 / 0.6)
    assert against_calm(post, "surprise") == pytest.approx(0.8)
    assert against_calm({"neutral": 0.5, "joy": 0.3, "surprise": 0.2}, "neutral") == 0.625
    assert against_calm({"anger": 1.0}, "joy") == 0.5  # neither: undecided


def test_the_meter_blends_the_geometry_with_how_clearly_the_face_shows_the_emotion(model):
    """overall = (1 - own_blend) x geometry + own_blend x 100 x against_calm; the areas stay the
    geometry's (they say what to change)."""
    joy = model.presets["joy"]
    placed = 0.6 * joy
    geometry = model.score(placed, joy)
    s = model.score(placed, joy, emotions={"joy": 0.3, "surprise": 0.6, "neutral": 0.1},
                    emotion="joy")  # fmt: skip
    assert model.own_blend == 0.5
    assert s.overall == pytest.approx(0.5 * geometry.overall + 0.5 * 100 * 0.75)
    assert s.areas == geometry.areas


def test_a_calm_face_counts_at_its_own_weights_for_the_landmarks_and_for_the_look():
    """own_neutral: the landmarks and raw features at ``weight``, the appearance at
    ``look_weight`` (0 for a photo of another day, 1 for a webcam calibration)."""
    from analysis.fitted import _APPEARANCE_SLICE, own_neutral

    pop, own = np.zeros(len(DESCRIPTOR)), np.ones(len(DESCRIPTOR))
    look = np.zeros(len(DESCRIPTOR), bool)
    look[_APPEARANCE_SLICE] = True
    out = own_neutral(pop, own, 0.3)
    assert np.allclose(out[~look], 0.3) and np.allclose(out[look], 0.0)
    out = own_neutral(pop, own, 0.3, look_weight=1.0)
    assert np.allclose(out[~look], 0.3) and np.allclose(out[look], 1.0)
    assert np.allclose(own_neutral(pop, own, 1.0, 1.0), 1.0)


def test_the_still_search_pads_a_tight_crop_by_its_edge_and_scales_it_up():
    """StillSearch.prepared: each side padded by 30 % of the larger side (edge pixels
    repeated), then scaled up to 400 px; photo pixel p lands at (p + pad) x scale."""
    from analysis.faces import StillSearch

    image = np.full((100, 80), 40, np.uint8)
    image[-5:, -5:] = 120  # a corner unlike the photo's median grey (a constant border's)
    image[19:22, 49:52] = 250  # a bright dot at row 20, column 50
    img, scale, pad = StillSearch().prepared(image)
    assert (pad, scale, img.shape) == (30, 2.5, (400, 350))
    row, col = np.unravel_index(np.argmax(img), img.shape)
    assert abs(row - (20 + pad) * scale) <= 1.5 and abs(col - (50 + pad) * scale) <= 1.5
    assert img[10, 10] == 40 and img[390, 340] == 120  # the border repeats the edge pixels


def _calm_photo_world(offset: float, noise: float, seed: int):
    """Photos of 12 people (2 calm photos and 1 smile each, "points" unused) whose descriptors
    differ only in column 0, the smile adding 1.0 to it: each person's own offset (+-``offset``)
    and each photo's own ``noise``; and a placement that reads joy against calm from column 0
    alone (p(joy) = sigmoid(4 x)), the same for both folds."""
    from analysis.fit import OutOfFold, Photo, basis_poses, preset_features
    from analysis.fitted import DESCRIPTOR

    rng = np.random.default_rng(seed)
    names, basis = basis_poses(preset_features())
    weights = np.zeros((len(DESCRIPTOR) + 1, len(names)))
    weights[0, names.index("joy")] = 4.0
    weights[-1] = -30.0  # every other pose out of the question
    weights[-1, names.index("joy")] = weights[-1, names.index("neutral")] = 0.0
    placement = {"spread": [1.0] * len(DESCRIPTOR), "areas": [{
        "name": "face", "inputs": list(DESCRIPTOR), "features": list(FEATURES),
        "kind": "softmax", "weights": weights.tolist(), "basis": basis.tolist(),
        "basis_names": names}]}  # fmt: skip
    photos, rows = [], []
    for k in range(12):
        own = offset * (1 if k % 2 else -1)
        for n, emotion in enumerate(("neutral", "neutral", "happiness")):
            photos.append(Photo(f"p{k}_{n}.jpg", emotion, f"p{k}", (100, 100), "plain",
                                np.zeros((2, 2))))  # fmt: skip
            row = np.zeros(len(DESCRIPTOR))
            row[0] = own + rng.normal(0, noise) + (1.0 if emotion == "happiness" else 0.0)
            rows.append(row)
    oof = OutOfFold(np.zeros((len(photos), 1)), [], (placement, placement),
                    {f"p{k}": k % 2 for k in range(12)})  # fmt: skip
    return photos, np.array(rows), oof


def test_the_calm_photos_weight_is_fitted_to_what_a_calm_photo_tells():
    """Known answers of fit_calibration_weight: where people differ much more than their calm
    photos do, a calm photo counts fully (1); where people are alike and every photo is noisy,
    it counts nothing (0): subtracting it only adds its noise."""
    from analysis.fit import fit_calibration_weight

    photos, desc, oof = _calm_photo_world(offset=1.5, noise=0.02, seed=1)
    index = list(range(len(photos)))
    assert fit_calibration_weight(photos, desc, index, np.zeros(desc.shape[1]), oof) == 1.0
    photos, desc, oof = _calm_photo_world(offset=0.0, noise=0.4, seed=2)
    assert fit_calibration_weight(photos, desc, index, np.zeros(desc.shape[1]), oof) == 0.0


def test_the_placement_learns_a_one_sided_face_on_its_own_side():
    """fit_placement on a synthetic world whose raw entries carry the expression: a smile goes
    to joy; a sneer of the right brow to disgust and its mirror image (every photo is also
    fitted mirrored, under the mirrored pose) to disgust's mirror image, exactly mirrored."""
    from analysis.fit import Examples, fit_placement, preset_features
    from analysis.fitted import DESCRIPTOR_INDEX, _placement

    col = {n: DESCRIPTOR_INDEX[f"raw.{n}"]
           for n in ("brow_raise_R", "mouth_open", "lip_corner_lift_R", "lip_corner_lift_L")}  # fmt: skip
    moves = {"neutral": {}, "joy": {"lip_corner_lift_R": 1.0, "lip_corner_lift_L": 1.0},
             "disgust": {"brow_raise_R": -1.0, "mouth_open": 1.0}}  # fmt: skip
    rng = np.random.default_rng(3)
    rows, labels, persons = [], [], []
    for k in range(20):
        for label, move in moves.items():
            d = rng.normal(0.0, 0.05, len(DESCRIPTOR))
            for name, v in move.items():
                d[col[name]] += v
            rows.append(d)
            labels.append(label)
            persons.append(f"p{k}")
    ex = Examples(np.array(rows), np.array(labels), np.array(persons), np.arange(len(rows)))
    placement = _placement(fit_placement(ex, preset_features()))

    def face(label):
        d = np.zeros(len(DESCRIPTOR))
        for name, v in moves[label].items():
            d[col[name]] = v
        return d

    post = placement.emotions(face("joy"))
    assert max(post, key=post.get) == "joy"
    sneer = face("disgust")
    assert placement.emotions(sneer)["disgust"] > 0.6
    assert placement.emotions(mirror_descriptor(sneer))["disgust"] > 0.6
    right, left = placement.place(sneer), placement.place(mirror_descriptor(sneer))
    brow_r, brow_l = FEATURES.index("brow_raise_R"), FEATURES.index("brow_raise_L")
    assert right[brow_r] < -0.5 and abs(right[brow_l]) < 0.2  # disgust's preset: the right brow
    assert np.allclose(left, right[list(MIRROR)], atol=0.02)


def test_the_meters_feature_weights_are_the_inverse_within_emotion_variance():
    """fit_scoring: a feature whose placements scatter half as far around their own emotion's
    preset weighs four times as much; each area's weights have mean 1."""
    from analysis.fit import fit_scoring, preset_features
    from analysis.scoring import AREAS

    presets = preset_features()
    labels = np.array([SIX[i % 6] for i in range(1200)])
    target = np.array([presets[lab] for lab in labels])
    sd = np.full(len(FEATURES), 0.2)
    sd[FEATURES.index("mouth_open")] = 0.1
    placed = target + np.random.default_rng(4).normal(0.0, 1.0, target.shape) * sd
    w = fit_scoring(placed, labels, presets)["feature_weights"]
    assert w["mouth_open"] / w["mouth_width"] == pytest.approx(4.0, rel=0.2)
    assert w["brow_raise_R"] == pytest.approx(1.0, rel=0.1)
    for names in AREAS.values():
        assert np.mean([w[n] for n in names]) == pytest.approx(1.0, abs=1e-3)  # rounded


def test_the_calm_limit_is_the_score_nine_in_ten_neutral_photos_reach():
    """calm_limit: the 10th percentile of the neutral photos' scores against the neutral pose
    (other photos do not count)."""
    from types import SimpleNamespace

    from analysis.fit import calm_limit

    class Meter:  # scores a face by its first entry
        presets = {"neutral": np.zeros(1)}

        def score(self, placed, target, emotions=None, emotion=None):
            return SimpleNamespace(overall=float(placed[0]))

    placed = np.concatenate([np.arange(101.0), np.zeros(50)])[:, None]
    labels = np.array(["neutral"] * 101 + ["joy"] * 50)
    assert calm_limit(Meter(), placed, [{}] * len(labels), labels) == pytest.approx(10.0)


def test_softmax_fit_separates_separable_classes():
    rng = np.random.default_rng(3)
    x = np.vstack([rng.normal(-2, 0.5, (40, 2)), rng.normal(2, 0.5, (40, 2))])
    y = np.array([0] * 40 + [1] * 40)
    wb = fit_softmax(x, y, 2, np.ones(80), 1e-3)
    logits = x @ wb[:-1] + wb[-1]
    assert np.mean(np.argmax(logits, axis=1) == y) == 1.0


def test_a_column_penalized_hard_keeps_almost_no_weight_while_the_other_keeps_its_own():
    rng = np.random.default_rng(4)
    x = np.vstack([rng.normal(-1, 0.7, (60, 2)), rng.normal(1, 0.7, (60, 2))])
    y = np.array([0] * 60 + [1] * 60)
    both = fit_softmax(x, y, 2, np.ones(120), 0.01)
    one = fit_softmax(x, y, 2, np.ones(120), np.array([0.01, 100.0]))
    spread = lambda wb, i: abs(wb[i, 1] - wb[i, 0])  # noqa: E731
    # the two columns are alike: with one penalty they weigh alike
    assert spread(both, 1) > 0.5 * spread(both, 0) > 0.2
    # the hard penalty drives its column's weight near zero, the other column takes over
    assert spread(one, 1) < 0.05 * spread(one, 0)
    assert spread(one, 0) > spread(both, 0)


def test_the_basis_holds_every_preset_and_the_mirror_of_the_one_sided_ones(model):
    names, basis = basis_poses(model.presets)
    assert set(SIX) <= set(names) and "disgust~mirror" in names
    assert np.allclose(basis[names.index("disgust~mirror")], model.presets["disgust"][list(MIRROR)])


# --- real labelled photos -----------------------------------------------------------------------
needs_faces = pytest.mark.skipif(
    not (faces_dir() / "labels.csv").is_file(),
    reason=f"the labelled photos ({faces_dir()}) are absent",
)


def _photos(emotion: str, n: int, person: str | None = None) -> list[str]:
    import csv

    with open(faces_dir() / "labels.csv", newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if emotion in ("", r["emotion"])
                and person in (None, r["person"])]  # fmt: skip
    step = max(len(rows) // n, 1)
    return [str(faces_dir() / "images" / r["file"]) for r in rows[::step][:n]]


@needs_faces
def test_real_happy_photos_score_joy_higher_than_real_neutral_photos(tracker):
    from analysis.frames import load_image
    from analysis.pipeline import Gate, analyze_image

    model = load_model()

    def joy_scores(emotion):
        out = []
        for path in _photos(emotion, 12):
            r = analyze_image(load_image(path), tracker)
            if r.gate is Gate.OK:
                out.append(dict(model.match(r.relative))["joy"].overall)
        return np.array(out)

    happy, calm = joy_scores("happiness"), joy_scores("neutral")
    assert len(happy) >= 10 and len(calm) >= 10
    assert _auc(happy, calm) > 0.8 and np.median(happy) > np.median(calm) + 20


@needs_faces
def test_the_still_search_finds_small_tight_crops_the_plain_pass_misses(dlib_parts):
    from analysis.faces import find_face
    from analysis.frames import load_image

    detector, landmarker = dlib_parts
    found = {}
    # two people whose photos are small, tight web crops (about 100 px, chin or brows cut off)
    small = [p for who in ("FaridaJalal", "Dwarakish") for p in _photos("", 15, who)]
    for path in small:
        image = load_image(path)
        if max(image.shape[:2]) > 200:
            continue
        face, how = find_face(image, detector, landmarker)
        found[path] = how
        if face is not None:  # the landmarks are mapped back onto the photo's own pixels
            h, w = image.shape[:2]
            centre = face.points.mean(axis=0)
            assert 0 < centre[0] < w and 0 < centre[1] < h
            assert 0.3 * w < face.box[2] - face.box[0] < 1.6 * w
    assert len(found) >= 20
    plain = sum(h == "plain" for h in found.values())
    later = sum(h is not None and h != "plain" for h in found.values())
    assert later >= 0.25 * len(found) and later + plain > 1.5 * plain, found


# --- the command line ---------------------------------------------------------------------------
def test_match_refuses_a_turned_head_with_a_clear_error(astronaut_png, monkeypatch, capsys):
    from analysis import pipeline
    from game.cli import main

    monkeypatch.setattr(pipeline.GateLimits, "allows", lambda self, pose: False)
    code = main(["match", "--image", str(astronaut_png), "--character", "boy", "--json"])
    captured = capsys.readouterr()
    assert code == 2 and "look at the camera" in captured.err
    assert "NaN" not in captured.out and captured.out == ""


def test_a_closed_pipe_ends_quietly(astronaut_png):
    code = (
        "import sys; from game.cli import main; "
        f"sys.exit(main(['analyze', {str(astronaut_png)!r}, '--json']))"
    )
    proc = subprocess.run(
        f"{sys.executable} -c {json.dumps(code)} | head -c 20",
        shell=True, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.stdout.startswith("{")
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr
