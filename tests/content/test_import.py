"""Importing a user's mesh: round trip through OBJ, and the errors bad setups get."""

import json

import numpy as np
import pytest
import trimesh

import content
from content import layout as L
from content.authoring import sketch_pose, stroke_through
from content.importer import SETUP_SCHEMA, import_mesh
from engine.files import FileFormatError
from engine.solve import solve


@pytest.fixture(scope="module")
def face_obj(tmp_path_factory, characters):
    """The boy's reference surface (one closed face surface) as an OBJ plus a setup file
    naming his joints: what a user would prepare in a modelling tool."""
    boy = characters["boy"]
    folder = tmp_path_factory.mktemp("user")
    mesh_path = folder / "face.obj"
    boy.rig.surface.export(mesh_path)
    joints = {j.name: list(j.neutral) for j in boy.rig.joints}
    sem = boy.semantic_points()
    setup = {
        "schema": SETUP_SCHEMA,
        "id": "myface",
        "name": "My face",
        "style": "imported test face",
        "joints": joints,
        "semantic": {k: v.tolist() for k, v in sem.items() if k.startswith("eye_")},
        "palette": {"skin": [230, 190, 160]},
    }
    setup_path = folder / "setup.json"
    setup_path.write_text(json.dumps(setup))
    return mesh_path, setup_path, setup


def test_imported_obj_round_trips(face_obj, tmp_path, characters):
    mesh_path, setup_path, _ = face_obj
    out, notes = import_mesh(mesh_path, setup_path, tmp_path / "pkg")
    assert (out / "character.json").exists()
    c = content.load_character(out)
    boy = characters["boy"]
    assert c.rig.layout_signature() == boy.rig.layout_signature()
    assert len(c.mesh.faces) == len(boy.rig.surface.faces)
    np.testing.assert_allclose(c.mesh.vertices, boy.rig.surface.vertices, atol=1e-6)
    np.testing.assert_allclose(c.rig.neutral, boy.rig.neutral, atol=1e-5)
    assert c.palette["skin"] == pytest.approx((230 / 255, 190 / 255, 160 / 255))
    assert any("nose_base" in n for n in notes)
    # presets solve; a lower-lip stroke moves the lower lip down but not the upper one
    for p in content.PRESETS:
        assert np.isfinite(solve(c.rig, content.load_preset(p))).all()
    j = solve(
        c.rig,
        sketch_pose(c.rig, {"mouth_lower": stroke_through([(0.2, 0.8), (0.5, 1), (0.8, 0.8)])}),
    )
    v = c.posed_vertices(j) - c.mesh.vertices
    s0 = c.semantic_points()
    s1 = c.semantic_points(j)
    assert s1["lip_bottom"][1] < s0["lip_bottom"][1] - 0.05
    # one closed surface (no slit): the upper lip may stretch a little, it is not dragged
    drop = s0["lip_bottom"][1] - s1["lip_bottom"][1]
    assert abs(s1["lip_top"][1] - s0["lip_top"][1]) < 0.2 * drop
    assert np.abs(v).max() > 0.05
    # a second import into the same folder needs --force
    with pytest.raises(FileExistsError):
        import_mesh(mesh_path, setup_path, tmp_path / "pkg")
    import_mesh(mesh_path, setup_path, tmp_path / "pkg", force=True)


def _setup(tmp_path, setup, **changes):
    data = json.loads(json.dumps(setup))
    for k, v in changes.items():
        if v is None:
            data.pop(k, None)
        else:
            data[k] = v
    p = tmp_path / "setup.json"
    p.write_text(json.dumps(data))
    return p


def test_missing_joint_is_named(face_obj, tmp_path):
    mesh_path, _, setup = face_obj
    joints = dict(setup["joints"])
    joints.pop("nose_tip")
    with pytest.raises(FileFormatError, match="missing nose_tip"):
        import_mesh(mesh_path, _setup(tmp_path, setup, joints=joints), tmp_path / "o")


def test_joint_off_the_surface_is_named(face_obj, tmp_path):
    mesh_path, _, setup = face_obj
    joints = dict(setup["joints"])
    joints["chin"] = [0.0, -0.9, 3.0]
    with pytest.raises(FileFormatError, match=r"chin \("):
        import_mesh(mesh_path, _setup(tmp_path, setup, joints=joints), tmp_path / "o")


def test_empty_region_in_a_custom_layout(face_obj, tmp_path):
    mesh_path, _, setup = face_obj
    regions = [
        {"name": "mouth", "joints": [], "canvas": [0.2, 0.6, 0.8, 0.9], "d": 0.1},
    ]
    with pytest.raises(FileFormatError, match="empty"):
        import_mesh(
            mesh_path,
            _setup(tmp_path, setup, layout="my.layout/1", regions=regions),
            tmp_path / "o",
        )


def test_custom_layout_imports_without_presets(face_obj, tmp_path):
    mesh_path, _, setup = face_obj
    joints = {n: setup["joints"][n] for n in L.REGION_JOINTS["mouth_upper"]}
    regions = [{"name": "smile", "joints": list(joints), "canvas": [0.2, 0.6, 0.8, 0.8], "d": 0.1}]
    p = _setup(tmp_path, setup, layout="my.layout/1", regions=regions, joints=joints, semantic={})
    out, notes = import_mesh(mesh_path, p, tmp_path / "o")
    assert any("preset" in n for n in notes)
    c = content.load_character(out)
    assert c.rig.layout == "my.layout/1"
    assert c.extra["presets"] is False and "not available" in c.extra["layout_note"]


def test_broken_mesh_and_setup_files(face_obj, tmp_path):
    mesh_path, setup_path, setup = face_obj
    bad = tmp_path / "broken.obj"
    bad.write_text("this is not an obj file\nf 1 2 3\n")
    with pytest.raises(FileFormatError):
        import_mesh(bad, setup_path, tmp_path / "o")
    with pytest.raises(FileNotFoundError):
        import_mesh(tmp_path / "nothing.glb", setup_path, tmp_path / "o")
    wrong = _setup(tmp_path, setup, schema="buildaface.pose/1")
    with pytest.raises(FileFormatError, match="schema"):
        import_mesh(mesh_path, wrong, tmp_path / "o")
    joints = dict(setup["joints"])
    joints["chin"] = [0, "x", 1]
    with pytest.raises(FileFormatError, match="joints.chin"):
        import_mesh(mesh_path, _setup(tmp_path, setup, joints=joints), tmp_path / "o")


def test_glb_import(face_obj, tmp_path, characters):
    _, setup_path, _ = face_obj
    glb = tmp_path / "face.glb"
    characters["boy"].rig.surface.export(glb)
    out, _ = import_mesh(glb, setup_path, tmp_path / "g")
    c = content.load_character(out)
    assert len(c.mesh.faces) == len(characters["boy"].rig.surface.faces)
    assert isinstance(c.mesh, trimesh.Trimesh)


@pytest.fixture(scope="module")
def boy_with_parts(tmp_path_factory, characters):
    """The boy's own render mesh (eyes, teeth, tongue, a mouth slit with its pouch) and his
    parts as a JSON file named by a path relative to the setup file."""
    from engine.character import PARTS

    boy = characters["boy"]
    folder = tmp_path_factory.mktemp("boy_parts")
    mesh_path = folder / "boy.ply"
    trimesh.Trimesh(boy.mesh.vertices, boy.mesh.faces, process=False).export(mesh_path)
    (folder / "model").mkdir()
    (folder / "model" / "parts.json").write_text(json.dumps([PARTS[p] for p in boy.parts]))
    setup = {
        "schema": SETUP_SCHEMA,
        "id": "boy_again",
        "joints": {j.name: list(j.neutral) for j in boy.rig.joints},
        "semantic": {k: v.tolist() for k, v in boy.semantic_points().items()},
        "parts": "model/parts.json",
    }
    setup_path = folder / "setup.json"
    setup_path.write_text(json.dumps(setup))
    return mesh_path, setup_path, setup


def test_import_keeps_parts_from_a_file_beside_the_setup(
    boy_with_parts, tmp_path, monkeypatch, characters
):
    from engine.character import PART_ID

    mesh_path, setup_path, _ = boy_with_parts
    monkeypatch.chdir(tmp_path)  # the parts path is relative to the setup file, not the cwd
    out, _ = import_mesh(mesh_path, setup_path, tmp_path / "pkg")
    assert json.loads((out / "character.json").read_text())["parts"] == "parts.json"
    assert (out / "parts.json").exists()  # the package carries its own copy
    boy, c = characters["boy"], content.load_character(out)
    np.testing.assert_array_equal(c.parts, boy.parts)
    for preset in ("surprise", "fear", "joy"):
        j = solve(c.rig, content.load_preset(preset))
        moved = c.posed_vertices(j) - c.mesh.vertices
        # eyeballs and teeth are static, as on the generated boy: nothing stretches a pupil
        for part in ("eye_white", "iris", "pupil", "highlight", "teeth"):
            assert np.abs(moved[c.parts == PART_ID[part]]).max() == 0.0, (preset, part)
        # the tongue is rigid: every vertex of it moves by the same vector
        tongue = moved[c.parts == PART_ID["tongue"]]
        assert np.ptp(tongue, axis=0).max() < 1e-6, preset
    # the mouth opens along its slit: the inner lips part (the generated boy: 0.29)
    s0, s1 = c.semantic_points(), c.semantic_points(solve(c.rig, content.load_preset("surprise")))
    gap = (s1["lip_inner_top"] - s1["lip_inner_bottom"])[1]
    assert abs(s0["lip_inner_top"][1] - s0["lip_inner_bottom"][1]) < 1e-3 and gap > 0.2


@pytest.mark.parametrize(
    "parts, message",
    [
        ("missing.json", "readable JSON list"),
        (["skin", "lips"], "list of .* part names"),
        ("eyeball", "a part name"),
    ],
)
def test_bad_parts_are_named_and_write_nothing(boy_with_parts, tmp_path, parts, message):
    mesh_path, _, setup = boy_with_parts
    with pytest.raises(FileFormatError, match=message):
        import_mesh(mesh_path, _setup(tmp_path, setup, parts=parts), tmp_path / "pkg")
    assert not (tmp_path / "pkg").exists()


def test_unknown_part_names_are_listed(boy_with_parts, tmp_path):
    mesh_path, setup_path, setup = boy_with_parts
    names = json.loads((setup_path.parent / "model" / "parts.json").read_text())
    names[3] = "eyeball"
    with pytest.raises(FileFormatError, match="not eyeball"):
        import_mesh(mesh_path, _setup(tmp_path, setup, parts=names), tmp_path / "pkg")


_COMBOS = (
    ("mouth_upper",),
    ("mouth_lower",),
    ("mouth_upper", "mouth_lower"),
    ("mouth_lower", "jaw"),
    ("mouth_upper", "mouth_lower", "jaw"),
)


def _random_lip_strokes(c, count, orientation, pairs):
    """Per seeded random child stroke (tests/content/test_characters.py): the number of guarded
    triangles turned over, and the lowest height of an upper edge vertex over its partner."""
    from tests.content.test_characters import _child_stroke

    rng = np.random.default_rng(1414)
    a0 = orientation(c.mesh.vertices)
    facing = np.abs(a0) > 1e-7
    turned, gaps = [], []
    for trial in range(count):
        regions = _COMBOS[trial % len(_COMBOS)]
        pv = c.posed_vertices(
            solve(c.rig, sketch_pose(c.rig, {r: _child_stroke(rng) for r in regions}))
        )
        turned.append(int((facing & (np.sign(orientation(pv)) != np.sign(a0))).sum()))
        gaps.append(float((pv[pairs[:, 0], 1] - pv[pairs[:, 1], 1]).min()) if len(pairs) else 0.0)
    return np.array(turned), np.array(gaps)


def test_imported_lips_never_cross_nor_turn_under_random_child_strokes(
    boy_with_parts, tmp_path, characters
):
    """An artist's mesh with a lips part and a slit mouth (the boy's render mesh re-imported
    with his parts) gets the lip guards the generated characters have (content/lips.py): its
    seam pairs are found (all 23 of the slit's), and the same 800 seeded random child strokes
    as on the shipped characters turn no front-facing lip triangle over and never put the
    upper lip's edge under the lower one's. Without the guards 86 of the first 200 strokes
    crossed the lips (by up to 0.026) and 31 turned up to 8 triangles over."""
    import dataclasses

    from tests.content.test_characters import _lip_edges, _lip_orientation

    mesh_path, setup_path, _ = boy_with_parts
    out, notes = import_mesh(mesh_path, setup_path, tmp_path / "pkg")
    c = content.load_character(out)
    assert c.rig.lip_sheet is not None and c.rig.lip_seam is not None
    assert not any("lips" in n for n in notes), notes  # it has what the guards need
    pairs = _lip_edges(characters["boy"])  # the vertex order is kept: the slit's true pairs
    found = set(zip(c.rig.lip_seam.upper.tolist(), c.rig.lip_seam.lower.tolist(), strict=True))
    assert all(tuple(p) in found for p in pairs.tolist()), "every slit pair is guarded"
    turned, gaps = _random_lip_strokes(c, 800, lambda v: _lip_orientation(c, v), pairs)
    assert turned.max() == 0, (np.nonzero(turned)[0], turned[turned > 0])
    assert gaps.min() > -1e-4, gaps.min()
    # the same strokes on the same mesh without the guards: they are what keeps it in order
    bare = dataclasses.replace(c, rig=dataclasses.replace(c.rig, lip_seam=None, lip_sheet=None))
    turned, gaps = _random_lip_strokes(bare, 200, lambda v: _lip_orientation(c, v), pairs)
    assert (gaps < -1e-3).sum() > 20 and (turned > 0).sum() > 5


def test_an_imported_skin_mouth_without_a_lips_part_does_not_fold(face_obj, tmp_path):
    """A closed skin mesh with no parts (the boy's reference surface): the guard falls back to
    the skin triangles of the mouth's box, and the notes say what a mouth that opens needs.
    The seeded random child strokes turn none of them over."""
    import dataclasses

    from content.lips import NO_LIPS_PART, mouth_box_faces
    from engine.rig import front_areas

    mesh_path, setup_path, _ = face_obj
    out, notes = import_mesh(mesh_path, setup_path, tmp_path / "pkg")
    assert NO_LIPS_PART in notes
    c = content.load_character(out)
    assert c.extra["lip_note"] == NO_LIPS_PART
    faces = mouth_box_faces(c.mesh, c.rig.neutral, c.rig.joint_index)
    assert len(faces) > 30 and len(c.rig.lip_sheet.triangles) == len(faces)

    def orientation(v):
        return front_areas(np.asarray(v)[faces][:, :, :2])

    turned, _ = _random_lip_strokes(c, 400, orientation, np.zeros((0, 2), int))
    assert turned.max() == 0, (np.nonzero(turned)[0], turned[turned > 0])
    # without it 56 of these 400 strokes turned up to 5 of them over
    bare = dataclasses.replace(c, rig=dataclasses.replace(c.rig, lip_seam=None, lip_sheet=None))
    turned, _ = _random_lip_strokes(bare, 400, orientation, np.zeros((0, 2), int))
    assert (turned > 0).sum() > 20


def test_an_imported_slit_mouth_gets_the_lip_line(boy_with_parts, face_obj, tmp_path):
    """engine/render/lip_line.py on imports: the re-imported boy's closed and barely open
    mouths are one continuous line (its seam's slit pairs only: the looser column pairs of
    content/lips.py made the line zigzag into a moustache), and a mouth of closed skin gets
    none (it has no slit to draw)."""
    from content.presets import preset_pose
    from engine.render import Renderer, create_offscreen_context, portrait_camera
    from engine.render.lip_line import LipLine
    from tests.render.test_characters import BG, _mouth_line_gaps

    out, _ = import_mesh(*boy_with_parts[:2], tmp_path / "boy")
    c = content.load_character(out)
    assert LipLine(c).count == 2 * (23 + 1)  # the slit's 23 pairs and the two corners
    skin = content.load_character(import_mesh(*face_obj[:2], tmp_path / "skin")[0])
    assert LipLine(skin).count == 0
    ctx = create_offscreen_context()
    try:
        r = Renderer(ctx, c, size=(220, 220), samples=4, supersample=2)
        cam = portrait_camera(r.bounds, "front", 220, 220, zoom=1.3)
        for name in ("anger", "sadness"):
            j = solve(c.rig, preset_pose(c.rig, name))
            gaps, slit = _mouth_line_gaps(r.render(j, cam, background=BG), cam, c, j)
            assert slit < 2.5 and gaps <= 1, (name, gaps, slit)
        r.release()
    finally:
        ctx.release()
