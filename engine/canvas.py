"""Canvases and deformation spaces (thesis §3.5.3, eqs. 3.3–3.5).

Coordinates: canvas points are screen-like (x right, y *down*); model space is y *up*."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle [x0, x1] × [y0, y1] in screen-like coordinates (y down)."""

    x0: float
    y0: float
    x1: float
    y1: float

    def __post_init__(self) -> None:
        if not (self.x1 > self.x0 and self.y1 > self.y0):
            raise ValueError(f"a rectangle needs x1 > x0 and y1 > y0, got {self}")

    @property
    def c0(self) -> np.ndarray:
        return np.array([self.x0, self.y0])

    @property
    def c1(self) -> np.ndarray:
        return np.array([self.x1, self.y1])

    @property
    def size(self) -> np.ndarray:
        return self.c1 - self.c0

    def contains(self, x: float, y: float) -> bool:
        return self.x0 <= x <= self.x1 and self.y0 <= y <= self.y1

    def normalize(self, points) -> np.ndarray:
        """Points (n, 2) in this rectangle's coordinates → [0, 1]² (y still down)."""
        return (np.asarray(points, np.float64) - self.c0) / self.size

    def denormalize(self, points) -> np.ndarray:
        return self.c0 + np.asarray(points, np.float64) * self.size

    def to_list(self) -> list[float]:
        return [self.x0, self.y0, self.x1, self.y1]


UNIT = Rect(0.0, 0.0, 1.0, 1.0)


def deformation_space(neutral: np.ndarray, d: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 3.3: the bounding box [r0, r1] of a region's neutral joints (t, 3), expanded by d:
    b0 = r0 − d, b1 = r1 + d. Returns (b0, b1), each (3,)."""
    if d <= 0:
        raise ValueError(f"the displacement d must be positive, got {d}")
    neutral = np.asarray(neutral, dtype=np.float64)
    return neutral.min(axis=0) - d, neutral.max(axis=0) + d


def affine_map(points, c0, c1, b0, b1) -> np.ndarray:
    """Eqs. 3.4–3.5 per axis: j = a·ep + f, a = (b1 − b0)/(c1 − c0), f = b1 − c1·a."""
    c0, c1, b0, b1 = (np.asarray(v, np.float64) for v in (c0, c1, b0, b1))
    a = (b1 - b0) / (c1 - c0)
    f = b1 - c1 * a
    return np.asarray(points, np.float64) * a + f


def canvas_to_model_xy(points, canvas: Rect, b0, b1) -> np.ndarray:
    """Stage 1 of SKC on a 2D canvas: canvas points (n, 2), y down → model xy (n, 2), y up.

    The y flip is done by mirroring the canvas y inside the canvas (y' = y0 + y1 − y) before
    eq. 3.4, so the canvas top edge maps to the top of the deformation space (b1.y)."""
    p = np.array(points, dtype=np.float64)
    p[:, 1] = canvas.y0 + canvas.y1 - p[:, 1]
    return affine_map(p, canvas.c0, canvas.c1, np.asarray(b0)[:2], np.asarray(b1)[:2])


def model_xy_to_canvas(points, canvas: Rect, b0, b1) -> np.ndarray:
    """Inverse of ``canvas_to_model_xy``: model xy (n, 2) → canvas points (n, 2), y down."""
    p = affine_map(points, np.asarray(b0)[:2], np.asarray(b1)[:2], canvas.c0, canvas.c1)
    p[:, 1] = canvas.y0 + canvas.y1 - p[:, 1]
    return p


def box_map(points, c0, c1, b0, b1) -> np.ndarray:
    """Box-to-box extension of eq. 3.4 in 3D (2.5D billboard canvas, §3.5.3).

    An axis along which the canvas box is flat (c1 = c0, a plane seen face-on) cannot be
    scaled: the points keep their offset from the canvas centre on that axis, moved with
    the box centre."""
    c0, c1, b0, b1 = (np.asarray(v, np.float64) for v in (c0, c1, b0, b1))
    span = c1 - c0
    flat = np.abs(span) < 1e-12
    a = np.where(flat, 1.0, (b1 - b0) / np.where(flat, 1.0, span))
    f = np.where(flat, (b0 + b1) / 2 - (c0 + c1) / 2, b1 - c1 * a)
    return np.asarray(points, np.float64) * a + f


def normalize_in_box(points, b0, b1) -> np.ndarray:
    """Model points (n, 3) → coordinates in [0, 1]³ of the box [b0, b1] (retargetable)."""
    return (np.asarray(points, np.float64) - b0) / (np.asarray(b1) - b0)


def denormalize_in_box(points, b0, b1) -> np.ndarray:
    return np.asarray(b0) + np.asarray(points, np.float64) * (np.asarray(b1) - b0)
