"""Error-bounded key reduction: a dense recording of poses → a few editable keyframes.

A performance (issue 15) is recorded as one pose per camera frame. Keys are chosen greedily,
Douglas–Peucker style in time: the first and last frames are keys; then, while some frame's
pose departs from the linear interpolation of the keys around it by more than ``tolerance``,
the frame that departs most becomes a key. It stops when every frame is within the tolerance
or the key budget (``max_rate`` keys per second of recording, and at most ``max_keys``) is
spent; no two keys are closer
than ``min_gap`` seconds. Played back with linear eases, the keys reproduce every recorded
frame within the tolerance (unless the budget ran out first).

Distances are measured in pose space: the edit points of every region's curve (canvas units,
[0, 1] of the region's canvas) and the d factors, the same space the timeline interpolates in."""

from __future__ import annotations

import heapq
from collections.abc import Sequence

import numpy as np

from engine.pose import Pose
from engine.timeline import Keyframe, Timeline

TOLERANCE = 0.03  # canvas units: ~3 % of a region's canvas
MAX_RATE = 4.0  # keys per second of recording, at most
MIN_GAP = 0.25  # seconds between two keys, at least (Build-a-Face's shortest key duration)


def _worst(times: np.ndarray, values: np.ndarray, a: int, b: int, min_gap: float):
    """(error, index) of the frame strictly between keys a and b that departs most from the
    line a→b (only frames at least ``min_gap`` from both keys); (0, -1) when there is none."""
    if b - a < 2:
        return 0.0, -1
    inner = np.arange(a + 1, b)
    ok = (times[inner] - times[a] >= min_gap - 1e-9) & (times[b] - times[inner] >= min_gap - 1e-9)
    if not ok.any():
        return 0.0, -1
    inner = inner[ok]
    span = times[b] - times[a]
    u = ((times[inner] - times[a]) / span)[:, None] if span > 0 else np.zeros((len(inner), 1))
    line = values[a] + u * (values[b] - values[a])
    err = np.max(np.abs(values[inner] - line), axis=1)
    k = int(np.argmax(err))
    return float(err[k]), int(inner[k])


def reduce_keys(
    times,
    values,
    tolerance: float = TOLERANCE,
    max_rate: float = MAX_RATE,
    min_gap: float = MIN_GAP,
    max_keys: int | None = None,
) -> list[int]:
    """Indices (ascending) of the frames kept as keys. ``times`` (N,) seconds, ascending;
    ``values`` (N, D) one pose-space vector per frame."""
    t = np.asarray(times, np.float64)
    if len(t) == 0:
        return []
    v = np.asarray(values, np.float64).reshape(len(t), -1)
    if np.any(np.diff(t) < 0):
        raise ValueError("frame times must be ascending")
    if len(t) == 1:
        return [0]
    budget = max(2, int(np.floor(max_rate * (t[-1] - t[0]))) + 1)
    if max_keys is not None:
        budget = max(2, min(budget, int(max_keys)))
    keys = {0, len(t) - 1}
    heap: list[tuple[float, int, int, int]] = []

    def push(a: int, b: int) -> None:
        err, k = _worst(t, v, a, b, min_gap)
        if k >= 0 and err > tolerance:
            heapq.heappush(heap, (-err, k, a, b))

    push(0, len(t) - 1)
    while heap and len(keys) < budget:
        _err, k, a, b = heapq.heappop(heap)
        keys.add(k)
        push(a, k)
        push(k, b)
    return sorted(keys)


def max_error(times, values, keys: Sequence[int]) -> float:
    """The largest departure of any frame from the linear interpolation of ``keys``."""
    t = np.asarray(times, np.float64)
    v = np.asarray(values, np.float64).reshape(len(t), -1)
    keys = sorted(keys)
    worst = 0.0
    for a, b in zip(keys[:-1], keys[1:], strict=False):
        if b - a < 2:
            continue
        inner = np.arange(a + 1, b)
        u = ((t[inner] - t[a]) / max(t[b] - t[a], 1e-12))[:, None]
        line = v[a] + u * (v[b] - v[a])
        worst = max(worst, float(np.max(np.abs(v[inner] - line))))
    return worst


def pose_vector(pose: Pose, regions: Sequence[str]) -> np.ndarray:
    """A pose as one vector: every region's edit points and displacement, then the d factors
    (regions in ``regions`` order; every pose of a recording has the same curves)."""
    parts = []
    for r in regions:
        c = pose.curves[r]
        parts.extend([c.points.ravel(), c.displacement])
    parts.append(np.array([pose.d_factor(r) for r in regions]))
    return np.concatenate(parts)


def performance_timeline(
    times,
    poses: Sequence[Pose],
    tolerance: float = TOLERANCE,
    max_rate: float = MAX_RATE,
    min_gap: float = MIN_GAP,
    max_keys: int | None = None,
    name: str = "take",
) -> Timeline:
    """A recording (one Pose per frame, all with the same regions and curve kinds) → a
    Timeline of linear-eased keys, the first at time 0."""
    if len(poses) == 0:
        return Timeline()
    t = np.asarray(times, np.float64)
    if len(t) != len(poses):
        raise ValueError(f"{len(t)} times for {len(poses)} poses")
    regions = sorted(poses[0].curves)
    shape = [(r, poses[0].curves[r].kind, poses[0].curves[r].joint_count) for r in regions]
    for p in poses:
        if [(r, p.curves[r].kind, p.curves[r].joint_count) for r in sorted(p.curves)] != shape:
            raise ValueError("every pose of a recording needs the same regions and curve kinds")
    values = np.stack([pose_vector(p, regions) for p in poses])
    keep = reduce_keys(t, values, tolerance, max_rate, min_gap, max_keys)
    keys = tuple(
        Keyframe(poses[i].named(f"{name} {n + 1}"), float(t[i] - t[0]), "linear")
        for n, i in enumerate(keep)
    )
    return Timeline(keys)
