"""The performance mapping (analysis.performance): a face → the fitted blend of preset poses →
canvas curves → SKC. Synthetic faces (no photos needed); the committed fitted model."""

import numpy as np
import pytest

import content
from analysis.drivers import joint_displacements, mirror_shape
from analysis.fitted import load_model
from analysis.layouts import SEMANTIC_INDEX
from analysis.performance import Performance, descriptor_shape, face_descriptor
from engine.solve import solve

from .conftest import synthetic_face, to_image

CHARACTERS = content.shipped_ids()


@pytest.fixture(scope="module")
def presets():
    return {name: content.load_preset(name) for name in content.PRESETS}


@pytest.fixture(scope="module", params=CHARACTERS)
def perf(request, presets):
    return Performance(content.load_character(request.param).rig, presets)


def desc_of(**kw):
    """A synthetic face seen by a camera (pixels, y down, rolled 8°) → its human descriptor."""
    return face_descriptor(to_image(synthetic_face(**kw), scale=110, angle_deg=8))


NEUTRAL = desc_of()
SMILE = desc_of(smile_R=0.15, smile_L=0.15)
SURPRISE = desc_of(brow_R=0.12, brow_L=0.12, mouth_open=0.4, eyes=0.04)


def moved(perf, joints, name):
    rig = perf.rig
    return joints[rig.joint_index[name]] - rig.neutral[rig.joint_index[name]]


def joints_of(perf, d, **kw):
    return solve(perf.rig, perf.pose(d, NEUTRAL, 1.0, **kw))


def mirror_joints(rig, joints):
    """The joints of the mirror image: R <-> L swapped, model x negated."""
    out = np.empty_like(joints)
    for j in rig.joints:
        parts = j.name.split("_")
        other = "_".join({"R": "L", "L": "R"}.get(p, p) for p in parts)
        out[rig.joint_index[other]] = joints[rig.joint_index[j.name]] * (-1.0, 1.0, 1.0)
    return out


def test_the_basis_poses_are_the_presets_exactly(perf, presets):
    for name in ("joy", "sadness", "anger", "fear", "disgust", "surprise"):
        a, b = solve(perf.rig, presets[name]), solve(perf.rig, perf.basis_pose(name))
        assert np.abs(a - b).max() < 1e-9, name


def test_the_mirrored_sneer_is_the_sneer_seen_in_a_mirror(perf):
    sneer = solve(perf.rig, perf.basis_pose("disgust"))
    other = solve(perf.rig, perf.basis_pose("disgust~mirror"))
    assert np.abs(other - mirror_joints(perf.rig, sneer)).max() < 0.005 * perf.rig.size
    assert np.abs(other - sneer).max() > 0.03 * perf.rig.size  # one-sided: it does differ


def test_the_weights_are_the_fitted_placement(perf, presets):
    """Unsharpened, Σ_k (p_k(face) − p_k(neutral)) × basis features is what
    FittedModel.place_descriptor gives: the pose blends the poses the fitted placement says the
    face shows (sharpened, the same poses lean further towards the likeliest)."""
    model = load_model()
    perf = Performance(perf.rig, presets, sharpen=1.0)
    from analysis.features import FEATURE_INDEX

    for d, neutral, weight in (
        (SMILE, None, None),
        (SURPRISE, NEUTRAL, 1.0),
        (SMILE, NEUTRAL, None),
    ):
        placed = model.place_descriptor(d, neutral, weight)
        for area, dp in perf.weights(d, neutral, weight):
            assert abs(dp.sum()) < 1e-9  # centred: a face at its neutral moves nothing
            cols = [FEATURE_INDEX[f] for f in area.features]
            assert np.allclose(dp @ area.basis, placed[cols], atol=1e-9)


def test_the_neutral_gives_the_neutral_joints(perf):
    assert np.abs(joints_of(perf, NEUTRAL) - perf.rig.neutral).max() < 1e-9
    assert np.abs(solve(perf.rig, perf.neutral_pose()) - perf.rig.neutral).max() < 1e-9
    fitted = load_model().neutral  # the fitted human neutral, no calibration
    assert np.abs(solve(perf.rig, perf.pose(fitted)) - perf.rig.neutral).max() < 1e-9


def test_a_pose_is_canvas_curves_for_every_region(perf):
    pose = perf.pose(SMILE, NEUTRAL, 1.0)
    assert set(pose.curves) == {r.name for r in perf.rig.regions}
    for curve in pose.curves.values():
        assert curve.kind == "canvas"
        assert curve.points.min() >= 0.0 and curve.points.max() <= 1.0


def test_a_smile_is_mostly_joy_and_lifts_both_corners_alike(perf):
    area, dp = perf.weights(SMILE, NEUTRAL, 1.0)[0]
    assert area.basis_names[int(np.argmax(dp))] == "joy"
    joints = joints_of(perf, SMILE)
    r, lft = moved(perf, joints, "mouth_corner_R"), moved(perf, joints, "mouth_corner_L")
    assert r[1] > 0.015 * perf.rig.size and lft[1] > 0.015 * perf.rig.size
    assert abs(r[1] - lft[1]) < 0.002 * perf.rig.size  # not lopsided
    assert abs(r[0] + lft[0]) < 0.002 * perf.rig.size  # both corners out alike


def test_a_mouth_off_the_eye_midline_still_smiles_evenly(perf, presets):
    """A crooked smile or a turned head puts the mouth beside the eyes' midline: the avatar's
    mouth must not be pulled to one side (the lopsided smile of docs/become.md)."""
    face = synthetic_face(smile_R=0.12, smile_L=0.12)
    for n in ("mouth_corner_R", "mouth_corner_L", "lip_top", "lip_bottom", "lip_inner_top",
              "lip_inner_bottom"):  # fmt: skip
        face[SEMANTIC_INDEX[n], 0] += 0.06
    lively = Performance(perf.rig, presets, lively=1.0)
    joints = solve(perf.rig, lively.pose(face_descriptor(to_image(face)), NEUTRAL, 1.0))
    r, lft = moved(perf, joints, "mouth_corner_R"), moved(perf, joints, "mouth_corner_L")
    assert abs(r[0] + lft[0]) < 0.004 * perf.rig.size
    assert abs(r[1] - lft[1]) < 0.004 * perf.rig.size


def test_surprise_opens_the_mouth_and_raises_the_brows(perf):
    joints = joints_of(perf, SURPRISE)
    assert moved(perf, joints, "lip_lower_mid")[1] < -0.02 * perf.rig.size
    assert moved(perf, joints, "chin")[1] < -0.01 * perf.rig.size
    for name in ("brow_R_mid", "brow_L_mid"):
        assert moved(perf, joints, name)[1] > 0.005 * perf.rig.size


def test_a_mirror_pairs_sides_as_a_mirror_does(presets):
    """The subject raises their LEFT brow. Face to face (a photo) the avatar's left brow
    rises more; in a mirror the brow on the same side of the screen, the avatar's RIGHT."""
    perf = Performance(content.load_character("boy").rig, presets, lively=1.0, blend=0.0)
    face = desc_of(brow_L=0.12)
    plain = solve(perf.rig, perf.pose(face, NEUTRAL, 1.0, mirrored=False))
    mirror = solve(perf.rig, perf.pose(face, NEUTRAL, 1.0, mirrored=True))
    size = perf.rig.size
    assert moved(perf, plain, "brow_L_mid")[1] > 0.005 * size
    assert abs(moved(perf, plain, "brow_R_mid")[1]) < 1e-9
    assert moved(perf, mirror, "brow_R_mid")[1] > 0.005 * size
    assert abs(moved(perf, mirror, "brow_L_mid")[1]) < 1e-9
    # the fitted blend pairs sides the same way: the mirrored pose is the plain one mirrored
    full = Performance(perf.rig, presets)
    a = solve(full.rig, full.pose(face, NEUTRAL, 1.0, mirrored=True))
    b = solve(full.rig, full.pose(face, NEUTRAL, 1.0, mirrored=False))
    assert np.abs(a - mirror_joints(full.rig, b)).max() < 0.01 * size


def test_a_wide_smile_is_clipped_alike_on_both_sides(perf, presets):
    """The one-sided sneer reaches further on one side: the limits must not follow it there
    (a wide smile clipped on one side only is lopsided)."""
    lively = Performance(perf.rig, presets, lively=3.0)
    wide = desc_of(smile_R=0.4, smile_L=0.4)
    moves = lively.moves(wide, NEUTRAL, 1.0)
    assert np.any(moves <= lively.low + 1e-12)  # the limits do bind
    joints = solve(perf.rig, lively.pose(wide, NEUTRAL, 1.0))
    for part in ("mouth_corner", "lip_upper", "lip_lower", "cheek"):
        r = moved(perf, joints, part + "_R" + ("_outer" if part == "cheek" else ""))
        lft = moved(perf, joints, part + "_L" + ("_outer" if part == "cheek" else ""))
        assert abs(r[1] - lft[1]) < 0.003 * perf.rig.size, part
        assert abs(r[0] + lft[0]) < 0.003 * perf.rig.size, part


def test_wild_faces_are_clipped_to_the_presets_reach(perf):
    wild = desc_of(mouth_open=5.0, brow_R=3.0, smile_L=2.0)
    moves = perf.moves(wild, NEUTRAL, 1.0)
    assert np.all(moves <= perf.high + 1e-12) and np.all(moves >= perf.low - 1e-12)
    assert np.all(np.isfinite(solve(perf.rig, perf.pose(wild, NEUTRAL, 1.0))))


def test_a_character_without_the_presets_cannot_follow_a_face(presets):
    rig = content.load_character("boy").rig
    with pytest.raises(ValueError, match="joy"):
        Performance(rig, {k: v for k, v in presets.items() if k != "joy"})


def test_joint_displacements_known_answer():
    neutral = descriptor_shape(NEUTRAL)
    face = neutral.copy()
    face[SEMANTIC_INDEX["eye_top_R"], 1] += 0.05  # the right eye opens by 0.05
    face[SEMANTIC_INDEX["chin"]] += (0.3, -0.2)  # the chin drops (and slides: x is not used)
    for n in ("mouth_corner_R", "mouth_corner_L", "lip_top"):  # the mouth slides: not used
        face[SEMANTIC_INDEX[n], 0] += 0.1
    face[SEMANTIC_INDEX["mouth_corner_L"], 0] += 0.04  # the left corner widens
    names = ("lid_R_mid", "lid_R_outer", "chin", "brow_R_mid", "mouth_corner_L", "lip_upper_mid")
    d = joint_displacements(face, neutral, names)
    # canvas directions: y down, so "up" is negative; x from the corners' mean (0.12)
    expected = [[0, -0.05], [0, -0.02], [0, 0.2], [0, 0], [0.02, 0], [-0.02, 0]]
    assert np.allclose(d, expected, atol=1e-12)


def test_mirror_shape_swaps_sides_and_flips_x():
    s = descriptor_shape(desc_of(smile_R=0.2))
    m = mirror_shape(s)
    right, left = SEMANTIC_INDEX["mouth_corner_R"], SEMANTIC_INDEX["mouth_corner_L"]
    assert np.allclose(m[left], s[right] * [-1, 1])
    assert np.allclose(mirror_shape(m), s)


def test_the_descriptor_shape_is_the_face_frame():
    from analysis.features import face_frame

    pts = to_image(synthetic_face(smile_R=0.1), scale=90, angle_deg=-10)
    assert np.allclose(descriptor_shape(face_descriptor(pts)), face_frame(pts), atol=1e-12)


def test_the_weights_rule_prefers_liveliness_within_the_tolerance():
    from analysis.performance_fit import pick

    table = {(0.0, 1.3): 0.652, (0.1, 1.3): 0.649, (0.2, 1.3): 0.640, (0.1, 1.0): 0.6495}
    assert pick(table, 0.005) == (0.1, 1.0)  # the livelier, then the better of the near ones
    assert pick(table, 0.0) == (0.0, 1.3)  # no tolerance: the best alone
    assert pick(table, 0.02) == (0.2, 1.3)
    # the committed rule: the best on the training folds, an exact tie to the livelier
    tie = {(0.1, 1.0, 1.0, 1.0, 2.0): 0.679, (0.2, 0.8, 1.0, 1.0, 2.0): 0.677,
           (0.2, 1.0, 1.0, 1.0, 2.0): 0.679, (0.0, 1.0, 1.0, 1.0, None): 0.625}  # fmt: skip
    assert pick(tie) == (0.2, 1.0, 1.0, 1.0, 2.0)


def test_check_figures_known_answer():
    from analysis.performance_fit import Check

    c = Check("boy", False)
    for label, answer in [("joy", "joy"), ("joy", "neutral"), ("neutral", "neutral")]:
        c.add(label, answer, 0)
    assert c.total == 3 and c.top1 == pytest.approx(2 / 3)
    assert c.per_class() == {"joy": 0.5, "neutral": 1.0} and c.balanced == pytest.approx(0.75)
    assert c.confusion(("joy", "neutral")) == {
        "joy": {"joy": 1, "neutral": 1},
        "neutral": {"joy": 0, "neutral": 1},
    }


def test_a_model_with_one_softmax_per_area_moves_each_region_by_its_area(presets):
    """The brows follow the brows' model, the lids the eyes', the rest the mouth's: with the
    three areas all copies of the one committed model the pose is the same; with the brows'
    weights zeroed (p uniform, so no move) only the brows stay calm."""
    import copy

    from analysis.fitted import FittedModel
    from analysis.scoring import AREAS

    base = load_model()
    params = copy.deepcopy(dict(base.params))

    def split(face):  # one softmax area -> the same softmax for each of the three areas
        feats = list(face["features"])
        out = []
        for name in ("brows", "eyes", "mouth"):
            a = copy.deepcopy(face)
            a["name"] = name
            a["features"] = list(AREAS[name])
            a["basis"] = [[row[feats.index(f)] for f in AREAS[name]] for row in face["basis"]]
            out.append(a)
        return out

    for placement in params["placements"].values():
        if isinstance(placement, dict):  # (a string names another kind's placement)
            placement["areas"] = split(placement["areas"][0])
    rig = content.load_character("boy").rig
    from analysis.performance import WEIGHTS_GEOMETRY as GEO  # the probabilities' path

    one = Performance(rig, presets, base, GEO)
    three = Performance(rig, presets, FittedModel(params), GEO)
    assert np.allclose(one.moves(SURPRISE, NEUTRAL, 1.0), three.moves(SURPRISE, NEUTRAL, 1.0))
    for placement in params["placements"].values():
        if isinstance(placement, dict):  # the brows' model: uniform, whatever the face
            brows = placement["areas"][0]
            brows["weights"] = np.zeros_like(np.asarray(brows["weights"])).tolist()
    calm_brows = Performance(rig, presets, FittedModel(params), GEO, lively=0.0)
    joints = solve(rig, calm_brows.pose(SURPRISE, NEUTRAL, 1.0))
    assert np.abs(moved(calm_brows, joints, "brow_R_mid")).max() < 1e-9
    assert moved(calm_brows, joints, "lip_lower_mid")[1] < -0.02 * rig.size


def test_the_check_fits_the_folds_as_the_validity_check_does():
    """On real labelled photos (a twelfth of them): the `match` answers of
    analysis.performance_fit's per-fold models give exactly analysis.fit.validity's top-1 (the
    same folds, the same fits), and the poses' answers are figures of the same photos."""
    from pathlib import Path

    faces = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "faces"
    if not (faces / "labels.csv").exists():
        pytest.skip(f"the labelled photos are not at {faces} (needed for this test)")
    from analysis.fit import descriptors, fold_fits, load_photos, preset_features, validity
    from analysis.performance import WEIGHTS_GEOMETRY
    from analysis.performance_fit import check

    photos = load_photos(faces)[::12]
    chars = {"boy": content.load_character("boy")}
    poses = {n: content.load_preset(n) for n in content.PRESETS}
    # two folds, each meter on two inner folds (a placement fit is ~10 s however few the photos)
    result = check(photos, chars, poses, k=2, grid=(WEIGHTS_GEOMETRY,), inner=2)
    presets = preset_features()
    fits = fold_fits(photos, descriptors(photos), presets, 2, inner=2)
    match, pose = result.get("match"), result.get("boy")
    v = validity(photos, k=2, presets=presets, fits=fits)
    assert match.total == pose.total == v.examples
    assert match.top1 == pytest.approx(v.top1, abs=1e-12)
    assert pose.top1 > 0.4  # chance is 1/6
    assert result.picked == [WEIGHTS_GEOMETRY] * 2


def test_the_meters_weights_at_a_low_temperature_pose_matchs_answer(presets):
    """Weights from the fitted meter's scores: cold (temperature 0.01), without the child's own
    moves, the pose is exactly the preset ``match`` ranks first; the neutral stays the neutral."""
    rig = content.load_character("boy").rig
    cold = Performance(rig, presets, lively=0.0, blend=1.0, temperature=0.01)
    model = cold.model
    for d in (desc_of(smile_R=0.3, smile_L=0.3), desc_of(brow_R=0.3, brow_L=0.3, mouth_open=0.8)):
        answer = model.match(model.place_descriptor(d, NEUTRAL, 1.0))[0][0]
        assert answer != "neutral"
        joints = solve(rig, cold.pose(d, NEUTRAL, 1.0))
        assert np.abs(joints - solve(rig, presets[answer])).max() < 1e-6, answer
    assert np.abs(solve(rig, cold.pose(NEUTRAL, NEUTRAL, 1.0)) - rig.neutral).max() < 1e-9
    warm = Performance(rig, presets, lively=0.0, blend=1.0, temperature=8.0)
    dw = warm.score_weights(desc_of(smile_R=0.3, smile_L=0.3), NEUTRAL, 1.0)
    assert abs(dw.sum()) < 1e-9 and 0 < dw.max() < 1  # warm: a blend, centred


def test_the_weights_follow_the_kind_of_meter(presets):
    from analysis.performance import WEIGHTS_GEOMETRY, WEIGHTS_POSTERIOR, fitted_weights

    class Meter:
        own_blend = 0.5

    assert fitted_weights(Meter()) == WEIGHTS_POSTERIOR
    Meter.own_blend = 0.0
    assert fitted_weights(Meter()) == WEIGHTS_GEOMETRY
    rig = content.load_character("boy").rig
    perf = Performance(rig, presets, weights=WEIGHTS_POSTERIOR, lively=0.0)
    assert perf.settings == (0.0, *WEIGHTS_POSTERIOR[1:]) and perf.temperature == 2.0
    with pytest.raises(TypeError):
        Performance(rig, presets, livelyness=1.0)


def test_sharpening_raises_the_probabilities_to_a_power_and_renormalizes(presets):
    """Known answer of the SHARPEN / MIX weights (the geometry meter's mapping): q = p^2 / sum,
    mixed half and half with p."""
    rig = content.load_character("boy").rig
    perf = Performance(rig, presets, sharpen=2.0, mix=0.5)
    p = np.array([0.5, 0.25, 0.25])
    q = np.array([2 / 3, 1 / 6, 1 / 6])
    assert np.allclose(perf._sharp(p), 0.5 * p + 0.5 * q)
    assert np.isclose(perf._sharp(p).sum(), 1.0)
    assert np.array_equal(Performance(rig, presets, sharpen=1.0)._sharp(p), p)


def _match_first(model, d, neutral):
    """`buildaface match`'s answer among the six classes (fear left out, as the check does)."""
    from analysis.reading import READ_CLASSES

    ranked = model.match(
        model.place_descriptor(d, neutral, 1.0),
        emotions=model.emotions_descriptor(d, neutral, 1.0),
    )
    return next(name for name, _score in ranked if name in READ_CLASSES)


@pytest.mark.parametrize("cid", CHARACTERS)
def test_the_reading_check_makes_the_pose_read_as_match_and_still_follow_the_face(cid, presets):
    """Eyes widening from calm: with the committed weights the mapping's own pose reads as
    surprise (or sadness) where `match` still says neutral (eyes ~0.09 IOD); the reading check
    pulls it a little (a third of the way to the preset at most) so every pose along the way
    reads as `match`'s answer, leaves the poses that already did exactly as they were, and the
    largest change from one step to the next stays the mapping's own (its softmax switches
    between the presets there too)."""
    from analysis.reading import Reading
    from game.camera.performer import Performer

    ch = content.load_character(cid)
    model = load_model()
    plain = Performance(ch.rig, presets, model)
    read = Performance(ch.rig, presets, model, reading=Reading(ch, presets))
    steps = {"plain": 0.0, "read": 0.0}
    prev: dict = {}
    pulled = []
    for k in range(61):
        d = desc_of(eyes=0.12 * k / 60)
        want = _match_first(model, d, NEUTRAL)
        mine, theirs = plain.solved(d, NEUTRAL, 1.0), read.solved(d, NEUTRAL, 1.0)
        assert theirs.want == want
        assert read.reading.answer(model, theirs.joints) == want, k
        if theirs.pull == 0.0:
            assert theirs.read == want
            assert np.array_equal(theirs.joints, mine.joints)
        else:
            assert theirs.read != want and read.reading.answer(model, mine.joints) != want
            pulled.append(k)
            assert 0.0 < theirs.pull <= 0.5
        for name, s in (("plain", mine), ("read", theirs)):
            if name in prev:
                steps[name] = max(steps[name], Performer.pose_distance(prev[name], s.pose))
            prev[name] = s.pose
    # around eyes 0.09 (steps 45-46 on the committed model): the mapping alone reads otherwise
    assert pulled and all(30 <= k <= 60 for k in pulled), pulled
    assert steps["read"] <= 1.25 * steps["plain"]


def test_the_pull_is_the_smallest_share_found_by_bisection(presets):
    """Known answer: a reading that says the face's answer only from 30 % of the way to the
    preset on gets a pull of 0.3125 (5 halvings: 0.5 yes, 0.25 no, 0.375 yes, 0.3125 yes,
    0.28125 no), and the pose is exactly that share of the line between the mapping's pose and
    the preset's."""
    from analysis.performance import Solved
    from analysis.reading import READ_STEPS, Reading

    assert READ_STEPS == 5
    ch = content.load_character("boy")
    model = load_model()
    real = Reading(ch, presets)
    perf = Performance(ch.rig, presets, model, reading=real)
    d = desc_of(smile_R=0.3, smile_L=0.3)
    scores = perf.meter_scores(d, NEUTRAL, 1.0)
    top = perf.first(scores[0])
    assert top == "joy"
    start, goal = perf.moves(d, NEUTRAL, 1.0, scores=scores), perf._basis_moves("joy")
    line = {a: solve(ch.rig, perf.pose_from_moves((1 - a) * start + a * goal))
            for a in (0.0, 0.5, 0.25, 0.375, 0.3125, 0.28125)}  # fmt: skip

    class Stub(Reading):
        def __init__(self):
            self.targets, self.seen = real.targets, []

        def answer(self, model, joints):
            a = min(line, key=lambda a: np.abs(line[a] - joints).max())
            assert np.abs(line[a] - joints).max() < 1e-12
            self.seen.append(a)
            return "joy" if a >= 0.3 else "neutral"

    perf.reading = Stub()
    out = perf.solved(d, NEUTRAL, 1.0)
    assert isinstance(out, Solved) and (out.want, out.read) == ("joy", "neutral")
    assert out.pull == 0.3125
    assert perf.reading.seen == [0.0, 0.5, 0.25, 0.375, 0.3125, 0.28125]
    assert np.abs(out.joints - line[0.3125]).max() < 1e-12
    assert perf.pose(d, NEUTRAL, 1.0).curves.keys() == out.pose.curves.keys()


@pytest.mark.parametrize("cid", CHARACTERS)
def test_the_reading_is_matchs_meter_on_the_characters_targets(cid, presets):
    """Reading.scores computes the meter for every target at once: the same scores (1e-9) and
    the same answer as FittedModel.match on the solved poses, for the basis poses, halfway
    blends of two of them and random poses within the limits."""
    from analysis.reading import Reading

    ch = content.load_character(cid)
    model = load_model()
    reading = Reading(ch, presets)
    perf = Performance(ch.rig, presets, model)
    names = ("neutral", "joy", "sadness", "anger", "fear", "disgust", "disgust~mirror", "surprise")
    moves = [perf._basis_moves(n) for n in names]
    moves += [0.5 * (a + b) for k, a in enumerate(moves) for b in moves[k + 1 :]]
    rng = np.random.default_rng(3)
    moves += [perf.low + rng.random(perf.low.shape) * (perf.high - perf.low) for _ in range(20)]
    answers = set()
    for m in moves:
        joints = solve(ch.rig, perf.pose_from_moves(m))
        rel = reading.features.relative_joints(joints)
        ranked = model.match(rel, reading.targets)
        mine = reading.scores(model, rel)
        assert mine.keys() == reading.targets.keys()
        for name, score in ranked:
            assert mine[name] == pytest.approx(score.overall, abs=1e-9), name
        assert reading.answer(model, joints) == ranked[0][0]
        answers.add(ranked[0][0])
    assert answers == set(reading.targets)  # every answer occurs: the check is not trivial
