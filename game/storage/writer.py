"""Writes of the child's play (events, attempts, scores, photos, the end of a session) go
through one ordered queue, so a database that is full, locked by another program or down
never crashes or freezes the game (issue 13):

- :class:`SyncWriter` runs each write at once on the caller's thread (tools, tests, the CLI);
- :class:`BackgroundWriter` runs them on a thread of its own with its own connection (the
  game): the game loop only appends to a list.

Either way a write that meets :class:`StorageUnavailable` stays at the head of the queue, in
memory, and is tried again later (the background writer retries with a growing pause, the sync
writer at the next write); later writes wait behind it so the order is kept. ``unavailable``
holds the reason while writes wait (the game shows a small grown-ups' sign). A write the
database refuses for good (its child was deleted meanwhile, a bad value) is dropped and logged.

An attempt's id is known only once its row is written: :class:`AttemptRef` stands for it, and
events and the attempt's result that refer to it are resolved when they are written.
"""

from __future__ import annotations

import logging
import sqlite3
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from game.storage.errors import StorageError, StorageUnavailable

log = logging.getLogger(__name__)

MAX_QUEUED = 200_000  # events kept in memory while the database is away (~100 MB at most)


@dataclass(eq=False)
class AttemptRef:
    """An attempt as the game knows it before (and after) its row is written."""

    mode: str
    emotion: str | None
    target_pose: str | None
    started_at: float
    id: int | None = None  # set by the writer once the row exists
    lost: bool = False  # the database refused it for good


def resolve(value: Any) -> Any:
    """An id for a row: AttemptRef -> its id (None until written or when lost)."""
    return value.id if isinstance(value, AttemptRef) else value


MERGE_EVENTS = 2000  # consecutive event-only jobs are written in one transaction, up to this


def resolve_row(event: dict) -> dict:
    """An event with its AttemptRef (and other refs) replaced by ids."""
    return {**event, **{k: resolve(event.get(k)) for k in ("child_id", "session_id", "attempt_id")}}


def _refused_errors() -> tuple[type[BaseException], ...]:
    """Errors that mean "never": retrying cannot help (a deleted child, a bad value)."""
    errors: tuple[type[BaseException], ...] = (sqlite3.IntegrityError, ValueError, StorageError)
    try:
        import psycopg

        errors += (psycopg.IntegrityError, psycopg.DataError, psycopg.ProgrammingError)
    except ImportError:  # pragma: no cover - psycopg is a declared dependency
        pass
    return errors


@dataclass
class Job:
    run: Callable[[Any], Any]
    what: str
    events: int = 0  # how many interaction events it carries
    rows: list | None = None  # an event-only job: its events (merged with its neighbours)
    on_done: Callable[[Any], None] | None = None
    on_lost: Callable[[BaseException], None] | None = None
    result: Any = field(default=None)


class WriteQueue:
    """The ordered queue both writers share (see the module's docstring)."""

    def __init__(self, max_events: int = MAX_QUEUED) -> None:
        self._jobs: deque[Job] = deque()
        self._lock = threading.RLock()
        self.max_events = max_events
        self.unavailable = ""  # why writes are waiting ("" = all written)
        self.unavailable_since: float | None = None
        self.dropped_events = 0
        self.lost_jobs = 0
        self._refused = _refused_errors()

    # ------------------------------------------------------------------ the game's side

    def submit(self, job: Job) -> None:
        with self._lock:
            self._jobs.append(job)
            self._trim()
        self._wake()

    def _trim(self) -> None:
        """Past ``max_events`` queued events, the oldest event-only jobs go (counted)."""
        total = sum(j.events for j in self._jobs)
        while total > self.max_events:
            victim = next((j for j in self._jobs if j.events and j.on_done is None), None)
            if victim is None:
                return
            self._jobs.remove(victim)
            total -= victim.events
            self.dropped_events += victim.events

    @property
    def backlog(self) -> int:
        """Writes waiting (0: everything the game asked for is in the database)."""
        with self._lock:
            return len(self._jobs)

    @property
    def queued_events(self) -> int:
        with self._lock:
            return sum(j.events for j in self._jobs)

    def kick(self) -> None:
        """Try the waiting writes again now (the sync writer: here; the thread: wake it)."""
        self._wake()

    def _wake(self) -> None:
        pass

    # -------------------------------------------------------------- the writing side

    def run_pending(self, storage) -> bool:
        """Write the queued jobs in order on ``storage``; stop at the first one the database
        cannot take right now (kept). True when the queue is empty."""
        while True:
            with self._lock:
                if not self._jobs:
                    if self.unavailable:
                        log.info("database back: every queued write is stored")
                    self.unavailable, self.unavailable_since = "", None
                    return True
                job = self._jobs[0]
                group = self._event_group()
            if len(group) > 1:  # neighbouring event batches: one transaction, one commit
                if self._write_group(storage, group):
                    continue
                return False
            try:
                job.result = job.run(storage)
            except StorageUnavailable as exc:
                with self._lock:
                    if not self.unavailable:
                        log.warning(
                            "database unavailable, keeping %d write(s) in memory: %s",
                            len(self._jobs),
                            exc,
                        )
                        self.unavailable_since = time.monotonic()
                    self.unavailable = str(exc) or "the database is unavailable"
                return False
            except self._refused as exc:
                log.warning("%s not stored (the database refused it): %s", job.what, exc)
                with self._lock:
                    self._pop(job)
                    self.lost_jobs += 1
                    self.dropped_events += job.events
                if job.on_lost is not None:
                    job.on_lost(exc)
                continue
            except Exception as exc:  # a bug in one write must not block every later one
                log.exception("%s not stored: %s", job.what, exc)
                with self._lock:
                    self._pop(job)
                    self.lost_jobs += 1
                    self.dropped_events += job.events
                if job.on_lost is not None:
                    job.on_lost(exc)
                continue
            with self._lock:
                self._pop(job)
            if job.on_done is not None:
                job.on_done(job.result)

    def _event_group(self) -> list[Job]:
        """The event-only jobs at the head of the queue (at most MERGE_EVENTS events)."""
        group, total = [], 0
        for j in self._jobs:
            if j.rows is None or j.on_done is not None or total + j.events > MERGE_EVENTS:
                break
            group.append(j)
            total += j.events
        return group

    def _write_group(self, storage, group: list[Job]) -> bool:
        """Write ``group`` in one call; True when done (or when the database refused it and
        the jobs were left to be written one by one). False: unavailable, all kept."""
        rows = [resolve_row(e) for j in group for e in j.rows]
        try:
            storage.log_events(rows)
        except StorageUnavailable as exc:
            with self._lock:
                if not self.unavailable:
                    log.warning(
                        "database unavailable, keeping %d write(s) in memory: %s",
                        len(self._jobs),
                        exc,
                    )
                    self.unavailable_since = time.monotonic()
                self.unavailable = str(exc) or "the database is unavailable"
            return False
        except self._refused:
            # one of them is refused (a deleted child): write them one by one instead
            self._split(group)
            return True
        with self._lock:
            for j in group:
                self._pop(j)
        return True

    def _split(self, group: list[Job]) -> None:
        for j in group:
            j.rows = None  # run alone next time (its own run() writes it)

    def _pop(self, job: Job) -> None:
        if self._jobs and self._jobs[0] is job:
            self._jobs.popleft()


class SyncWriter(WriteQueue):
    """Writes at once on the caller's thread; waiting writes are tried again at the next one
    (at most every ``retry_s`` seconds while the database is away)."""

    def __init__(self, storage, retry_s: float = 0.0, **kw) -> None:
        super().__init__(**kw)
        self.storage = storage
        self.retry_s = retry_s
        self._last_try = -1e9

    def _wake(self) -> None:
        now = time.monotonic()
        if self.unavailable and now - self._last_try < self.retry_s:
            return
        self._last_try = now
        self.run_pending(self.storage)

    def flush(self, timeout: float | None = None) -> bool:
        self._last_try = time.monotonic()
        return self.run_pending(self.storage)

    def close(self, timeout: float = 0.0) -> int:
        self.flush()
        return self.backlog


class BackgroundWriter(WriteQueue):
    """Writes on its own thread with its own connection (``open_companion()`` of the game's
    storage), so no write ever runs on the game loop's thread."""

    def __init__(
        self,
        open_storage: Callable[[], Any],
        retry_s: tuple[float, float] = (0.25, 5.0),
        **kw,
    ) -> None:
        super().__init__(**kw)
        self._open = open_storage
        self._storage = None
        self.retry_s = retry_s
        self._event = threading.Event()
        self._stop = False
        self._idle = threading.Event()
        self._idle.set()
        self._thread = threading.Thread(target=self._loop, name="buildaface-writer", daemon=True)
        self._thread.start()

    def _wake(self) -> None:
        self._idle.clear()
        self._event.set()

    def _loop(self) -> None:
        pause = self.retry_s[0]
        while True:
            self._event.wait(timeout=pause if self.backlog else None)
            self._event.clear()
            done = self._write_once()
            if done:
                self._idle.set()
                pause = self.retry_s[0]
                if self._stop:
                    break
            else:
                if self._stop and self._deadline is not None and time.monotonic() > self._deadline:
                    break
                pause = min(pause * 2, self.retry_s[1])
        self._close_storage()

    _deadline: float | None = None

    def _write_once(self) -> bool:
        if self._storage is None:
            try:
                self._storage = self._open()
            except StorageError as exc:
                with self._lock:
                    if not self.unavailable:
                        log.warning("writer cannot open the database: %s", exc)
                        self.unavailable_since = time.monotonic()
                    self.unavailable = str(exc)
                return not self.backlog
        try:
            return self.run_pending(self._storage)
        except Exception as exc:  # the writer thread must never die: keep the writes
            log.exception("writer: unexpected failure, retrying: %s", exc)
            self.unavailable = str(exc)
            return False

    def _close_storage(self) -> None:
        if self._storage is not None:
            try:
                self._storage.close()
            except Exception as exc:  # closing at exit must not raise
                log.warning("writer: closing its connection: %s", exc)
            self._storage = None

    def flush(self, timeout: float | None = 10.0) -> bool:
        """Wait (up to ``timeout`` s) until every queued write is stored; True when so."""
        self._wake()
        return self._idle.wait(timeout) and not self.backlog

    def close(self, timeout: float = 5.0) -> int:
        """Write what can be written within ``timeout`` s, stop; returns the writes lost."""
        self._deadline = time.monotonic() + timeout
        self._stop = True
        self._event.set()
        self._thread.join(timeout + 1.0)
        left = self.backlog
        if left:
            log.warning("%d write(s) could not be stored before closing", left)
        return left
