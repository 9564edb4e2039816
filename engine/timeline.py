"""Animation (thesis §3.6.3): keyframed poses, interpolated in pose space, then solved.

Interpolating edit points and d (not joints) keeps every in-between frame a valid sketch whose
joints the Z stage puts back on the surface."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from engine.files import FileFormatError, dump_json, load_json, require
from engine.pose import Pose, RegionCurve
from engine.rig import Rig
from engine.solve import as_kind, implied_curve

SCHEMA = "buildaface.timeline/1"
EASES = ("linear", "cosine", "catmull-rom")


@dataclass(frozen=True, eq=False)
class Keyframe:
    """A pose at ``time`` seconds; ``ease`` shapes the segment that starts at this key."""

    pose: Pose
    time: float
    ease: str = "cosine"

    def __post_init__(self) -> None:
        if self.ease not in EASES:
            raise ValueError(f"ease must be one of {EASES}, got {self.ease!r}")
        if not np.isfinite(self.time) or self.time < 0:
            raise ValueError(f"keyframe time must be a finite number ≥ 0, got {self.time}")


@dataclass(frozen=True, eq=False)
class Timeline:
    keys: tuple[Keyframe, ...] = ()
    loop: bool = False

    def __post_init__(self) -> None:
        keys = tuple(sorted(self.keys, key=lambda k: k.time))
        times = [k.time for k in keys]
        if len(set(times)) != len(times):
            raise ValueError("two keyframes share the same time")
        object.__setattr__(self, "keys", keys)

    @classmethod
    def from_durations(cls, poses, durations, eases=None, loop=False) -> Timeline:
        """Keys placed one after another: key i holds for ``durations[i]`` seconds (the time
        to reach the next key)."""
        eases = eases or ["cosine"] * len(poses)
        times = np.concatenate([[0.0], np.cumsum(durations[:-1])]) if len(poses) else []
        return cls(
            tuple(Keyframe(p, float(t), e) for p, t, e in zip(poses, times, eases, strict=True)),
            loop,
        )

    @property
    def duration(self) -> float:
        return self.keys[-1].time if self.keys else 0.0

    def sample(self, time: float, rig: Rig) -> Pose:
        """The pose at ``time`` (clamped to the timeline, or wrapped when ``loop``)."""
        if not self.keys:
            return Pose()
        if len(self.keys) == 1:
            return self.keys[0].pose
        if self.loop and self.duration > 0:
            time = time % self.duration
        time = float(np.clip(time, 0.0, self.duration))
        times = np.array([k.time for k in self.keys])
        i = int(np.clip(np.searchsorted(times, time, side="right") - 1, 0, len(times) - 2))
        a, b = self.keys[i], self.keys[i + 1]
        u = (time - a.time) / (b.time - a.time)
        if u <= 0.0:
            return a.pose
        if u >= 1.0:
            return b.pose
        if a.ease == "catmull-rom":
            prev = self.keys[max(i - 1, 0)].pose
            nxt = self.keys[min(i + 2, len(self.keys) - 1)].pose
            return blend_catmull_rom(rig, (prev, a.pose, b.pose, nxt), u)
        w = (1 - np.cos(np.pi * u)) / 2 if a.ease == "cosine" else u
        return blend(rig, a.pose, b.pose, float(w))


def _aligned(rig: Rig, poses: tuple[Pose, ...]):
    """Per region, the curves of all poses in one kind (gaps filled with the curve the solve
    implies: neutral, or an upper lip with the corners a lower lip alone raised)."""
    regions = sorted({r for p in poses for r in p.curves})
    out = {}
    for region in regions:
        present = [p.curves[region] for p in poses if region in p.curves]
        kind = present[0].kind
        if any(c.kind != kind for c in present):
            kind = "mesh"
        normal = next((c.plane_normal for c in present if c.plane_normal is not None), None)
        curves = []
        for p in poses:
            c = p.curves.get(region) or implied_curve(rig, region, p, kind, normal)
            curves.append(as_kind(rig, region, c, kind, p))
        out[region] = curves
    return out


def _combine(rig: Rig, poses: tuple[Pose, ...], weights: np.ndarray) -> Pose:
    curves = {}
    for region, cs in _aligned(rig, poses).items():
        pts = sum(w * c.points for w, c in zip(weights, cs, strict=True))
        disp = sum(w * c.displacement for w, c in zip(weights, cs, strict=True))
        curves[region] = RegionCurve(cs[0].kind, cs[0].joint_count, pts, disp, cs[0].plane_normal)
    regions = {r for p in poses for r in p.d}
    d = {
        r: float(sum(w * p.d_factor(r) for w, p in zip(weights, poses, strict=True)))
        for r in regions
    }
    d = {r: float(np.clip(v, 0.05, 5.0)) for r, v in d.items()}
    return Pose(curves, d)


def blend(rig: Rig, a: Pose, b: Pose, w: float) -> Pose:
    """Linear blend in pose space: (1 − w)·a + w·b."""
    return _combine(rig, (a, b), np.array([1.0 - w, w]))


def catmull_rom_weights(u: float) -> np.ndarray:
    """Weights of P0..P3 for the uniform Catmull-Rom segment P1→P2 at u ∈ [0, 1]."""
    u2, u3 = u * u, u * u * u
    return 0.5 * np.array([-u3 + 2 * u2 - u, 3 * u3 - 5 * u2 + 2, -3 * u3 + 4 * u2 + u, u3 - u2])


def blend_catmull_rom(rig: Rig, poses: tuple[Pose, Pose, Pose, Pose], u: float) -> Pose:
    return _combine(rig, poses, catmull_rom_weights(u))


# --- JSON ---------------------------------------------------------------------------------
def timeline_to_dict(timeline: Timeline) -> dict:
    return {
        "schema": SCHEMA,
        "loop": timeline.loop,
        "keys": [{"time": k.time, "ease": k.ease, "pose": k.pose.to_dict()} for k in timeline.keys],
    }


def timeline_from_dict(data: dict, path=None) -> Timeline:
    if data.get("schema") != SCHEMA:
        raise FileFormatError(path, "schema", f'"{SCHEMA}", found {data.get("schema")!r}')
    keys = []
    for i, entry in enumerate(require(data, "keys", list, path)):
        prefix = f"keys[{i}]."
        if not isinstance(entry, dict):
            raise FileFormatError(path, f"keys[{i}]", "an object with time, ease and pose")
        time = require(entry, "time", (int, float), path, prefix)
        ease = entry.get("ease", "cosine")
        if ease not in EASES:
            raise FileFormatError(path, prefix + "ease", f"one of {', '.join(EASES)}")
        if not np.isfinite(time) or time < 0:
            raise FileFormatError(path, prefix + "time", "a number ≥ 0")
        pose_data = require(entry, "pose", dict, path, prefix)
        try:
            pose = Pose.from_dict(pose_data, path)
        except FileFormatError as exc:
            raise FileFormatError(path, prefix + "pose." + exc.field, exc.expected) from None
        keys.append(Keyframe(pose, float(time), ease))
    if len({k.time for k in keys}) != len(keys):
        raise FileFormatError(path, "keys", "keyframes with distinct times")
    loop = data.get("loop", False)
    if not isinstance(loop, bool):
        raise FileFormatError(path, "loop", "true or false")
    return Timeline(tuple(keys), loop)


def save_timeline(path: str | os.PathLike, timeline: Timeline) -> None:
    dump_json(path, timeline_to_dict(timeline))


def load_timeline(path: str | os.PathLike) -> Timeline:
    return timeline_from_dict(load_json(path, SCHEMA), path)
