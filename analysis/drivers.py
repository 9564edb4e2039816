"""Which landmarks drive which rig joint (analysis.performance's liveliness): the hand-written
table :data:`DRIVERS` (joint -> semantic points and weights, the axes it follows) and the
child's own landmark displacement of each joint, sides as a mirror shows them when asked."""

from __future__ import annotations

import numpy as np

from analysis.layouts import SEMANTIC_INDEX
from engine.character import SEMANTIC_POINTS

# joint -> ((semantic point, weight), ...), axes (x, y) it follows. Sides in semantic names are
# the subject's own; ``{s}`` is the joint's side (R/L).
_SIDED = {
    "brow_{s}_outer": ((("brow_outer_{s}", 1.0),), (True, True)),
    "brow_{s}_mid": ((("brow_mid_{s}", 1.0),), (True, True)),
    "brow_{s}_inner": ((("brow_inner_{s}", 1.0),), (True, True)),
    "lid_{s}_outer": ((("eye_top_{s}", 0.4), ("eye_bottom_{s}", -0.4)), (False, True)),
    "lid_{s}_mid": ((("eye_top_{s}", 1.0), ("eye_bottom_{s}", -1.0)), (False, True)),
    "lid_{s}_inner": ((("eye_top_{s}", 0.4), ("eye_bottom_{s}", -0.4)), (False, True)),
    "cheek_{s}_outer": ((("mouth_corner_{s}", 0.5), ("eye_bottom_{s}", 0.5)), (False, True)),
    "cheek_{s}_inner": ((("mouth_corner_{s}", 0.5), ("eye_bottom_{s}", 0.5)), (False, True)),
    "mouth_corner_{s}": ((("mouth_corner_{s}", 1.0),), (True, True)),
    "lip_upper_{s}": ((("mouth_corner_{s}", 0.5), ("lip_top", 0.5)), (True, True)),
    "lip_lower_{s}": ((("mouth_corner_{s}", 0.5), ("lip_bottom", 0.5)), (True, True)),
    "nostril_{s}": ((("nose_base", 1.0),), (False, True)),
}
_CENTRE = {
    "nose_tip": ((("nose_base", 1.0),), (False, True)),
    "lip_upper_mid": ((("lip_top", 1.0),), (True, True)),
    "lip_lower_mid": ((("lip_bottom", 1.0),), (False, True)),
    "chin": ((("chin", 1.0),), (False, True)),
}
DRIVERS: dict[str, tuple[tuple[tuple[str, float], ...], tuple[bool, bool]]] = dict(_CENTRE)
for _pattern, (_terms, _axes) in _SIDED.items():
    for _s in ("R", "L"):
        DRIVERS[_pattern.format(s=_s)] = (
            tuple((p.format(s=_s), w) for p, w in _terms),
            _axes,
        )

# regions whose two sides share one fitted gain (the gain is a property of the face, not of a
# side; a one-sided preset such as the disgust sneer still teaches both sides)
GROUPS = {
    "brow_R": "brow",
    "brow_L": "brow",
    "lid_R": "lid",
    "lid_L": "lid",
    "cheek_R": "cheek",
    "cheek_L": "cheek",
}

# subject's R <-> L for every semantic point (a mirror swaps them and flips x)
_SWAP = [
    SEMANTIC_INDEX[n[:-2] + ("_L" if n.endswith("_R") else "_R") if n[-2:] in ("_R", "_L") else n]
    for n in SEMANTIC_POINTS
]


def group_of(region: str) -> str:
    return GROUPS.get(region, region)


def mirror_shape(shape: np.ndarray) -> np.ndarray:
    """The shape of the face seen in a mirror: sides swapped, x flipped (S, 2) → (S, 2)."""
    out = np.asarray(shape, np.float64)[_SWAP].copy()
    out[:, 0] *= -1.0
    return out


_MOUTH = [SEMANTIC_INDEX[n] for n in SEMANTIC_POINTS if n.startswith(("mouth_", "lip_"))]
_CORNERS = [SEMANTIC_INDEX["mouth_corner_R"], SEMANTIC_INDEX["mouth_corner_L"]]


def driver_matrix(joints: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(J, S) weights and (J, 2) axis mask: joint displacement = (W @ shape_delta) * mask."""
    w = np.zeros((len(joints), len(SEMANTIC_POINTS)))
    mask = np.zeros((len(joints), 2))
    for i, name in enumerate(joints):
        if name not in DRIVERS:
            raise ValueError(f"no landmarks drive joint '{name}' (not the standard layout?)")
        terms, axes = DRIVERS[name]
        for point, weight in terms:
            w[i, SEMANTIC_INDEX[point]] += weight
        mask[i] = axes
    return w, mask


def joint_displacements(
    shape: np.ndarray, neutral: np.ndarray, joints: tuple[str, ...], mirrored: bool = False
) -> np.ndarray:
    """The child's displacement (J, 2) for each rig joint, in canvas directions (x right on the
    screen, y *down*) and inter-ocular distances: the drivers' move from the neutral shape."""
    shape, neutral = np.asarray(shape, np.float64), np.asarray(neutral, np.float64)
    if mirrored:
        shape, neutral = mirror_shape(shape), mirror_shape(neutral)
    w, mask = driver_matrix(joints)
    delta = shape - neutral
    # the mouth sliding sideways as a whole (a turned head, a crooked smile) is no expression:
    # the lips' x moves are taken from the mouth's own centre (the corners' mean), so a smile
    # widens both corners alike instead of pulling the avatar's mouth to one side
    delta[_MOUTH, 0] -= delta[_CORNERS, 0].mean()
    d = (w @ delta) * mask
    d[:, 1] *= -1.0  # face frame y up -> canvas y down
    return d
