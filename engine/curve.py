"""Edit points (eq. 3.1) and the edit-point curve N: a cubic B-spline through the edit points."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import make_interp_spline

MIN_EDIT_POINTS = 3


def edit_point_count(joint_count: int) -> int:
    """Edit points a region of ``joint_count`` joints gets: t, but at least 3 (thesis §3.5.1)."""
    if joint_count < 1:
        raise ValueError(f"a region needs at least one joint, got {joint_count}")
    return max(MIN_EDIT_POINTS, joint_count)


def edit_point_indices(n: int, count: int) -> np.ndarray:
    """Eq. 3.1: sample indices ep_i = S(i·(n−1)/(count−1)), i = 0..count−1, rounded to the
    nearest sample (halves round up). Returns (count,) int64."""
    if n < 2:
        raise ValueError(f"a stroke needs at least 2 samples, got {n}")
    if count < 2:
        raise ValueError(f"need at least 2 edit points, got {count}")
    exact = np.arange(count, dtype=np.float64) * (n - 1) / (count - 1)
    return np.floor(exact + 0.5).astype(np.int64)


def edit_points(samples: np.ndarray, joint_count: int) -> np.ndarray:
    """Eq. 3.1 on raw samples (n, d) for a region of ``joint_count`` joints: (max(3, t), d)."""
    samples = np.asarray(samples, dtype=np.float64)
    idx = edit_point_indices(len(samples), edit_point_count(joint_count))
    return samples[idx]


def joint_edit_point_indices(joint_count: int) -> np.ndarray:
    """Which edit points drive the joints: all of them for t >= 3; the middle one for t = 1;
    the first and the middle ones for t = 2 (thesis §3.5.1)."""
    m = edit_point_count(joint_count)
    if joint_count == 1:
        return np.array([m // 2])
    if joint_count == 2:
        return np.array([0, m // 2])
    return np.arange(m)


def joint_edit_points(points: np.ndarray, joint_count: int) -> np.ndarray:
    """The edit points (t, d) that drive the t joints, from the curve's edit points (m, d)."""
    return np.asarray(points)[joint_edit_point_indices(joint_count)]


def chord_parameters(points: np.ndarray) -> np.ndarray:
    """Chord-length parameters u in [0, 1] for (m, d) points, strictly increasing even when
    consecutive points coincide."""
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    total = steps.sum()
    steps = steps / total if total > 0 else np.ones_like(steps) / len(steps)
    steps = steps + 1e-9  # duplicate edit points still get distinct knots
    u = np.concatenate([[0.0], np.cumsum(steps)])
    return u / u[-1]


@dataclass(frozen=True, eq=False)
class Curve:
    """Non-rational cubic B-spline interpolating its edit points, a knot at every edit point
    (a Maya edit-point curve). ``points`` is (m, d), m >= 3; natural end conditions, so 3 edit
    points work (scipy's default end conditions need 4)."""

    points: np.ndarray

    def __post_init__(self) -> None:
        p = np.array(self.points, dtype=np.float64)
        if p.ndim != 2 or len(p) < MIN_EDIT_POINTS:
            raise ValueError(f"a curve needs at least 3 edit points, got shape {p.shape}")
        if not np.all(np.isfinite(p)):
            raise ValueError("curve edit points must be finite")
        p.setflags(write=False)
        object.__setattr__(self, "points", p)
        u = chord_parameters(p)
        object.__setattr__(self, "_u", u)
        object.__setattr__(self, "_spline", make_interp_spline(u, p, k=3, bc_type="natural"))

    @property
    def knots(self) -> np.ndarray:
        """The parameters of the edit points (one knot each)."""
        return self._u

    def __call__(self, u) -> np.ndarray:
        return self._spline(np.clip(u, 0.0, 1.0))

    def sample(self, count: int = 64) -> np.ndarray:
        """(count, d) points along the curve, for display."""
        return self(np.linspace(0.0, 1.0, max(2, count)))

    def moved(self, index: int, point) -> Curve:
        """A new curve with edit point ``index`` moved to ``point`` (the curve is re-fitted)."""
        p = self.points.copy()
        p[index] = point
        return Curve(p)
