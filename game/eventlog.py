"""The interaction log (the thesis' effort measures: clicks, curves created / modified /
deleted, d changes, presets, poses saved, time to create a pose).

One small interface, :class:`EventLog`: ``record(kind, **fields)``. The timestamp comes from an
injected clock (or ``t=`` passed in), never read inside feature code. This module has the
JSON-lines implementation (one file per session day in the user data dir); the storage layer adds
a database-backed implementation of the same protocol.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

log = logging.getLogger(__name__)

# The kinds the game writes (documented in docs/game.md).
KINDS = (
    "session_start",
    "session_end",
    "scene",
    "tap",
    "stroke",
    "curve_created",
    "curve_modified",
    "curve_deleted",
    "d_changed",
    "preset_used",
    "pose_saved",
    "pose_loaded",
    "pose_reset",
    "undo",
    "redo",
    "character_changed",
    "timeline_reordered",
    "timeline_removed",
    "timeline_played",
    "timeline_saved",
    "timeline_opened",
    "timeline_exported",
    "kiosk_unlock",
    "kiosk_locked_attempt",
    "idle_reset",
    # the mimic and mirror modes (game/camera/attempts.py)
    "attempt_start",
    "attempt_score",
    "attempt_success",
    "attempt_end",
    "camera_state",
    "calibrated",
    "calibration_skipped",
    "photo_countdown",
    "photo_taken",
    "photo_chosen",
    # the therapist area
    "pin_changed",
)


@runtime_checkable
class EventLog(Protocol):
    def record(self, kind: str, **fields: Any) -> None: ...

    def close(self) -> None: ...


def _plain(value):
    if isinstance(value, np.ndarray):
        return np.round(value, 6).tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


class MemoryEventLog:
    """Keeps the events in ``self.events`` (tests, and the session summary)."""

    def __init__(self, clock: Callable[[], float] | None = None) -> None:
        self.clock = clock or (lambda: 0.0)
        self.events: list[dict[str, Any]] = []

    def record(self, kind: str, **fields: Any) -> None:
        t = fields.pop("t", None)
        self.events.append({"t": self.clock() if t is None else t, "kind": kind, **_plain(fields)})

    def kinds(self) -> list[str]:
        return [e["kind"] for e in self.events]

    def count(self, kind: str) -> int:
        return sum(1 for e in self.events if e["kind"] == kind)

    def close(self) -> None:
        pass


class JsonLinesEventLog:
    """Appends one JSON object per line to ``path`` (flushed at every event: nothing is lost
    when the kiosk is switched off). A write failure is logged once and never stops the game."""

    def __init__(self, path: Path, clock: Callable[[], float], session: str = "") -> None:
        self.path = Path(path)
        self.clock = clock
        self.session = session
        self._fh = None
        self._failed = False

    def _open(self):
        if self._fh is None and not self._failed:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self._fh = open(self.path, "a", encoding="utf-8")  # noqa: SIM115
            except OSError as exc:
                self._failed = True
                log.warning("interaction log disabled: cannot open %s (%s)", self.path, exc)
        return self._fh

    def record(self, kind: str, **fields: Any) -> None:
        t = fields.pop("t", None)
        entry = {"t": round(self.clock() if t is None else t, 4), "kind": kind}
        if self.session:
            entry["session"] = self.session
        entry.update(_plain(fields))
        fh = self._open()
        if fh is None:
            return
        try:
            fh.write(json.dumps(entry, separators=(",", ":")) + "\n")
            fh.flush()
        except OSError as exc:
            self._failed = True
            log.warning("interaction log write failed: %s", exc)

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def read_events(path: Path) -> list[dict[str, Any]]:
    """All events of a JSON-lines log; a torn last line (power cut) is skipped."""
    events = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        try:
            events.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return events
