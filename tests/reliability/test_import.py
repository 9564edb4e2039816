"""Issue 13, case 6 (and the character cases of 9): `buildaface import --force` (the real CLI,
in a subprocess) refuses to overwrite a folder that is not a character package, builds the
new package in a temporary folder and swaps it in only once it validates; a package whose
folder name differs from its id loads by id; import warns about non-manifold meshes and very
large ones; one broken user package does not stop `buildaface characters`."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import trimesh

from content.importer import LARGE_MESH_TRIANGLES, SETUP_SCHEMA, mesh_notes


def cli(*args, env=None, timeout=600):
    r = subprocess.run(
        [sys.executable, "-m", "game", *map(str, args)],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert "Traceback" not in r.stderr, r.stderr
    return r


@pytest.fixture(scope="module")
def user_face(tmp_path_factory):
    """The boy's reference surface as an OBJ and a setup naming his joints (a user's files)."""
    import content

    folder = tmp_path_factory.mktemp("user")
    env = {**os.environ, "BUILDAFACE_CACHE_DIR": str(folder / "cache")}
    env["BUILDAFACE_DATA_DIR"] = str(folder / "data")
    os.environ.setdefault("BUILDAFACE_CACHE_DIR", env["BUILDAFACE_CACHE_DIR"])
    boy = content.load_character("boy")
    mesh_path = folder / "face.obj"
    boy.rig.surface.export(mesh_path)
    setup = {
        "schema": SETUP_SCHEMA,
        "id": "myface",
        "name": "My face",
        "joints": {j.name: list(j.neutral) for j in boy.rig.joints},
    }
    setup_path = folder / "setup.json"
    setup_path.write_text(json.dumps(setup))
    first = boy.rig.joints[0].name
    bad = dict(setup, joints={k: v for k, v in setup["joints"].items() if k != first})
    bad_path = folder / "bad_setup.json"
    bad_path.write_text(json.dumps(bad))
    late = dict(setup, palette={"skin": "pink"})  # refused only when the package loads
    (folder / "late_setup.json").write_text(json.dumps(late))
    return mesh_path, setup_path, bad_path, env, boy


def tree(folder):
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_force_refuses_a_folder_that_is_not_a_character_package(user_face, tmp_path):
    mesh, setup, _bad, env, _boy = user_face
    photos = tmp_path / "Family photos"
    (photos / "2019").mkdir(parents=True)
    (photos / "2019" / "beach.jpg").write_bytes(b"\xff\xd8 a family photo")
    (photos / "notes.txt").write_text("grandma's birthday")
    before = tree(photos)
    r = cli("import", mesh, "--setup", setup, "--out", photos, "--force", env=env)
    assert r.returncode == 2
    assert "not a character package" in r.stderr and str(photos) in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert tree(photos) == before  # nothing deleted, nothing added
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".Family")]


def test_a_bad_setup_never_replaces_a_working_package(user_face, tmp_path):
    mesh, setup, bad, env, _boy = user_face
    out = tmp_path / "pkg"
    assert cli("import", mesh, "--setup", setup, "--out", out, env=env).returncode == 0
    before = tree(out)
    r = cli("import", mesh, "--setup", bad, "--out", out, "--force", env=env)
    first = user_face[4].rig.joints[0].name
    assert r.returncode == 2 and first in r.stderr and str(bad) in r.stderr
    assert tree(out) == before  # the working package is untouched
    late = bad.with_name("late_setup.json")  # fails while loading the written package
    r = cli("import", mesh, "--setup", late, "--out", out, "--force", env=env)
    assert r.returncode == 2 and "palette" in r.stderr, r.stderr
    assert tree(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pkg"]  # no temp folder left
    # a good setup replaces it (validated first)
    (out / "character.json").write_text((out / "character.json").read_text())
    r = cli("import", mesh, "--setup", setup, "--out", out, "--force", env=env)
    assert r.returncode == 0, r.stderr
    assert (out / "character.json").is_file() and sorted(p.name for p in tmp_path.iterdir()) == [
        "pkg"
    ]


def test_a_package_whose_folder_differs_from_its_id_loads_by_id(user_face):
    mesh, setup, _bad, env, _boy = user_face
    out = os.path.join(env["BUILDAFACE_DATA_DIR"], "characters", "my_face")
    r = cli("import", mesh, "--setup", setup, "--out", out, env=env)
    assert r.returncode == 0, r.stderr
    broken = os.path.join(env["BUILDAFACE_DATA_DIR"], "characters", "broken")
    os.makedirs(broken)
    with open(os.path.join(broken, "character.json"), "w") as fh:
        json.dump({"schema": "buildaface.character/1", "id": "broken", "mesh": 7}, fh)
    garbage = os.path.join(env["BUILDAFACE_DATA_DIR"], "characters", "garbage")
    os.makedirs(garbage)
    manifest = json.load(open(os.path.join(out, "character.json")))
    manifest["id"] = "garbage"
    with open(os.path.join(garbage, "character.json"), "w") as fh:
        json.dump(manifest, fh)
    with open(os.path.join(garbage, "mesh.ply"), "wb") as fh:
        fh.write(b"ply\nformat binary_little_endian 1.0\nelement vertex 99999999\n" + b"\x00" * 64)
    r = cli("characters", "--json", env=env)
    assert r.returncode == 0, r.stderr
    rows = {c["id"]: c for c in json.loads(r.stdout)}
    assert rows["garbage"]["error"]  # listed, with why it cannot be loaded
    assert "error" not in rows["myface"] and rows["myface"]["joints"] == 28
    r = cli("pose", "solve", "--character", "myface", "--pose", "joy", "--json", env=env)
    assert r.returncode == 0, r.stderr
    assert len(json.loads(r.stdout)) == 28


def test_import_warns_about_a_non_manifold_mesh(user_face, tmp_path):
    mesh_path, setup, _bad, env, boy = user_face
    m = boy.rig.surface.copy()
    a, b = m.faces[0][:2]
    extra = len(m.vertices)
    fin = m.vertices[a] + np.array([0.0, 0.0, 0.002])
    m = trimesh.Trimesh(
        np.vstack([m.vertices, fin]),
        np.vstack([m.faces, [[a, b, extra], [b, a, extra]]]),
        process=False,
    )
    path = tmp_path / "fin.obj"
    m.export(path)
    r = cli("import", path, "--setup", setup, "--out", tmp_path / "fin", env=env)
    assert r.returncode == 0, r.stderr
    assert "not manifold" in r.stdout and "edge(s)" in r.stdout


def test_a_very_large_mesh_is_named_before_the_long_work():
    big = trimesh.creation.icosphere(subdivisions=7)  # 327,680 triangles
    assert len(big.faces) > LARGE_MESH_TRIANGLES
    notes = mesh_notes(big)
    assert any("very large mesh (327,680 triangles)" in n for n in notes)
    assert not any("manifold" in n for n in notes)
    assert mesh_notes(trimesh.creation.icosphere(subdivisions=2)) == []
