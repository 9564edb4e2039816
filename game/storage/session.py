"""A running therapy session: what the game scenes call while a child plays.

The therapist area starts one (``app.state["therapist_session"]``); a game mode then calls
``begin_attempt`` when the child starts a pose, ``score`` for each score it computes, and
``end_attempt`` when the pose is done (or the child moves on). Attempts are durable per the
storage rules: a crash loses at most the attempt in progress.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

from game.storage.errors import PhotoNotAllowed, StorageError
from game.storage.eventlog import StorageEventLog
from game.storage.models import Attempt, Child, PhotoInfo, ScoreSample, Session, SessionConfig
from game.storage.store import Storage

log = logging.getLogger(__name__)


class SessionRunner:
    def __init__(
        self,
        storage: Storage,
        child: Child,
        session: Session,
        event_log: StorageEventLog | None,
        clock: Callable[[], float],
    ) -> None:
        self.storage = storage
        self.child = child
        self.session = session
        self.event_log = event_log
        self.clock = clock
        self.attempt: Attempt | None = None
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
    ) -> Attempt | None:
        """Start an attempt; None (and a warning) when the database cannot be written: the
        child plays on, that attempt is simply not recorded."""
        if self.attempt is not None:
            self.end_attempt(status="abandoned")
        if self.event_log is not None:
            self.event_log.flush()
        try:
            self.attempt = self.storage.start_attempt(
                self.session.id, mode, emotion, target_pose, now=self.clock()
            )
        except StorageError as exc:
            log.warning("attempt not recorded: %s", exc)
            self.attempt = None
            return None
        self._scores = []
        self._matched_at = None
        if self.event_log is not None:
            self.event_log.bind(attempt_id=self.attempt.id)
        return self.attempt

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
    ) -> Attempt | None:
        """Finish the attempt in progress. ``success`` defaults to "a score reached the
        difficulty" (build mode without scores: pass it explicitly). ``time_to_success``:
        the game's own measure when it has one (else the first recorded matching score's
        time, else the attempt's duration)."""
        if self.attempt is None:
            return None
        if self.event_log is not None:
            self.event_log.flush()
        matched = self._matched_at is not None
        ok = matched if success is None else bool(success)
        tts = time_to_success if time_to_success is not None else self._matched_at
        tts = tts if ok else None
        try:
            done = self.storage.finish_attempt(
                self.attempt.id,
                success=ok,
                now=self.clock(),
                scores=self._scores,
                time_to_success=tts,
                status=status,
            )
        except StorageError as exc:
            log.warning("attempt not saved: %s", exc)
            done = None
        self.attempt = None
        self._scores = []
        if self.event_log is not None:
            self.event_log.bind(attempt_id=None)
        return done

    def save_photo(self, png: bytes, note: str = "") -> PhotoInfo:
        if not self.may_save_photos:
            raise PhotoNotAllowed("photos may not be saved in this session")
        return self.storage.save_photo(self.child.id, png, note, now=self.clock())

    def end(self) -> Session:
        if self.attempt is not None:
            self.end_attempt(status="abandoned")
        if self.event_log is not None:
            self.event_log.record("session_end", child=self.child.id)
            self.event_log.flush()
            self.event_log.bind(child_id=None, session_id=None, attempt_id=None)
        self.ended = True
        try:
            return self.storage.end_session(self.session.id, now=self.clock())
        except StorageError as exc:
            log.warning("session end not recorded: %s", exc)
            return self.session
