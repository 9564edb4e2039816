"""Undo and redo over pose edits, as plain immutable data the game keeps.

Every edit records the pose before and after, so undo/redo are exact and cheap (poses are a
few dozen numbers)."""

from __future__ import annotations

from dataclasses import dataclass

from engine.pose import Pose

EDIT_KINDS = ("curve_set", "point_moved", "curve_deleted", "d_changed", "preset", "reset")


@dataclass(frozen=True, eq=False)
class Edit:
    kind: str
    region: str | None
    before: Pose
    after: Pose

    def __post_init__(self) -> None:
        if self.kind not in EDIT_KINDS:
            raise ValueError(f"edit kind must be one of {EDIT_KINDS}, got {self.kind!r}")


@dataclass(frozen=True, eq=False)
class History:
    """The current pose with the edits that led to it (``done``) and those undone (``undone``).
    ``limit`` bounds memory: the oldest edits are dropped first."""

    pose: Pose = Pose()
    done: tuple[Edit, ...] = ()
    undone: tuple[Edit, ...] = ()
    limit: int = 200

    def apply(self, kind: str, after: Pose, region: str | None = None) -> History:
        """Record an edit that turns the current pose into ``after``; clears the redo list."""
        edit = Edit(kind, region, self.pose, after)
        done = (*self.done, edit)[-self.limit :]
        return History(after, done, (), self.limit)

    @property
    def can_undo(self) -> bool:
        return bool(self.done)

    @property
    def can_redo(self) -> bool:
        return bool(self.undone)

    def undo(self) -> History:
        if not self.done:
            return self
        edit = self.done[-1]
        return History(edit.before, self.done[:-1], (edit, *self.undone), self.limit)

    def redo(self) -> History:
        if not self.undone:
            return self
        edit = self.undone[0]
        return History(edit.after, (*self.done, edit), self.undone[1:], self.limit)
