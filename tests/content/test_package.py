"""Character packages: loading by id and path, validation errors, the generated-mesh cache."""

import json
import shutil
import time

import numpy as np
import pytest

import content
from content import package
from engine.files import FileFormatError


def test_list_characters_names_the_shipped_ones():
    infos = content.list_characters()
    ids = [i.id for i in infos]
    assert ids[:4] == ["boy", "girl", "cat", "blu"]
    for i in infos:
        assert i.shipped and i.name and i.style and i.layout == "buildaface.standard/1"


def test_load_by_id_and_by_path_agree(characters):
    a = characters["cat"]
    b = content.load_character(content.package.SHIPPED_DIR / "cat")
    c = content.load_character(str(content.package.SHIPPED_DIR / "cat" / "character.json"))
    for other in (b, c):
        np.testing.assert_array_equal(a.mesh.faces, other.mesh.faces)
        np.testing.assert_allclose(a.rig.neutral, other.rig.neutral)


def test_unknown_character_names_the_known_ones():
    with pytest.raises(FileNotFoundError, match="boy"):
        content.load_character("dragon")


def test_generation_is_deterministic_and_cached(tmp_path, monkeypatch, characters):
    monkeypatch.setenv("BUILDAFACE_CACHE_DIR", str(tmp_path / "c1"))
    a = content.load_character("boy")
    files = list((tmp_path / "c1").glob("*.npz"))
    assert len(files) == 1
    # a second load reads the cache: the generator is not called
    import content.face as face

    def boom(*_a, **_k):
        raise AssertionError("generated again")

    monkeypatch.setattr(face, "generate", boom)
    t = time.perf_counter()
    b = content.load_character("boy")
    assert time.perf_counter() - t < 5
    np.testing.assert_array_equal(a.mesh.vertices, b.mesh.vertices)
    monkeypatch.undo()
    # a fresh cache gives the very same arrays
    monkeypatch.setenv("BUILDAFACE_CACHE_DIR", str(tmp_path / "c2"))
    c = content.load_character("boy")
    np.testing.assert_array_equal(a.mesh.vertices, c.mesh.vertices)
    np.testing.assert_array_equal(a.rig.skin.weights, c.rig.skin.weights)


def test_corrupt_cache_entry_is_regenerated(tmp_path, monkeypatch):
    monkeypatch.setenv("BUILDAFACE_CACHE_DIR", str(tmp_path))
    a = content.load_character("girl")
    (entry,) = tmp_path.glob("*.npz")
    entry.write_bytes(b"not a zip file at all")
    b = content.load_character("girl")
    np.testing.assert_array_equal(a.mesh.faces, b.mesh.faces)
    assert entry.stat().st_size > 1000  # rewritten
    # a truncated-but-valid archive with a wrong shape is regenerated too
    with np.load(entry) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["parts"] = arrays["parts"][:10]
    np.savez(entry, **arrays)
    c = content.load_character("girl")
    assert c.parts.shape == (len(c.mesh.vertices),)


def _copy_shipped(tmp_path, cid="boy"):
    dst = tmp_path / cid
    shutil.copytree(content.package.SHIPPED_DIR / cid, dst)
    return dst


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d.pop("name"), "name"),
        (lambda d: d.update(schema="buildaface.character/9"), "schema"),
        (lambda d: d["generator"]["params"].update(eye_radiuss=0.2), "generator.params"),
        (lambda d: d["generator"]["params"].update(hair="curly"), "generator.params"),
        (lambda d: d["generator"]["params"].update(eye_radius=-1), "generator.params"),
        (lambda d: d["palette"].update(skin=[1, 2]), "palette.skin"),
        (lambda d: d["palette"].update(fur=[1, 1, 1]), "palette.fur"),
        (lambda d: d.update(regions=[{"name": "brow_X", "d": 0.1}]), "regions[0].name"),
        (lambda d: d.update(regions=[{"name": "brow_R", "d": -1}]), "regions[0].d"),
        (lambda d: d.pop("generator"), "mesh"),
    ],
)
def test_bad_character_json_names_the_field(tmp_path, edit, field):
    folder = _copy_shipped(tmp_path)
    path = folder / "character.json"
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))
    with pytest.raises(FileFormatError) as err:
        content.load_character(folder)
    assert err.value.field == field
    assert "character.json" in str(err.value)


def test_broken_json_is_a_clear_error(tmp_path):
    folder = _copy_shipped(tmp_path)
    (folder / "character.json").write_text("{ not json")
    with pytest.raises(FileFormatError, match="valid JSON"):
        content.load_character(folder)


def test_region_d_override_is_used(tmp_path, characters):
    folder = _copy_shipped(tmp_path)
    path = folder / "character.json"
    data = json.loads(path.read_text())
    data["regions"] = [{"name": "jaw", "d": 0.33}]
    path.write_text(json.dumps(data))
    c = content.load_character(folder)
    assert c.rig.region("jaw").default_d == pytest.approx(0.33)
    assert c.rig.region("nose").default_d == characters["boy"].rig.region("nose").default_d


def test_cache_key_changes_with_parameters():
    a = package.cache_key("face", {"eye_radius": 0.2})
    b = package.cache_key("face", {"eye_radius": 0.21})
    assert a != b and len(a) == 24
