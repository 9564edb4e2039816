"""The Build-a-Face model (no pygame): the character, the pose with its undo/redo history,
the solved joints, and the interaction log entries for every edit.

Every edit goes through here, so the scene, the tests and the fuzz test share one path."""

from __future__ import annotations

import logging

import numpy as np

from engine.history import History
from engine.pose import D_RANGE, Pose
from engine.rig import LayoutMismatch
from engine.solve import as_kind, check_pose, solve

log = logging.getLogger(__name__)


def fit_pose(rig, pose: Pose) -> Pose:
    """The part of ``pose`` that fits ``rig`` (regions it has, same joint counts)."""
    sig = dict(rig.layout_signature())
    curves = {r: c for r, c in pose.curves.items() if sig.get(r) == c.joint_count}
    d = {r: f for r, f in pose.d.items() if r in sig}
    return Pose(curves, d, pose.name)


class FaceEditor:
    def __init__(self, character, event_log, now=lambda: 0.0) -> None:
        self.character = character
        self.log = event_log
        self.now = now  # game time, for "time to create a pose"
        self.history = History()
        self._solved_for: Pose | None = None
        self._joints = character.rig.neutral.copy()
        self.preview_pose: Pose | None = None  # a stroke in progress (not in the history)
        self._preview_for: Pose | None = None
        self._preview_joints = self._joints
        self.pose_started = now()
        self.preset_tap: str | None = None  # the preset the pose is, unchanged since its tap

    @property
    def rig(self):
        return self.character.rig

    @property
    def pose(self) -> Pose:
        return self.history.pose

    # --- joints ---------------------------------------------------------------------------
    def joints_for(self, pose: Pose) -> np.ndarray:
        try:
            return solve(self.rig, pose)
        except LayoutMismatch as exc:
            log.warning("pose does not fit %s: %s", self.character.id, exc)
            return solve(self.rig, fit_pose(self.rig, pose))

    @property
    def joints(self) -> np.ndarray:
        """Joints of the preview (a stroke being drawn) or of the committed pose."""
        if self.preview_pose is not None:
            if self._preview_for is not self.preview_pose:
                self._preview_joints = self.joints_for(self.preview_pose)
                self._preview_for = self.preview_pose
            return self._preview_joints
        if self._solved_for is not self.pose:
            self._joints = self.joints_for(self.pose)
            self._solved_for = self.pose
        return self._joints

    @property
    def shown_pose(self) -> Pose:
        return self.preview_pose if self.preview_pose is not None else self.pose

    # --- edits ----------------------------------------------------------------------------
    def preview(self, pose: Pose | None) -> None:
        self.preview_pose = pose

    def _apply(self, kind: str, pose: Pose, region: str | None) -> None:
        self.preview_pose = None
        self.history = self.history.apply(kind, pose, region)
        self.preset_tap = None  # any edit makes it the child's own pose

    def set_curve(self, region: str, curve, source: str = "canvas", samples: int = 0) -> None:
        """A new stroke's curve for ``region`` (replaces its old curve, Fig. 3.18)."""
        replaced = region in self.pose.curves
        self._apply("curve_set", self.pose.with_curve(region, curve), region)
        self.log.record("stroke", region=region, source=source, samples=samples)
        self.log.record(
            "curve_created",
            region=region,
            curve_kind=curve.kind,
            replaced=replaced,
            points=curve.points,
        )

    def canvas_points(self, region: str) -> np.ndarray:
        """The region's edit points on its 2D canvas (mesh and billboard curves projected)."""
        return self.canvas_curve(region).points

    def canvas_curve(self, region: str):
        curve = self.pose.curves[region]
        if curve.kind == "canvas":
            return curve
        return as_kind(self.rig, region, curve, "canvas", self.pose)

    def move_point(self, region: str, index: int, point) -> None:
        """Move one edit point on the canvas (a mesh/billboard curve becomes a canvas curve)."""
        self._apply("point_moved", self.moved_point_pose(region, index, point), region)
        self.log.record("curve_modified", region=region, index=index, point=np.asarray(point))

    def moved_point_pose(self, region: str, index: int, point) -> Pose:
        return self.pose.with_curve(region, self.canvas_curve(region).moved(index, point))

    def erase(self, region: str) -> bool:
        if region not in self.pose.curves:
            return False
        self._apply("curve_deleted", self.pose.without_curve(region), region)
        self.log.record("curve_deleted", region=region)
        return True

    def d_pose(self, region: str, factor: float) -> Pose:
        return self.pose.with_d(region, float(np.clip(factor, *D_RANGE)))

    def set_d(self, region: str, factor: float) -> None:
        before = self.pose.d_factor(region)
        pose = self.d_pose(region, factor)
        if abs(pose.d_factor(region) - before) < 1e-9:
            self.preview_pose = None
            return
        self._apply("d_changed", pose, region)
        self.log.record("d_changed", region=region, before=before, d=pose.d_factor(region))
        # the exaggeration slider modifies the region's curve: it counts as a modification
        self.log.record("curve_modified", region=region, via="d")

    def load_preset(self, name: str, pose: Pose) -> None:
        self._apply("preset", fit_pose(self.rig, pose).named(name), None)
        self.preset_tap = name
        self.log.record("preset_used", preset=name)

    def load_pose(self, pose: Pose, source: str = "timeline") -> None:
        self._apply("preset", fit_pose(self.rig, pose), None)
        self.log.record("pose_loaded", source=source)

    def reset(self) -> None:
        if not self.pose.curves and not self.pose.d:
            return
        self._apply("reset", Pose(), None)
        self.log.record("pose_reset")
        self.pose_started = self.now()

    def undo(self) -> bool:
        if not self.history.can_undo:
            return False
        self.preview_pose = None
        self.preset_tap = None
        self.history = self.history.undo()
        self.log.record("undo")
        return True

    def redo(self) -> bool:
        if not self.history.can_redo:
            return False
        self.preview_pose = None
        self.preset_tap = None
        self.history = self.history.redo()
        self.log.record("redo")
        return True

    def set_character(self, character) -> None:
        """Switch character; the pose carries over (retargeting, thesis §3.6.4)."""
        old = self.character.id
        self.character = character
        self._solved_for = None
        self._preview_for = None
        self.preview_pose = None
        try:
            check_pose(self.rig, self.pose)
        except LayoutMismatch:
            self.history = History(fit_pose(self.rig, self.pose))
        self.log.record("character_changed", before=old, character=character.id)

    def pose_saved(self, index: int) -> None:
        self.log.record(
            "pose_saved",
            index=index,
            regions=sorted(self.pose.curves),
            seconds=round(self.now() - self.pose_started, 2),
        )
        self.pose_started = self.now()
