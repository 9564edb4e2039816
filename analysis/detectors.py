"""Face detector decoding for user ONNX models (a sidecar's ``role: "detector"``, docs/analysis.md).

SSD-style detectors (RetinaFace and its kin) output, per prior box (anchor), a box regression,
class scores and optionally five facial points. ``DetectorSpec`` is what the sidecar says about
the decode; the functions here are the maths: the prior boxes, the box and point decode with the
variances, non-maximum suppression, and the *box convention*: how the detector's box is moved and
scaled onto the dlib-style box the landmark model, the crop of a classifier and the tracker
expect. Pure numpy; the model itself runs in analysis.onnx_models.OnnxDetector."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np

from engine.files import FileFormatError

SCORE_KINDS = ("probabilities", "logits", "sigmoid")


@dataclass(frozen=True)
class BoxConvention:
    """Detector box -> dlib-style box: the centre moves by ``shift`` (x, y) times the box's
    (width, height), then the sides are multiplied by ``scale`` (x, y). Identity by default."""

    shift: tuple[float, float] = (0.0, 0.0)
    scale: tuple[float, float] = (1.0, 1.0)

    def apply(self, boxes: np.ndarray) -> np.ndarray:
        b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
        size = b[:, 2:] - b[:, :2]
        centre = 0.5 * (b[:, :2] + b[:, 2:]) + size * np.asarray(self.shift)
        half = 0.5 * size * np.asarray(self.scale)
        return np.concatenate([centre - half, centre + half], axis=1)


@dataclass(frozen=True)
class DetectorSpec:
    """The sidecar's detector fields (see docs/analysis.md)."""

    boxes: str | None = None  # output names (None: found by their last dimension 4 / 2 / 10)
    scores: str | None = None
    points: str | None = None
    score_kind: str = "probabilities"
    face_class: int = 1  # the scores' column of "face"
    steps: tuple[int, ...] = (8, 16, 32)
    min_sizes: tuple[tuple[float, ...], ...] = ((16, 32), (64, 128), (256, 512))
    variances: tuple[float, float] = (0.1, 0.2)
    threshold: float = 0.5
    nms_iou: float = 0.4
    max_faces: int = 20
    box: BoxConvention = BoxConvention()


def _num(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _pair(data: dict, key: str, default, path, prefix) -> tuple[float, float]:
    value = data.get(key, default)
    if _num(value):
        value = [value, value]
    if not isinstance(value, (list, tuple)) or len(value) != 2 or not all(map(_num, value)):
        raise FileFormatError(path, prefix + key, "a number or [x, y]")
    return float(value[0]), float(value[1])


def parse_detector(data: dict, path=None) -> DetectorSpec:
    """The detector fields of a sidecar (``output``, ``anchors``, ``variances``, ``threshold``,
    ``nms_iou``, ``box``); FileFormatError names a bad field."""
    out = data.get("output", {})
    names = {}
    for key in ("boxes", "scores", "points"):
        value = out.get(key)
        if value is not None and not isinstance(value, str):
            raise FileFormatError(path, f"output.{key}", "the name of one of the model's outputs")
        names[key] = value
    kind = out.get("score_kind", "probabilities")
    if kind not in SCORE_KINDS:
        raise FileFormatError(path, "output.score_kind", f"one of {', '.join(SCORE_KINDS)}")
    face_class = out.get("face_class", 1)
    if not isinstance(face_class, int) or isinstance(face_class, bool) or face_class < 0:
        raise FileFormatError(path, "output.face_class", "a column index (0, 1, ...)")
    anchors = data.get("anchors")
    if not isinstance(anchors, dict):
        raise FileFormatError(path, "anchors", 'an object {"steps": [...], "min_sizes": [[...]]}')
    steps = anchors.get("steps")
    sizes = anchors.get("min_sizes")
    if (
        not isinstance(steps, list)
        or not steps
        or not all(isinstance(s, int) and s > 0 for s in steps)
    ):
        raise FileFormatError(path, "anchors.steps", "a list of positive integers (the strides)")
    if (
        not isinstance(sizes, list)
        or len(sizes) != len(steps)
        or not all(isinstance(s, list) and s and all(map(_num, s)) for s in sizes)
    ):
        raise FileFormatError(
            path, "anchors.min_sizes", f"{len(steps)} lists of anchor sizes, one per step"
        )
    variances = _pair(data, "variances", [0.1, 0.2], path, "")
    threshold = data.get("threshold", 0.5)
    nms_iou = data.get("nms_iou", 0.4)
    for key, value in (("threshold", threshold), ("nms_iou", nms_iou)):
        if not _num(value) or not 0 < value < 1:
            raise FileFormatError(path, key, "a number between 0 and 1")
    box = data.get("box", {})
    if not isinstance(box, dict):
        raise FileFormatError(path, "box", 'an object {"shift": [x, y], "scale": [x, y]}')
    convention = BoxConvention(
        _pair(box, "shift", [0.0, 0.0], path, "box."), _pair(box, "scale", [1.0, 1.0], path, "box.")
    )
    if min(convention.scale) <= 0:
        raise FileFormatError(path, "box.scale", "positive numbers")
    return DetectorSpec(
        names["boxes"], names["scores"], names["points"], kind, face_class,
        tuple(steps), tuple(tuple(float(v) for v in s) for s in sizes), variances,
        float(threshold), float(nms_iou), box=convention,
    )  # fmt: skip


def priors(width: int, height: int, steps, min_sizes) -> np.ndarray:
    """SSD prior boxes (P, 4) cx, cy, w, h in [0, 1] of the input, in the order RetinaFace and
    its kin use: per step, row by row, column by column, each anchor size."""
    out = []
    for step, sizes in zip(steps, min_sizes, strict=True):
        rows, cols = int(np.ceil(height / step)), int(np.ceil(width / step))
        for i, j in product(range(rows), range(cols)):
            for s in sizes:
                out.append(((j + 0.5) * step / width, (i + 0.5) * step / height,
                            s / width, s / height))  # fmt: skip
    return np.array(out, dtype=np.float64).reshape(-1, 4)


def decode_boxes(loc: np.ndarray, prior: np.ndarray, variances) -> np.ndarray:
    """Box regressions (P, 4) against priors (P, 4) -> boxes (P, 4) x0, y0, x1, y1 in [0, 1]."""
    v0, v1 = variances
    centre = prior[:, :2] + loc[:, :2] * v0 * prior[:, 2:]
    size = prior[:, 2:] * np.exp(np.clip(loc[:, 2:] * v1, -10, 10))
    return np.concatenate([centre - size / 2, centre + size / 2], axis=1)


def decode_points(pre: np.ndarray, prior: np.ndarray, variances) -> np.ndarray:
    """Point regressions (P, 2K) -> points (P, K, 2) in [0, 1] of the input."""
    k = pre.shape[1] // 2
    p = pre.reshape(-1, k, 2)
    return prior[:, None, :2] + p * variances[0] * prior[:, None, 2:]


def face_scores(scores: np.ndarray, kind: str, face_class: int) -> np.ndarray:
    s = np.asarray(scores, dtype=np.float64)
    if s.ndim == 1:
        s = s[:, None]
    if kind == "logits":
        e = np.exp(s - s.max(axis=1, keepdims=True))
        s = e / e.sum(axis=1, keepdims=True)
    elif kind == "sigmoid":
        s = 1.0 / (1.0 + np.exp(-s))
    return s[:, min(face_class, s.shape[1] - 1)]


def nms(boxes: np.ndarray, scores: np.ndarray, iou: float, limit: int = 20) -> np.ndarray:
    """Indices kept by greedy non-maximum suppression, best first."""
    order = np.argsort(-scores)
    keep = []
    area = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
    while order.size and len(keep) < limit:
        i = order[0]
        keep.append(i)
        rest = order[1:]
        xy0 = np.maximum(boxes[i, :2], boxes[rest, :2])
        xy1 = np.minimum(boxes[i, 2:], boxes[rest, 2:])
        inter = np.prod(np.clip(xy1 - xy0, 0, None), axis=1)
        overlap = inter / np.maximum(area[i] + area[rest] - inter, 1e-12)
        order = rest[overlap <= iou]
    return np.array(keep, dtype=int)


def letterbox(width: int, height: int, size: tuple[int, int]) -> float:
    """The scale that fits a width x height image into ``size`` (it sits at the top left)."""
    return min(size[0] / width, size[1] / height)
