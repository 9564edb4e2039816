"""From strokes to region curves: the 2D canvas, the 3D mesh and the 2.5D billboard canvas."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from engine import surface
from engine.camera import Camera
from engine.canvas import box_map, normalize_in_box
from engine.curve import edit_point_count, edit_points
from engine.pose import Pose, RegionCurve
from engine.rig import Rig
from engine.solve import curve_model_points, region_space
from engine.stroke import Stroke, canonical_order


def canvas_region(rig: Rig, stroke: Stroke) -> str | None:
    """The region whose canvas holds the stroke's first sample (panel-normalized coords)."""
    x, y = stroke.xy[0]
    return rig.region_at(float(x), float(y))


def canvas_curve(rig: Rig, region: str, stroke: Stroke) -> RegionCurve:
    """A stroke drawn in panel-normalized coordinates ([0, 1]² over the sketch panel, y down)
    → the region's canvas curve: canvas-normalized, region order, eq. 3.1 edit points."""
    canvas = rig.region(region).canvas
    return curve_from_canvas_points(len(rig.region(region).joints), canvas.normalize(stroke.xy))


def curve_from_canvas_points(joint_count: int, points) -> RegionCurve:
    """Raw samples (n, 2) already in canvas-normalized coordinates → a canvas RegionCurve."""
    pts = canonical_order(np.asarray(points, np.float64))
    return RegionCurve("canvas", joint_count, edit_points(pts, joint_count))


@dataclass(frozen=True, eq=False)
class Billboard:
    """A screen-aligned plane through ``origin`` with unit ``normal`` (towards the camera);
    ``c0``/``c1`` bound its canvas rectangle in 3D (the canvas box of the box-to-box map)."""

    origin: np.ndarray
    normal: np.ndarray
    c0: np.ndarray
    c1: np.ndarray

    def intersect(self, origins, dirs) -> np.ndarray:
        """Ray/plane points (n, 3); rays parallel to the plane stay at their origin's foot."""
        origins, dirs = np.asarray(origins, np.float64), np.asarray(dirs, np.float64)
        denom = dirs @ self.normal
        safe = np.where(np.abs(denom) > 1e-12, denom, 1.0)
        t = ((self.origin - origins) @ self.normal) / safe
        pts = origins + dirs * t[:, None]
        parallel = np.abs(denom) <= 1e-12
        if parallel.any():
            foot = origins[parallel] - ((origins[parallel] - self.origin) @ self.normal)[:, None]
            pts[parallel] = foot
        return pts


def billboard_for_region(rig: Rig, region: str, camera: Camera, through=None, pose=None):
    """The automatic billboard of a region: facing the camera, through ``through`` (default the
    region's centre), its canvas box the region's deformation space B (so the box-to-box map
    is exact for strokes drawn over the region)."""
    b0, b1 = region_space(rig, region, pose)
    origin = (b0 + b1) / 2 if through is None else np.asarray(through, np.float64)
    normal = -camera.forward / np.linalg.norm(camera.forward)
    return Billboard(origin, normal, b0, b1)


def billboard_curve(rig: Rig, region: str, points, board: Billboard, pose: Pose) -> RegionCurve:
    """Stroke samples (n, 3) on a billboard → the region's new curve (thesis §3.5.3).

    The edit points are mapped from the billboard's box to B (box-to-box eq. 3.4). A region
    that already has a curve keeps it and gets the displacement of eq. 3.7 — the move of the
    middle edit point — applied to all its joints (eq. 3.8). A region without one takes the
    billboard curve; its joints then move parallel to the plane (no Z stage)."""
    t = len(rig.region(region).joints)
    b0, b1 = region_space(rig, region, pose)
    pts = canonical_order(np.asarray(points, np.float64))
    eps = box_map(edit_points(pts, t), board.c0, board.c1, b0, b1)
    old = pose.curves.get(region)
    if old is not None:
        mid = edit_point_count(t) // 2
        before = curve_model_points(rig, region, old, pose)[mid]
        d_vec = eps[mid] - before  # eq. 3.7
        return RegionCurve(
            old.kind,
            t,
            old.points,
            old.displacement + d_vec / (b1 - b0),
            old.plane_normal,
        )
    return RegionCurve("billboard", t, normalize_in_box(eps, b0, b1), plane_normal=board.normal)


def mesh_stroke(
    rig: Rig, camera: Camera, pixels, pose: Pose, joints=None, whole_stroke: bool = False
) -> tuple[str, RegionCurve] | None:
    """A stroke drawn over the 3D view (pixel samples (n, 2)) → (region, curve).

    Samples are ray-cast onto the reference mesh (eq. 3.2's s0 is the first hit); the region
    is that of the joint nearest to s0 (eq. 3.2, current joint positions). When all samples
    hit, j_i = ep_i (a ``mesh`` curve). When the stroke leaves the face, a billboard canvas is
    made through the last surface hit, facing the camera, and the whole stroke is drawn on it.
    Returns None when no sample touches the face. With ``whole_stroke`` the region is the one
    whose joints lie nearest to the stroke's surface hits on average (each hit to its nearest
    joint of the region), not only to s0: a child's line across the mouth that starts just past
    a corner (nearest to a cheek joint) is a mouth stroke (the game uses this)."""
    px = np.asarray(pixels, np.float64)
    if len(px) < 2:
        raise ValueError(f"a stroke needs at least 2 samples, got {len(px)}")
    origins, dirs = camera.rays(px)
    hits, _tri, hit = surface.cast_first(rig.surface, origins, dirs)
    if not hit.any():
        return None
    current = rig.neutral if joints is None else np.asarray(joints)
    s0 = hits[np.argmax(hit)]
    nearest = int(np.argmin(np.linalg.norm(current - s0, axis=1)))  # eq. 3.2
    region = rig.region_of_joint(nearest)
    if whole_stroke:
        on = hits[hit]
        dist = np.linalg.norm(on[:, None, :] - current[None, :, :], axis=2)  # (hits, J)
        cost = {
            r.name: float(dist[:, rig.region_joints[r.name]].min(axis=1).mean())
            for r in rig.regions
        }
        region = min(cost, key=cost.get)
    t = len(rig.region(region).joints)
    if hit.all():
        b0, b1 = region_space(rig, region, pose)
        eps = edit_points(canonical_order(hits), t)
        return region, RegionCurve("mesh", t, normalize_in_box(eps, b0, b1))
    last_hit = hits[np.nonzero(hit)[0][-1]]
    board = billboard_for_region(rig, region, camera, through=last_hit, pose=pose)
    on_plane = board.intersect(origins, dirs)
    return region, billboard_curve(rig, region, on_plane, board, pose)
