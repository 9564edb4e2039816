"""Poses (DESIGN §2): per region one normalized curve, a d factor and the kind of stroke.

A pose carries no character-specific numbers, so loading it on another character of the same
layout *is* retargeting (thesis §3.6.4):
- ``canvas`` curves: edit points in canvas-normalized coordinates, [0, 1]², y down;
- ``mesh`` and ``billboard`` curves: edit points normalized into the region's deformation space
  B (eq. 3.3), [0, 1]³;
- ``displacement``: the eq. 3.7–3.8 offset applied to all the region's joints, as a fraction of
  B's size per axis;
- ``d``: a multiple of the character's default d for that region (1 = default).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from engine.curve import edit_point_count
from engine.files import FileFormatError, dump_json, load_json, parse_json, require

SCHEMA = "buildaface.pose/1"
KINDS = ("canvas", "mesh", "billboard")
D_RANGE = (0.05, 5.0)


@dataclass(frozen=True, eq=False)
class RegionCurve:
    kind: str
    joint_count: int
    points: np.ndarray
    displacement: np.ndarray = field(default_factory=lambda: np.zeros(3))
    plane_normal: np.ndarray | None = None  # billboard only: the canvas plane's normal

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"curve kind must be one of {KINDS}, got {self.kind!r}")
        p = np.array(self.points, dtype=np.float64)
        dims = 2 if self.kind == "canvas" else 3
        need = edit_point_count(self.joint_count)
        if p.shape != (need, dims):
            raise ValueError(
                f"a {self.kind} curve of a {self.joint_count}-joint region needs {need} edit "
                f"points of {dims} coordinates, got shape {p.shape}"
            )
        disp = np.array(self.displacement, dtype=np.float64).reshape(3)
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(disp))):
            raise ValueError("curve points must be finite")
        p.setflags(write=False)
        disp.setflags(write=False)
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "displacement", disp)
        if self.kind == "billboard":
            n = np.array(
                self.plane_normal if self.plane_normal is not None else (0, 0, 1), np.float64
            )
            n = n / max(np.linalg.norm(n), 1e-12)
            n.setflags(write=False)
            object.__setattr__(self, "plane_normal", n)

    def with_points(self, points) -> RegionCurve:
        return RegionCurve(
            self.kind, self.joint_count, points, self.displacement, self.plane_normal
        )

    def moved(self, index: int, point) -> RegionCurve:
        p = self.points.copy()
        p[index] = point
        return self.with_points(p)

    def same(self, other: RegionCurve, tol: float = 0.0) -> bool:
        return (
            self.kind == other.kind
            and self.joint_count == other.joint_count
            and np.allclose(self.points, other.points, atol=tol, rtol=0)
            and np.allclose(self.displacement, other.displacement, atol=tol, rtol=0)
        )


@dataclass(frozen=True, eq=False)
class Pose:
    curves: Mapping[str, RegionCurve] = field(default_factory=dict)
    d: Mapping[str, float] = field(default_factory=dict)
    name: str = ""

    def __post_init__(self) -> None:
        for region, factor in self.d.items():
            if not (D_RANGE[0] <= factor <= D_RANGE[1]):
                raise ValueError(f"d factor of '{region}' must be in {D_RANGE}, got {factor}")
        object.__setattr__(self, "curves", MappingProxyType(dict(self.curves)))
        object.__setattr__(self, "d", MappingProxyType(dict(self.d)))

    def d_factor(self, region: str) -> float:
        return float(self.d.get(region, 1.0))

    def with_curve(self, region: str, curve: RegionCurve) -> Pose:
        """One curve per region: a new curve replaces the old one (thesis Fig. 3.18)."""
        return Pose({**self.curves, region: curve}, self.d, self.name)

    def without_curve(self, region: str) -> Pose:
        return Pose({k: v for k, v in self.curves.items() if k != region}, self.d, self.name)

    def with_d(self, region: str, factor: float) -> Pose:
        factor = float(np.clip(factor, *D_RANGE))
        return Pose(self.curves, {**self.d, region: factor}, self.name)

    def named(self, name: str) -> Pose:
        return Pose(self.curves, self.d, name)

    def same(self, other: Pose, tol: float = 0.0) -> bool:
        if set(self.curves) != set(other.curves):
            return False
        regions = set(self.d) | set(other.d)
        if any(abs(self.d_factor(r) - other.d_factor(r)) > tol for r in regions):
            return False
        return all(self.curves[r].same(other.curves[r], tol) for r in self.curves)

    def joint_counts(self) -> dict[str, int]:
        return {r: c.joint_count for r, c in self.curves.items()}

    # --- JSON -----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        curves = {}
        for region, c in self.curves.items():
            entry = {
                "kind": c.kind,
                "joints": c.joint_count,
                "points": np.round(c.points, 9).tolist(),
            }
            if np.any(c.displacement):
                entry["displacement"] = np.round(c.displacement, 9).tolist()
            if c.plane_normal is not None:
                entry["plane_normal"] = np.round(c.plane_normal, 9).tolist()
            curves[region] = entry
        return {"schema": SCHEMA, "name": self.name, "curves": curves, "d": dict(self.d)}

    @classmethod
    def from_dict(cls, data: dict, path: str | os.PathLike | None = None) -> Pose:
        if data.get("schema") != SCHEMA:
            raise FileFormatError(path, "schema", f'"{SCHEMA}", found {data.get("schema")!r}')
        name = data.get("name", "")
        if not isinstance(name, str):
            raise FileFormatError(path, "name", "a string")
        raw_curves = require(data, "curves", dict, path)
        curves = {}
        for region, entry in raw_curves.items():
            prefix = f"curves.{region}."
            if not isinstance(entry, dict):
                raise FileFormatError(path, f"curves.{region}", "an object")
            kind = require(entry, "kind", str, path, prefix)
            if kind not in KINDS:
                raise FileFormatError(path, prefix + "kind", f"one of {', '.join(KINDS)}")
            joints = require(entry, "joints", int, path, prefix)
            if not 1 <= joints <= 64:
                raise FileFormatError(path, prefix + "joints", "a joint count from 1 to 64")
            dims = 2 if kind == "canvas" else 3
            need = edit_point_count(joints)
            points = _number_array(
                require(entry, "points", list, path, prefix),
                (need, dims),
                path,
                prefix + "points",
                f"{need} edit points of {dims} numbers",
                POINT_RANGE,
            )
            disp = _number_array(
                entry.get("displacement", [0, 0, 0]),
                (3,),
                path,
                prefix + "displacement",
                "3 numbers",
                (-DISPLACEMENT_LIMIT, DISPLACEMENT_LIMIT),
            )
            normal = None
            if "plane_normal" in entry:
                normal = _number_array(
                    entry["plane_normal"], (3,), path, prefix + "plane_normal", "3 numbers"
                )
            curves[region] = RegionCurve(kind, joints, points, disp, normal)
        raw_d = data.get("d", {})
        if not isinstance(raw_d, dict):
            raise FileFormatError(path, "d", "an object of region → number")
        d = {}
        for region, factor in raw_d.items():
            if isinstance(factor, bool) or not isinstance(factor, int | float):
                raise FileFormatError(path, f"d.{region}", "a number")
            if not (D_RANGE[0] <= factor <= D_RANGE[1]):
                raise FileFormatError(path, f"d.{region}", f"a number in {D_RANGE}")
            d[region] = float(factor)
        return cls(curves, d, name)


# Normalized coordinates: edit points within a canvas (or B) size beyond each side, a
# displacement of at most two B sizes. Further out is not a drawing but a damaged file (with
# 1e308 the joints land above the eyes).
POINT_RANGE = (-1.0, 2.0)
DISPLACEMENT_LIMIT = 2.0


def _number_array(value, shape, path, field_name, expected, limits=None) -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise FileFormatError(path, field_name, expected) from None
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise FileFormatError(path, field_name, f"{expected}, found shape {arr.shape}")
    if limits is not None and not np.all((arr >= limits[0]) & (arr <= limits[1])):
        worst = float(arr.flat[np.argmax(np.abs(arr - np.clip(arr, *limits)))])
        raise FileFormatError(
            path, field_name, f"{expected} in [{limits[0]:g}, {limits[1]:g}], found {worst:g}"
        )
    return arr


def save_pose(path: str | os.PathLike, pose: Pose) -> None:
    dump_json(path, pose.to_dict())


def load_pose(path: str | os.PathLike) -> Pose:
    return Pose.from_dict(load_json(path, SCHEMA), path)


def parse_pose(text: str, path=None) -> Pose:
    return Pose.from_dict(parse_json(text, SCHEMA, path), path)
