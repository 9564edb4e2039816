"""Authoring stroke poses from code or the command line (`buildaface pose sketch`).

Strokes are raw samples in *canvas-normalized* coordinates: [0, 1]² inside the region's
canvas, y down (the same numbers whatever the character). Each stroke goes through the very
path a child's stroke takes: canonical order, eq. 3.1 edit points, a canvas curve."""

from __future__ import annotations

import re
from collections.abc import Mapping

import numpy as np

from engine.pose import D_RANGE, POINT_RANGE, Pose
from engine.rig import Rig
from engine.sketch import curve_from_canvas_points
from engine.solve import neutral_points

_STROKE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*:\s*(.+)$")


def parse_stroke(text: str) -> tuple[str, np.ndarray]:
    """``"REGION: x,y x,y …"`` → (region, samples (n, 2)). Raises ValueError naming the problem."""
    m = _STROKE.match(text)
    if not m:
        raise ValueError(f"a stroke looks like 'REGION: x,y x,y ...', got {text!r}")
    region, rest = m.group(1), m.group(2)
    pts = []
    for token in rest.replace(";", " ").split():
        parts = token.split(",")
        if len(parts) != 2:
            raise ValueError(f"stroke '{region}': sample {token!r} is not 'x,y'")
        try:
            x, y = float(parts[0]), float(parts[1])
        except ValueError:
            raise ValueError(f"stroke '{region}': sample {token!r} is not two numbers") from None
        if not (np.isfinite(x) and np.isfinite(y)):
            raise ValueError(f"stroke '{region}': sample {token!r} is not finite")
        lo, hi = POINT_RANGE
        if not (lo <= x <= hi and lo <= y <= hi):
            raise ValueError(
                f"stroke '{region}': sample {token!r} is outside the canvas "
                f"(canvas coordinates are 0..1, at most [{lo:g}, {hi:g}])"
            )
        pts.append((x, y))
    if len(pts) < 2:
        raise ValueError(f"stroke '{region}' needs at least 2 samples, got {len(pts)}")
    return region, np.array(pts)


def parse_d(text: str) -> tuple[str, float]:
    if "=" not in text:
        raise ValueError(f"--d looks like REGION=VALUE, got {text!r}")
    region, value = text.split("=", 1)
    try:
        v = float(value)
    except ValueError:
        raise ValueError(f"--d {region}: {value!r} is not a number") from None
    if not (np.isfinite(v) and D_RANGE[0] <= v <= D_RANGE[1]):
        raise ValueError(f"--d {region}: {value!r} is not a number in {D_RANGE}")
    return region.strip(), v


def sketch_pose(
    rig: Rig,
    strokes: Mapping[str, np.ndarray] | list[tuple[str, np.ndarray]],
    d: Mapping[str, float] | None = None,
    name: str = "",
) -> Pose:
    """A pose from canvas-normalized stroke samples per region; ``d`` maps regions to d
    factors (1 = the character's default). A later stroke on a region replaces an earlier one."""
    items = strokes.items() if isinstance(strokes, Mapping) else strokes
    pose = Pose(name=name)
    for region, samples in items:
        r = rig.region(region)  # KeyError names the region
        pts = np.asarray(samples, np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError(f"stroke '{region}' needs samples of shape (n >= 2, 2)")
        pose = pose.with_curve(region, curve_from_canvas_points(len(r.joints), pts))
    for region, factor in (d or {}).items():
        rig.region(region)
        pose = pose.with_d(region, factor)
    return pose


def stroke_through(points, samples: int = 41) -> np.ndarray:
    """Dense, evenly spread samples (samples, 2) along a smooth curve through ``points`` (m, 2)
    (a Catmull-Rom spline), so eq. 3.1 picks edit points close to the given points."""
    p = np.asarray(points, np.float64)
    if len(p) == 2:
        t = np.linspace(0, 1, samples)[:, None]
        return p[0] * (1 - t) + p[1] * t
    ext = np.vstack([2 * p[0] - p[1], p, 2 * p[-1] - p[-2]])
    segs = len(p) - 1
    out = []
    per = (samples - 1) / segs
    for i in range(segs):
        p0, p1, p2, p3 = ext[i : i + 4]
        count = int(round(per * (i + 1))) - int(round(per * i))
        for k in range(count):
            t = k / count
            t2, t3 = t * t, t * t * t
            out.append(
                0.5
                * (
                    2 * p1
                    + (-p0 + p2) * t
                    + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t2
                    + (-p0 + 3 * p1 - 3 * p2 + p3) * t3
                )
            )
    out.append(p[-1])
    return np.array(out)


def canvas_neutral(rig: Rig, region: str) -> np.ndarray:
    """The canvas-normalized edit points that solve to the region's neutral joints."""
    return neutral_points(rig, region, "canvas")
