"""Region-aware automatic skin weights (DESIGN §2, "Skinning"), pure numpy/scipy.

Translation skinning moves a vertex by Σ_k w_k (j_k − j_k,neutral). Weights here are built in
two factors per *group* of regions that share a surface (e.g. the upper and the lower lip):

- an **envelope** E_g(v) ∈ [0, 1]: 1 within ``core`` of the group's joint polylines, falling
  smoothly (smootherstep) to 0 at ``radius`` — how much the group moves the vertex at all;
- a **partition** of E_g among the group's joints: Gaussians of the distance to each joint,
  multiplied by an ``allow`` factor per vertex and joint, renormalized over the allowed joints.

``allow`` is what makes weights region-aware: a vertex on the lower lip allows the lower-lip
joints and the mouth corners but not the upper-lip joints, so pulling the lower lip down opens
the mouth instead of dragging the upper lip along. Groups add up; a row whose sum exceeds 1 is
scaled back to 1. Rows sum to at most 1: the remainder is the static head (no joint), so the
skin far from every joint stays put. At most 4 influences per vertex are kept (the row's sum is
preserved).

``mouth_lowerness`` and ``standard_allow`` derive the masks from geometry alone, for imported
meshes that come without part labels."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph
from scipy.spatial import cKDTree

from engine.skinning import MAX_INFLUENCES, SkinWeights


@dataclass(frozen=True)
class Group:
    """Joints (indices) that share one envelope and partition; ``chains`` are the polylines
    (lists of joint indices) the envelope distance is measured to; ``spread`` is the width of
    the partition Gaussians (model units)."""

    name: str
    joints: tuple[int, ...]
    chains: tuple[tuple[int, ...], ...]
    core: float
    radius: float
    spread: float


def smootherstep(e0: float, e1: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((np.asarray(x, np.float64) - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * t * (t * (6 * t - 15) + 10)


def distance_to_polyline(points: np.ndarray, chain: np.ndarray) -> np.ndarray:
    """Distances (n,) from points (n, 3) to a polyline (m, 3) (a point if m == 1)."""
    points = np.asarray(points, np.float64)
    chain = np.asarray(chain, np.float64)
    if len(chain) == 1:
        return np.linalg.norm(points - chain[0], axis=1)
    best = np.full(len(points), np.inf)
    for a, b in zip(chain[:-1], chain[1:], strict=True):
        ab = b - a
        t = np.clip(((points - a) @ ab) / max(ab @ ab, 1e-18), 0.0, 1.0)
        d = np.linalg.norm(points - (a + t[:, None] * ab), axis=1)
        best = np.minimum(best, d)
    return best


def group_weights(
    vertices: np.ndarray,
    joints: np.ndarray,
    groups: Sequence[Group],
    allow: np.ndarray | None = None,
    scale: np.ndarray | None = None,
) -> np.ndarray:
    """Dense weights (V, J) before the 4-influence cut.

    ``vertices`` (V, 3), ``joints`` (J, 3) neutral positions, ``allow`` (V, J) factors in
    [0, 1] (default all 1), ``scale`` (V,) an extra factor on every envelope (default 1)."""
    v = np.asarray(vertices, np.float64)
    j = np.asarray(joints, np.float64)
    dense = np.zeros((len(v), len(j)))
    for g in groups:
        idx = np.asarray(g.joints, np.int64)
        dist = np.min([distance_to_polyline(v, j[list(c)]) for c in g.chains], axis=0)
        env = 1.0 - smootherstep(g.core, g.radius, dist)
        live = env > 1e-6
        if not live.any():
            continue
        vl = v[live]
        d2 = ((vl[:, None, :] - j[None, idx, :]) ** 2).sum(axis=2)
        part = np.exp(-d2 / (2 * g.spread**2))
        # keep the nearest joint from vanishing numerically far from the group
        part += 1e-12 * (d2 == d2.min(axis=1, keepdims=True))
        if allow is not None:
            part *= allow[np.ix_(live, idx)]
        total = part.sum(axis=1, keepdims=True)
        part = np.divide(part, total, out=np.zeros_like(part), where=total > 1e-15)
        allowed_env = env[live]
        if allow is not None:
            # a vertex whose allowed joints all are masked off gets nothing from this group
            allowed_env = allowed_env * (allow[np.ix_(live, idx)].max(axis=1) > 0)
        dense[np.ix_(live, idx)] += part * allowed_env[:, None]
    if scale is not None:
        dense *= np.asarray(scale, np.float64)[:, None]
    total = dense.sum(axis=1, keepdims=True)
    return np.where(total > 1.0, dense / np.maximum(total, 1e-12), dense)


def top_influences(dense: np.ndarray, threshold: float = 1e-3) -> SkinWeights:
    """Keep the 4 largest weights of each row, preserving the row's sum (which stays ≤ 1)."""
    dense = np.where(np.asarray(dense, np.float64) < threshold, 0.0, dense)
    v, jn = dense.shape
    k = min(MAX_INFLUENCES, jn)
    top = np.argsort(-dense, axis=1, kind="stable")[:, :k]
    w = np.take_along_axis(dense, top, axis=1)
    total, kept = dense.sum(axis=1, keepdims=True), w.sum(axis=1, keepdims=True)
    w = np.divide(w * total, kept, out=np.zeros_like(w), where=kept > 0)
    w = np.minimum(w, 1.0)
    idx = np.zeros((v, MAX_INFLUENCES), np.int32)
    wt = np.zeros((v, MAX_INFLUENCES), np.float32)
    idx[:, :k], wt[:, :k] = top, w
    return SkinWeights(idx, wt, jn)


def mouth_lowerness(
    vertices: np.ndarray,
    corner_r: np.ndarray,
    corner_l: np.ndarray,
    soft: float,
    middle: np.ndarray | None = None,
    line: np.ndarray | None = None,
) -> np.ndarray:
    """(V,) in [0, 1]: how much each vertex belongs below the mouth line (1) rather than above
    it (0), from geometry alone. The mouth line runs (front view, x and y) from one corner
    through ``middle`` (default: halfway) to the other; between the corners the split is sharp
    (``soft``/10 wide), beyond them it softens with the distance from the corner so the
    weights stay smooth around the mouth. ``line`` ((k, 2) x, y sorted by x, ``mouth_line``)
    replaces the corner-middle-corner line between the corners."""
    v = np.asarray(vertices, np.float64)
    a, b = np.asarray(corner_r, np.float64), np.asarray(corner_l, np.float64)
    m = (a + b) / 2 if middle is None else np.asarray(middle, np.float64)
    x = np.clip(v[:, 0], a[0], b[0])
    if line is None:
        line_y = np.interp(x, [a[0], m[0], b[0]], [a[1], m[1], b[1]])
    else:
        inner = np.asarray(line, np.float64)
        inner = inner[(inner[:, 0] > a[0]) & (inner[:, 0] < b[0])]
        line_y = np.interp(x, [a[0], *inner[:, 0], b[0]], [a[1], *inner[:, 1], b[1]])
    beyond = np.maximum(0.0, np.maximum(a[0] - v[:, 0], v[:, 0] - b[0]))
    width = soft * 0.1 + 1.5 * beyond
    return 1.0 - smootherstep(-width, width, v[:, 1] - line_y)


def standard_allow(
    vertices: np.ndarray,
    joint_names,
    joint_regions,
    joints,
    soft: float,
    line: np.ndarray | None = None,
):
    """Region-aware ``allow`` (V, J) for the standard layout from geometry alone (imports):

    - upper-lip joints (not the corners) only above the mouth line, lower-lip and chin joints
      only below it, the corners on both sides (``line``: the mouth line read from the mesh,
      ``mouth_line``; then the split is sharp, so a slit mouth opens);
    - lid joints only below the brows and not below the eye's lower edge;
    - brow joints only above the lids."""
    v = np.asarray(vertices, np.float64)
    names = list(joint_names)
    regions = list(joint_regions)
    jp = np.asarray(joints, np.float64)
    allow = np.ones((len(v), len(names)))
    idx = {n: i for i, n in enumerate(names)}
    if "mouth_corner_R" in idx and "mouth_corner_L" in idx:
        middle = None
        if "lip_upper_mid" in idx and "lip_lower_mid" in idx:
            middle = (jp[idx["lip_upper_mid"]] + jp[idx["lip_lower_mid"]]) / 2
        cr, cl = jp[idx["mouth_corner_R"]], jp[idx["mouth_corner_L"]]
        sharp = soft if line is None else 0.2 * soft
        low = mouth_lowerness(v, cr, cl, sharp, middle, line)
        for k, (n, r) in enumerate(zip(names, regions, strict=True)):
            if r == "mouth_upper" and not n.startswith("mouth_corner"):
                allow[:, k] = 1.0 - low
            elif r in ("mouth_lower", "jaw"):
                allow[:, k] = low
    for side in ("R", "L"):
        lids = [k for k, r in enumerate(regions) if r == f"lid_{side}"]
        brows = [k for k, r in enumerate(regions) if r == f"brow_{side}"]
        if lids and brows:
            lid_y = jp[lids, 1].max()
            brow_y = jp[brows, 1].min()
            cut = (lid_y + brow_y) / 2
            gap = max(brow_y - lid_y, 1e-6)
            above = smootherstep(cut - 0.15 * gap, cut + 0.15 * gap, v[:, 1])
            allow[:, lids] *= (1.0 - above)[:, None]
            allow[:, brows] *= above[:, None]
    return allow


# Parts (engine.character.PARTS) the way the generated characters skin them: the eyeballs,
# teeth and hair are static (no joint moves them: the lids close over the eyes); a tongue or a
# whisker is rigid (each connected piece moves as one, by the mean of its vertices' weights).
STATIC_PARTS = ("eye_white", "iris", "pupil", "highlight", "teeth", "hair")
RIGID_PARTS = ("tongue", "whisker")


def one_ring_centres(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(V, 3) the mean of each vertex's neighbours (the vertex itself when it has none). Where
    the lips meet, a row of the upper lip and a row of the lower lip sit at one height, but
    each row's neighbours lie on its own side: the centres tell them apart."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    if len(f) == 0:
        return v.copy()
    a = np.concatenate([f[:, 0], f[:, 1], f[:, 2], f[:, 1], f[:, 2], f[:, 0]])
    b = np.concatenate([f[:, 1], f[:, 2], f[:, 0], f[:, 0], f[:, 1], f[:, 2]])
    adj = scipy.sparse.coo_matrix((np.ones(len(a)), (a, b)), shape=(len(v), len(v))).tocsr()
    adj.data[:] = 1.0  # an edge shared by two faces counts once
    count = np.asarray(adj.sum(axis=1)).ravel()
    centres = adj @ v
    return np.where(count[:, None] > 0, centres / np.maximum(count, 1)[:, None], v)


def mouth_line(vertices: np.ndarray, parts: np.ndarray, interior: int, bins: int = 16):
    """(k, 2) points (x, y) of the mouth line, sorted by x, read from the mouth interior's rim
    (its vertices that coincide with another part's: where the pouch meets the lips), halfway
    between the upper and the lower rim at each x; None without a rim. A slit mouth whose
    lips nearly touch splits exactly along its slit this way."""
    v = np.asarray(vertices, np.float64)
    inside = np.asarray(parts) == interior
    if not inside.any() or inside.all():
        return None
    d, _ = cKDTree(v[~inside]).query(v[inside])
    rim = v[inside][d < 1e-6]
    if len(rim) < 3:
        return None
    edges = np.linspace(rim[:, 0].min(), rim[:, 0].max(), bins + 1)
    which = np.clip(np.searchsorted(edges, rim[:, 0], side="right") - 1, 0, bins - 1)
    line = []
    for b in range(bins):
        ys = rim[which == b]
        if len(ys):
            line.append((ys[:, 0].mean(), (ys[:, 1].min() + ys[:, 1].max()) / 2))
    return np.array(line) if len(line) >= 2 else None


def respect_parts(dense: np.ndarray, parts: np.ndarray, faces: np.ndarray, part_names) -> None:
    """In place on dense weights (V, J): static parts get none, each connected piece of a
    rigid part gets the mean row of its vertices (so it translates without stretching)."""
    parts = np.asarray(parts)
    ids = {name: i for i, name in enumerate(part_names)}
    static = np.isin(parts, [ids[n] for n in STATIC_PARTS if n in ids])
    dense[static] = 0.0
    f = np.asarray(faces, np.int64)
    for name in RIGID_PARTS:
        if name not in ids:
            continue
        mask = parts == ids[name]
        if not mask.any():
            continue
        inside = f[mask[f].all(axis=1)]
        n = len(parts)
        edges = scipy.sparse.coo_matrix(
            (np.ones(2 * len(inside)), (inside[:, [0, 1]].ravel(), inside[:, [1, 2]].ravel())),
            shape=(n, n),
        )
        _count, label = scipy.sparse.csgraph.connected_components(edges, directed=False)
        for piece in np.unique(label[mask]):
            rows = mask & (label == piece)
            dense[rows] = dense[rows].mean(axis=0)


def auto_weights(
    vertices: np.ndarray,
    joint_names: Sequence[str],
    joint_regions: Sequence[str],
    joints: np.ndarray,
    size: float,
    allow: np.ndarray | None = None,
    faces: np.ndarray | None = None,
    parts: np.ndarray | None = None,
    part_names: Sequence[str] = (),
) -> SkinWeights:
    """Automatic region-aware weights for a mesh on the standard layout (or any layout: regions
    it does not know get one group each). ``size`` is the head height (model units); radii
    scale with it. Used for imported meshes. With ``faces`` the region masks are read at each
    vertex's one-ring centre (``one_ring_centres``); with ``parts`` (V,) ids into
    ``part_names`` too, the lips split along the mouth interior's rim (a slit mouth opens) and
    static and rigid parts stay so (``respect_parts``)."""
    names = list(joint_names)
    regions = list(joint_regions)
    jp = np.asarray(joints, np.float64)
    if allow is None:
        line = None
        if parts is not None and "mouth_interior" in part_names:
            line = mouth_line(vertices, parts, list(part_names).index("mouth_interior"))
        probe = vertices if faces is None else one_ring_centres(vertices, faces)
        allow = standard_allow(probe, names, regions, jp, soft=0.1 * size, line=line)
    by_region: dict[str, list[int]] = {}
    for k, r in enumerate(regions):
        by_region.setdefault(r, []).append(k)
    s = size / 2.0  # radii below are for a head 2 units tall
    groups = []
    mouth = by_region.get("mouth_upper", []) + by_region.get("mouth_lower", [])
    used = set()
    if by_region.get("mouth_upper") and by_region.get("mouth_lower"):
        up, lo = by_region["mouth_upper"], by_region["mouth_lower"]
        chains = (tuple(up), (up[0], *lo, up[-1]))
        groups.append(Group("mouth", tuple(mouth), chains, 0.04 * s, 0.3 * s, 0.08 * s))
        used |= set(mouth)
    table = {
        "brow": (0.05, 0.22, 0.09),
        "lid": (0.03, 0.14, 0.08),
        "nose": (0.05, 0.2, 0.07),
        "cheek": (0.06, 0.3, 0.12),
        "jaw": (0.15, 0.55, 0.3),
    }
    for r, ks in by_region.items():
        if set(ks) & used:
            continue
        core, radius, spread = table.get(r.split("_")[0], (0.05, 0.25, 0.1))
        groups.append(Group(r, tuple(ks), (tuple(ks),), core * s, radius * s, spread * s))
    dense = group_weights(vertices, jp, groups, allow)
    if parts is not None:
        if faces is None:
            raise ValueError("auto_weights: parts need the mesh's faces (rigid pieces)")
        respect_parts(dense, parts, faces, part_names)
    return top_influences(dense)


def nearest_rows(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Index (m,) of the nearest ``source`` point (n, 3) for each ``target`` point (m, 3)."""
    return cKDTree(np.asarray(source, np.float64)).query(np.asarray(target, np.float64))[1]
