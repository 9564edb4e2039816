"""The interaction log in the database: the same ``EventLog`` protocol as game/eventlog.py
(``record(kind, **fields)``, ``close()``), with each event tied to the current child, session
and attempt so the progress report can count the effort measures per pose.

Every event is committed when recorded (``batch=1``), like the JSON-lines log flushes every
line; a larger ``batch`` trades at most that many events for fewer commits. A failing database
never stops the game: the events are kept in memory (up to ``max_pending``) and written at the
next successful call; a warning is logged once.
"""

from __future__ import annotations

import logging
import sqlite3
from collections.abc import Callable
from typing import Any

from game.eventlog import _plain
from game.storage.errors import StorageError
from game.storage.store import Storage

log = logging.getLogger(__name__)

# Scenes where a tap's position would give away what was typed (a name on the on-screen
# keyboard, a PIN): their taps are stored without coordinates.
REDACTED_SCENES = frozenset({"pin_pad", "therapist_pin", "therapist_name"})
# Taps of the grown-ups (PIN pad, therapist area) never count as the child's effort.
GROWN_UP_SCENE_PREFIXES = ("pin_pad", "therapist", "grownups")


def _driver_errors() -> tuple[type[BaseException], ...]:
    errors: tuple[type[BaseException], ...] = (StorageError, sqlite3.Error, OSError)
    try:
        import psycopg

        errors += (psycopg.Error,)
    except ImportError:  # pragma: no cover - psycopg is a declared dependency
        pass
    return errors


def _integrity_errors() -> tuple[type[BaseException], ...]:
    errors: tuple[type[BaseException], ...] = (sqlite3.IntegrityError,)
    try:
        import psycopg

        errors += (psycopg.IntegrityError,)
    except ImportError:  # pragma: no cover
        pass
    return errors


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
    ) -> None:
        self.storage = storage
        self.clock = clock
        self.child_id = child_id
        self.session_id = session_id
        self.attempt_id = attempt_id
        self.batch = max(1, int(batch))
        self.max_pending = max_pending
        self._pending: list[dict[str, Any]] = []
        self._warned = False
        self._errors = _driver_errors()
        self._integrity = _integrity_errors()
        self.dropped = 0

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
            self.dropped += drop
        if len(self._pending) >= self.batch:
            self.flush()

    def flush(self) -> bool:
        """Write the pending events; False (and they stay pending) when the database fails."""
        if not self._pending:
            return True
        try:
            self.storage.log_events(self._pending)
        except self._integrity as exc:
            # The child, session or attempt is gone (deleted meanwhile): these events belong
            # to nobody any more; drop them rather than block every later write.
            log.warning("interaction log: %d event(s) dropped: %s", len(self._pending), exc)
            self.dropped += len(self._pending)
            self._pending.clear()
            return False
        except self._errors as exc:
            if not self._warned:
                log.warning("interaction log: database write failed, keeping events: %s", exc)
                self._warned = True
            return False
        self._pending.clear()
        self._warned = False
        return True

    @property
    def pending(self) -> int:
        return len(self._pending)

    def close(self) -> None:
        self.flush()
