"""Queries on the hidden reference mesh R_m (thesis §3.5.2): normals, rays, nearest points.

trimesh picks embreex for rays when installed (rtree otherwise); both accelerators are built
on first use and cached on the mesh, so build them once on the reference mesh and reuse it."""

from __future__ import annotations

import weakref

import numpy as np
import trimesh

_ARRAYS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _arrays(mesh: trimesh.Trimesh) -> dict[str, np.ndarray]:
    """Plain-ndarray copies of the reference mesh's arrays, made once.

    Indexing trimesh's tracked arrays marks them dirty and makes every later cache check re-hash
    the whole mesh (≈ 0.1 ms a time on 20k triangles); the reference mesh never changes, so the
    per-stroke path reads these copies instead."""
    found = _ARRAYS.get(mesh)
    if found is None:
        found = {
            "vertices": np.array(mesh.vertices, dtype=np.float64),
            "faces": np.array(mesh.faces, dtype=np.int64),
            "face_normals": np.array(mesh.face_normals, dtype=np.float64),
            "vertex_normals": np.array(mesh.vertex_normals, dtype=np.float64),
        }
        _ARRAYS[mesh] = found
    return found


def closest_points(mesh: trimesh.Trimesh, points) -> tuple[np.ndarray, np.ndarray]:
    """Nearest surface points (n, 3) and their triangle indices (n,)."""
    closest, _dist, tri = trimesh.proximity.closest_point(mesh, np.asarray(points, np.float64))
    return np.asarray(closest, np.float64), np.asarray(tri, np.int64)


def smooth_normals_at(mesh: trimesh.Trimesh, points, triangles) -> np.ndarray:
    """Unit normals (n, 3) at surface ``points`` on ``triangles``: vertex normals blended by
    barycentric coordinates (smooth across triangle edges)."""
    a = _arrays(mesh)
    corners = a["faces"][triangles]
    bary = trimesh.triangles.points_to_barycentric(a["vertices"][corners], points)
    n = np.einsum("nk,nkc->nc", bary, a["vertex_normals"][corners])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    fallback = a["face_normals"][triangles]
    return np.where(length > 1e-12, n / np.maximum(length, 1e-12), fallback)


def normals_at(mesh: trimesh.Trimesh, points) -> np.ndarray:
    """Unit surface normals (n, 3) at the surface points nearest to ``points``."""
    closest, tri = closest_points(mesh, points)
    return smooth_normals_at(mesh, closest, tri)


def _exact_hits(mesh, origins, dirs, tri) -> np.ndarray:
    """Ray/plane intersection in float64 for rays already known to hit triangle ``tri``."""
    a = _arrays(mesh)
    n = a["face_normals"][tri]
    v0 = a["vertices"][a["faces"][tri, 0]]
    denom = np.einsum("nc,nc->n", dirs, n)
    safe = np.where(np.abs(denom) > 1e-15, denom, 1.0)
    t = np.einsum("nc,nc->n", v0 - origins, n) / safe
    return origins + dirs * t[:, None]


def cast_nearest(
    mesh: trimesh.Trimesh, origins, dirs, anchors
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cast rays (n, 3 origins, n, 3 unit directions) and, of all hits along each ray, keep the
    one nearest to that ray's ``anchor`` (n, 3).

    Returns (points (n, 3), triangle (n,) with -1 where nothing was hit, hit mask (n,))."""
    origins = np.asarray(origins, np.float64)
    dirs = np.asarray(dirs, np.float64)
    anchors = np.asarray(anchors, np.float64)
    count = len(origins)
    out = np.zeros((count, 3))
    out_tri = np.full(count, -1, np.int64)
    if count == 0:
        return out, out_tri, np.zeros(0, bool)
    tri, ray = mesh.ray.intersects_id(origins, dirs, multiple_hits=True)[:2]
    tri, ray = np.asarray(tri, np.int64), np.asarray(ray, np.int64)
    if len(tri):
        loc = _exact_hits(mesh, origins[ray], dirs[ray], tri)
        dist = np.linalg.norm(loc - anchors[ray], axis=1)
        order = np.lexsort((dist, ray))
        first = order[np.r_[True, ray[order][1:] != ray[order][:-1]]]
        out[ray[first]] = loc[first]
        out_tri[ray[first]] = tri[first]
    hit = out_tri >= 0
    return out, out_tri, hit


def cast_first(mesh: trimesh.Trimesh, origins, dirs):
    """First hit along each ray: (points (n, 3), triangle (n,) or -1, hit mask (n,))."""
    return cast_nearest(mesh, origins, dirs, np.asarray(origins, np.float64))


def tangent_project(mesh: trimesh.Trimesh, points, normals, offset: float) -> np.ndarray:
    """Eq. 3.6, the Z stage: p_aux = j1 + offset·n, a ray from p_aux along −n onto the reference
    mesh; of its hits, the one nearest to j1 is the joint's final position j2. A ray that hits
    nothing keeps the nearest surface point instead (never NaN). (n, 3) → (n, 3).

    The ray is cast as two single-hit rays from (just beside) j1, one along −n and one along +n
    up to p_aux, and the nearer hit is kept: the same answer as walking every hit of the ray
    from p_aux, at a fraction of the cost."""
    points = np.asarray(points, np.float64)
    normals = np.asarray(normals, np.float64)
    count = len(points)
    if count == 0:
        return points.copy()
    eps = 1e-4 * float(mesh.scale)
    origins = np.concatenate([points + eps * normals, points - eps * normals])
    dirs = np.concatenate([-normals, normals])
    tri, ray = mesh.ray.intersects_id(origins, dirs, multiple_hits=False)[:2]
    tri, ray = np.asarray(tri, np.int64), np.asarray(ray, np.int64)
    best = np.full(count, np.inf)
    out = np.zeros((count, 3))
    if len(tri):
        loc = _exact_hits(mesh, origins[ray], dirs[ray], tri)
        joint = ray % count
        dist = np.linalg.norm(loc - points[joint], axis=1)
        outward = ray >= count
        keep = ~outward | (dist <= offset)  # nothing beyond p_aux
        joint, dist, loc = joint[keep], dist[keep], loc[keep]
        order = np.lexsort((dist, joint))
        first = order[np.r_[True, joint[order][1:] != joint[order][:-1]]] if len(order) else order
        best[joint[first]] = dist[first]
        out[joint[first]] = loc[first]
    missed = ~np.isfinite(best)
    if missed.any():
        out[missed] = closest_points(mesh, points[missed])[0]
    return out
