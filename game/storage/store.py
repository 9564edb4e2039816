"""The one storage interface of the game: :class:`Storage` over a :class:`Backend`.

Every method is a complete unit: it commits before returning, so a process killed between
two calls loses nothing already returned. An attempt is written in two steps (``start_attempt``
marks it in progress, ``finish_attempt`` writes its result and all its scores in one
transaction), so a crash loses at most the attempt in progress; the next :func:`open_storage`
marks such an attempt ``interrupted``.
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from game.storage.backend import (
    Backend,
    PostgresBackend,
    SqliteBackend,
    inspect_sqlite_file,
    keep_wal_copy,
    set_aside,
    wal_damage,
)
from game.storage.errors import (
    DatabaseCorrupt,
    DatabaseTooNew,
    ForeignDatabase,
    NotFound,
    PhotoNotAllowed,
    StorageUnavailable,
)
from game.storage.migrations import LATEST, MIGRATIONS
from game.storage.models import (
    EFFORT_KINDS,
    EMOTIONS,
    LANGUAGES,
    MODES,
    Attempt,
    Child,
    ChildFootprint,
    ChildSettings,
    Event,
    PhotoInfo,
    SavedItem,
    ScoreSample,
    Session,
    SessionConfig,
    SetAside,
    Therapist,
)

log = logging.getLogger(__name__)

ENV_DB_URL = "BUILDAFACE_DB_URL"
DB_FILENAME = "buildaface.db"


def _dumps(value: Any) -> str:
    return json.dumps(value, separators=(",", ":"), ensure_ascii=False, sort_keys=True, default=str)


def _loads(text: str | None) -> Any:
    return json.loads(text) if text else {}


def _now(t: float | None) -> float:
    return time.time() if t is None else float(t)


def _name(text: str, what: str = "name") -> str:
    text = " ".join(str(text).split())
    if not text:
        raise ValueError(f"a {what} cannot be empty")
    if len(text) > 80:
        raise ValueError(f"a {what} has at most 80 characters")
    return text


_CHILD_COLS = "id, display_name, avatar, language, settings_json, archived, created_at"
_SESSION_COLS = "id, child_id, started_at, ended_at, config_json, therapist_id, device"
_ATTEMPT_COLS = (
    "id, session_id, child_id, mode, emotion, target_pose, started_at, ended_at, status, "
    "success, time_to_success, best_score, curves_created, curves_modified, curves_deleted, clicks"
)


def _child(row: tuple) -> Child:
    return Child(
        id=int(row[0]),
        display_name=row[1],
        avatar=row[2],
        language=row[3],
        settings=ChildSettings.from_dict(_loads(row[4])),
        archived=bool(row[5]),
        created_at=float(row[6]),
    )


def _session(row: tuple) -> Session:
    return Session(
        id=int(row[0]),
        child_id=int(row[1]),
        started_at=float(row[2]),
        ended_at=None if row[3] is None else float(row[3]),
        config=SessionConfig.from_dict(_loads(row[4])),
        therapist_id=None if row[5] is None else int(row[5]),
        device=row[6],
    )


def _attempt(row: tuple) -> Attempt:
    return Attempt(
        id=int(row[0]),
        session_id=int(row[1]),
        child_id=int(row[2]),
        mode=row[3],
        emotion=row[4],
        target_pose=row[5],
        started_at=float(row[6]),
        ended_at=None if row[7] is None else float(row[7]),
        status=row[8],
        success=bool(row[9]),
        time_to_success=None if row[10] is None else float(row[10]),
        best_score=None if row[11] is None else float(row[11]),
        curves_created=int(row[12]),
        curves_modified=int(row[13]),
        curves_deleted=int(row[14]),
        clicks=int(row[15]),
    )


class Storage:
    """Profiles, sessions, attempts, events, saved poses and timelines, photos, settings.

    Create it with :func:`open_storage`. ``set_aside`` is not None when a damaged or foreign
    database file was moved out of the way at start (show ``set_aside.detail`` to the user)."""

    def __init__(
        self, backend: Backend, set_aside: SetAside | None = None, *, prepare: bool = True
    ) -> None:
        self.backend = backend
        self.set_aside = set_aside
        self.interrupted_attempts = 0
        if prepare:  # a companion connection skips these: the first one did them
            self._migrate()
            self._recover()

    def companion(self, busy_timeout: float = 15.0) -> Storage:
        """A second connection to the same database, already migrated (no recovery pass: it
        would mark this process's own attempts interrupted). The writer thread uses one."""
        return Storage(self.backend.companion(busy_timeout), prepare=False)

    # ------------------------------------------------------------------------- lifecycle

    @property
    def dialect(self) -> str:
        return self.backend.dialect

    def close(self) -> None:
        self.backend.close()

    def __enter__(self) -> Storage:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def schema_version(self) -> int:
        if "schema_migrations" not in self.backend.tables():
            return 0
        row = self.backend.execute("SELECT MAX(version) FROM schema_migrations")
        return int(row[0][0] or 0)

    def _migrate(self, target: int = LATEST) -> None:
        b = self.backend
        current = self.schema_version()
        if current > LATEST:
            raise DatabaseTooNew(
                f"{b.description}: the database was written by a newer buildaface (schema "
                f"{current}, this version knows up to {LATEST}); update the game. The database "
                "was not changed."
            )
        if current >= target:
            return
        with b.transaction():
            b.lock_for_migration()
            if "schema_migrations" not in b.tables():
                b.execute(
                    "CREATE TABLE schema_migrations (version INTEGER PRIMARY KEY, "
                    "description TEXT NOT NULL, applied_at TEXT NOT NULL)"
                )
            current = self.schema_version()  # another process may have migrated meanwhile
            for m in MIGRATIONS:
                if current < m.version <= target:
                    log.info(
                        "%s: migrating to schema %d (%s)", b.description, m.version, m.description
                    )
                    for statement in m.sql(b.dialect):
                        b.execute(statement)
                    b.execute(
                        "INSERT INTO schema_migrations (version, description, applied_at) "
                        "VALUES (?, ?, ?)",
                        (
                            m.version,
                            m.description,
                            time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                        ),
                    )

    def _recover(self) -> None:
        """Mark attempts whose writer died as ``interrupted`` (on a shared server, only those
        whose device is no longer connected: another kiosk may be mid-attempt)."""
        b = self.backend
        rows = b.execute("SELECT id FROM attempts WHERE status = 'in_progress'")
        orphans = [int(r[0]) for r in rows if b.attempt_is_orphaned(int(r[0]))]
        for aid in orphans:
            b.execute(
                "UPDATE attempts SET status = 'interrupted' WHERE id = ? AND status = 'in_progress'",
                (aid,),
            )
        self.interrupted_attempts = len(orphans)
        if isinstance(b, SqliteBackend):
            b.checkpoint()  # what an earlier delete left in the -wal goes now
        if orphans:
            log.warning(
                "%d attempt(s) were cut short by a crash; kept as interrupted", len(orphans)
            )

    # -------------------------------------------------------------------------- settings

    def get_setting(self, key: str, default: Any = None) -> Any:
        row = self.backend.execute("SELECT value FROM settings WHERE key = ?", (key,))
        return json.loads(row[0][0]) if row else default

    def set_setting(self, key: str, value: Any) -> None:
        b = self.backend
        with b.transaction():
            b.execute("DELETE FROM settings WHERE key = ?", (key,))
            b.execute("INSERT INTO settings (key, value) VALUES (?, ?)", (key, _dumps(value)))

    # PIN of the therapist area: a salted hash (game.security), never the digits. The game
    # keeps the same record in settings.json (game/scenes/pin_pad.py) so the PIN pad works
    # without the database.

    def pin_record(self) -> str | None:
        """The stored PIN record, None when none was set (or the stored value is not one)."""
        from game.security import is_pin_record

        stored = self.get_setting("pin_hash")
        if stored is None:
            return None
        if not (isinstance(stored, str) and is_pin_record(stored)):
            log.warning("%s: the stored PIN record is damaged; ignored", self.backend.description)
            return None
        return stored

    def has_pin(self) -> bool:
        return self.pin_record() is not None

    def set_pin_record(self, record: str) -> None:
        from game.security import is_pin_record

        if not is_pin_record(record):
            raise ValueError("a PIN record is a salted hash (game.security.hash_pin)")
        self.set_setting("pin_hash", record)

    def set_pin(self, pin: str) -> None:
        from game.security import hash_pin

        self.set_pin_record(hash_pin(pin))

    def check_pin(self, pin: str) -> bool:
        from game.security import verify_pin

        stored = self.pin_record()
        return stored is not None and verify_pin(pin, stored)

    # ------------------------------------------------------------------------ therapists

    def add_therapist(self, name: str, now: float | None = None) -> Therapist:
        name, t = _name(name), _now(now)
        row = self.backend.execute(
            "INSERT INTO therapists (name, created_at) VALUES (?, ?) RETURNING id", (name, t)
        )
        return Therapist(int(row[0][0]), name, t)

    def therapists(self) -> list[Therapist]:
        rows = self.backend.execute("SELECT id, name, created_at FROM therapists ORDER BY id")
        return [Therapist(int(r[0]), r[1], float(r[2])) for r in rows]

    # -------------------------------------------------------------------------- children

    def create_child(
        self,
        display_name: str,
        avatar: str = "",
        language: str | None = None,
        settings: ChildSettings | None = None,
        now: float | None = None,
    ) -> Child:
        name = _name(display_name, "display name")
        if language is not None and language not in LANGUAGES:
            raise ValueError(f"language must be one of {LANGUAGES}")
        settings = settings or ChildSettings()
        row = self.backend.execute(
            "INSERT INTO children (display_name, avatar, language, settings_json, archived, "
            "created_at) VALUES (?, ?, ?, ?, 0, ?) RETURNING id",
            (name, avatar, language, _dumps(settings.to_dict()), _now(now)),
        )
        return self.child(int(row[0][0]))

    def child(self, child_id: int) -> Child:
        rows = self.backend.execute(f"SELECT {_CHILD_COLS} FROM children WHERE id = ?", (child_id,))
        if not rows:
            raise NotFound(f"no child profile {child_id}")
        return _child(rows[0])

    def children(self, include_archived: bool = False) -> list[Child]:
        where = "" if include_archived else "WHERE archived = 0"
        rows = self.backend.execute(
            f"SELECT {_CHILD_COLS} FROM children {where} ORDER BY display_name, id"
        )
        return [_child(r) for r in rows]

    def _update_child(self, child_id: int, column: str, value: Any) -> Child:
        rows = self.backend.execute(
            f"UPDATE children SET {column} = ? WHERE id = ? RETURNING id", (value, child_id)
        )
        if not rows:
            raise NotFound(f"no child profile {child_id}")
        return self.child(child_id)

    def rename_child(self, child_id: int, display_name: str) -> Child:
        return self._update_child(child_id, "display_name", _name(display_name, "display name"))

    def archive_child(self, child_id: int, archived: bool = True) -> Child:
        return self._update_child(child_id, "archived", 1 if archived else 0)

    def set_child_avatar(self, child_id: int, avatar: str) -> Child:
        return self._update_child(child_id, "avatar", str(avatar))

    def set_child_language(self, child_id: int, language: str | None) -> Child:
        if language is not None and language not in LANGUAGES:
            raise ValueError(f"language must be one of {LANGUAGES}")
        return self._update_child(child_id, "language", language)

    def set_child_settings(self, child_id: int, settings: ChildSettings) -> Child:
        child = self._update_child(child_id, "settings_json", _dumps(settings.to_dict()))
        if not settings.photo_consent:
            # Consent withdrawn: the photos already kept go too.
            self.backend.execute("DELETE FROM photos WHERE child_id = ?", (child_id,))
        return child

    def child_footprint(self, child_id: int) -> ChildFootprint:
        """Counts of everything stored about a child (what :meth:`delete_child` removes)."""
        self.child(child_id)
        q = self.backend.execute

        def count(sql: str) -> int:
            return int(q(sql, (child_id,))[0][0])

        return ChildFootprint(
            sessions=count("SELECT COUNT(*) FROM sessions WHERE child_id = ?"),
            attempts=count("SELECT COUNT(*) FROM attempts WHERE child_id = ?"),
            scores=count(
                "SELECT COUNT(*) FROM scores s JOIN attempts a ON s.attempt_id = a.id "
                "WHERE a.child_id = ?"
            ),
            events=int(
                q(
                    "SELECT COUNT(*) FROM events e LEFT JOIN sessions s ON e.session_id = s.id "
                    "WHERE e.child_id = ? OR s.child_id = ?",
                    (child_id, child_id),
                )[0][0]
            ),
            poses=count("SELECT COUNT(*) FROM poses WHERE child_id = ?"),
            timelines=count("SELECT COUNT(*) FROM timelines WHERE child_id = ?"),
            photos=count("SELECT COUNT(*) FROM photos WHERE child_id = ?"),
        )

    wal_cleared = True  # False: another program's reader kept the deleted rows in the -wal

    @staticmethod
    def _checkpoint_until_clear(b: SqliteBackend, timeout: float = 3.0) -> bool:
        """Checkpoint (TRUNCATE) until the -wal is empty, so a deleted child's rows do not
        survive in it; another connection's open read keeps frames in use, so retry for up
        to ``timeout`` seconds, then say so (logged; ``wal_cleared`` False)."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                if b.checkpoint():
                    return True
            except StorageUnavailable as exc:
                log.warning("checkpoint after a delete: %s", exc)
            if time.monotonic() > deadline:
                log.warning(
                    "%s: another program is reading the database; the deleted rows stay in "
                    "the -wal file until it lets go (the next start clears them)",
                    b.description,
                )
                return False
            time.sleep(0.05)

    def delete_child(self, child_id: int) -> ChildFootprint:
        """Remove the child and everything of theirs (sessions, attempts, scores, events,
        poses, timelines, photos). Returns what was removed. SQLite's WAL is checkpointed so
        the deleted rows do not survive in the log either (secure_delete zeroes the pages)."""
        footprint = self.child_footprint(child_id)
        b = self.backend
        with b.transaction():
            b.execute(
                "DELETE FROM events WHERE child_id = ? OR session_id IN "
                "(SELECT id FROM sessions WHERE child_id = ?)",
                (child_id, child_id),
            )
            b.execute("DELETE FROM children WHERE id = ?", (child_id,))
        if isinstance(b, SqliteBackend):
            self.wal_cleared = self._checkpoint_until_clear(b)
        log.info("deleted child profile %d and %d stored items", child_id, footprint.total)
        return footprint

    # -------------------------------------------------------------------------- sessions

    def start_session(
        self,
        child_id: int,
        config: SessionConfig | None = None,
        now: float | None = None,
        therapist_id: int | None = None,
        device: str = "",
    ) -> Session:
        self.child(child_id)
        config = config or SessionConfig()
        row = self.backend.execute(
            "INSERT INTO sessions (child_id, therapist_id, started_at, config_json, device) "
            "VALUES (?, ?, ?, ?, ?) RETURNING id",
            (child_id, therapist_id, _now(now), _dumps(config.to_dict()), device),
        )
        return self.session(int(row[0][0]))

    def session(self, session_id: int) -> Session:
        rows = self.backend.execute(
            f"SELECT {_SESSION_COLS} FROM sessions WHERE id = ?", (session_id,)
        )
        if not rows:
            raise NotFound(f"no session {session_id}")
        return _session(rows[0])

    def end_session(self, session_id: int, now: float | None = None) -> Session:
        self.backend.execute(
            "UPDATE sessions SET ended_at = ? WHERE id = ? AND ended_at IS NULL",
            (_now(now), session_id),
        )
        return self.session(session_id)

    def sessions(self, child_id: int) -> list[Session]:
        rows = self.backend.execute(
            f"SELECT {_SESSION_COLS} FROM sessions WHERE child_id = ? ORDER BY started_at, id",
            (child_id,),
        )
        return [_session(r) for r in rows]

    # -------------------------------------------------------------------------- attempts

    def start_attempt(
        self,
        session_id: int,
        mode: str,
        emotion: str | None = None,
        target_pose: str | None = None,
        now: float | None = None,
    ) -> Attempt:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if emotion is not None and emotion not in EMOTIONS:
            raise ValueError(f"emotion must be one of {EMOTIONS}, got {emotion!r}")
        session = self.session(session_id)
        with self.backend.transaction():  # visible to others only once it is held
            row = self.backend.execute(
                "INSERT INTO attempts (session_id, child_id, mode, emotion, target_pose, "
                "started_at, status) VALUES (?, ?, ?, ?, ?, ?, 'in_progress') RETURNING id",
                (session_id, session.child_id, mode, emotion, target_pose, _now(now)),
            )
            attempt_id = int(row[0][0])
            self.backend.hold_attempt(attempt_id)
        return self.attempt(attempt_id)

    def attempt(self, attempt_id: int) -> Attempt:
        rows = self.backend.execute(
            f"SELECT {_ATTEMPT_COLS} FROM attempts WHERE id = ?", (attempt_id,)
        )
        if not rows:
            raise NotFound(f"no attempt {attempt_id}")
        return _attempt(rows[0])

    def finish_attempt(
        self,
        attempt_id: int,
        *,
        success: bool,
        now: float | None = None,
        scores: Sequence[ScoreSample] = (),
        time_to_success: float | None = None,
        status: str = "done",
        counts: dict[str, int] | None = None,
        emotion: str | None = None,
        target_pose: str | None = None,
    ) -> Attempt:
        """Write the attempt's result and its scores in one transaction. ``emotion`` /
        ``target_pose``, when given, replace what the attempt started with (Build-a-Face knows
        what a pose was built for only when it is saved).

        ``counts`` (curves_created / curves_modified / curves_deleted / clicks) default to the
        number of matching events logged for this attempt."""
        if status not in ("done", "abandoned", "interrupted"):  # interrupted: the game was stopped
            raise ValueError("an attempt finishes as 'done', 'abandoned' or 'interrupted'")
        b = self.backend
        attempt = self.attempt(attempt_id)
        ended = _now(now)
        if counts is None:
            counts = self.effort_counts(attempt_id)
        unknown = set(counts) - set(EFFORT_KINDS)
        if unknown:
            raise ValueError(f"unknown effort counts {sorted(unknown)}")
        best = max((s.overall for s in scores), default=None)
        if success and time_to_success is None:
            time_to_success = ended - attempt.started_at
        with b.transaction():
            b.execute("DELETE FROM scores WHERE attempt_id = ?", (attempt_id,))
            if scores:
                b.executemany(
                    "INSERT INTO scores (attempt_id, t, overall, brows, eyes, mouth) "
                    "VALUES (?, ?, ?, ?, ?, ?)",
                    [(attempt_id, s.t, s.overall, s.brows, s.eyes, s.mouth) for s in scores],
                )
            b.execute(
                "UPDATE attempts SET ended_at = ?, status = ?, success = ?, time_to_success = ?, "
                "best_score = ?, curves_created = ?, curves_modified = ?, curves_deleted = ?, "
                "clicks = ? WHERE id = ?",
                (
                    ended,
                    status,
                    1 if success else 0,
                    time_to_success if success else None,
                    best,
                    int(counts.get("curves_created", 0)),
                    int(counts.get("curves_modified", 0)),
                    int(counts.get("curves_deleted", 0)),
                    int(counts.get("clicks", 0)),
                    attempt_id,
                ),
            )
            if emotion is not None or target_pose is not None:
                b.execute(
                    "UPDATE attempts SET emotion = ?, target_pose = ? WHERE id = ?",
                    (
                        emotion if emotion is not None else attempt.emotion,
                        target_pose if target_pose is not None else attempt.target_pose,
                        attempt_id,
                    ),
                )
        self.backend.release_attempt(attempt_id)
        return self.attempt(attempt_id)

    def effort_counts(self, attempt_id: int) -> dict[str, int]:
        rows = self.backend.execute(
            "SELECT kind, COUNT(*) FROM events WHERE attempt_id = ? GROUP BY kind", (attempt_id,)
        )
        by_kind = {r[0]: int(r[1]) for r in rows}
        return {name: by_kind.get(kind, 0) for name, kind in EFFORT_KINDS.items()}

    def attempts(self, child_id: int | None = None, session_id: int | None = None) -> list[Attempt]:
        where, params = [], []
        if child_id is not None:
            where.append("child_id = ?")
            params.append(child_id)
        if session_id is not None:
            where.append("session_id = ?")
            params.append(session_id)
        clause = ("WHERE " + " AND ".join(where)) if where else ""
        rows = self.backend.execute(
            f"SELECT {_ATTEMPT_COLS} FROM attempts {clause} ORDER BY started_at, id", params
        )
        return [_attempt(r) for r in rows]

    def scores(self, attempt_id: int) -> list[ScoreSample]:
        rows = self.backend.execute(
            "SELECT t, overall, brows, eyes, mouth FROM scores WHERE attempt_id = ? ORDER BY t, id",
            (attempt_id,),
        )
        return [ScoreSample(*(None if v is None else float(v) for v in r)) for r in rows]

    # ---------------------------------------------------------------------------- events

    def log_events(self, events: Iterable[dict[str, Any]]) -> int:
        """Insert events (dicts with ``t``, ``kind`` and optional ``child_id``, ``session_id``,
        ``attempt_id``, ``data``) in one transaction. Returns how many."""
        rows = [
            (
                float(e["t"]),
                str(e["kind"]),
                _dumps(e.get("data") or {}),
                e.get("child_id"),
                e.get("session_id"),
                e.get("attempt_id"),
            )
            for e in events
        ]
        if rows:
            with self.backend.transaction():
                self.backend.executemany(
                    "INSERT INTO events (t, kind, data_json, child_id, session_id, attempt_id) "
                    "VALUES (?, ?, ?, ?, ?, ?)",
                    rows,
                )
        return len(rows)

    def events(
        self,
        *,
        child_id: int | None = None,
        session_id: int | None = None,
        attempt_id: int | None = None,
        kinds: Sequence[str] | None = None,
    ) -> list[Event]:
        where, params = [], []
        for col, value in (
            ("child_id", child_id),
            ("session_id", session_id),
            ("attempt_id", attempt_id),
        ):
            if value is not None:
                where.append(f"{col} = ?")
                params.append(value)
        if kinds:
            where.append("kind IN (" + ", ".join("?" for _ in kinds) + ")")
            params.extend(kinds)
        clause = ("WHERE " + " AND ".join(where)) if where else ""
        rows = self.backend.execute(
            "SELECT id, t, kind, data_json, child_id, session_id, attempt_id FROM events "
            f"{clause} ORDER BY t, id",
            params,
        )
        return [
            Event(
                int(r[0]),
                float(r[1]),
                r[2],
                _loads(r[3]),
                None if r[4] is None else int(r[4]),
                None if r[5] is None else int(r[5]),
                None if r[6] is None else int(r[6]),
            )
            for r in rows
        ]

    # ------------------------------------------------------------ saved poses, timelines

    def _save_item(self, table: str, child_id, name: str, data: dict, now) -> SavedItem:
        if not isinstance(data, dict) or "schema" not in data:
            raise ValueError('a saved document is a JSON object with a "schema" field')
        name, t = _name(name), _now(now)
        row = self.backend.execute(
            f"INSERT INTO {table} (child_id, name, data_json, created_at) VALUES (?, ?, ?, ?) "
            "RETURNING id",
            (child_id, name, _dumps(data), t),
        )
        return SavedItem(int(row[0][0]), child_id, name, data, t)

    def _items(self, table: str, child_id: int | None) -> list[SavedItem]:
        if child_id is None:
            rows = self.backend.execute(
                f"SELECT id, child_id, name, data_json, created_at FROM {table} "
                "WHERE child_id IS NULL ORDER BY created_at, id"
            )
        else:
            rows = self.backend.execute(
                f"SELECT id, child_id, name, data_json, created_at FROM {table} "
                "WHERE child_id = ? ORDER BY created_at, id",
                (child_id,),
            )
        return [
            SavedItem(
                int(r[0]), None if r[1] is None else int(r[1]), r[2], _loads(r[3]), float(r[4])
            )
            for r in rows
        ]

    def save_pose(self, child_id: int | None, name: str, data: dict, now=None) -> SavedItem:
        return self._save_item("poses", child_id, name, data, now)

    def poses(self, child_id: int | None) -> list[SavedItem]:
        return self._items("poses", child_id)

    def delete_pose(self, pose_id: int) -> None:
        self.backend.execute("DELETE FROM poses WHERE id = ?", (pose_id,))

    def save_timeline(self, child_id: int | None, name: str, data: dict, now=None) -> SavedItem:
        return self._save_item("timelines", child_id, name, data, now)

    def timelines(self, child_id: int | None) -> list[SavedItem]:
        return self._items("timelines", child_id)

    def delete_timeline(self, timeline_id: int) -> None:
        self.backend.execute("DELETE FROM timelines WHERE id = ?", (timeline_id,))

    # ---------------------------------------------------------------------------- photos

    def save_photo(self, child_id: int, png: bytes, note: str = "", now=None) -> PhotoInfo:
        """Keep a photo of the child, only when the child's settings allow it."""
        child = self.child(child_id)
        if not child.settings.photo_consent:
            raise PhotoNotAllowed(
                f"photos of {child.display_name} may not be saved (their settings do not allow it)"
            )
        if not png.startswith(b"\x89PNG\r\n\x1a\n"):
            raise ValueError("a photo is stored as PNG bytes")
        t = _now(now)
        row = self.backend.execute(
            "INSERT INTO photos (child_id, created_at, png, note) VALUES (?, ?, ?, ?) RETURNING id",
            (child_id, t, png, note),
        )
        return PhotoInfo(int(row[0][0]), child_id, t, len(png), note)

    def photos(self, child_id: int) -> list[PhotoInfo]:
        rows = self.backend.execute(
            "SELECT id, child_id, created_at, LENGTH(png), note FROM photos WHERE child_id = ? "
            "ORDER BY created_at, id",
            (child_id,),
        )
        return [PhotoInfo(int(r[0]), int(r[1]), float(r[2]), int(r[3]), r[4]) for r in rows]

    def photo_png(self, photo_id: int) -> bytes:
        rows = self.backend.execute("SELECT png FROM photos WHERE id = ?", (photo_id,))
        if not rows:
            raise NotFound(f"no photo {photo_id}")
        return bytes(rows[0][0])


# -------------------------------------------------------------------------------- opening


def default_db_path(data_dir: Path | None = None) -> Path:
    from game.settings import user_data_dir

    return Path(data_dir or user_data_dir()) / DB_FILENAME


def open_storage(
    url: str | None = None,
    *,
    data_dir: Path | None = None,
    target_version: int = LATEST,
    busy_timeout: float = 15.0,
) -> Storage:
    """Open (creating and migrating as needed) the game's database.

    ``url``: ``postgresql://...`` for a shared clinic database, ``sqlite:///path/file.db`` or a
    plain path; default ``$BUILDAFACE_DB_URL``, else ``buildaface.db`` in the user data dir.
    A damaged or foreign SQLite file is moved aside (``Storage.set_aside`` says where) and a
    fresh database is created; a foreign PostgreSQL schema is refused, untouched.
    ``target_version`` < latest exists for the migration tests. ``busy_timeout``: seconds a
    write waits for a lock another program holds before StorageUnavailable (the game's own
    connection, on the game loop's thread, uses a short one)."""
    url = url if url is not None else os.environ.get(ENV_DB_URL) or None
    if _is_postgres(url):
        backend = PostgresBackend(url, lock_timeout=busy_timeout)
        try:
            backend.check_ours()
            return _make(backend, None, target_version)
        except BaseException:
            backend.close()
            raise
    path = _sqlite_path(url, data_dir)
    moved: SetAside | None = None
    try:
        damage = None if path.is_dir() else wal_damage(path)
    except OSError as exc:
        damage = f"its -wal file cannot be read ({exc})"
    if damage:
        # Kept whole for a person (or a recovery tool); the database opens with what SQLite
        # can read, and the therapist area says what happened.
        copy = keep_wal_copy(path)
        detail = f"{path}: {damage}; a copy of the -wal was kept at {copy}"
        moved = SetAside(str(path) + "-wal", str(copy), "damaged-wal", detail)
        log.error("%s", detail)
    try:
        inspect_sqlite_file(path)
    except (DatabaseCorrupt, ForeignDatabase) as exc:
        reason = "corrupt" if isinstance(exc, DatabaseCorrupt) else "foreign"
        target = set_aside(path, reason)
        moved = SetAside(str(path), str(target), reason, str(exc))
        log.warning(
            "%s; it was moved to %s (nothing deleted) and a new database was started", exc, target
        )
    backend = SqliteBackend(path, busy_timeout)
    try:
        return _make(backend, moved, target_version)
    except BaseException:
        backend.close()
        raise


def _is_postgres(url: str | None) -> bool:
    return bool(url) and url.startswith(("postgresql://", "postgres://"))


def _sqlite_path(url: str | None, data_dir: Path | None) -> Path:
    if not url:
        return default_db_path(data_dir)
    return Path(url.removeprefix("sqlite:///") if url.startswith("sqlite:///") else url).absolute()


def raw_backend(url: str | None = None, *, data_dir: Path | None = None) -> Backend:
    """The bare connection behind :func:`open_storage`: no checks, no migrations (tools and
    tests that inspect a database as it is)."""
    url = url if url is not None else os.environ.get(ENV_DB_URL) or None
    if _is_postgres(url):
        return PostgresBackend(url)
    return SqliteBackend(_sqlite_path(url, data_dir))


def _make(backend: Backend, moved: SetAside | None, target_version: int) -> Storage:
    if target_version == LATEST:
        return Storage(backend, moved)
    # Tests of the migrations: stop at an earlier schema (no recovery pass, older tables).
    storage = Storage.__new__(Storage)
    storage.backend = backend
    storage.set_aside = moved
    storage.interrupted_attempts = 0
    storage._migrate(target_version)
    return storage
