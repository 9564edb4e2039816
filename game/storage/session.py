"""A running therapy session: what the game scenes call while a child plays.

The therapist area starts one (``app.state["therapist_session"]``); a game mode then calls
``begin_attempt`` when the child starts a pose, ``score`` for each score it computes, and
``end_attempt`` when the pose is done (or the child moves on). Attempts are durable per the
storage rules: a crash loses at most the attempt in progress. Every write goes through the
interaction log's writer (game/storage/writer.py): in the game, a thread of its own, so a full
disk, a held lock or a server that went away never stops or freezes the child's game.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

from game.storage.errors import PhotoNotAllowed
from game.storage.eventlog import StorageEventLog
from game.storage.models import Attempt, Child, PhotoInfo, ScoreSample, Session, SessionConfig
from game.storage.store import Storage
from game.storage.writer import AttemptRef, Job, SyncWriter, WriteQueue

log = logging.getLogger(__name__)


class SessionRunner:
    def __init__(
        self,
        storage: Storage,
        child: Child,
        session: Session,
        event_log: StorageEventLog | None,
        clock: Callable[[], float],
        writer: WriteQueue | None = None,
    ) -> None:
        self.storage = storage
        # One ordered queue with the interaction log's, so an attempt's events never reach
        # the database before the attempt.
        if writer is None:
            writer = getattr(event_log, "writer", None) or SyncWriter(storage)
        self.writer = writer
        self.child = child
        self.session = session
        self.event_log = event_log
        self.clock = clock
        self.attempt: AttemptRef | None = None
        self._scores: list[ScoreSample] = []
        self._matched_at: float | None = None
        self.ended = False
        if event_log is not None:
            event_log.bind(child_id=child.id, session_id=session.id, attempt_id=None)

    @classmethod
    def start(
        cls,
        storage: Storage,
        child: Child,
        config: SessionConfig,
        event_log: StorageEventLog | None,
        clock: Callable[[], float],
        device: str = "",
    ) -> SessionRunner:
        session = storage.start_session(child.id, config, now=clock(), device=device)
        runner = cls(storage, child, session, event_log, clock)
        if event_log is not None:
            event_log.record("session_start", child=child.id, config=config.to_dict())
        return runner

    @property
    def config(self) -> SessionConfig:
        return self.session.config

    @property
    def may_save_photos(self) -> bool:
        """Both the session and the child's own settings must allow saving photos."""
        return self.config.photos_allowed and self.child.settings.photo_consent

    def time_left(self) -> float:
        """Seconds left of the session's planned length (negative: over time)."""
        return self.session.started_at + self.config.length_min * 60.0 - self.clock()

    # ---------------------------------------------------------------------------- attempts

    def begin_attempt(
        self, mode: str, emotion: str | None = None, target_pose: str | None = None
    ) -> AttemptRef | Attempt | None:
        """Start an attempt. Its row is written through the writer (at once with the sync
        writer: the Attempt is returned; by the game's writer thread: an AttemptRef whose id
        is filled in when written). A database that cannot be written never stops the
        child: the attempt waits in memory and is written when the database is back."""
        if self.attempt is not None:
            self.end_attempt(status="abandoned")
        if self.event_log is not None:
            self.event_log.flush()
        ref = AttemptRef(mode, emotion, target_pose, self.clock())
        session_id = self.session.id

        def write(storage) -> Attempt:
            a = storage.start_attempt(session_id, mode, emotion, target_pose, now=ref.started_at)
            ref.id = a.id
            return a

        def lost(exc) -> None:
            ref.lost = True

        job = Job(write, f"attempt {mode}", on_lost=lost)
        self.writer.submit(job)
        self.attempt = ref
        self._scores = []
        self._matched_at = None
        if self.event_log is not None:
            self.event_log.bind(attempt_id=ref)
        return job.result if job.result is not None else ref

    def score(
        self,
        overall: float,
        brows: float | None = None,
        eyes: float | None = None,
        mouth: float | None = None,
    ) -> bool:
        """Record a score of the attempt in progress; True once it counts as a match (the
        session's difficulty). Scores are kept in memory until :meth:`end_attempt`."""
        if self.attempt is None:
            return False
        t = self.clock() - self.attempt.started_at
        self._scores.append(ScoreSample(round(t, 3), float(overall), brows, eyes, mouth))
        if self._matched_at is None and overall >= self.config.difficulty:
            self._matched_at = t
        return self._matched_at is not None

    def end_attempt(
        self,
        success: bool | None = None,
        status: str = "done",
        time_to_success: float | None = None,
        emotion: str | None = None,
        target_pose: str | None = None,
    ) -> Attempt | None:
        """Finish the attempt in progress. ``success`` defaults to "a score reached the
        difficulty" (build mode without scores: pass it explicitly). ``time_to_success``:
        the game's own measure when it has one (else the first recorded matching score's
        time, else the attempt's duration). Returns the stored Attempt when it was written
        at once (the sync writer), else None (the writer thread stores it)."""
        if self.attempt is None:
            return None
        if self.event_log is not None:
            self.event_log.flush()
        matched = self._matched_at is not None
        ok = matched if success is None else bool(success)
        tts = time_to_success if time_to_success is not None else self._matched_at
        tts = tts if ok else None
        ref, scores, ended = self.attempt, list(self._scores), self.clock()

        def write(storage) -> Attempt | None:
            if ref.id is None:  # its start was refused for good: nothing to finish
                return None
            return storage.finish_attempt(
                ref.id,
                success=ok,
                now=ended,
                scores=scores,
                time_to_success=tts,
                status=status,
                emotion=emotion,
                target_pose=target_pose,
            )

        job = Job(write, f"result of attempt {ref.mode}")
        self.writer.submit(job)
        self.attempt = None
        self._scores = []
        if self.event_log is not None:
            self.event_log.bind(attempt_id=None)
        return job.result

    def save_photo(self, png: bytes, note: str = "") -> PhotoInfo | None:
        """Keep a photo (only when the session and the child allow it); written through the
        writer like the rest (None when it is not stored yet)."""
        if not self.may_save_photos:
            raise PhotoNotAllowed("photos may not be saved in this session")
        child_id, now = self.child.id, self.clock()
        job = Job(lambda st: st.save_photo(child_id, png, note, now=now), "photo")
        self.writer.submit(job)
        return job.result

    @property
    def storage_problem(self) -> str:
        """Why writes are waiting in memory ("" when everything is stored)."""
        return self.writer.unavailable

    def end(self, attempt_status: str = "abandoned") -> Session:
        """End the session; an attempt in progress ends as ``attempt_status`` ("interrupted"
        when the game itself was stopped, e.g. a kiosk restarted), its scores kept."""
        if self.attempt is not None:
            self.end_attempt(status=attempt_status)
        if self.event_log is not None:
            self.event_log.record("session_end", child=self.child.id)
            self.event_log.flush()
            self.event_log.bind(child_id=None, session_id=None, attempt_id=None)
        self.ended = True
        session_id, now = self.session.id, self.clock()
        job = Job(lambda st: st.end_session(session_id, now=now), "end of the session")
        self.writer.submit(job)
        return job.result if job.result is not None else self.session
