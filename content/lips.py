"""The lip guards of an imported mesh: which triangles and vertex pairs engine.mouth keeps in
order (``Rig.lip_sheet``, ``Rig.lip_seam``), read off the mesh, its parts and its skin weights.

The generated characters know their slit exactly (content/face.py); an artist's mesh does not
say where its lips meet, so it is found here:

- the **sheet**: the triangles of the ``lips`` part that face the front camera; a mesh without
  a ``lips`` part gets the skin triangles of the mouth's box instead (between the corners, from
  half the lips' height under the lower lip's joints to half above the upper lip's), so a
  closed skin mouth does not fold either;
- the **seam**: across the mouth in narrow columns, the lowest vertex of the sheet that the
  upper lip's joints move more than the lower lip's and the highest one the lower lip moves
  more, paired per column where the upper one sits above (or on) the lower one at neutral. On a
  slit mouth (the lower lip with its own copies of the edge vertices) these are the two edges.

``lip_guards`` returns both (either may be None) and a note for the user when the mesh lacks
what a guard needs."""

from __future__ import annotations

import numpy as np

from engine.character import PART_ID
from engine.rig import LipSeam, LipSheet
from engine.skinning import SkinWeights

LIP_FRONT = 0.2  # a lip triangle faces the front camera when its normal's z is above this
SEAM_COLUMNS = 48  # columns across the mouth for pairing the lip edges
SEAM_INSIDE = 0.97  # of the half width: the corners themselves belong to both lips
UPPER = ("lip_upper_R", "lip_upper_mid", "lip_upper_L")
LOWER = ("lip_lower_R", "lip_lower_mid", "lip_lower_L")
CORNERS = ("mouth_corner_R", "mouth_corner_L")

NO_MOUTH = (
    "the lips are not kept from crossing: no lip or skin triangles were found between the "
    "mouth's corners (check the mouth joints sit on the mesh)"
)
NO_LIPS_PART = (
    "no 'lips' part: the skin around the mouth is kept from folding over, but a mouth that "
    "opens needs 'lips' and 'mouth_interior' in the parts file"
)


def front_lip_faces(mesh, parts: np.ndarray) -> np.ndarray:
    """(F, 3) faces of the ``lips`` part facing the front camera (by their first vertex)."""
    lips = np.asarray(parts)[mesh.faces[:, 0]] == PART_ID["lips"]
    return np.asarray(mesh.faces[lips & (mesh.face_normals[:, 2] > LIP_FRONT)], np.int64)


def mouth_box_faces(mesh, neutral: np.ndarray, index: dict[str, int]) -> np.ndarray:
    """(F, 3) front-facing faces with every vertex inside the mouth's box (no lips part)."""
    v = np.asarray(mesh.vertices)
    corners = neutral[[index[n] for n in CORNERS]]
    top = neutral[[index[n] for n in UPPER], 1].max()
    bottom = neutral[[index[n] for n in LOWER], 1].min()
    pad = 0.5 * max(top - bottom, 1e-6)
    x0, x1 = corners[:, 0].min(), corners[:, 0].max()
    inside = (v[:, 0] >= x0) & (v[:, 0] <= x1) & (v[:, 1] >= bottom - pad) & (v[:, 1] <= top + pad)
    faces = np.asarray(mesh.faces, np.int64)
    keep = inside[faces].all(axis=1) & (mesh.face_normals[:, 2] > LIP_FRONT)
    return faces[keep]


def seam_pairs(
    vertices: np.ndarray, faces: np.ndarray, skin: SkinWeights, neutral, index
) -> np.ndarray:
    """(K, 2) vertex pairs (upper lip's edge, lower lip's edge) across the mouth, per column."""
    v = np.asarray(vertices, np.float64)
    used = np.unique(faces)
    w = skin.matrix[used]
    up = np.asarray(w[:, [index[n] for n in UPPER]].sum(axis=1)).ravel()
    lo = np.asarray(w[:, [index[n] for n in LOWER]].sum(axis=1)).ravel()
    corners = neutral[[index[n] for n in CORNERS]]
    centre, half = corners[:, 0].mean(), 0.5 * abs(corners[1, 0] - corners[0, 0])
    x = (v[used, 0] - centre) / max(half, 1e-9)
    inner = np.abs(x) < SEAM_INSIDE
    col = np.floor((x + 1) / 2 * SEAM_COLUMNS).astype(np.int64)
    y = v[used, 1]
    pairs = []
    for c in np.unique(col[inner]):
        here = inner & (col == c)
        upper = np.nonzero(here & (up > lo + 1e-3))[0]
        lower = np.nonzero(here & (lo > up + 1e-3))[0]
        if not len(upper) or not len(lower):
            continue
        a, b = upper[np.argmin(y[upper])], lower[np.argmax(y[lower])]
        if y[a] >= y[b]:
            pairs.append((used[a], used[b]))
    return np.array(pairs, np.int64).reshape(-1, 2)


def lip_guards(
    mesh, parts: np.ndarray, skin: SkinWeights | None, names: list[str], neutral
) -> tuple[LipSeam | None, LipSheet | None, str | None]:
    """(seam, sheet, note) for an imported standard-layout mesh; the note (or None) says what
    the mesh lacks. Needs skin weights and the standard mouth joints."""
    index = {n: i for i, n in enumerate(names)}
    if skin is None or any(n not in index for n in (*UPPER, *LOWER, *CORNERS)):
        return None, None, NO_MOUTH
    neutral = np.asarray(neutral, np.float64)
    faces = front_lip_faces(mesh, parts)
    note = None
    if not len(faces):
        faces = mouth_box_faces(mesh, neutral, index)
        note = NO_LIPS_PART
    if not len(faces):
        return None, None, NO_MOUTH
    sheet = LipSheet.from_faces(skin, mesh.vertices, faces)
    pairs = seam_pairs(mesh.vertices, faces, skin, neutral, index)
    seam = None
    if len(pairs):
        seam = LipSeam.from_vertices(skin, mesh.vertices, pairs[:, 0], pairs[:, 1])
    return seam, sheet, note
