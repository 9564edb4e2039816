"""Importing a user's face mesh (thesis §3.6.1, the setup step) as a character package.

    path, notes = import_mesh("face.glb", "setup.json", "out/my_face")

The setup file (``buildaface.setup/1``) names the joints (positions in the mesh's model space,
y up, the face towards +z) and, for a custom layout, the regions; optional: id, name, style,
semantic points, palette, parts. The standard layout needs exactly its joints
(content/layout.py) and takes its canvases and default d from the layout; a custom layout needs
its regions and gets no presets (the notes say so)."""

from __future__ import annotations

import json
import logging
import os
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
import trimesh

from content import layout as L
from content.package import (
    SCHEMA,
    default_semantic,
    layout_problems,
    load_mesh_file,
    load_package,
)
from engine.character import PART_ID, PARTS, SEMANTIC_POINTS
from engine.files import FileFormatError, dump_json, load_json, require
from engine.rig import Region

log = logging.getLogger(__name__)

SETUP_SCHEMA = "buildaface.setup/1"
LARGE_MESH_TRIANGLES = 300_000  # beyond this an import takes minutes and gigabytes (warned)
NEAR_SURFACE = 0.05  # joints may sit at most this fraction of the mesh's diagonal off it


def mesh_notes(mesh) -> list[str]:
    """Warnings about a mesh that imports but may not behave: very large (slow, memory
    hungry: the auto weights scale with it), non-manifold edges (shared by more than two
    triangles: the skinning and the ink lines may tear there)."""
    notes = []
    n = len(mesh.faces)
    if n > LARGE_MESH_TRIANGLES:
        notes.append(
            f"a very large mesh ({n:,} triangles): the import and every load of the character "
            f"take long and use much memory; a mesh under {LARGE_MESH_TRIANGLES:,} triangles "
            "(decimated) works better"
        )
    if n:
        _, counts = np.unique(np.sort(mesh.edges, axis=1), axis=0, return_counts=True)
        bad = int(np.count_nonzero(counts > 2))
        if bad:
            notes.append(
                f"the mesh is not manifold: {bad} edge(s) are shared by more than two triangles "
                "(the face may tear or shade badly there)"
            )
    return notes


def _joint_table(setup: dict, path) -> dict[str, tuple[str | None, np.ndarray]]:
    raw = require(setup, "joints", (dict, list), path)
    out: dict[str, tuple[str | None, np.ndarray]] = {}
    items = raw.items() if isinstance(raw, dict) else None
    if items is None:
        items = []
        for i, entry in enumerate(raw):
            if not isinstance(entry, dict) or "name" not in entry or "position" not in entry:
                raise FileFormatError(path, f"joints[{i}]", 'an object with "name" and "position"')
            items.append((entry["name"], entry))
    for name, value in items:
        region = None
        pos = value
        if isinstance(value, dict):
            region = value.get("region")
            pos = value.get("position")
        try:
            p = np.asarray(pos, np.float64)
        except (TypeError, ValueError):
            p = np.zeros(0)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise FileFormatError(path, f"joints.{name}", "a position of 3 finite numbers")
        if name in out:
            raise FileFormatError(path, f"joints.{name}", "a unique joint name")
        out[str(name)] = (region, p)
    if not out:
        raise FileFormatError(path, "joints", "at least one joint")
    return out


def _regions(setup, path, layout, joints, height) -> list[dict]:
    if layout == L.LAYOUT_ID:
        names = set(joints)
        missing = [j for j in L.JOINTS if j not in names]
        extra = [j for j in names if j not in L.JOINT_REGION]
        if missing or extra:
            bits = []
            if missing:
                bits.append("missing " + ", ".join(missing))
            if extra:
                bits.append("unknown " + ", ".join(sorted(extra)))
            raise FileFormatError(
                path, "joints", f"the joints of {L.LAYOUT_ID} ({'; '.join(bits)})"
            )
        scale = height / 2.0
        d_default = {
            "brow": 0.12,
            "lid": 0.2,
            "nose": 0.07,
            "cheek": 0.09,
            "mouth": 0.1,
            "jaw": 0.2,
        }
        over = {}
        for entry in setup.get("regions", []) or []:
            if isinstance(entry, dict) and "name" in entry:
                over[entry["name"]] = entry
        regions = []
        for r in L.REGIONS:
            o = over.get(r, {})
            d = o.get("d", d_default[r.split("_")[0]] * scale)
            if r == "mouth_lower" and "d" not in o:
                d = 0.2 * scale
            _check_d(d, path, f"regions.{r}.d")
            regions.append(
                {
                    "name": r,
                    "joints": list(L.REGION_JOINTS[r]),
                    "canvas": list(o.get("canvas", L.CANVASES[r].to_list())),
                    "d": float(d),
                }
            )
        return regions
    raw = require(setup, "regions", list, path)
    regions = []
    for i, entry in enumerate(raw):
        f = f"regions[{i}]"
        if not isinstance(entry, dict):
            raise FileFormatError(path, f, "an object with name, joints, canvas, d")
        name = require(entry, "name", str, path, f + ".")
        js = require(entry, "joints", list, path, f + ".")
        if not js:
            raise FileFormatError(
                path, f + ".joints", f"at least one joint (region '{name}' is empty)"
            )
        for j in js:
            if j not in joints:
                raise FileFormatError(path, f + ".joints", f"joints listed under 'joints' ({j!r})")
        canvas = require(entry, "canvas", list, path, f + ".")
        d = require(entry, "d", (int, float), path, f + ".")
        _check_d(d, path, f + ".d")
        regions.append({"name": name, "joints": list(js), "canvas": canvas, "d": float(d)})
    return regions


def _check_d(d, path, field: str) -> None:
    """A region's d (the depth of its tangent ray cast, eq. 3.6): a positive finite number."""
    if isinstance(d, bool) or not isinstance(d, int | float) or not np.isfinite(d) or d <= 0:
        raise FileFormatError(path, field, f"a positive number (the region's depth), found {d!r}")


def _parts(setup: dict, setup_path: Path, n_vertices: int) -> str | list[str] | None:
    """The setup's ``parts``: one part name, a list of one name per vertex, or the name of a
    JSON file holding that list (a relative path is relative to the setup file). Checked here,
    before anything is written, so a bad parts file leaves no half-made package."""
    if "parts" not in setup:
        return None
    raw = setup["parts"]
    if isinstance(raw, str) and raw.endswith(".json"):
        file = Path(raw).expanduser()
        file = file if file.is_absolute() else setup_path.parent / file
        try:
            raw = json.loads(file.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise FileFormatError(
                setup_path, "parts", f"a readable JSON list of part names ({exc})"
            ) from None
    if isinstance(raw, str):
        if raw not in PART_ID:
            raise FileFormatError(setup_path, "parts", f"a part name ({', '.join(PARTS)})")
        return raw
    if not isinstance(raw, list) or len(raw) != n_vertices:
        got = f"{len(raw)} entries" if isinstance(raw, list) else type(raw).__name__
        raise FileFormatError(
            setup_path, "parts", f"one part name, or a list of {n_vertices} part names ({got})"
        )
    unknown = sorted({str(p) for p in raw if p not in PART_ID})
    if unknown:
        raise FileFormatError(
            setup_path, "parts", f"part names ({', '.join(PARTS)}), not {', '.join(unknown)}"
        )
    return list(raw)


def import_mesh(mesh_path, setup_path, out_dir, force: bool = False) -> tuple[Path, list[str]]:
    """Validate and write a character package; returns (folder, notes for the user)."""
    setup_path = Path(setup_path)
    if not setup_path.exists():
        raise FileNotFoundError(f"setup file not found: {setup_path}")
    setup = load_json(setup_path, SETUP_SCHEMA)
    mesh = load_mesh_file(mesh_path)
    notes: list[str] = mesh_notes(mesh)
    for n in notes:
        log.warning("%s: %s", mesh_path, n)
    layout = setup.get("layout", L.LAYOUT_ID)
    if not isinstance(layout, str) or not layout:
        raise FileFormatError(setup_path, "layout", f'a layout id such as "{L.LAYOUT_ID}"')
    joints = _joint_table(setup, setup_path)
    parts = _parts(setup, setup_path, len(mesh.vertices))
    height = float(np.ptp(mesh.vertices[:, 1])) or float(mesh.scale)
    regions = _regions(setup, setup_path, layout, joints, height)
    region_of = {}
    for r in regions:
        for j in r["joints"]:
            if j in region_of:
                raise FileFormatError(
                    setup_path, "regions", f"each joint in one region ({j} is in two)"
                )
            region_of[j] = r["name"]
    orphans = [j for j in joints if j not in region_of]
    if orphans:
        raise FileFormatError(
            setup_path, "regions", f"a region for every joint (none for {', '.join(orphans)})"
        )
    if layout != L.LAYOUT_ID:
        check = tuple(
            Region(r["name"], tuple(r["joints"]), L.CANVASES["nose"], 1.0) for r in regions
        )
        diffs = layout_problems(check)
        notes.append(
            f"custom layout '{layout}' ({len(diffs)} difference(s) from {L.LAYOUT_ID}): the preset "
            "poses are not available for this character"
        )
    # joints near the surface, then snapped onto it
    names = list(joints)
    pos = np.array([joints[n][1] for n in names])
    closest, dist, _tri = trimesh.proximity.closest_point(mesh, pos)
    limit = NEAR_SURFACE * float(mesh.scale)
    far = [(n, d) for n, d in zip(names, dist, strict=True) if d > limit]
    if far:
        listing = ", ".join(f"{n} ({d:.3f} away)" for n, d in far)
        raise FileFormatError(
            setup_path, "joints", f"joints on the mesh surface (within {limit:.3f}); {listing}"
        )
    snapped = {n: closest[i] for i, n in enumerate(names)}
    # semantic points: given, else derived from the joints, else estimated
    sem_raw = setup.get("semantic", {})
    if not isinstance(sem_raw, dict):
        raise FileFormatError(setup_path, "semantic", "an object of name → [x, y, z]")
    sem = default_semantic(np.array([snapped[n] for n in names]), names)
    for k, v in sem_raw.items():
        if k not in SEMANTIC_POINTS:
            raise FileFormatError(setup_path, f"semantic.{k}", "a semantic point name")
        arr = np.asarray(v, np.float64)
        if arr.shape != (3,) or not np.all(np.isfinite(arr)):
            raise FileFormatError(setup_path, f"semantic.{k}", "3 finite numbers")
        sem[k] = arr
    if layout == L.LAYOUT_ID:
        estimated = []
        for side in ("R", "L"):
            outer, inner = snapped[f"lid_{side}_outer"], snapped[f"lid_{side}_inner"]
            width = np.linalg.norm(outer - inner)
            guess = {
                f"eye_inner_{side}": inner,
                f"eye_outer_{side}": outer,
                f"eye_bottom_{side}": snapped[f"lid_{side}_mid"] - [0, 0.55 * width, 0],
            }
            for k, v in guess.items():
                if k not in sem:
                    sem[k] = v
                    estimated.append(k)
        if "nose_base" not in sem:
            sem["nose_base"] = (snapped["nostril_R"] + snapped["nostril_L"]) / 2
            estimated.append("nose_base")
        if estimated:
            notes.append("semantic points estimated from the joints: " + ", ".join(estimated))
    out = _check_out(Path(out_dir), force)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.importing-", dir=out.parent))
    try:
        _write_package(
            tmp, mesh, mesh_path, setup, layout, names, region_of, snapped, regions, sem, parts
        )
        loaded = load_package(tmp)  # proves it loads like a shipped one (errors name the field)
        _swap_in(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if loaded.extra.get("lip_note"):  # what keeps its lips in order (content/lips.py)
        notes.append(loaded.extra["lip_note"])
    return out, notes


def _write_package(
    out, mesh, mesh_path, setup, layout, names, region_of, snapped, regions, sem, parts
):
    """The package's files, written into ``out`` (a fresh temporary folder)."""
    mesh.export(out / "mesh.ply")
    stem = re.sub(r"[^a-z0-9_]+", "_", Path(mesh_path).stem.lower()).strip("_") or "imported"
    manifest = {
        "schema": SCHEMA,
        "id": str(setup.get("id", stem)),
        "name": str(setup.get("name", Path(mesh_path).stem)),
        "style": str(setup.get("style", "imported")),
        "layout": layout,
        "mesh": "mesh.ply",
        "source_mesh": os.path.basename(str(mesh_path)),
        "joints": [
            {"name": n, "region": region_of[n], "position": np.round(snapped[n], 7).tolist()}
            for n in names
        ],
        "regions": regions,
        "semantic": {k: np.round(np.asarray(v), 7).tolist() for k, v in sem.items()},
        "skin_weights": "auto",
    }
    if "palette" in setup:
        manifest["palette"] = setup["palette"]
    if isinstance(parts, list):  # the package carries its own copy of the per-vertex parts
        (out / "parts.json").write_text(json.dumps(parts), encoding="utf-8")
        manifest["parts"] = "parts.json"
    elif parts is not None:
        manifest["parts"] = parts
    dump_json(out / "character.json", manifest)


# The files an imported package holds (import --force replaces only a folder made of these).
PACKAGE_FILES = frozenset({"character.json", "mesh.ply", "parts.json"})


def package_problem(folder: Path) -> str | None:
    """Why ``folder`` is not a character package import may replace (None: it is one)."""
    manifest = folder / "character.json"
    if not manifest.is_file():
        return "it has no character.json"
    try:
        data = load_json(manifest, SCHEMA)
    except (FileFormatError, OSError) as exc:
        return f"its character.json is not a character manifest ({exc})"
    known = set(PACKAGE_FILES)
    for key in ("mesh", "parts", "skin_weights"):
        if isinstance(data.get(key), str) and "/" not in data[key]:
            known.add(data[key])
    others = sorted(p.name for p in folder.iterdir() if p.name not in known)
    if others:
        listing = ", ".join(others[:3]) + (
            f" and {len(others) - 3} more" if len(others) > 3 else ""
        )
        return f"it holds files that are not part of a character package ({listing})"
    return None


def _check_out(out: Path, force: bool) -> Path:
    """The absolute output folder, refusing anything import must not overwrite."""
    out = out.absolute()
    if out.is_symlink():
        raise FileExistsError(f"{out} is a symbolic link; give the real folder")
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"{out} is a file, not a folder for a character package")
    if out.exists() and any(out.iterdir()):
        if not force:
            raise FileExistsError(f"{out} exists and is not empty (use --force to replace it)")
        problem = package_problem(out)
        if problem:
            raise FileExistsError(
                f"{out} is not a character package ({problem}); --force replaces only a "
                "character package: nothing was changed, choose another --out folder"
            )
    out.parent.mkdir(parents=True, exist_ok=True)
    return out


def _swap_in(tmp: Path, out: Path) -> None:
    """Put the validated package ``tmp`` at ``out``: the old package (if any) is moved away
    first and removed only once the new one is in place."""
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
        os.replace(out, old / out.name)
    try:
        os.replace(tmp, out)
    except OSError:
        if old is not None:
            os.replace(old / out.name, out)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
