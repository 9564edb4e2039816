"""The two database backends behind :class:`game.storage.Storage`: SQLite (default) and
PostgreSQL (``BUILDAFACE_DB_URL``). Both take SQL written with ``?`` placeholders and return
rows as tuples; ``transaction()`` groups statements into one atomic commit.

SQLite: WAL journal, ``synchronous=FULL`` (a commit survives a power cut, not only a killed
process), foreign keys on, ``secure_delete`` on (deleted rows are overwritten with zeros, so a
deleted child does not linger in free pages). A file that is not ours is detected before
anything is written to it (:func:`inspect_sqlite_file`).
"""

from __future__ import annotations

import contextlib
import logging
import os
import sqlite3
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from game.storage.errors import (
    DatabaseCorrupt,
    ForeignDatabase,
    StorageError,
    StorageUnavailable,
)
from game.storage.migrations import APPLICATION, SQLITE_APPLICATION_ID

log = logging.getLogger(__name__)

SQLITE_HEADER = b"SQLite format 3\x00"


class Backend:
    dialect: str = ""
    description: str = ""

    def execute(self, sql: str, params: Sequence[Any] = ()) -> list[tuple]:
        raise NotImplementedError

    def executemany(self, sql: str, rows: Sequence[Sequence[Any]]) -> None:
        raise NotImplementedError

    def transaction(self) -> contextlib.AbstractContextManager[None]:
        raise NotImplementedError

    def tables(self) -> set[str]:
        raise NotImplementedError

    def lock_for_migration(self) -> None:
        """Inside a transaction: keep other processes from migrating at the same time."""

    # Liveness of an attempt in progress. SQLite serves one device: an attempt found in
    # progress at start belonged to a process that died. A shared server needs to know whether
    # the device that started it is still connected: it holds a lock while the attempt runs.
    def hold_attempt(self, attempt_id: int) -> None:
        """Mark ``attempt_id`` as being worked on by this connection."""

    def release_attempt(self, attempt_id: int) -> None:
        pass

    def attempt_is_orphaned(self, attempt_id: int) -> bool:
        """True when no live connection holds ``attempt_id`` (its writer died)."""
        return True

    def close(self) -> None:
        raise NotImplementedError


# --------------------------------------------------------------------------------------- SQLite


def inspect_sqlite_file(path: Path) -> None:
    """Raise :class:`DatabaseCorrupt` or :class:`ForeignDatabase` when ``path`` exists and is
    not a usable buildaface database. Opens read-only: never changes the file.

    Checked: a folder in the file's place, the SQLite header, ``PRAGMA quick_check`` (which
    reads the -wal too, so flipped bytes in a committed WAL frame are caught at start), a
    schema that cannot be decoded, another application's tables. A file holding only the
    empty schema of a first start cut short (no ``buildaface_meta`` row yet) is accepted."""
    path = Path(path).absolute()
    if path.is_dir():
        raise ForeignDatabase(path, "it is a folder, not a database file")
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        return
    except OSError as exc:
        raise DatabaseCorrupt(path, f"it cannot be read ({exc.strerror or exc})") from exc
    if size == 0:
        return
    try:
        with open(path, "rb") as fh:
            header = fh.read(len(SQLITE_HEADER))
    except OSError as exc:
        raise DatabaseCorrupt(path, f"it cannot be read ({exc.strerror or exc})") from exc
    if header != SQLITE_HEADER:
        raise ForeignDatabase(path, "the file is not an SQLite database")
    try:
        con = sqlite3.connect(f"{path.as_uri()}?mode=ro", uri=True, timeout=10)
    except sqlite3.Error as exc:
        raise DatabaseCorrupt(path, f"it cannot be opened ({exc})") from exc
    try:
        check = [str(r[0]) for r in con.execute("PRAGMA quick_check").fetchall()]
        if check != ["ok"]:
            raise DatabaseCorrupt(path, "integrity check failed: " + "; ".join(check[:3]))
        tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        tables = {t for t in tables if not t.startswith("sqlite_")}
        if not tables:
            return
        app_id = con.execute("PRAGMA application_id").fetchone()[0]
        if app_id not in (0, SQLITE_APPLICATION_ID):
            raise ForeignDatabase(path, "it belongs to another application")
        ours = {"buildaface_meta", "schema_migrations"}
        if not tables & ours:
            raise ForeignDatabase(path, f"it holds other tables ({', '.join(sorted(tables)[:4])})")
        if "buildaface_meta" not in tables:
            if tables <= ours | _FIRST_TABLES and app_id == SQLITE_APPLICATION_ID:
                return  # the very first setup was cut short: the migration starts again
            raise ForeignDatabase(path, f"it holds other tables ({', '.join(sorted(tables)[:4])})")
        row = con.execute("SELECT value FROM buildaface_meta WHERE key='application'").fetchone()
        if row is None or row[0] != APPLICATION:
            raise ForeignDatabase(path, "it belongs to another application")
    except (sqlite3.DatabaseError, UnicodeDecodeError) as exc:
        raise DatabaseCorrupt(path, f"it cannot be read ({exc})") from exc
    finally:
        con.close()


# The tables the first migration creates: a file with these and no meta row is a first setup
# that a kill cut short (SQLite's DDL is transactional, so in practice the file is empty).
_FIRST_TABLES = frozenset(
    {"settings", "therapists", "children", "sessions", "attempts", "events", "buildaface_meta"}
)


def _unavailable(path, exc: sqlite3.Error) -> StorageUnavailable:
    """A friendly StorageUnavailable for a failing SQLite call (full disk, held lock, I/O)."""
    text = str(exc)
    if "full" in text:
        why = "the disk is full"
    elif "locked" in text or "busy" in text:
        why = "another program holds the database's write lock"
    else:
        why = text
    err = StorageUnavailable(f"{path}: {why} ({text})")
    err.__cause__ = exc
    return err


class SqliteBackend(Backend):
    """``busy_timeout``: how long a write waits for another program's lock before giving up
    with StorageUnavailable (the game's own connection uses a short one: it runs on the game
    loop's thread; the writer thread's connection a long one)."""

    dialect = "sqlite"

    def __init__(self, path: Path, busy_timeout: float = 15.0) -> None:
        self.path = Path(path).absolute()
        self.description = str(self.path)
        self._lock = threading.RLock()
        self._depth = 0
        self.busy_timeout = float(busy_timeout)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._con = sqlite3.connect(
                self.path, isolation_level=None, check_same_thread=False, timeout=busy_timeout
            )
            self._con.execute("PRAGMA foreign_keys = ON")
            self._con.execute(f"PRAGMA busy_timeout = {int(busy_timeout * 1000)}")
            mode = self._con.execute("PRAGMA journal_mode = WAL").fetchone()[0]
            if mode.lower() != "wal":
                log.warning("%s: WAL journal unavailable (got %s)", self.path, mode)
            self._con.execute("PRAGMA synchronous = FULL")
            self._con.execute("PRAGMA secure_delete = ON")
            if self._con.execute("PRAGMA application_id").fetchone()[0] == 0:
                self._con.execute(f"PRAGMA application_id = {SQLITE_APPLICATION_ID}")
        except sqlite3.OperationalError as exc:
            raise _unavailable(self.path, exc) from exc
        except sqlite3.DatabaseError as exc:
            raise DatabaseCorrupt(self.path, f"it cannot be opened ({exc})") from exc
        except OSError as exc:
            raise StorageUnavailable(f"{self.path}: {exc.strerror or exc}") from exc

    def execute(self, sql: str, params: Sequence[Any] = ()) -> list[tuple]:
        with self._lock:
            try:
                return self._con.execute(sql, tuple(params)).fetchall()
            except sqlite3.IntegrityError:
                raise
            except sqlite3.DatabaseError as exc:
                raise _unavailable(self.path, exc) from exc

    def executemany(self, sql: str, rows: Sequence[Sequence[Any]]) -> None:
        with self._lock:
            try:
                self._con.executemany(sql, [tuple(r) for r in rows])
            except sqlite3.IntegrityError:
                raise
            except sqlite3.DatabaseError as exc:
                raise _unavailable(self.path, exc) from exc

    def _rollback(self) -> None:
        try:
            if self._con.in_transaction:
                self._con.execute("ROLLBACK")
        except sqlite3.Error as exc:  # the connection rolls back when it can
            log.warning("%s: rollback failed: %s", self.path, exc)

    @contextlib.contextmanager
    def transaction(self) -> Iterator[None]:
        with self._lock:
            if self._depth:
                self._depth += 1
                try:
                    yield
                finally:
                    self._depth -= 1
                return
            try:
                self._con.execute("BEGIN IMMEDIATE")
            except sqlite3.DatabaseError as exc:
                raise _unavailable(self.path, exc) from exc
            self._depth = 1
            try:
                yield
            except BaseException:
                self._depth = 0
                self._rollback()
                raise
            self._depth = 0
            try:
                self._con.execute("COMMIT")
            except sqlite3.DatabaseError as exc:  # full disk at commit: nothing was written
                self._rollback()
                raise _unavailable(self.path, exc) from exc

    def tables(self) -> set[str]:
        rows = self.execute("SELECT name FROM sqlite_master WHERE type='table'")
        return {r[0] for r in rows if not r[0].startswith("sqlite_")}

    def checkpoint(self) -> bool:
        """Fold the WAL into the main file and truncate it (after deleting a child). False
        when another connection's reader kept part of the log in use (try again later)."""
        with self._lock:
            try:
                busy = self._con.execute("PRAGMA wal_checkpoint(TRUNCATE)").fetchone()[0]
            except sqlite3.DatabaseError as exc:
                raise _unavailable(self.path, exc) from exc
            return not busy

    def companion(self, busy_timeout: float = 15.0) -> SqliteBackend:
        """A second connection to the same file (the writer thread's)."""
        return SqliteBackend(self.path, busy_timeout)

    def close(self) -> None:
        with self._lock:
            self._con.close()


WAL_MAGIC = 0x377F0682
WAL_CHECK_MAX_BYTES = 256 * 1024 * 1024  # larger logs are not checked (logged)


def _wal_checksum(data: bytes, s0: int, s1: int, big_endian: bool) -> tuple[int, int]:
    """SQLite's WAL checksum (https://www.sqlite.org/fileformat.html#checksum_algorithm)."""
    import numpy as np

    words = np.frombuffer(data, dtype=">u4" if big_endian else "<u4").tolist()
    m = 0xFFFFFFFF
    for i in range(0, len(words), 2):
        s0 = (s0 + words[i] + s1) & m
        s1 = (s1 + words[i + 1] + s0) & m
    return s0, s1


def wal_damage(path: Path) -> str | None:
    """Why the ``-wal`` beside ``path`` silently loses committed changes, or None.

    SQLite stops reading its write-ahead log at the first frame whose checksum fails and
    drops everything after it without a word. A bad frame followed (at or after it) by a
    commit frame of the same log generation means committed changes would vanish; a torn
    tail without a commit after it (a power cut mid-write) is normal and not reported."""
    wal = Path(path).with_name(Path(path).name + "-wal")
    try:
        size = wal.stat().st_size
    except OSError:
        return None
    if size <= 32:
        return None
    if size > WAL_CHECK_MAX_BYTES:
        log.info("%s: %d bytes, not checked", wal, size)
        return None
    data = wal.read_bytes()
    magic, _version, page_size = (int.from_bytes(data[i : i + 4], "big") for i in (0, 4, 8))
    if magic & 0xFFFFFFFE != WAL_MAGIC or page_size < 512 or page_size & (page_size - 1):
        return "its -wal file has a damaged header: every change in it would be dropped"
    big = bool(magic & 1)
    salts = data[16:24]
    s0, s1 = _wal_checksum(data[:24], 0, 0, big)
    if (s0, s1) != (int.from_bytes(data[24:28], "big"), int.from_bytes(data[28:32], "big")):
        return "its -wal file has a damaged header: every change in it would be dropped"
    frame = 24 + page_size
    bad = None
    n_frames = (len(data) - 32) // frame
    for i in range(n_frames):
        off = 32 + i * frame
        head = data[off : off + 24]
        if head[8:16] != salts:
            if bad is None:
                return None  # an older generation's leftovers: SQLite's normal end of log
            continue
        commit = int.from_bytes(head[4:8], "big")
        if bad is None:
            s0, s1 = _wal_checksum(head[:8] + data[off + 24 : off + frame], s0, s1, big)
            if (s0, s1) != (int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")):
                bad = i
        if bad is not None and commit:
            return (
                f"its -wal file is damaged at frame {bad + 1} of {n_frames}: committed "
                "changes after it would be silently dropped"
            )
    return None


def keep_wal_copy(path: Path, reason: str = "damaged-wal") -> Path:
    """Copy the ``-wal`` of ``path`` to ``<name>-wal.<reason>-<UTC time>`` (kept for a person;
    SQLite then opens what it can read)."""
    import shutil

    wal = Path(path).with_name(Path(path).name + "-wal")
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    target = wal.with_name(f"{wal.name}.{reason}-{stamp}")
    n = 1
    while target.exists():
        n += 1
        target = wal.with_name(f"{wal.name}.{reason}-{stamp}-{n}")
    shutil.copy2(wal, target)
    return target


def set_aside(path: Path, reason: str) -> Path:
    """Move ``path`` (and its -wal / -shm companions) to ``<name>.<reason>-<UTC time>``; the
    data is kept for a person to look at, never deleted. Returns the new path."""
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    target = path.with_name(f"{path.name}.{reason}-{stamp}")
    n = 1
    while target.exists():
        n += 1
        target = path.with_name(f"{path.name}.{reason}-{stamp}-{n}")
    for suffix in ("-wal", "-shm", "-journal"):
        companion = path.with_name(path.name + suffix)
        if companion.exists():
            os.replace(companion, target.with_name(target.name + suffix))
    os.replace(path, target)
    return target


# ----------------------------------------------------------------------------------- PostgreSQL


def _psycopg():
    try:
        import psycopg
    except ImportError as exc:  # pragma: no cover - psycopg is a declared dependency
        raise StorageError(
            "BUILDAFACE_DB_URL names a PostgreSQL database but psycopg is not installed: "
            "pip install 'psycopg[binary]'"
        ) from exc
    return psycopg


def redact_url(url: str) -> str:
    """``url`` without its password (for messages and logs)."""
    if "@" not in url or "://" not in url:
        return url
    scheme, rest = url.split("://", 1)
    creds, host = rest.rsplit("@", 1)
    user = creds.split(":", 1)[0]
    return f"{scheme}://{user}@{host}"


class PostgresBackend(Backend):
    dialect = "postgresql"

    def __init__(self, url: str, connect_timeout: float = 10.0, lock_timeout: float = 15.0) -> None:
        psycopg = _psycopg()
        self.url = url
        self.description = redact_url(url)
        self._lock = threading.RLock()
        self._psycopg = psycopg
        self._timeout = max(1, int(connect_timeout))
        self.lock_timeout = float(lock_timeout)
        self._con = None
        self._shut = False
        self._failed_at: float | None = None
        self._connect()
        self.schema = self.execute("SELECT current_schema()")[0][0]
        if self.schema is None:
            raise StorageError(
                f"{self.description}: no schema to create tables in (check search_path)"
            )

    RECONNECT_PAUSE_S = 5.0  # after a failed reconnect, fail at once for this long

    def _connect(self) -> None:
        try:
            self._con = self._psycopg.connect(
                self.url, autocommit=True, connect_timeout=self._timeout
            )
            # A lock held by another program makes a statement fail after lock_timeout
            # (StorageUnavailable) instead of waiting for ever.
            self._con.execute(f"SET lock_timeout = {int(self.lock_timeout * 1000)}")
        except self._psycopg.Error as exc:
            self._failed_at = time.monotonic()
            raise StorageUnavailable(
                f"cannot reach the database {self.description}: {str(exc).strip()}"
            ) from exc
        self._failed_at = None

    def companion(self, busy_timeout: float = 15.0) -> PostgresBackend:
        """A second connection to the same database (the writer thread's)."""
        return PostgresBackend(self.url, self._timeout, lock_timeout=busy_timeout)

    def _ensure(self) -> None:
        """Reconnect after the server or the network dropped the connection (the statement
        that met the broken connection failed with StorageUnavailable; this is the next one)."""
        if self._shut:
            raise StorageError(f"{self.description}: the storage was closed")
        if self._con is None or self._con.closed or self._con.broken:
            if (
                self._failed_at is not None
                and time.monotonic() - self._failed_at < self.RECONNECT_PAUSE_S
            ):
                raise StorageUnavailable(f"cannot reach the database {self.description}")
            log.warning("%s: connection lost, reconnecting", self.description)
            self._connect()

    @staticmethod
    def _sql(sql: str) -> str:
        return sql.replace("?", "%s")

    def execute(self, sql: str, params: Sequence[Any] = ()) -> list[tuple]:
        with self._lock:
            self._ensure()
            try:
                cur = self._con.execute(self._sql(sql), tuple(params))
            except self._psycopg.OperationalError as exc:
                raise StorageUnavailable(f"{self.description}: {str(exc).strip()}") from exc
            if cur.description is None:
                return []
            return [tuple(bytes(v) if isinstance(v, memoryview) else v for v in r) for r in cur]

    def executemany(self, sql: str, rows: Sequence[Sequence[Any]]) -> None:
        with self._lock:
            self._ensure()
            try:
                with self._con.cursor() as cur:
                    cur.executemany(self._sql(sql), [tuple(r) for r in rows])
            except self._psycopg.OperationalError as exc:
                raise StorageUnavailable(f"{self.description}: {str(exc).strip()}") from exc

    @contextlib.contextmanager
    def transaction(self) -> Iterator[None]:
        with self._lock:
            self._ensure()
            try:
                with self._con.transaction():
                    yield
            except self._psycopg.OperationalError as exc:
                raise StorageUnavailable(f"{self.description}: {str(exc).strip()}") from exc

    def tables(self) -> set[str]:
        rows = self.execute(
            "SELECT table_name FROM information_schema.tables WHERE table_schema = ?",
            (self.schema,),
        )
        return {r[0] for r in rows}

    def lock_for_migration(self) -> None:
        # One migrating process at a time per database (kiosks and laptops start together).
        self.execute("SELECT pg_advisory_xact_lock(?)", (0x42464143,))

    # Session-level advisory locks: released by the server when a client's connection ends,
    # however it ends (kill -9 included).
    _ATTEMPT_LOCK_CLASS = 0x4246

    def hold_attempt(self, attempt_id: int) -> None:
        self.execute("SELECT pg_advisory_lock(?, ?)", (self._ATTEMPT_LOCK_CLASS, int(attempt_id)))

    def release_attempt(self, attempt_id: int) -> None:
        self.execute("SELECT pg_advisory_unlock(?, ?)", (self._ATTEMPT_LOCK_CLASS, int(attempt_id)))

    def attempt_is_orphaned(self, attempt_id: int) -> bool:
        got = self.execute(
            "SELECT pg_try_advisory_lock(?, ?)", (self._ATTEMPT_LOCK_CLASS, int(attempt_id))
        )[0][0]
        if got:
            self.release_attempt(attempt_id)
        return bool(got)

    def check_ours(self) -> None:
        tables = self.tables()
        if tables and "buildaface_meta" not in tables:
            raise ForeignDatabase(
                self.description,
                f"schema '{self.schema}' already holds other tables "
                f"({', '.join(sorted(tables)[:4])}); point BUILDAFACE_DB_URL at an empty "
                "database or schema",
            )
        if tables:
            row = self.execute("SELECT value FROM buildaface_meta WHERE key='application'")
            if not row or row[0][0] != APPLICATION:
                raise ForeignDatabase(self.description, "it belongs to another application")

    def close(self) -> None:
        with self._lock:
            self._shut = True
            self._con.close()
