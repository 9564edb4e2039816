"""The standard rig layout (DESIGN §3): region names, joint names in screen order, canvases.

Joints are ordered by model x ascending (screen x in the front view): the character's right
side (R) is on the screen's left. Canvas rectangles are panel-normalized [0, 1]² (y down),
laid out like a face so a child draws brows over the eyes and the mouth over the mouth."""

from __future__ import annotations

from engine.canvas import Rect

LAYOUT_ID = "buildaface.standard/1"

# region → joint names (screen order, left to right)
REGION_JOINTS: dict[str, tuple[str, ...]] = {
    "brow_R": ("brow_R_outer", "brow_R_mid", "brow_R_inner"),
    "brow_L": ("brow_L_inner", "brow_L_mid", "brow_L_outer"),
    "lid_R": ("lid_R_outer", "lid_R_mid", "lid_R_inner"),
    "lid_L": ("lid_L_inner", "lid_L_mid", "lid_L_outer"),
    "nose": ("nostril_R", "nose_tip", "nostril_L"),
    "cheek_R": ("cheek_R_outer", "cheek_R_inner"),
    "cheek_L": ("cheek_L_inner", "cheek_L_outer"),
    "mouth_upper": (
        "mouth_corner_R",
        "lip_upper_R",
        "lip_upper_mid",
        "lip_upper_L",
        "mouth_corner_L",
    ),
    "mouth_lower": ("lip_lower_R", "lip_lower_mid", "lip_lower_L"),
    "jaw": ("chin",),
}

# panel-normalized canvases (x0, y0, x1, y1), y down; the character's right is on the left
CANVASES: dict[str, Rect] = {
    "brow_R": Rect(0.10, 0.08, 0.45, 0.25),
    "brow_L": Rect(0.55, 0.08, 0.90, 0.25),
    "lid_R": Rect(0.13, 0.26, 0.43, 0.42),
    "lid_L": Rect(0.57, 0.26, 0.87, 0.42),
    "nose": Rect(0.41, 0.43, 0.59, 0.58),
    "cheek_R": Rect(0.08, 0.44, 0.36, 0.59),
    "cheek_L": Rect(0.64, 0.44, 0.92, 0.59),
    "mouth_upper": Rect(0.28, 0.60, 0.72, 0.72),
    "mouth_lower": Rect(0.28, 0.72, 0.72, 0.84),
    "jaw": Rect(0.36, 0.85, 0.64, 0.97),
}

REGIONS = tuple(REGION_JOINTS)
JOINTS = tuple(j for r in REGIONS for j in REGION_JOINTS[r])
JOINT_REGION = {j: r for r in REGIONS for j in REGION_JOINTS[r]}
SIGNATURE = tuple((r, len(REGION_JOINTS[r])) for r in REGIONS)


def side_of(name: str) -> int:
    """-1 for the character's right side (negative model x), +1 for its left, 0 centre."""
    if "_R" in name:
        return -1
    if "_L" in name:
        return 1
    return 0
