"""Mesh-building helpers for the character generators: grids, closed shells, tubes, ellipsoids,
part splitting and contour snapping. Pure numpy; every function returns plain arrays.

Conventions: a *piece* is ``(vertices (n, 3) float64, faces (m, 3) int64, face_parts (m,)
int)``; faces are wound counter-clockwise seen from outside (outward normals)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Piece:
    """A closed mesh component under construction, with per-face part ids and free-form
    per-vertex attributes the generator uses for skin weights (``attrs[name]`` (n,) arrays)."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    face_parts: np.ndarray
    attrs: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.vertices = np.asarray(self.vertices, np.float64)
        self.faces = np.asarray(self.faces, np.int64)
        fp = np.asarray(self.face_parts)
        if fp.ndim == 0:
            fp = np.full(len(self.faces), int(fp))
        self.face_parts = fp.astype(np.int64)


def smoothstep(e0, e1, x):
    """Hermite smoothstep from 0 at ``e0`` to 1 at ``e1`` (either order), elementwise."""
    t = np.clip((np.asarray(x, np.float64) - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def grid_faces(rows: int, cols: int, wrap: bool = False, offset: int = 0) -> np.ndarray:
    """Two triangles per quad of a rows × cols vertex grid (row-major); ``wrap`` joins the last
    column to the first. Wound so that a grid whose rows go +v and columns +u has normal
    u × v... callers flip when needed. (2·(rows−1)·(cols−1 or cols), 3)."""
    r, c = np.meshgrid(np.arange(rows - 1), np.arange(cols if wrap else cols - 1), indexing="ij")
    r, c = r.ravel(), c.ravel()
    c1 = (c + 1) % cols
    a = r * cols + c
    b = r * cols + c1
    d = (r + 1) * cols + c
    e = (r + 1) * cols + c1
    return np.concatenate([np.column_stack([a, d, b]), np.column_stack([b, d, e])]) + offset


def fix_winding(vertices: np.ndarray, faces: np.ndarray, centre) -> np.ndarray:
    """Flip the whole face array if most faces point towards ``centre`` (a star-shaped piece)."""
    tri = vertices[faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    out = tri.mean(axis=1) - np.asarray(centre, np.float64)
    if np.einsum("ij,ij->i", n, out).sum() < 0:
        return faces[:, ::-1].copy()
    return faces


def sphere_grid(rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """Faces of a latitude-longitude sphere: vertex 0 the north pole, then ``rows`` rings of
    ``cols`` vertices, then the south pole. Returns (faces, ring_offset=1)."""
    body = grid_faces(rows, cols, wrap=True, offset=1)
    north = np.column_stack(
        [np.zeros(cols, np.int64), 1 + np.arange(cols), 1 + (np.arange(cols) + 1) % cols]
    )
    last = 1 + (rows - 1) * cols
    south_i = 1 + rows * cols
    south = np.column_stack(
        [np.full(cols, south_i), last + (np.arange(cols) + 1) % cols, last + np.arange(cols)]
    )
    return np.concatenate([north, body, south]), 1


def ellipsoid(
    centre,
    radii,
    rows: int = 16,
    cols: int = 24,
    rotation=None,
    part: int = 0,
    name: str = "ellipsoid",
) -> Piece:
    """A closed UV ellipsoid; ``rotation`` (3, 3) is applied to the unit shape before moving."""
    theta = np.linspace(0, np.pi, rows + 2)[1:-1]
    phi = np.linspace(0, 2 * np.pi, cols, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.sin(p), np.cos(t), np.sin(t) * np.cos(p)], -1).reshape(-1, 3)
    unit = np.vstack([[0, 1, 0], ring, [0, -1, 0]]) * np.asarray(radii, np.float64)
    if rotation is not None:
        unit = unit @ np.asarray(rotation, np.float64).T
    verts = unit + np.asarray(centre, np.float64)
    faces, _ = sphere_grid(rows, cols)
    faces = fix_winding(verts, faces, centre)
    return Piece(name, verts, faces, part)


def closed_patch(outer: np.ndarray, inner: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A closed thin shell from two (rows, cols, 3) vertex grids (outer and inner surface, same
    parametrization): both grids plus the four side strips joining their borders.
    Returns (vertices, faces); the caller fixes the winding."""
    rows, cols, _ = outer.shape
    verts = np.vstack([outer.reshape(-1, 3), inner.reshape(-1, 3)])
    n = rows * cols
    faces = [grid_faces(rows, cols), grid_faces(rows, cols, offset=n)[:, ::-1]]
    border = np.concatenate(
        [
            np.arange(cols),  # first row
            (np.arange(1, rows) * cols + cols - 1),  # last column
            (rows - 1) * cols + np.arange(cols - 2, -1, -1),  # last row backwards
            np.arange(rows - 2, 0, -1) * cols,  # first column upwards
        ]
    )
    a, b = border, np.roll(border, -1)
    faces.append(np.column_stack([a, b, b + n]))
    faces.append(np.column_stack([a, b + n, a + n]))
    return verts, np.concatenate(faces)


def tube(
    path: np.ndarray, radius_x, radius_y, up, segments: int = 12, part: int = 0, name: str = "tube"
) -> Piece:
    """A closed tube along ``path`` (n, 3) with elliptical cross-sections: ``radius_x`` across
    the path (in the plane ⟂ ``up``), ``radius_y`` along ``up`` (scalars or (n,) arrays);
    the ends are capped with fans. Tapering radii to ~0 gives rounded-pointed ends."""
    path = np.asarray(path, np.float64)
    n = len(path)
    rx = np.broadcast_to(np.asarray(radius_x, np.float64), (n,))
    ry = np.broadcast_to(np.asarray(radius_y, np.float64), (n,))
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    up = np.broadcast_to(np.asarray(up, np.float64), (n, 3))
    side = np.cross(tangent, up)
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    upn = np.cross(side, tangent)
    ang = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = (
        path[:, None, :]
        + np.cos(ang)[None, :, None] * (rx[:, None, None] * side[:, None, :])
        + np.sin(ang)[None, :, None] * (ry[:, None, None] * upn[:, None, :])
    )
    verts = np.vstack([ring.reshape(-1, 3), path[:1], path[-1:]])
    faces = [grid_faces(n, segments, wrap=True)]
    start, end = n * segments, n * segments + 1
    k = np.arange(segments)
    faces.append(np.column_stack([np.full(segments, start), k, (k + 1) % segments]))
    last = (n - 1) * segments
    faces.append(np.column_stack([np.full(segments, end), last + (k + 1) % segments, last + k]))
    faces = np.concatenate(faces)
    # orient outward: compare with the offset from the path at each ring
    tri = verts[faces]
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    body = faces[: len(faces) - 2 * segments]
    centre_of = path[body[:, 0] // segments]
    out = verts[body].mean(axis=1) - centre_of
    if np.einsum("ij,ij->i", nrm[: len(body)], out).sum() < 0:
        faces = faces[:, ::-1].copy()
    return Piece(name, verts, faces, part)


def snap_to_contours(params: np.ndarray, faces: np.ndarray, fields, locked=None) -> np.ndarray:
    """Move grid vertices onto the zero contours of scalar fields so part boundaries are smooth
    curves instead of triangle staircases.

    ``params`` (n, 2) vertex parameters; ``fields``: callables (n, 2) → (n,) signed values.
    For every edge crossing a contour, the endpoint nearer to the crossing moves onto it (each
    vertex at most once, for the first field that claims it). Returns new (n, 2) params."""
    p = np.asarray(params, np.float64).copy()
    done = np.zeros(len(p), bool) if locked is None else np.asarray(locked, bool).copy()
    edges = np.unique(
        np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1),
        axis=0,
    )
    for fn in fields:
        f = fn(p)
        a, b = edges[:, 0], edges[:, 1]
        cross = (np.sign(f[a]) != np.sign(f[b])) & (f[a] != f[b])
        a, b = a[cross], b[cross]
        t = f[a] / (f[a] - f[b])  # crossing at a + t (b − a)
        # candidate moves: vertex a by t, vertex b by 1 − t
        who = np.concatenate([a, b])
        frac = np.concatenate([t, 1 - t])
        target = np.concatenate(
            [p[a] + t[:, None] * (p[b] - p[a]), p[b] + (1 - t)[:, None] * (p[a] - p[b])]
        )
        order = np.argsort(frac, kind="stable")
        who, frac, target = who[order], frac[order], target[order]
        first = np.unique(who, return_index=True)[1]
        who, frac, target = who[first], frac[first], target[first]
        ok = (frac < 0.5) & ~done[who]
        p[who[ok]] = target[ok]
        done[who[ok]] = True
    return p


def merge_pieces(pieces: list[Piece]):
    """Concatenate pieces: (vertices, faces, face_parts, piece_index per vertex, offsets)."""
    verts, faces, fparts, owner, offsets = [], [], [], [], []
    off = 0
    for i, pc in enumerate(pieces):
        verts.append(pc.vertices)
        faces.append(pc.faces + off)
        fparts.append(pc.face_parts)
        owner.append(np.full(len(pc.vertices), i))
        offsets.append(off)
        off += len(pc.vertices)
    return (
        np.vstack(verts),
        np.vstack(faces),
        np.concatenate(fparts),
        np.concatenate(owner),
        offsets,
    )


def split_by_part(vertices: np.ndarray, faces: np.ndarray, face_parts: np.ndarray):
    """Give every part its own vertices: a vertex shared by faces of several parts is
    duplicated once per part (crisp per-vertex colours at part seams).

    Returns (vertices (n', 3), faces (m, 3), vertex_parts (n',), source (n',) index of each new
    vertex in the input)."""
    key = faces * 64 + face_parts[:, None]  # (vertex, part) pairs; parts < 64
    uniq, inverse = np.unique(key.ravel(), return_inverse=True)
    source = uniq // 64
    vparts = uniq % 64
    return vertices[source], inverse.reshape(faces.shape), vparts, source


def drop_unused(vertices, faces):
    used = np.unique(faces)
    remap = np.full(len(vertices), -1, np.int64)
    remap[used] = np.arange(len(used))
    return vertices[used], remap[faces], used
