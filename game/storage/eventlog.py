"""The interaction log in the database: the same ``EventLog`` protocol as game/eventlog.py
(``record(kind, **fields)``, ``close()``), with each event tied to the current child, session
and attempt so the progress report can count the effort measures per pose.

Every event is handed to the writer when recorded (``batch=1``), like the JSON-lines log
flushes every line; a larger ``batch`` trades at most that many events for fewer commits. The
writer (game/storage/writer.py) writes at once (SyncWriter, the default) or on its own thread
(BackgroundWriter, the game). A failing database never stops the game: the events wait in
memory (up to the writer's ``max_events``) and are written when the database is back; a
warning is logged once. Events of a child deleted meanwhile are dropped (counted).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from game.eventlog import _plain
from game.storage.store import Storage
from game.storage.writer import Job, SyncWriter, WriteQueue, resolve_row

log = logging.getLogger(__name__)

# Scenes where a tap's position would give away what was typed (a name on the on-screen
# keyboard, a PIN): their taps are stored without coordinates.
REDACTED_SCENES = frozenset({"pin_pad", "therapist_pin", "therapist_name"})
# Taps of the grown-ups (PIN pad, therapist area) never count as the child's effort.
GROWN_UP_SCENE_PREFIXES = ("pin_pad", "therapist", "grownups")


class StorageEventLog:
    """``EventLog`` writing into :class:`Storage` (the table ``events``)."""

    def __init__(
        self,
        storage: Storage,
        clock: Callable[[], float],
        *,
        child_id: int | None = None,
        session_id: int | None = None,
        attempt_id: int | None = None,
        batch: int = 1,
        max_pending: int = 10_000,
        writer: WriteQueue | None = None,
    ) -> None:
        self.storage = storage
        self.writer = writer if writer is not None else SyncWriter(storage)
        self.clock = clock
        self.child_id = child_id
        self.session_id = session_id
        self.attempt_id = attempt_id
        self.batch = max(1, int(batch))
        self.max_pending = max_pending
        self._pending: list[dict[str, Any]] = []
        self._warned = False
        self._dropped = 0

    def bind(self, **ids: int | None) -> None:
        """Set the current ``child_id`` / ``session_id`` / ``attempt_id`` (None clears)."""
        for key, value in ids.items():
            if key not in ("child_id", "session_id", "attempt_id"):
                raise TypeError(f"unknown binding {key!r}")
            setattr(self, key, value)

    def record(self, kind: str, **fields: Any) -> None:
        t = fields.pop("t", None)
        if kind == "tap" and fields.get("scene") in REDACTED_SCENES:
            fields = {k: v for k, v in fields.items() if k not in ("x", "y")}
        ids = {
            key: fields.pop(key, getattr(self, key))
            for key in ("child_id", "session_id", "attempt_id")
        }
        if str(fields.get("scene", "")).startswith(GROWN_UP_SCENE_PREFIXES):
            ids["attempt_id"] = None
        self._pending.append(
            {
                "t": self.clock() if t is None else float(t),
                "kind": kind,
                "data": _plain(fields),
                **ids,
            }
        )
        if len(self._pending) > self.max_pending:
            drop = len(self._pending) - self.max_pending
            del self._pending[:drop]
            self._dropped += drop
        if len(self._pending) >= self.batch:
            self.flush()

    def flush(self) -> bool:
        """Hand the pending events to the writer; False when they wait in memory (the
        database cannot take them right now: they are written when it is back)."""
        if self._pending:
            batch, self._pending = self._pending, []

            def write(storage) -> int:
                return storage.log_events([resolve_row(e) for e in batch])

            job = Job(write, f"{len(batch)} interaction event(s)", events=len(batch), rows=batch)
            self.writer.submit(job)
        elif self.writer.backlog:
            self.writer.kick()
        return not self.writer.backlog

    @property
    def pending(self) -> int:
        """Events not in the database yet (waiting here or in the writer's queue)."""
        return len(self._pending) + self.writer.queued_events

    @property
    def dropped(self) -> int:
        return self._dropped + self.writer.dropped_events

    def close(self) -> None:
        self.flush()
        self.writer.close()
