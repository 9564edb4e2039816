"""SKC (thesis §3.5): from a pose's curves to joint positions on a rig."""

from __future__ import annotations

import numpy as np

from engine import surface
from engine.canvas import (
    UNIT,
    canvas_to_model_xy,
    deformation_space,
    denormalize_in_box,
    model_xy_to_canvas,
    normalize_in_box,
)
from engine.curve import edit_point_count, joint_edit_points
from engine.pose import Pose, RegionCurve
from engine.rig import Rig, check_layout


def region_d(rig: Rig, pose: Pose | None, region: str) -> float:
    """The d of eq. 3.3 for ``region``, in model units."""
    factor = pose.d_factor(region) if pose is not None else 1.0
    return rig.region(region).default_d * factor


def region_space(rig: Rig, region: str, pose: Pose | None = None):
    """Deformation space B = (b0, b1) of a region (eq. 3.3)."""
    return deformation_space(rig.region_neutral(region), region_d(rig, pose, region))


def check_pose(rig: Rig, pose: Pose) -> None:
    """Raise LayoutMismatch if the pose names regions or joint counts this rig lacks."""
    check_layout(dict(rig.layout_signature()), pose.joint_counts(), "pose")


def _targets(rig: Rig, region: str, curve: RegionCurve, pose: Pose):
    """Stage-1 joint targets (t, 3) for one curve and whether the Z stage applies."""
    b0, b1 = region_space(rig, region, pose)
    t = curve.joint_count
    neutral = rig.region_neutral(region)
    eps = joint_edit_points(curve.points, t)
    if curve.kind == "canvas":
        xy = canvas_to_model_xy(eps, UNIT, b0, b1)  # eqs. 3.4–3.5
        return np.column_stack([xy, neutral[:, 2]]), True
    model = denormalize_in_box(eps, b0, b1)
    if curve.kind == "mesh":
        return model, True  # j_i = ep_i, re-projected so retargets stay on the surface
    n = curve.plane_normal  # billboard: the joints move parallel to the canvas plane
    along = (model - neutral) @ n
    return model - along[:, None] * n, False


def solve(rig: Rig, pose: Pose) -> np.ndarray:
    """Joint positions (J, 3) for ``pose`` on ``rig``; regions without a curve stay neutral.

    Raises LayoutMismatch when the pose does not fit the rig's layout."""
    check_pose(rig, pose)
    joints = rig.neutral.copy()
    z_rows, z_points = [], []
    for region, curve in pose.curves.items():
        rows = rig.region_joints[region]
        targets, z_stage = _targets(rig, region, curve, pose)
        joints[rows] = targets
        if z_stage:
            z_rows.append(rows)
            z_points.append(targets)
    if z_rows:
        rows = np.concatenate(z_rows)
        joints[rows] = surface.tangent_project(
            rig.surface, np.concatenate(z_points), rig.normals[rows], rig.ray_offset
        )
    for region, curve in pose.curves.items():
        if np.any(curve.displacement):  # eqs. 3.7–3.8: the same offset on every joint
            b0, b1 = region_space(rig, region, pose)
            joints[rig.region_joints[region]] += curve.displacement * (b1 - b0)
    keep_lips_apart(rig, joints)
    return joints


def keep_lips_apart(rig: Rig, joints: np.ndarray) -> np.ndarray:
    """Keep the lips from crossing, in place: no upper-lip joint ends up lower, relative to
    its neutral place, than the lower-lip joint under it (the closed lips are the limit).

    The standard mouth: ``mouth_upper`` = corner, t upper joints, corner and ``mouth_lower`` =
    the t lower joints, pairwise under them; the corners are shared by both lips' skin. The
    lip edges are skinned from these joints' offsets, so an upper joint that drops further
    than its lower partner (or a lower one that rises further) drags the upper lip's edge
    below the lower lip's and the mouth tears. Each crossing pair meets halfway: the mouth as
    a whole still goes where the strokes took it (a frown drawn on both lips moves both)."""
    up = rig.region_joints.get("mouth_upper")
    lo = rig.region_joints.get("mouth_lower")
    if up is None or lo is None or len(up) != len(lo) + 2:
        return joints
    inner = up[1:-1]
    rise_up = joints[inner, 1] - rig.neutral[inner, 1]
    rise_lo = joints[lo, 1] - rig.neutral[lo, 1]
    over = np.maximum(rise_lo - rise_up, 0.0)  # > 0: the lower lip's edge above the upper's
    joints[inner, 1] += over / 2
    joints[lo, 1] -= over / 2
    if rig.lip_seam is not None:
        _seam_apart(rig, joints, np.concatenate([up, lo]))
    return joints


def _seam_apart(rig: Rig, joints: np.ndarray, mouth: np.ndarray, sweeps: int = 30) -> None:
    """The exact condition on the skinned lip edges (the rig knows them): every upper-edge
    vertex stays at or above its lower partner. Each violated pair is projected onto its
    half-space by moving only the mouth joints' heights (Kaczmarz sweeps; the pairs are few)."""
    seam = rig.lip_seam
    d_all = seam.difference
    d = d_all[:, mouth]
    norm2 = (d * d).sum(axis=1)
    rise = joints[:, 1] - rig.neutral[:, 1]
    for _ in range(sweeps):
        g = seam.gap + d_all @ rise
        bad = np.nonzero((g < -1e-5) & (norm2 > 1e-12))[0]
        if not len(bad):
            break
        for k in bad[np.argsort(g[bad])]:
            gk = seam.gap[k] + d_all[k] @ rise
            if gk < 0:
                rise[mouth] -= gk * d[k] / norm2[k]
    joints[mouth, 1] = rig.neutral[mouth, 1] + rise[mouth]


def curve_model_points(rig: Rig, region: str, curve: RegionCurve, pose: Pose | None = None):
    """The curve's edit points (m, 3) in model space, displacement included (for display)."""
    b0, b1 = region_space(rig, region, pose)
    if curve.kind == "canvas":
        xy = canvas_to_model_xy(curve.points, UNIT, b0, b1)
        z = np.interp(xy[:, 0], *_sorted_xz(rig.region_neutral(region)))
        pts = np.column_stack([xy, z])
    else:
        pts = denormalize_in_box(curve.points, b0, b1)
    return pts + curve.displacement * (b1 - b0)


def _sorted_xz(neutral):
    order = np.argsort(neutral[:, 0])
    return neutral[order, 0], neutral[order, 2]


def neutral_points(rig: Rig, region: str, kind: str = "canvas", pose: Pose | None = None):
    """Edit points whose curve solves to the region's neutral joints: the canvas image of the
    neutral joints (or their normalized positions in B for mesh/billboard kinds). A 1-joint
    region gets a short horizontal stroke centred on the joint; a 2-joint region one that
    continues past the second joint."""
    b0, b1 = region_space(rig, region, pose)
    neutral = rig.region_neutral(region)
    if kind == "canvas":
        pts = model_xy_to_canvas(neutral[:, :2], UNIT, b0, b1)
    else:
        pts = normalize_in_box(neutral, b0, b1)
    t = len(neutral)
    if t == 1:
        step = np.zeros(pts.shape[1])
        step[0] = 0.1
        pts = np.array([pts[0] - step, pts[0], pts[0] + step])
    elif t == 2:  # the joints take the first and middle edit points; the third continues
        ahead = 2 * pts[1] - pts[0]  # the line, kept inside the canvas so it can be grabbed
        if kind == "canvas":
            ahead = np.clip(ahead, 0.0, 1.0)
        pts = np.array([pts[0], pts[1], ahead])
    assert len(pts) == edit_point_count(t)
    return pts


def neutral_curve(rig: Rig, region: str, kind: str = "canvas", pose=None, plane_normal=None):
    t = len(rig.region(region).joints)
    return RegionCurve(kind, t, neutral_points(rig, region, kind, pose), plane_normal=plane_normal)


def as_kind(rig: Rig, region: str, curve: RegionCurve, kind: str, pose=None) -> RegionCurve:
    """The same curve expressed as another kind (for blending keyframes of different kinds)."""
    if curve.kind == kind:
        return curve
    b0, b1 = region_space(rig, region, pose)
    model = curve_model_points(rig, region, curve, pose) - curve.displacement * (b1 - b0)
    if kind == "canvas":
        pts = model_xy_to_canvas(model[:, :2], UNIT, b0, b1)
    else:
        pts = normalize_in_box(model, b0, b1)
    normal = curve.plane_normal if kind == "billboard" else None
    return RegionCurve(kind, curve.joint_count, pts, curve.displacement, normal)
