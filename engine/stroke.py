"""Strokes (thesis §3.5.1): the raw pointer samples between pointer-down and pointer-up."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Stroke:
    """Ordered samples ``(x, y, t)``, shape (n, 3) float64, n >= 2, all finite.

    The samples are kept exactly as drawn: never resampled (thesis Fig. 3.6)."""

    samples: np.ndarray

    def __post_init__(self) -> None:
        s = np.asarray(self.samples, dtype=np.float64)
        if s.ndim != 2 or s.shape[1] not in (2, 3):
            raise ValueError(f"a stroke needs samples of shape (n, 2) or (n, 3), got {s.shape}")
        if s.shape[1] == 2:
            s = np.column_stack([s, np.arange(len(s), dtype=np.float64)])
        if len(s) < 2:
            raise ValueError(f"a stroke needs at least 2 samples, got {len(s)}")
        if not np.all(np.isfinite(s)):
            raise ValueError("a stroke's samples must all be finite numbers (found NaN or inf)")
        s.setflags(write=False)
        object.__setattr__(self, "samples", s)

    @classmethod
    def from_points(cls, xy, t=None) -> Stroke:
        xy = np.asarray(xy, dtype=np.float64)
        if xy.ndim != 2 or xy.shape[1] != 2:
            raise ValueError(f"stroke points need shape (n, 2), got {xy.shape}")
        t = np.arange(len(xy), dtype=np.float64) if t is None else np.asarray(t, np.float64)
        return cls(np.column_stack([xy, t]) if len(xy) else np.zeros((0, 3)))

    @property
    def xy(self) -> np.ndarray:
        return self.samples[:, :2]

    def __len__(self) -> int:
        return len(self.samples)

    def reversed(self) -> Stroke:
        return Stroke(self.samples[::-1].copy())


def canonical_order(points: np.ndarray) -> np.ndarray:
    """Points (n, d) in the region order: left to right on the screen (DESIGN §2).

    A stroke drawn right-to-left is reversed. Ties (a vertical stroke) go top to bottom, then a
    lexicographic comparison, so a stroke and its reverse always give the same sequence."""
    p = np.asarray(points)
    back = p[::-1]
    for axis in range(p.shape[1]):
        delta = p[-1, axis] - p[0, axis]
        if delta > 0:
            return p
        if delta < 0:
            return back
    fwd, rev = p.ravel().tolist(), back.ravel().tolist()
    return p if fwd <= rev else back
