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
from engine.mouth import (
    MOUTH_REGIONS,
    keep_lips_apart,
    mouth_rows,
    shape_mouth,
    shared_corner_rise,
)
from engine.pose import Pose, RegionCurve
from engine.rig import Rig, check_layout


def _shared_corners(rig: Rig, pose: Pose, joints: np.ndarray):
    """A lower lip drawn on a face whose upper lip has no curve: the shared mouth corners follow
    its bend (engine.mouth.shared_corner_rise), within the upper lip's deformation space.
    Returns the corner rows (for the Z stage), or None."""
    rows = mouth_rows(rig)
    if rows is None or "mouth_lower" not in pose.curves or "mouth_upper" in pose.curves:
        return None
    up, lo = rows
    ub0, ub1 = region_space(rig, "mouth_upper", pose)
    lb0, lb1 = region_space(rig, "mouth_lower", pose)
    rise = shared_corner_rise(rig, joints[lo], ub1[1] - ub0[1], lb1[1] - lb0[1])
    corners = up[[0, -1]]
    targets = rig.neutral[corners].copy()
    targets[:, 1] = np.clip(targets[:, 1] + rise, ub0[1], ub1[1])
    joints[corners] = targets
    return corners


def implied_curve(rig: Rig, region: str, pose: Pose, kind: str = "canvas", plane_normal=None):
    """The curve that stands for ``region`` in ``pose`` when the pose has none: the neutral
    curve, except an upper lip beside a lower-lip curve, whose corners the solve raises with
    the lower lip's bend (``_shared_corners``): the neutral curve with those corners raised,
    which solves to the same joints. Blending keyframes fills gaps with it, so a timeline
    passes through such a key without a jump at the corners."""
    rows = mouth_rows(rig)
    lower = pose.curves.get("mouth_lower")
    if region != "mouth_upper" or rows is None or lower is None or region in pose.curves:
        return neutral_curve(rig, region, kind, pose, plane_normal)
    targets, _ = _targets(rig, "mouth_lower", lower, pose)
    ub0, ub1 = region_space(rig, "mouth_upper", pose)
    lb0, lb1 = region_space(rig, "mouth_lower", pose)
    rise = shared_corner_rise(rig, targets, ub1[1] - ub0[1], lb1[1] - lb0[1])
    up = rows[0]
    y = np.clip(rig.neutral[up[[0, -1]], 1] + rise, ub0[1], ub1[1])
    pts = neutral_points(rig, region, "canvas", pose).copy()
    xy = canvas_to_model_xy(pts[[0, -1]], UNIT, ub0, ub1)
    xy[:, 1] = y
    pts[[0, -1]] = model_xy_to_canvas(xy, UNIT, ub0, ub1)
    curve = RegionCurve("canvas", len(up), pts)
    return as_kind(rig, region, curve, kind, pose) if kind != "canvas" else curve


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
    z_rows = []
    for region, curve in pose.curves.items():
        rows = rig.region_joints[region]
        targets, z_stage = _targets(rig, region, curve, pose)
        joints[rows] = targets
        if z_stage:
            z_rows.append(rows)
    corners = _shared_corners(rig, pose, joints)
    if corners is not None:
        z_rows.append(corners)
    if mouth_rows(rig) is not None and any(r in pose.curves for r in MOUTH_REGIONS):
        shape_mouth(rig, joints)
        for region in MOUTH_REGIONS:  # joints the rules moved land on the surface too
            if region in rig.region_joints and region not in pose.curves:
                z_rows.append(rig.region_joints[region])
    if z_rows:
        rows = np.unique(np.concatenate(z_rows))
        joints[rows] = surface.tangent_project(
            rig.surface, joints[rows], rig.normals[rows], rig.ray_offset
        )
    for region, curve in pose.curves.items():
        if np.any(curve.displacement):  # eqs. 3.7–3.8: the same offset on every joint
            b0, b1 = region_space(rig, region, pose)
            joints[rig.region_joints[region]] += curve.displacement * (b1 - b0)
    keep_lips_apart(rig, joints)
    return joints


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
