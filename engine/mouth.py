"""The standard mouth's rules on top of SKC: the corners are shared by both lips, the lips never
cross, and the lower lip stays between the corners.

The standard mouth: ``mouth_upper`` = corner, t upper joints, corner (screen order) and
``mouth_lower`` = the t lower joints, pairwise under the upper ones; the corners are shared by
both lips' skin. A rig whose regions are laid out otherwise is left alone by every function here.
"""

from __future__ import annotations

import numpy as np

from engine.rig import Rig, front_areas

MOUTH_REGIONS = ("mouth_upper", "mouth_lower", "jaw")

# A lower-lip stroke on a face whose upper lip has no curve bends the mouth at the shared
# corners: each corner rises by CORNER_GAIN × (how much higher that end of the lower lip is
# than its middle), in the upper lip's canvas units, so a U drawn on the lower lip alone is a
# smile (its corners go up) and a ∩ a sad mouth; a flat stroke, however high or low, leaves
# the corners where they are.
CORNER_GAIN = 0.6
# The lower lip's joints keep at least INSIDE × (their neutral distance to the corner) away from
# the corners (and from each other): past that the skin between them shears and turns over.
# Moves beyond KNEE × that distance are eased in smoothly (tanh) so the limit is never a wall.
INSIDE = 0.8
KNEE = 0.95
MIN_WIDTH = 0.36
# how far (× half the mouth's width) a corner may move outwards (a line drawn on the face far
# past the corners pulled them out until the cheek beside them folded over: a bright wedge)
CORNER_OUT = 0.45
# how far (× half the mouth's width) a mouth joint may move sideways
MAX_SHIFT = 0.25
# the share of the lip-to-chin height the skin between them always keeps
CHIN_ROOM = 0.5
# the steepest the lower lip may get between neighbouring joints (rise per neutral x gap)
SLOPE = 2.0
# how far (× half the mouth's width) a lower-lip joint may rise: it only presses the lips
PRESS = 0.25
# every front-facing lip triangle keeps at least this share of its neutral front-view area
LIP_AREA = 0.1


def mouth_rows(rig: Rig) -> tuple[np.ndarray, np.ndarray] | None:
    """(upper rows, lower rows) of a standard mouth, or None when the rig has another layout."""
    up = rig.region_joints.get("mouth_upper")
    lo = rig.region_joints.get("mouth_lower")
    if up is None or lo is None or len(up) != len(lo) + 2:
        return None
    return up, lo


def shared_corner_rise(rig: Rig, lower_targets: np.ndarray, upper_span: float, lower_span: float):
    """The corners' (right, left) rise for a lower-lip curve alone, from its joint targets (t, 3)
    (stage 1 of SKC): the corners follow the lower lip's bend, not its height. ``upper_span`` and
    ``lower_span`` are the heights of the two lips' deformation spaces (their canvases' scale)."""
    rows = mouth_rows(rig)
    assert rows is not None
    _, lo = rows
    rise = np.asarray(lower_targets)[:, 1] - rig.neutral[lo, 1]
    mid = (
        rise[len(rise) // 2]
        if len(rise) % 2
        else rise[len(rise) // 2 - 1 : len(rise) // 2 + 1].mean()
    )
    bend = np.array([rise[0] - mid, rise[-1] - mid])  # > 0: that end higher than the middle
    return CORNER_GAIN * bend * (upper_span / max(lower_span, 1e-12))


def keep_lips_apart(rig: Rig, joints: np.ndarray) -> np.ndarray:
    """Keep the lips from crossing, in place (heights; the last step of the solve).

    Heights: no upper-lip joint ends up lower, relative to its neutral place, than the lower-lip
    joint under it (the closed lips are the limit). The lip edges are skinned from these joints'
    offsets, so an upper joint that drops further than its lower partner (or a lower one that
    rises further) drags the upper lip's edge below the lower lip's and the mouth tears. Each
    crossing pair meets halfway: the mouth as a whole still goes where the strokes took it (a
    frown drawn on both lips moves both). With the rig's lip edges (``Rig.lip_seam``) the mouth
    joints' heights are then projected until every upper-edge vertex is at or above its partner.
    Before that the chin stays under the lower lip and the lower lip's slope is bounded."""
    rows = mouth_rows(rig)
    if rows is None:
        return joints
    up, lo = rows
    _heights(rig, joints, up, lo)
    mouth = np.concatenate([up, lo, rig.region_joints.get("jaw", [])[:1]]).astype(np.int64)
    for _ in range(4):
        moved = rig.lip_seam is not None and _seam_apart(rig, joints, mouth)
        if rig.lip_sheet is None or not _lips_unfolded(rig, joints, mouth) and not moved:
            break
    return joints


def _heights(rig: Rig, joints: np.ndarray, up: np.ndarray, lo: np.ndarray) -> None:
    """The chin under the lower lip, the lower lip's slope, no upper joint under its lower one."""
    _chin_below_lip(rig, joints, lo)
    _lower_lip_slope(rig, joints, np.concatenate([[up[0]], lo, [up[-1]]]))
    _uncross(rig, joints, up, lo)


def _uncross(rig: Rig, joints: np.ndarray, up: np.ndarray, lo: np.ndarray) -> None:
    """No upper-lip joint lower (from neutral) than the lower one under it: they meet halfway."""
    inner = up[1:-1]
    rise_up = joints[inner, 1] - rig.neutral[inner, 1]
    rise_lo = joints[lo, 1] - rig.neutral[lo, 1]
    over = np.maximum(rise_lo - rise_up, 0.0)  # > 0: the lower lip's edge above the upper's
    joints[inner, 1] += over / 2
    joints[lo, 1] -= over / 2


def _lower_lip_slope(rig: Rig, joints: np.ndarray, chain: np.ndarray, sweeps: int = 4) -> None:
    """Along the lower lip (corner, lower joints, corner) no two neighbours' rises differ by more
    than SLOPE × their x gap (neutral, or posed when narrower): a corner pulled up while the
    lower joint beside it is pulled far down (a lopsided stroke) sheared the lip's skin between
    them over. A lower joint yields to a corner (the upper lip owns those); two
    lower joints meet halfway."""
    n = rig.neutral
    g0 = np.diff(n[chain, 0])
    gap = np.clip(np.diff(joints[chain, 0]), 0.2 * g0, g0)  # neutral, or posed when narrower
    rise = joints[chain, 1] - n[chain, 1]
    last = len(chain) - 1
    for _ in range(sweeps):
        for k in range(last):
            step = rise[k + 1] - rise[k]
            excess = abs(step) - SLOPE * gap[k]
            if excess <= 0:
                continue
            step = np.sign(step) * excess
            if k == 0:
                rise[1] -= step
            elif k + 1 == last:
                rise[k] += step
            else:
                rise[k] += step / 2
                rise[k + 1] -= step / 2
    joints[chain[1:-1], 1] = n[chain[1:-1], 1] + rise[1:-1]


def shape_mouth(rig: Rig, joints: np.ndarray) -> np.ndarray:
    """The mouth's rules on the stage-1 targets, in place: before the Z stage, so each joint
    lands on the surface where the rules leave it (an upper lip drawn far down and then held
    above the lower lip was projected where it was drawn, behind the teeth, and the teeth
    showed through it). Widths (``_between_corners``: the lower lip's joints stay between the
    posed corners and in order; a lower-lip stroke drawn across its whole canvas, wider than
    the mouth, pulled its outer joints past the corners and turned the lip over there), the
    lower lip's press, and crossing joints meeting halfway (``keep_lips_apart`` runs all the
    heights again after the Z stage, with the lip edges)."""
    rows = mouth_rows(rig)
    if rows is not None:
        x = joints[:, 0].copy()
        _between_corners(rig, joints, *rows)
        moved = np.abs(joints[:, 0] - x) > 1e-9  # held back sideways: the depth a mesh stroke
        joints[moved, 2] = rig.neutral[moved, 2]  # hit out there is not where it lands now
        _lower_lip_presses(rig, joints, *rows)
        _uncross(rig, joints, *rows)
    return joints


def _lower_lip_presses(rig: Rig, joints: np.ndarray, up: np.ndarray, lo: np.ndarray) -> None:
    """A lower-lip joint drawn above its neutral place can only press into the upper lip (the
    lips never cross): it rises at most PRESS × half the mouth's width (eased in from half of
    that), so a stroke along the top of the lower lip's canvas presses the lips together and
    lifts the upper lip a little instead of shoving the whole mouth up (which sheared the lip
    beside a lower joint pulled down by the same lopsided stroke)."""
    n = rig.neutral
    limit = PRESS * (n[up[-1], 0] - n[up[0], 0]) / 2
    rise = joints[lo, 1] - n[lo, 1]
    joints[lo, 1] = n[lo, 1] + [_ease_past(r, limit / 2, limit) for r in rise]


def _chin_below_lip(rig: Rig, joints: np.ndarray, lo: np.ndarray) -> None:
    """The chin stays below the lower lip: at most (1 − CHIN_ROOM) of their neutral height
    difference closer, else the chin drops with the lip (a lip pulled down past a raised chin
    folded the skin between them over)."""
    jaw = rig.region_joints.get("jaw")
    if jaw is None or len(jaw) != 1:
        return
    chin = jaw[0]
    gap = rig.neutral[lo, 1] - rig.neutral[chin, 1]
    if np.any(gap <= 0):
        return
    short = joints[chin, 1] + CHIN_ROOM * gap - joints[lo, 1]
    if short.max() > 0:
        joints[chin, 1] -= short.max()


def _ease_past(x: float, knee: float, limit: float) -> float:
    """x unchanged up to ``knee``, then eased towards ``limit`` (> knee), never past it."""
    if x <= knee:
        return x
    room = limit - knee
    return knee + room * float(np.tanh((x - knee) / room))


def _between_corners(rig: Rig, joints: np.ndarray, up: np.ndarray, lo: np.ndarray) -> None:
    """In x: no lip joint between the corners (nor the chin) moves sideways further than
    MAX_SHIFT × half the mouth's neutral width, nor do the corners together (a wider or
    narrower mouth is not a shift), eased in from half that (the cheeks beside the mouth stay,
    and the skin between them and a mouth pulled far to one side turned over); the corners keep MIN_WIDTH of the
    neutral width between them, and each lip's inner joints stay in order between the posed
    corners (``_chain_inside``)."""
    n = rig.neutral
    c = up[[0, -1]]
    width0 = n[c[1], 0] - n[c[0], 0]
    limit = MAX_SHIFT * width0 / 2
    inner = np.concatenate([up[1:-1], lo, rig.region_joints.get("jaw", [])]).astype(int)
    shift = joints[inner, 0] - n[inner, 0]
    eased = [_ease_past(abs(s), limit / 2, limit) for s in shift]
    joints[inner, 0] = n[inner, 0] + np.sign(shift) * eased
    both = float(np.mean(joints[c, 0] - n[c, 0]))  # the corners' common shift (not a widening)
    joints[c, 0] += np.sign(both) * _ease_past(abs(both), limit / 2, limit) - both
    wide = CORNER_OUT * width0 / 2  # each corner outwards: the skin beside it folds over
    for k, side in ((c[0], -1.0), (c[1], 1.0)):
        out = side * (joints[k, 0] - n[k, 0])
        joints[k, 0] = n[k, 0] + side * _ease_past(out, wide / 2, wide)
    short = MIN_WIDTH * width0 - (joints[c[1], 0] - joints[c[0], 0])
    if short > 0:
        joints[c[0], 0] -= short / 2
        joints[c[1], 0] += short / 2
    narrow = min(1.0, (joints[c[1], 0] - joints[c[0], 0]) / width0)  # an O: gaps shrink too
    _chain_inside(rig, joints, up, narrow)
    _chain_inside(rig, joints, np.concatenate([[up[0]], lo, [up[-1]]]), narrow)


def _chain_inside(rig: Rig, joints: np.ndarray, chain: np.ndarray, scale: float) -> None:
    """The joints of ``chain`` between its two ends (the corners), in order: each keeps at least
    INSIDE × its neutral gap to its neighbour (narrowed as the mouth is), eased in from KNEE × that gap (a skin vertex
    between two joints follows both partly, so a joint that passes its neighbour turns the
    skin between them over well before it reaches it)."""
    gap = scale * np.diff(rig.neutral[chain, 0])  # neutral gaps (× the mouth's narrowing)
    x = joints[chain, 0].copy()
    for k in range(1, len(chain) - 1):  # not past the neighbour on the screen's left
        near = x[k - 1]
        x[k] = -_ease_past(-x[k], -(near + KNEE * gap[k - 1]), -(near + INSIDE * gap[k - 1]))
    for k in range(len(chain) - 2, 0, -1):  # nor past the one on the right
        near = x[k + 1]
        x[k] = _ease_past(x[k], near - KNEE * gap[k], near - INSIDE * gap[k])
    joints[chain[1:-1], 0] = x[1:-1]


def _seam_apart(rig: Rig, joints: np.ndarray, mouth: np.ndarray, sweeps: int = 30) -> None:
    """The exact condition on the skinned lip edges (the rig knows them): every upper-edge
    vertex stays at or above its lower partner. Each violated pair is projected onto its
    half-space by moving only the mouth joints' heights (Kaczmarz sweeps; the pairs are few)."""
    seam = rig.lip_seam
    moved = False
    d_all = seam.difference
    d = d_all[:, mouth]
    norm2 = (d * d).sum(axis=1)
    rise = joints[:, 1] - rig.neutral[:, 1]
    for _ in range(sweeps):
        g = seam.gap + d_all @ rise
        bad = np.nonzero((g < -1e-5) & (norm2 > 1e-12))[0]
        if not len(bad):
            break
        moved = True
        for k in bad[np.argsort(g[bad])]:
            gk = seam.gap[k] + d_all[k] @ rise
            if gk < 0:
                rise[mouth] -= gk * d[k] / norm2[k]
    joints[mouth, 1] = rig.neutral[mouth, 1] + rise[mouth]
    return moved


def _lips_unfolded(rig: Rig, joints: np.ndarray, mouth: np.ndarray, sweeps: int = 30) -> bool:
    """The exact condition on the skinned lip triangles (``Rig.lip_sheet``): each keeps at
    least LIP_AREA of its neutral front-view area, so none turns over. Where the mouth is
    squeezed narrow the lower lip's joints sit close together in x while their heights may
    still differ by SLOPE × their gap, and a linear skin between two such joints (its weights
    also change with height) shears past upright beside a corner: a few triangles turned over
    when both lips were drawn lopsided. Each thin triangle's area (bilinear in the joints'
    front-view offsets) is raised to the floor by a least-norm step of the mouth joints'
    (x, y) (Kaczmarz sweeps, re-linearised each time; the triangles in trouble are few).
    True when it moved anything."""
    sheet = rig.lip_sheet
    off = joints[:, :2] - rig.neutral[:, :2]
    w, tri = sheet.weights, sheet.triangles
    floor = LIP_AREA * sheet.area
    moved = False
    for _ in range(sweeps):
        a = front_areas((sheet.rest + w @ off)[tri])
        bad = np.nonzero(a < floor * (1 - 1e-6))[0]
        if not len(bad):
            break
        moved = True
        for k in bad[np.argsort(a[bad] / floor[bad])]:
            p = sheet.rest[tri[k]] + w[tri[k]] @ off  # (3, 2)
            ak = front_areas(p[None])[0]
            if ak >= floor[k]:
                continue
            gx = p[[1, 2, 0], 1] - p[[2, 0, 1], 1]  # d(2 × area) / d(vertex x, y)
            gy = p[[2, 0, 1], 0] - p[[1, 2, 0], 0]
            g = w[tri[k]][:, mouth].T @ np.column_stack([gx, gy])  # (M, 2)
            n2 = float((g * g).sum())
            if n2 > 1e-12:
                off[mouth] += (1.05 * floor[k] - ak) * g / n2
    joints[mouth, :2] = rig.neutral[mouth, :2] + off[mouth]
    return moved
