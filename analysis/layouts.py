"""Landmark point layouts and their mapping to the semantic points (DESIGN §3, §5).

A *layout* is a numbering of face landmarks (ibug68 = dlib/300-W, wflw98 = WFLW/PFLD,
insightface106 = insightface 2d106det, mediapipe468 = MediaPipe Face Mesh). Each semantic point
(``engine.character.SEMANTIC_POINTS``) is the mean of one or more landmarks of the layout.
R/L are the subject's own sides, like the characters' (the subject's right eye is on the
image's left in an unmirrored camera frame)."""

from __future__ import annotations

from dataclasses import dataclass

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

# ibug68's own mirror: landmark i of a face is landmark MIRROR[i] of its mirror image (the
# jaw, brows, eyes, nostrils and lips swap sides; the nose's ridge and the lips' middle stay)
IBUG68_MIRROR = (
    tuple(range(16, -1, -1))  # jaw
    + tuple(range(26, 16, -1))  # brows
    + (27, 28, 29, 30)  # the nose's ridge
    + (35, 34, 33, 32, 31)  # nostrils
    + (45, 44, 43, 42, 47, 46, 39, 38, 37, 36, 41, 40)  # eyes
    + (54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55)  # the lips' outline
    + (64, 63, 62, 61, 60, 67, 66, 65)  # their inner line
)
MIRRORS: dict[str, tuple[int, ...]] = {"ibug68": IBUG68_MIRROR}

LAYOUTS: dict[str, tuple[int, dict[str, tuple[int, ...]]]] = {
    "ibug68": (68, _IBUG68),
    "wflw98": (98, _WFLW98),
    "insightface106": (106, _INSIGHTFACE106),
    "mediapipe468": (468, _MEDIAPIPE468),
}


@dataclass(frozen=True, eq=False)
class Layout:
    """A point layout: ``count`` landmarks and the (S, count) matrix that averages them into the
    semantic points (a row of zeros: that semantic point is not covered by this layout)."""

    name: str
    count: int
    matrix: np.ndarray

    @property
    def covered(self) -> np.ndarray:
        """(S,) bool: which semantic points this layout gives."""
        return self.matrix.sum(axis=1) > 0

    @property
    def complete(self) -> bool:
        return bool(self.covered.all())

    def same_as(self, other: Layout) -> bool:
        return self.count == other.count and np.allclose(self.matrix, other.matrix)


def _table_matrix(count: int, table: dict[str, tuple[int, ...]]) -> np.ndarray:
    m = np.zeros((len(SEMANTIC_POINTS), count))
    for name, idx in table.items():
        m[SEMANTIC_INDEX[name], list(idx)] = 1.0 / len(idx)
    return m


_REGISTRY: dict[str, Layout] = {
    name: Layout(name, count, _table_matrix(count, table))
    for name, (count, table) in LAYOUTS.items()
}


def _indices(value, count: int, what: str) -> tuple[int, ...]:
    """One entry of an index map: an index, a list of indices (averaged) or None (no point)."""
    if value is None:
        return ()
    items = value if isinstance(value, list) else [value]
    if not items or not all(isinstance(i, int) and not isinstance(i, bool) for i in items):
        raise ValueError(f"{what}: expected an index, a list of indices or null, found {value!r}")
    bad = [i for i in items if not 0 <= i < count]
    if bad:
        raise ValueError(f"{what}: index {bad[0]} is outside 0..{count - 1}")
    return tuple(items)


def custom_layout(
    name: str,
    count: int,
    ibug68: list | None = None,
    semantic: dict | None = None,
) -> Layout:
    """A layout of ``count`` points from an index map: ``ibug68`` (68 entries, iBUG order: each the
    index of this layout's point at that iBUG point, a list of indices to average, or None) and/or
    ``semantic`` (semantic point name -> index or list of indices; overrides ``ibug68``).
    Semantic points that neither map reaches are left uncovered (see ``Layout.covered``)."""
    if not isinstance(count, int) or isinstance(count, bool) or count < 1:
        raise ValueError(f"layout {name!r}: 'points' must be a positive integer, found {count!r}")
    if ibug68 is None and semantic is None:
        raise ValueError(f"layout {name!r}: give an 'ibug68' or a 'semantic' index map")
    m = np.zeros((len(SEMANTIC_POINTS), count))
    if ibug68 is not None:
        if not isinstance(ibug68, list) or len(ibug68) != 68:
            n = len(ibug68) if isinstance(ibug68, list) else type(ibug68).__name__
            raise ValueError(f"layout {name!r}: 'ibug68' must list 68 entries, found {n}")
        to_ibug = np.zeros((68, count))
        for k, value in enumerate(ibug68):
            idx = _indices(value, count, f"layout {name!r}: ibug68[{k}]")
            if idx:
                to_ibug[k, list(idx)] = 1.0 / len(idx)
        sem = _REGISTRY["ibug68"].matrix
        for s in range(len(SEMANTIC_POINTS)):
            used = np.flatnonzero(sem[s])
            if all(to_ibug[k].any() for k in used):
                m[s] = sem[s] @ to_ibug
    if semantic is not None:
        if not isinstance(semantic, dict):
            raise ValueError(f"layout {name!r}: 'semantic' must map semantic point names")
        for point, value in semantic.items():
            if point not in SEMANTIC_INDEX:
                raise ValueError(
                    f"layout {name!r}: unknown semantic point {point!r} "
                    f"(known: {', '.join(SEMANTIC_POINTS)})"
                )
            idx = _indices(value, count, f"layout {name!r}: semantic.{point}")
            m[SEMANTIC_INDEX[point]] = 0.0
            if idx:
                m[SEMANTIC_INDEX[point], list(idx)] = 1.0 / len(idx)
    return Layout(name, count, m)


def register_layout(layout: Layout) -> Layout:
    """Make ``layout`` known by its name (a sidecar's custom layout). Registering the same name
    again with the same map is a no-op; a different map under a known name is refused."""
    known = _REGISTRY.get(layout.name)
    if known is not None:
        if known.same_as(layout):
            return known
        raise ValueError(
            f"layout name {layout.name!r} is already used by a different layout; pick another name"
        )
    _REGISTRY[layout.name] = layout
    return layout


def get_layout(layout: str) -> Layout:
    check_layout(layout)
    return _REGISTRY[layout]


def point_count(layout: str) -> int:
    return get_layout(layout).count


def check_layout(layout: str) -> None:
    if layout not in _REGISTRY:
        raise ValueError(
            f"unknown point layout {layout!r}; known layouts: {', '.join(_REGISTRY)} "
            "(or describe your own in the sidecar: docs/analysis.md)"
        )


def layout_for_count(count: int) -> str | None:
    """The built-in layout with ``count`` points, or None."""
    for name, (n, _) in LAYOUTS.items():
        if n == count:
            return name
    return None


def semantic_points(landmarks: np.ndarray, layout: str) -> np.ndarray:
    """Semantic points (S, 2) in SEMANTIC_POINTS order from landmarks (N, 2+) of ``layout``;
    points the layout does not cover are NaN."""
    lay = get_layout(layout)
    lm = np.asarray(landmarks, dtype=np.float64)
    if lm.ndim != 2 or lm.shape[0] != lay.count or lm.shape[1] < 2:
        raise ValueError(f"layout {layout} needs ({lay.count}, 2) landmarks, got shape {lm.shape}")
    out = lay.matrix @ lm[:, :2]
    out[~lay.covered] = np.nan
    return out


def point_confidence(confidence: np.ndarray, layout: str) -> np.ndarray:
    """Per semantic point (S,): the lowest confidence of the landmarks it is made of (NaN where
    the layout does not cover the point), from per-landmark confidences (N,)."""
    lay = get_layout(layout)
    c = np.asarray(confidence, dtype=np.float64).reshape(-1)
    if c.size != lay.count:
        raise ValueError(f"layout {layout} needs {lay.count} confidences, got {c.size}")
    out = np.full(len(SEMANTIC_POINTS), np.nan)
    for s in np.flatnonzero(lay.covered):
        out[s] = c[lay.matrix[s] > 0].min()
    return out


def points_array(points: dict[str, np.ndarray]) -> np.ndarray:
    """(S, 2) array in SEMANTIC_POINTS order from a name -> (2+,) mapping (x, y of each)."""
    missing = [n for n in SEMANTIC_POINTS if n not in points]
    if missing:
        raise ValueError(f"semantic points missing: {', '.join(missing)}")
    return np.array([np.asarray(points[n], dtype=np.float64)[:2] for n in SEMANTIC_POINTS])
