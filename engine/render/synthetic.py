"""Helpers for testing and benchmarking the renderer without shipped content.

- ``synthetic_face()``: a small synthetic Character built from trimesh icospheres (skin head, nose,
  glossy eyes with iris and pupil, brows, a dark mouth interior) on a 5-region rig;
- ``scaled_character(character, triangles)``: the same character with its render mesh
  subdivided (midpoints, parts and skin weights carried over) to about that many triangles,
  for the 10k–200k benchmarks."""

from __future__ import annotations

import numpy as np
import scipy.sparse
import trimesh

from engine.canvas import Rect
from engine.character import PART_ID, Character, SemanticAnchors
from engine.rig import Joint, Region, Rig
from engine.skinning import MAX_INFLUENCES, SkinWeights

HEAD_SCALE = np.array([1.0, 1.1, 0.95])


def _head_z(x: float, y: float) -> float:
    sx, sy, sz = HEAD_SCALE
    return float(sz * np.sqrt(max(1.0 - (x / sx) ** 2 - (y / sy) ** 2, 0.0)))


def _ellipsoid(centre, radii, subdivisions: int) -> trimesh.Trimesh:
    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    m.vertices = m.vertices * np.asarray(radii) + np.asarray(centre)
    return m


def _top4(dense: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(V, J) non-negative weights → (V, 4) indices and weights keeping each row's sum."""
    k = min(MAX_INFLUENCES, dense.shape[1])
    top = np.argsort(-dense, axis=1)[:, :k]
    w = np.take_along_axis(dense, top, axis=1)
    total, kept = dense.sum(axis=1, keepdims=True), w.sum(axis=1, keepdims=True)
    w = np.divide(w * total, kept, out=np.zeros_like(w), where=kept > 0)
    idx = np.zeros((len(dense), MAX_INFLUENCES), np.int32)
    wt = np.zeros((len(dense), MAX_INFLUENCES), np.float32)
    idx[:, :k], wt[:, :k] = top, w
    return idx, wt


def synthetic_face(subdivisions: int = 5) -> Character:
    """A friendly synthetic face (about 12k triangles at ``subdivisions=5``) on a small rig:
    brow_R, brow_L (3 joints), mouth_upper (5), mouth_lower (3), jaw (1). Deterministic."""
    pieces: list[tuple[trimesh.Trimesh, np.ndarray | str]] = []
    head = _ellipsoid((0, 0, 0), HEAD_SCALE, subdivisions)
    pieces.append((head, "skin"))
    pieces.append((_ellipsoid((0, -0.08, _head_z(0, -0.08) - 0.02), (0.13, 0.11, 0.12), 3), "nose"))
    for side in (-1, 1):
        cx, cy, r = 0.34 * side, 0.14, 0.17
        cz = _head_z(cx, cy) + 0.05 - r
        eye = _ellipsoid((cx, cy, cz), (r, r, r), 3)
        d = (eye.vertices - (cx, cy, cz)) / r
        facing = d @ np.array([0.0, 0.0, 1.0])
        labels = np.where(facing > np.cos(np.radians(18)), PART_ID["pupil"], PART_ID["eye_white"])
        labels = np.where(
            (facing > np.cos(np.radians(36))) & (labels != PART_ID["pupil"]),
            PART_ID["iris"],
            labels,
        )
        pieces.append((eye, labels))
        by = 0.44
        brow = _ellipsoid((cx, by, _head_z(cx, by) + 0.005), (0.16, 0.035, 0.04), 2)
        pieces.append((brow, "brow"))
    my = -0.5
    mouth = _ellipsoid((0, my, _head_z(0, my) - 0.03), (0.26, 0.05, 0.06), 3)
    pieces.append((mouth, "mouth_interior"))

    vertices, faces, parts, offset = [], [], [], 0
    for mesh, label in pieces:
        vertices.append(mesh.vertices)
        faces.append(mesh.faces + offset)
        lab = np.full(len(mesh.vertices), PART_ID[label]) if isinstance(label, str) else label
        parts.append(lab)
        offset += len(mesh.vertices)
    mesh = trimesh.Trimesh(np.vstack(vertices), np.vstack(faces), process=False)
    parts = np.concatenate(parts).astype(np.int32)

    layout = [
        ("brow_R", [(-0.48, 0.44), (-0.34, 0.47), (-0.2, 0.44)], Rect(0.08, 0.08, 0.46, 0.3)),
        ("brow_L", [(0.2, 0.44), (0.34, 0.47), (0.48, 0.44)], Rect(0.54, 0.08, 0.92, 0.3)),
        (
            "mouth_upper",
            [(-0.27, -0.5), (-0.13, -0.46), (0.0, -0.45), (0.13, -0.46), (0.27, -0.5)],
            Rect(0.25, 0.6, 0.75, 0.72),
        ),
        ("mouth_lower", [(-0.13, -0.55), (0.0, -0.56), (0.13, -0.55)], Rect(0.3, 0.72, 0.7, 0.84)),
        ("jaw", [(0.0, -0.95)], Rect(0.35, 0.86, 0.65, 0.98)),
    ]
    joints, regions = [], []
    for name, xy, canvas in layout:
        names = []
        for i, (x, y) in enumerate(xy):
            jn = f"{name}_{i}"
            joints.append(Joint(jn, name, (x, y, _head_z(x, y))))
            names.append(jn)
        regions.append(Region(name, tuple(names), canvas, 0.12))
    neutral = np.array([j.neutral for j in joints])

    # Gaussian falloff around each joint, region-aware: brow joints only move what lies above
    # the eyes, mouth joints what lies below the nose; the lower lip joints only what lies
    # below the mouth line. Row sums stay <= 1 so the far skin stays put.
    v = mesh.vertices
    dist = np.linalg.norm(v[:, None, :] - neutral[None, :, :], axis=2)
    dense = np.exp(-((dist / 0.11) ** 2))
    region_of = np.array([j.region for j in joints])
    y = v[:, 1]
    dense[:, np.isin(region_of, ["brow_R", "brow_L"])] *= (y > 0.36)[:, None]
    dense[:, region_of == "mouth_upper"] *= ((y > -0.52) & (y < -0.2))[:, None]
    dense[:, region_of == "mouth_lower"] *= (y < -0.52)[:, None]
    dense[:, region_of == "jaw"] *= (y < -0.55)[:, None]
    dense[dense < 1e-3] = 0.0
    for part, regs in (("brow", ("brow_R", "brow_L")), ("mouth_interior", ("mouth_lower",))):
        rows = parts == PART_ID[part]
        if part == "mouth_interior":
            cols = region_of == "mouth_lower"
            dense[rows] = 0.0
            lower = v[rows, 1] < my
            sub = np.exp(-((dist[np.ix_(rows, cols)] / 0.2) ** 2)) * lower[:, None]
            dense[np.ix_(rows, cols)] = sub
        else:
            cols = np.isin(region_of, regs)
            dense[rows] = 0.0
            dense[np.ix_(rows, cols)] = np.exp(-((dist[np.ix_(rows, cols)] / 0.12) ** 2))
            s = dense[rows].sum(axis=1, keepdims=True)
            dense[rows] = np.divide(dense[rows], s, out=np.zeros_like(dense[rows]), where=s > 0)
    total = dense.sum(axis=1, keepdims=True)
    dense = np.where(total > 1.0, dense / np.maximum(total, 1e-12), dense)
    idx, wt = _top4(dense)
    skin = SkinWeights(idx, wt, len(joints))
    rig = Rig("test-face/1", tuple(joints), tuple(regions), head, skin)

    names = ("nose_tip", "chin", "lip_inner_top", "lip_inner_bottom")
    targets = np.array(
        [(0, -0.08, 1.0), (0, -1.1, 0.2), (0, -0.46, 1.0), (0, -0.56, 1.0)], np.float64
    )
    nearest = [int(np.argmin(np.linalg.norm(v - t, axis=1))) for t in targets]
    semantic = SemanticAnchors(
        names,
        np.array([[n, n, n] for n in nearest], np.int64),
        np.tile([1.0, 0.0, 0.0], (len(names), 1)),
    )
    palette = {
        "skin": (0.99, 0.80, 0.66),
        "nose": (0.99, 0.74, 0.62),
        "eye_white": (0.98, 0.98, 0.98),
        "iris": (0.25, 0.55, 0.85),
        "pupil": (0.04, 0.04, 0.08),
        "brow": (0.38, 0.24, 0.15),
        "mouth_interior": (0.30, 0.07, 0.10),
    }
    return Character(
        "testface", "Test face", "synthetic", mesh, parts, palette, rig, semantic, "synthetic"
    )


def _midpoint_split(vertices, faces, parts, weights: scipy.sparse.csr_matrix, chosen):
    """Split the ``chosen`` faces into 4 at their edge midpoints (the others stay: T-junctions
    are fine for a benchmark mesh). Returns the new arrays; old vertex indices are kept."""
    sel = faces[chosen]
    edges = np.sort(np.concatenate([sel[:, [0, 1]], sel[:, [1, 2]], sel[:, [2, 0]]]), axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    inverse = inverse.reshape(3, -1).T + len(vertices)  # (n, 3) midpoints of ab, bc, ca
    a, b = unique[:, 0], unique[:, 1]
    new_vertices = np.vstack([vertices, (vertices[a] + vertices[b]) / 2])
    new_parts = np.concatenate([parts, parts[a]])
    new_weights = scipy.sparse.vstack([weights, (weights[a] + weights[b]) * 0.5]).tocsr()
    x, y, z = sel[:, 0], sel[:, 1], sel[:, 2]
    ab, bc, ca = inverse[:, 0], inverse[:, 1], inverse[:, 2]
    # the 4 children take their parent's place in the face order: consecutive triangles keep
    # sharing vertices (llvmpipe shades the unique vertices of each chunk of the index list,
    # so a scattered order costs up to 3x in the vertex stage)
    children = np.stack(
        [
            np.column_stack([x, ab, ca]),
            np.column_stack([ab, y, bc]),
            np.column_stack([ca, bc, z]),
            np.column_stack([ab, bc, ca]),
        ],
        axis=1,
    )  # (n, 4, 3)
    count = np.ones(len(faces), np.int64)
    count[chosen] = 4
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    out = np.empty((int(count.sum()), 3), np.int64)
    keep = np.ones(len(faces), bool)
    keep[chosen] = False
    out[start[keep]] = faces[keep]
    slots = start[chosen][:, None] + np.arange(4)[None, :]
    out[slots.ravel()] = children.reshape(-1, 3)
    return new_vertices, out, new_parts, new_weights


def scaled_character(character: Character, triangles: int) -> Character:
    """``character`` with a render mesh of about ``triangles`` triangles (never fewer than it
    has): the largest faces are split at their edge midpoints, parts and skin weights
    interpolated (≤ 4 influences kept, row sums preserved). The rig (reference surface,
    joints) is shared, so poses solve exactly as on the original."""
    vertices = np.asarray(character.mesh.vertices, np.float64)
    faces = np.asarray(character.mesh.faces, np.int64)
    parts = np.asarray(character.parts, np.int32)
    skin = character.rig.skin
    weights = skin.matrix.tocsr() if skin is not None else None
    if weights is None:
        weights = scipy.sparse.csr_matrix((len(vertices), len(character.rig.joints)))
    while len(faces) < triangles:
        need = int(np.ceil((triangles - len(faces)) / 3))
        if need >= len(faces):
            chosen = np.arange(len(faces))
        else:
            tri = vertices[faces]
            area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
            chosen = np.argsort(-area, kind="stable")[:need]
        vertices, faces, parts, weights = _midpoint_split(vertices, faces, parts, weights, chosen)
    if len(faces) == len(character.mesh.faces):
        return character
    idx, wt = _top4(weights.toarray())
    rig = character.rig
    new_rig = Rig(
        rig.layout,
        rig.joints,
        rig.regions,
        rig.surface,
        SkinWeights(idx, wt, len(rig.joints)),
        rig.ray_offset,
    )
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    return Character(
        character.id,
        character.name,
        character.style,
        mesh,
        parts,
        dict(character.palette),
        new_rig,
        character.semantic,
        character.source,
        {**character.extra, "scaled_from": len(character.mesh.faces)},
    )
