"""Character packages (``buildaface.character/1``): validation, loading, the generated-mesh cache.

A package is a folder with a ``character.json``. Two kinds (docs/characters.md):

- **generated** (the shipped characters): ``"generator": {"name": "face", "params": {…}}``; the
  mesh, joints, skin weights and semantic points come from content/face.py, deterministic and
  cached in the user cache dir (``BUILDAFACE_CACHE_DIR`` overrides it), keyed by a hash of the
  generator's source code and the parameters; a corrupt cache entry is regenerated.
- **mesh** (imported): ``"mesh": "mesh.obj"`` (any format trimesh loads), ``joints`` with
  neutral positions, ``regions`` with canvases and default d, ``semantic`` points as positions
  (anchored to the nearest triangle on load), optional ``parts`` (a JSON list of part names per
  vertex, or one name for all), ``skin_weights``: ``"auto"`` (engine/weights.py) or a ``.npz``
  file with ``indices`` and ``weights``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import logging
import os
import tempfile
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from content import layout as L
from content.lips import front_lip_faces, lip_guards
from engine.canvas import Rect
from engine.character import PART_ID, PARTS, SEMANTIC_POINTS, Character, SemanticAnchors
from engine.files import FileFormatError, load_json, require
from engine.rig import Joint, LipSeam, LipSheet, Region, Rig
from engine.skinning import SkinWeights
from engine.weights import auto_weights

log = logging.getLogger(__name__)

SCHEMA = "buildaface.character/1"
CACHE_VERSION = "1"
CACHE_ENV = "BUILDAFACE_CACHE_DIR"
HERE = Path(__file__).resolve().parent
SHIPPED_DIR = HERE / "characters"
GENERATOR_SOURCES = ("face.py", "geometry.py", "layout.py", "package.py")


@dataclass(frozen=True)
class CharacterInfo:
    id: str
    name: str
    style: str
    layout: str
    path: Path
    shipped: bool

    def as_dict(self) -> dict:
        return {
            "id": self.id,
            "name": self.name,
            "style": self.style,
            "layout": self.layout,
            "path": str(self.path),
            "shipped": self.shipped,
        }


# ----------------------------------------------------------------------------------------
# cache


def cache_dir() -> Path:
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    import platformdirs

    return Path(platformdirs.user_cache_dir("buildaface")) / "characters"


def _source_hash() -> str:
    h = hashlib.sha256(CACHE_VERSION.encode())
    for name in GENERATOR_SOURCES:
        h.update((HERE / name).read_bytes())
    h.update((HERE.parent / "engine" / "weights.py").read_bytes())
    return h.hexdigest()


def cache_key(kind: str, payload: dict) -> str:
    h = hashlib.sha256(_source_hash().encode())
    h.update(kind.encode())
    h.update(json.dumps(payload, sort_keys=True).encode())
    return h.hexdigest()[:24]


def _cache_load(key: str, required: tuple[str, ...]) -> dict | None:
    path = cache_dir() / f"{key}.npz"
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            out = {k: np.array(data[k]) for k in required}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        # truncated, bit-flipped (zip's CRC-32), not an npz at all: always regenerated
        log.warning("regenerating a corrupt cache entry %s (%s)", path, exc)
        return None
    return out


def _cache_store(key: str, arrays: dict) -> None:
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{key}.", suffix=".tmp", dir=folder)
        with os.fdopen(fd, "wb") as fh:
            buf = io.BytesIO()
            np.savez(buf, **arrays)
            fh.write(buf.getvalue())
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, folder / f"{key}.npz")
    except OSError as exc:  # a read-only cache only costs time
        log.warning("could not write the character cache in %s: %s", folder, exc)


# ----------------------------------------------------------------------------------------
# validation helpers


def _vec(value, n, path, field) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, np.float64)
    except (TypeError, ValueError):
        raise FileFormatError(path, field, f"{n} numbers") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise FileFormatError(path, field, f"{n} finite numbers")
    return tuple(float(x) for x in arr)


def _palette(data: dict, path) -> dict[str, tuple[float, float, float]]:
    raw = data.get("palette", {})
    if not isinstance(raw, dict):
        raise FileFormatError(path, "palette", "an object of part name → [r, g, b]")
    out = {}
    for part, rgb in raw.items():
        if part not in PART_ID:
            raise FileFormatError(path, f"palette.{part}", f"a part name ({', '.join(PARTS)})")
        c = _vec(rgb, 3, path, f"palette.{part}")
        if max(c) > 1.0:
            c = tuple(x / 255.0 for x in c)
        if min(c) < 0 or max(c) > 1:
            raise FileFormatError(path, f"palette.{part}", "colour values in [0, 1] or 0..255")
        out[part] = c
    return out


def read_manifest(path: str | os.PathLike) -> tuple[dict, Path]:
    """Read and check the common fields of a character.json; returns (data, folder)."""
    p = Path(path)
    if p.is_dir():
        p = p / "character.json"
    if not p.exists():
        raise FileNotFoundError(f"no character package at {path} (expected {p})")
    data = load_json(p, SCHEMA)
    for key in ("id", "name", "style"):
        value = require(data, key, str, p)
        if not value.strip():
            raise FileFormatError(p, key, "a non-empty string")
    require(data, "layout", str, p)
    if "generator" not in data and "mesh" not in data:
        raise FileFormatError(p, "mesh", 'a mesh file name, or a "generator" object')
    return data, p.parent


def _regions_from(data, path, joint_region: dict[str, str]) -> tuple[Region, ...]:
    raw = require(data, "regions", list, path)
    regions = []
    for i, entry in enumerate(raw):
        f = f"regions[{i}]"
        if not isinstance(entry, dict):
            raise FileFormatError(path, f, "an object")
        name = require(entry, "name", str, path, f + ".")
        joints = require(entry, "joints", list, path, f + ".")
        if not joints:
            raise FileFormatError(path, f + ".joints", f"at least one joint (region '{name}')")
        for j in joints:
            if not isinstance(j, str) or j not in joint_region:
                raise FileFormatError(
                    path, f + ".joints", f"names of joints listed in 'joints' ({j!r})"
                )
            if joint_region[j] != name:
                raise FileFormatError(
                    path,
                    f + ".joints",
                    f"joints whose region is '{name}' ({j} says '{joint_region[j]}')",
                )
        canvas = _vec(require(entry, "canvas", list, path, f + "."), 4, path, f + ".canvas")
        if not (0 <= canvas[0] < canvas[2] <= 1 and 0 <= canvas[1] < canvas[3] <= 1):
            raise FileFormatError(
                path, f + ".canvas", "[x0, y0, x1, y1] inside [0, 1] with x0 < x1, y0 < y1"
            )
        d = require(entry, "d", (int, float), path, f + ".")
        if not (np.isfinite(d) and d > 0):
            raise FileFormatError(path, f + ".d", "a positive number")
        regions.append(Region(name, tuple(joints), Rect(*canvas), float(d)))
    named = {r.name for r in regions}
    for j, r in joint_region.items():
        if r not in named:
            raise FileFormatError(path, "regions", f"a region '{r}' (joint '{j}' names it)")
    return tuple(regions)


def _joints_from(data, path) -> tuple[Joint, ...]:
    raw = require(data, "joints", list, path)
    joints, seen = [], set()
    for i, entry in enumerate(raw):
        f = f"joints[{i}]"
        if not isinstance(entry, dict):
            raise FileFormatError(path, f, "an object with name, region, position")
        name = require(entry, "name", str, path, f + ".")
        if name in seen:
            raise FileFormatError(path, f + ".name", f"a unique joint name ('{name}' repeats)")
        seen.add(name)
        region = require(entry, "region", str, path, f + ".")
        pos = _vec(require(entry, "position", list, path, f + "."), 3, path, f + ".position")
        joints.append(Joint(name, region, pos))
    if not joints:
        raise FileFormatError(path, "joints", "at least one joint")
    return tuple(joints)


def layout_problems(regions: tuple[Region, ...]) -> list[str]:
    """Differences from the standard layout (empty when it is the standard rig)."""
    found = {r.name: r.joints for r in regions}
    problems = []
    for name, joints in L.REGION_JOINTS.items():
        if name not in found:
            problems.append(f"region '{name}' is missing")
        elif len(found[name]) != len(joints):
            problems.append(
                f"region '{name}' has {len(found[name])} joints, the standard rig {len(joints)}"
            )
    for name in found:
        if name not in L.REGION_JOINTS:
            problems.append(f"region '{name}' is not in the standard rig")
    return problems


# ----------------------------------------------------------------------------------------
# generated characters


def _generated(data: dict, folder: Path, path: Path) -> Character:
    from content.face import FaceModel, FaceParams, generate

    gen = require(data, "generator", dict, path)
    if gen.get("name") != "face":
        raise FileFormatError(path, "generator.name", '"face" (the only generator)')
    params_raw = gen.get("params", {})
    if not isinstance(params_raw, dict):
        raise FileFormatError(path, "generator.params", "an object of generator parameters")
    try:
        params = FaceParams.from_dict(params_raw)
    except (TypeError, ValueError) as exc:
        raise FileFormatError(path, "generator.params", str(exc)) from None
    if data["layout"] != L.LAYOUT_ID:
        raise FileFormatError(path, "layout", f'"{L.LAYOUT_ID}" for generated characters')
    key = cache_key("face", params.to_dict())
    names = tuple(f.name for f in dataclasses.fields(FaceModel))
    arrays = _cache_load(key, names)
    if arrays is None or not _model_ok(arrays):
        model = generate(params)
        arrays = model.arrays()
        _cache_store(key, arrays)
    overrides = {}
    for i, entry in enumerate(data.get("regions", []) or []):
        if not isinstance(entry, dict) or "name" not in entry:
            raise FileFormatError(path, f"regions[{i}]", 'an object with "name" and "d"')
        if entry["name"] not in L.REGION_JOINTS:
            raise FileFormatError(path, f"regions[{i}].name", "a region of the standard rig")
        d = entry.get("d")
        if d is not None and not (isinstance(d, int | float) and d > 0):
            raise FileFormatError(path, f"regions[{i}].d", "a positive number")
        overrides[entry["name"]] = entry
    joints = tuple(
        Joint(n, L.JOINT_REGION[n], tuple(float(c) for c in arrays["joints"][i]))
        for i, n in enumerate(L.JOINTS)
    )
    regions = []
    for k, r in enumerate(L.REGIONS):
        o = overrides.get(r, {})
        d = float(o.get("d", arrays["default_d"][k]))
        regions.append(Region(r, L.REGION_JOINTS[r], L.CANVASES[r], d))
    mesh = trimesh.Trimesh(
        arrays["vertices"],
        arrays["faces"],
        vertex_normals=arrays["normals"],
        process=False,
    )
    surface = trimesh.Trimesh(arrays["ref_vertices"], arrays["ref_faces"], process=False)
    skin = SkinWeights(arrays["skin_indices"], arrays["skin_weights"], len(joints))
    seam = arrays["lip_seam"]
    front = front_lip_faces(mesh, arrays["parts"])
    rig = Rig(
        L.LAYOUT_ID,
        joints,
        tuple(regions),
        surface,
        skin,
        lip_seam=LipSeam.from_vertices(skin, arrays["vertices"], seam[:, 0], seam[:, 1]),
        lip_sheet=LipSheet.from_faces(skin, arrays["vertices"], front),
    )
    sem = arrays["semantic"].astype(np.int64)
    anchors = SemanticAnchors(
        SEMANTIC_POINTS, np.repeat(sem[:, None], 3, axis=1), np.tile([1.0, 0.0, 0.0], (len(sem), 1))
    )
    return Character(
        id=data["id"],
        name=data["name"],
        style=data["style"],
        mesh=mesh,
        parts=arrays["parts"].astype(np.int32),
        palette=_palette(data, path),
        rig=rig,
        semantic=anchors,
        source=str(folder),
        extra={"generator": "face", "cache_key": key},
    )


def _model_ok(a: dict) -> bool:
    try:
        v, f = a["vertices"], a["faces"]
        return (
            v.ndim == 2
            and v.shape[1] == 3
            and f.ndim == 2
            and f.shape[1] == 3
            and len(f) > 0
            and int(f.max()) < len(v)
            and a["parts"].shape == (len(v),)
            and a["normals"].shape == (len(v), 3)
            and a["lip_seam"].ndim == 2
            and a["lip_seam"].shape[1] == 2
            and (len(a["lip_seam"]) == 0 or int(a["lip_seam"].max()) < len(v))
            and a["skin_indices"].shape == (len(v), 4)
            and a["skin_weights"].shape == (len(v), 4)
            and a["joints"].shape == (len(L.JOINTS), 3)
            and a["default_d"].shape == (len(L.REGIONS),)
            and a["semantic"].shape == (len(SEMANTIC_POINTS),)
            and int(a["semantic"].max()) < len(v)
            and np.all(np.isfinite(v))
        )
    except (KeyError, AttributeError, ValueError):
        return False


# ----------------------------------------------------------------------------------------
# mesh packages


def load_mesh_file(path: str | os.PathLike) -> trimesh.Trimesh:
    """Load a face mesh (glTF/GLB, OBJ, PLY, STL…) as one Trimesh; clear errors otherwise."""
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"mesh file not found: {p}")
    try:
        loaded = trimesh.load(p, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds for broken files
        raise FileFormatError(
            p, "", f"a mesh trimesh can read ({type(exc).__name__}: {exc})"
        ) from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise FileFormatError(p, "", "a mesh with at least one triangle")
    v = np.asarray(loaded.vertices, np.float64)
    if not np.all(np.isfinite(v)):
        raise FileFormatError(p, "", "finite vertex coordinates (found NaN or inf)")
    return trimesh.Trimesh(v, np.asarray(loaded.faces, np.int64), process=False)


def _mesh_package(data: dict, folder: Path, path: Path) -> Character:
    mesh_name = require(data, "mesh", str, path)
    mesh = load_mesh_file(folder / mesh_name)
    joints = _joints_from(data, path)
    regions = _regions_from(data, path, {j.name: j.region for j in joints})
    layout = data["layout"]
    problems = layout_problems(regions)
    if layout == L.LAYOUT_ID and problems:
        raise FileFormatError(path, "regions", "the standard rig layout: " + "; ".join(problems))
    surface = mesh
    if "surface" in data:
        surface = load_mesh_file(folder / require(data, "surface", str, path))
    n = len(mesh.vertices)
    parts_raw = data.get("parts", "skin")
    if isinstance(parts_raw, str) and parts_raw.endswith(".json"):
        try:
            parts_raw = json.loads((folder / parts_raw).read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise FileFormatError(
                path, "parts", f"a readable JSON list of part names ({exc})"
            ) from None
    if isinstance(parts_raw, str):
        if parts_raw not in PART_ID:
            raise FileFormatError(path, "parts", f"a part name ({', '.join(PARTS)})")
        parts = np.full(n, PART_ID[parts_raw], np.int32)
    elif (
        isinstance(parts_raw, list) and len(parts_raw) == n and all(p in PART_ID for p in parts_raw)
    ):
        parts = np.array([PART_ID[p] for p in parts_raw], np.int32)
    else:
        raise FileFormatError(path, "parts", f"one part name, or a list of {n} part names")
    names = [j.name for j in joints]
    neutral = np.array([j.neutral for j in joints])
    sw = data.get("skin_weights", "auto")
    if sw == "auto":
        key = cache_key(
            "auto",
            {
                "mesh": hashlib.sha256((folder / mesh_name).read_bytes()).hexdigest(),
                "joints": neutral.round(9).tolist(),
                "names": names,
                "regions": [j.region for j in joints],
                "parts": hashlib.sha256(parts.tobytes()).hexdigest(),
            },
        )
        cached = _cache_load(key, ("indices", "weights"))
        skin = None
        if cached is not None and cached["indices"].shape == (n, 4):
            try:
                skin = SkinWeights(cached["indices"], cached["weights"], len(joints))
            except (ValueError, TypeError, IndexError) as exc:
                log.warning("regenerating a corrupt skin-weight cache entry (%s)", exc)
        if skin is None:
            size = float(np.ptp(mesh.vertices[:, 1])) or float(mesh.scale)
            skin = auto_weights(
                mesh.vertices,
                names,
                [j.region for j in joints],
                neutral,
                size,
                faces=mesh.faces,
                parts=parts,
                part_names=PARTS,
            )
            _cache_store(key, {"indices": skin.indices, "weights": skin.weights})
    elif isinstance(sw, str) and sw.endswith(".npz"):
        try:
            with np.load(folder / sw) as z:
                skin = SkinWeights(z["indices"], z["weights"], len(joints))
        except (OSError, KeyError, ValueError) as exc:
            raise FileFormatError(
                path, "skin_weights", f"an .npz with indices and weights ({exc})"
            ) from None
        if len(skin.indices) != n:
            raise FileFormatError(path, "skin_weights", f"weights for all {n} vertices")
    else:
        raise FileFormatError(path, "skin_weights", '"auto" or an .npz file name')
    seam = sheet = lip_note = None
    if layout == L.LAYOUT_ID:  # the lips kept in order, as on the generated characters
        seam, sheet, lip_note = lip_guards(mesh, parts, skin, names, neutral)
    rig = Rig(layout, joints, regions, surface, skin, lip_seam=seam, lip_sheet=sheet)
    sem_raw = data.get("semantic", {})
    if not isinstance(sem_raw, dict):
        raise FileFormatError(path, "semantic", "an object of name → [x, y, z]")
    positions = default_semantic(neutral, names)
    for k, v in sem_raw.items():
        if k not in SEMANTIC_POINTS:
            raise FileFormatError(
                path, f"semantic.{k}", f"a semantic point name ({', '.join(SEMANTIC_POINTS)})"
            )
        positions[k] = np.array(_vec(v, 3, path, f"semantic.{k}"))
    missing = [k for k in SEMANTIC_POINTS if k not in positions]
    if missing and layout == L.LAYOUT_ID:
        raise FileFormatError(path, "semantic", f"positions for {', '.join(missing)}")
    names_s = tuple(k for k in SEMANTIC_POINTS if k in positions)
    anchors = anchor_points(mesh, np.array([positions[k] for k in names_s]), names_s)
    extra = {"presets": layout == L.LAYOUT_ID}
    if lip_note:
        extra["lip_note"] = lip_note
    if layout != L.LAYOUT_ID:
        extra["layout_note"] = (
            f"custom layout '{layout}': the preset poses are made for {L.LAYOUT_ID} and are "
            "not available for this character"
        )
    return Character(
        id=data["id"],
        name=data["name"],
        style=data["style"],
        mesh=mesh,
        parts=parts,
        palette=_palette(data, path),
        rig=rig,
        semantic=anchors,
        source=str(folder),
        extra=extra,
    )


def anchor_points(mesh: trimesh.Trimesh, points: np.ndarray, names) -> SemanticAnchors:
    """Anchor positions (S, 3) to their nearest triangles (barycentric weights)."""
    closest, _d, tri = trimesh.proximity.closest_point(mesh, np.asarray(points, np.float64))
    bary = trimesh.triangles.points_to_barycentric(mesh.triangles[tri], closest)
    bary = np.clip(bary, 0, None)
    bary /= bary.sum(axis=1, keepdims=True)
    return SemanticAnchors(tuple(names), np.asarray(mesh.faces[tri], np.int64), bary)


def default_semantic(neutral: np.ndarray, names: list[str]) -> dict[str, np.ndarray]:
    """Semantic points that follow from standard-rig joints (the rest needs the setup file)."""
    idx = {n: i for i, n in enumerate(names)}
    out = {}
    pairs = {
        "nose_tip": "nose_tip",
        "mouth_corner_R": "mouth_corner_R",
        "mouth_corner_L": "mouth_corner_L",
        "lip_top": "lip_upper_mid",
        "lip_bottom": "lip_lower_mid",
        "chin": "chin",
        "eye_top_R": "lid_R_mid",
        "eye_top_L": "lid_L_mid",
    }
    for side in ("R", "L"):
        for k in ("inner", "mid", "outer"):
            pairs[f"brow_{k}_{side}"] = f"brow_{side}_{k}"
    for sem, joint in pairs.items():
        if joint in idx:
            out[sem] = neutral[idx[joint]].copy()
    if "lip_upper_mid" in idx and "lip_lower_mid" in idx:
        mid = (neutral[idx["lip_upper_mid"]] + neutral[idx["lip_lower_mid"]]) / 2
        out.setdefault("lip_inner_top", mid + [0, 0.002, 0])
        out.setdefault("lip_inner_bottom", mid - [0, 0.002, 0])
    return out


# ----------------------------------------------------------------------------------------
# public


def load_package(path: str | os.PathLike) -> Character:
    data, folder = read_manifest(path)
    manifest = folder / "character.json"
    if "generator" in data:
        return _generated(data, folder, manifest)
    return _mesh_package(data, folder, manifest)


def info_of(path: str | os.PathLike, shipped: bool) -> CharacterInfo:
    data, folder = read_manifest(path)
    return CharacterInfo(data["id"], data["name"], data["style"], data["layout"], folder, shipped)
