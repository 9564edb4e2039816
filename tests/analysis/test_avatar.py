"""Avatar features on a small synthetic character built here (content/ has its own tests in
test_rig_features.py): the fast anchor skinning, neutral, range and pose targets."""

import numpy as np
import pytest
import trimesh

from analysis.avatar import AvatarFeatures
from analysis.features import FEATURE_INDEX, HUMAN_RANGE
from analysis.scoring import compare
from engine.canvas import Rect
from engine.character import SEMANTIC_POINTS, Character, SemanticAnchors
from engine.pose import Pose
from engine.rig import Joint, Region, Rig
from engine.skinning import SkinWeights
from engine.solve import neutral_curve
from engine.surface import closest_points
from tests.analysis.conftest import BASE

F = FEATURE_INDEX
SCALE = 0.4  # the synthetic face's inter-ocular distance on a unit sphere

RIG_REGIONS = {
    "brow_R": (("brow_outer_R", "brow_mid_R", "brow_inner_R"), Rect(0.1, 0.05, 0.45, 0.25)),
    "brow_L": (("brow_inner_L", "brow_mid_L", "brow_outer_L"), Rect(0.55, 0.05, 0.9, 0.25)),
    "mouth_upper": (("mouth_corner_R", "lip_top", "mouth_corner_L"), Rect(0.25, 0.6, 0.75, 0.72)),
    "mouth_lower": (("lip_inner_bottom",), Rect(0.3, 0.72, 0.7, 0.84)),
}


@pytest.fixture(scope="module")
def character() -> Character:
    mesh = trimesh.creation.icosphere(subdivisions=6, radius=1.0)
    on_sphere = {}
    base = {**BASE, "lip_inner_top": (0.0, -0.96), "lip_inner_bottom": (0.0, -1.04)}
    for name, (x, y) in base.items():
        x, y = SCALE * x, SCALE * y
        on_sphere[name] = np.array([x, y, np.sqrt(1 - x * x - y * y)])
    joints, regions = [], []
    for region, (names, canvas) in RIG_REGIONS.items():
        for n in names:
            joints.append(Joint(n, region, tuple(closest_points(mesh, on_sphere[n][None])[0][0])))
        regions.append(Region(region, names, canvas, 0.12))
    # each semantic point on the triangle nearest to it, with its barycentric weights
    pts = np.array([on_sphere[n] for n in SEMANTIC_POINTS])
    closest, _, tri = trimesh.proximity.closest_point(mesh, pts)
    verts = mesh.faces[tri]
    bary = trimesh.triangles.points_to_barycentric(mesh.vertices[verts], closest)
    anchors = SemanticAnchors(tuple(SEMANTIC_POINTS), verts, bary)
    # a joint drives exactly the triangle of the semantic point of the same name
    dense = np.zeros((len(mesh.vertices), len(joints)))
    for j, joint in enumerate(joints):
        dense[verts[SEMANTIC_POINTS.index(joint.name)], j] = 1.0
    rig = Rig("analysis-test/1", tuple(joints), tuple(regions), mesh, SkinWeights.from_dense(dense))
    parts = np.zeros(len(mesh.vertices), np.int32)
    return Character("ball", "Ball", "test", mesh, parts, {"skin": (1, 1, 1)}, rig, anchors)


def shifted(rig, region: str, dy: float) -> Pose:
    curve = neutral_curve(rig, region)
    return Pose().with_curve(region, curve.with_points(curve.points + np.array([0.0, dy])))


def test_anchor_skinning_matches_the_characters_semantic_points(character):
    avatar = AvatarFeatures(character)
    from engine.solve import solve

    joints = solve(character.rig, shifted(character.rig, "brow_R", -0.3))
    full = character.semantic_points(joints)
    np.testing.assert_allclose(avatar.points(joints), [full[n] for n in SEMANTIC_POINTS], atol=1e-9)


def test_the_rest_pose_is_the_avatars_neutral(character):
    avatar = AvatarFeatures(character)
    target = avatar.target(Pose(), "rest")
    np.testing.assert_allclose(target.relative, 0.0, atol=1e-9)
    assert avatar.neutral.source == "avatar"
    np.testing.assert_allclose(avatar.neutral.scale, HUMAN_RANGE)  # no presets: the human range


def test_a_raised_brow_stroke_raises_that_brow_feature(character):
    avatar = AvatarFeatures(character)
    up = avatar.target(shifted(character.rig, "brow_R", -0.4)).relative
    assert up[F["brow_raise_R"]] > 0.3
    assert abs(up[F["brow_raise_L"]]) < 0.05
    smile = avatar.target(shifted(character.rig, "mouth_upper", -0.4)).relative
    assert smile[F["lip_corner_lift_R"]] > 0.3 and smile[F["lip_corner_lift_L"]] > 0.3


def test_presets_set_the_range_so_each_preset_reaches_about_one(character):
    presets = {
        "brows": shifted(character.rig, "brow_L", -0.4),
        "open": shifted(character.rig, "mouth_lower", 0.5),
    }
    avatar = AvatarFeatures(character, presets)
    brows = avatar.target(presets["brows"]).relative
    assert brows[F["brow_raise_L"]] == pytest.approx(1.0)
    opened = avatar.target(presets["open"]).relative
    assert opened[F["mouth_open"]] == pytest.approx(1.0)
    assert compare(opened, opened).overall == 100.0
    assert compare(brows, opened).overall < 50
