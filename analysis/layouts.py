"""Landmark point layouts and their mapping to the semantic points (DESIGN §3, §5).

A *layout* is a numbering of face landmarks (ibug68 = dlib/300-W, wflw98 = WFLW/PFLD,
insightface106 = insightface 2d106det, mediapipe468 = MediaPipe Face Mesh). Each semantic point
(``engine.character.SEMANTIC_POINTS``) is the mean of one or more landmarks of the layout.
R/L are the subject's own sides, like the characters' (the subject's right eye is on the
image's left in an unmirrored camera frame)."""

from __future__ import annotations

import numpy as np

from engine.character import SEMANTIC_POINTS

SEMANTIC_INDEX = {name: i for i, name in enumerate(SEMANTIC_POINTS)}

# semantic point -> landmark indices (averaged) for each layout
_IBUG68 = {
    "brow_inner_R": (21,),
    "brow_mid_R": (19,),
    "brow_outer_R": (17,),
    "brow_inner_L": (22,),
    "brow_mid_L": (24,),
    "brow_outer_L": (26,),
    "eye_top_R": (37, 38),
    "eye_bottom_R": (40, 41),
    "eye_inner_R": (39,),
    "eye_outer_R": (36,),
    "eye_top_L": (43, 44),
    "eye_bottom_L": (46, 47),
    "eye_inner_L": (42,),
    "eye_outer_L": (45,),
    "nose_tip": (30,),
    "nose_base": (33,),
    "mouth_corner_R": (48,),
    "mouth_corner_L": (54,),
    "lip_top": (51,),
    "lip_bottom": (57,),
    "lip_inner_top": (62,),
    "lip_inner_bottom": (66,),
    "chin": (8,),
}

_WFLW98 = {
    "brow_inner_R": (37,),
    "brow_mid_R": (35,),
    "brow_outer_R": (33,),
    "brow_inner_L": (42,),
    "brow_mid_L": (44,),
    "brow_outer_L": (46,),
    "eye_top_R": (62,),
    "eye_bottom_R": (66,),
    "eye_inner_R": (64,),
    "eye_outer_R": (60,),
    "eye_top_L": (70,),
    "eye_bottom_L": (74,),
    "eye_inner_L": (68,),
    "eye_outer_L": (72,),
    "nose_tip": (54,),
    "nose_base": (57,),
    "mouth_corner_R": (76,),
    "mouth_corner_L": (82,),
    "lip_top": (79,),
    "lip_bottom": (85,),
    "lip_inner_top": (90,),
    "lip_inner_bottom": (94,),
    "chin": (16,),
}

# insightface 2d106det -> ibug68 (the index table the insightface community uses to convert
# 2d106det output to the 68-point markup); semantic points then follow the ibug68 table.
_INSIGHTFACE106_TO_IBUG68 = (
    1, 10, 12, 14, 16, 3, 5, 7, 0, 23, 21, 19, 32, 30, 28, 26, 17,
    43, 48, 49, 51, 50,
    102, 103, 104, 105, 101,
    72, 73, 74, 86, 78, 79, 80, 85, 84,
    35, 41, 42, 39, 37, 36,
    89, 95, 96, 93, 91, 90,
    52, 64, 63, 71, 67, 68, 61, 58, 59, 53, 56, 55,
    65, 66, 62, 70, 69, 57, 60, 54,
)  # fmt: skip
_INSIGHTFACE106 = {
    name: tuple(_INSIGHTFACE106_TO_IBUG68[i] for i in idx) for name, idx in _IBUG68.items()
}

_MEDIAPIPE468 = {
    "brow_inner_R": (107,),
    "brow_mid_R": (105,),
    "brow_outer_R": (70,),
    "brow_inner_L": (336,),
    "brow_mid_L": (334,),
    "brow_outer_L": (300,),
    "eye_top_R": (159,),
    "eye_bottom_R": (145,),
    "eye_inner_R": (133,),
    "eye_outer_R": (33,),
    "eye_top_L": (386,),
    "eye_bottom_L": (374,),
    "eye_inner_L": (362,),
    "eye_outer_L": (263,),
    "nose_tip": (1,),
    "nose_base": (2,),
    "mouth_corner_R": (61,),
    "mouth_corner_L": (291,),
    "lip_top": (0,),
    "lip_bottom": (17,),
    "lip_inner_top": (13,),
    "lip_inner_bottom": (14,),
    "chin": (152,),
}

LAYOUTS: dict[str, tuple[int, dict[str, tuple[int, ...]]]] = {
    "ibug68": (68, _IBUG68),
    "wflw98": (98, _WFLW98),
    "insightface106": (106, _INSIGHTFACE106),
    "mediapipe468": (468, _MEDIAPIPE468),
}


def _matrix(layout: str) -> np.ndarray:
    count, table = LAYOUTS[layout]
    m = np.zeros((len(SEMANTIC_POINTS), count))
    for name, idx in table.items():
        m[SEMANTIC_INDEX[name], list(idx)] = 1.0 / len(idx)
    return m


_MATRICES = {name: _matrix(name) for name in LAYOUTS}


def point_count(layout: str) -> int:
    check_layout(layout)
    return LAYOUTS[layout][0]


def check_layout(layout: str) -> None:
    if layout not in LAYOUTS:
        raise ValueError(f"unknown point layout {layout!r}; known layouts: {', '.join(LAYOUTS)}")


def layout_for_count(count: int) -> str | None:
    """The layout with ``count`` points, or None."""
    for name, (n, _) in LAYOUTS.items():
        if n == count:
            return name
    return None


def semantic_points(landmarks: np.ndarray, layout: str) -> np.ndarray:
    """Semantic points (S, 2) in SEMANTIC_POINTS order from landmarks (N, 2+) of ``layout``."""
    check_layout(layout)
    lm = np.asarray(landmarks, dtype=np.float64)
    n = LAYOUTS[layout][0]
    if lm.ndim != 2 or lm.shape[0] != n or lm.shape[1] < 2:
        raise ValueError(f"layout {layout} needs ({n}, 2) landmarks, got shape {lm.shape}")
    return _MATRICES[layout] @ lm[:, :2]


def points_array(points: dict[str, np.ndarray]) -> np.ndarray:
    """(S, 2) array in SEMANTIC_POINTS order from a name -> (2+,) mapping (x, y of each)."""
    missing = [n for n in SEMANTIC_POINTS if n not in points]
    if missing:
        raise ValueError(f"semantic points missing: {', '.join(missing)}")
    return np.array([np.asarray(points[n], dtype=np.float64)[:2] for n in SEMANTIC_POINTS])
