"""Attempts of the camera modes: each try at one target goes through ``app.event_log`` and,
when a therapist's session runs, into that session (docs/mimic_modes.md, "Attempts")."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

log = logging.getLogger(__name__)

AREA_KEYS = ("brows", "eyes", "mouth")

# preset pose names -> the storage layer's emotion names (game/storage/models.py EMOTIONS)
PRESET_EMOTION = {
    "joy": "happy",
    "sadness": "sad",
    "anger": "angry",
    "surprise": "surprised",
    "fear": "afraid",
    "disgust": "disgusted",
    "neutral": "neutral",
}
EMOTION_PRESET = {v: k for k, v in PRESET_EMOTION.items()}


def match_threshold(app, geometry: bool = False) -> float:
    """The therapist's difficulty in a session, else the fitted match (game.camera.match;
    ``geometry``: of the geometry alone, Mimic's meter)."""
    from game.camera.match import default_match

    runner = therapist_session(app)
    if runner is not None:
        try:
            return float(runner.config.difficulty)
        except (AttributeError, TypeError, ValueError):
            pass
    return default_match(geometry)


def therapist_session(app):
    runner = app.state.get("therapist_session")
    return None if runner is None or getattr(runner, "ended", False) else runner


@dataclass
class AttemptLog:
    """One try at one target: ``attempt_start``, ``attempt_score`` (at most every
    ``score_every`` seconds), ``attempt_success`` (once), ``attempt_end``, all through
    ``app.event_log``; mirrored into the therapist's running session when there is one.

    Times: ``now`` is the game time (seconds); ``elapsed`` in the events is since the start."""

    app: object
    mode: str  # "mimic" | "mirror"
    target: str  # a preset name, "timeline:N" or "photo:<what>"
    emotion: str | None = None
    score_every: float = 0.25
    started: float = 0.0
    scores: list = field(default_factory=list)  # [(elapsed, overall, brows, eyes, mouth)]
    best: float | None = None
    time_to_success: float | None = None
    ended: bool = False
    _last_logged: float = -1e9

    def begin(self, now: float) -> AttemptLog:
        self.started = now
        self.app.event_log.record(
            "attempt_start", mode=self.mode, target=self.target, emotion=self.emotion
        )
        runner = therapist_session(self.app)
        if runner is not None:
            try:
                runner.begin_attempt(self.mode, self.emotion, self.target)
            except Exception as exc:  # the database must never stop the game
                log.warning("attempt not started in the session: %s", exc)
        return self

    def score(self, now: float, score, force: bool = False) -> None:
        if self.ended or score is None:
            return
        elapsed = now - self.started
        self.best = score.overall if self.best is None else max(self.best, score.overall)
        if not force and elapsed - self._last_logged < self.score_every:
            return
        self._last_logged = elapsed
        a = score.areas
        row = (round(elapsed, 3), round(score.overall, 2), *(round(a[k], 2) for k in AREA_KEYS))
        self.scores.append(row)
        self.app.event_log.record(
            "attempt_score",
            mode=self.mode,
            target=self.target,
            elapsed=row[0],
            overall=row[1],
            brows=row[2],
            eyes=row[3],
            mouth=row[4],
        )
        runner = therapist_session(self.app)
        if runner is not None:
            try:
                runner.score(row[1], row[2], row[3], row[4])
            except Exception as exc:
                log.warning("score not kept in the session: %s", exc)

    def success(self, now: float) -> None:
        if self.ended or self.time_to_success is not None:
            return
        self.time_to_success = round(now - self.started, 3)
        self.app.event_log.record(
            "attempt_success",
            mode=self.mode,
            target=self.target,
            time_to_success=self.time_to_success,
        )

    def end(self, now: float, status: str = "done") -> None:
        if self.ended:
            return
        self.ended = True
        ok = self.time_to_success is not None
        self.app.event_log.record(
            "attempt_end",
            mode=self.mode,
            target=self.target,
            emotion=self.emotion,
            success=ok,
            time_to_success=self.time_to_success,
            best=None if self.best is None else round(self.best, 2),
            duration=round(now - self.started, 3),
            samples=len(self.scores),
            status=status,
        )
        runner = therapist_session(self.app)
        if runner is not None:
            try:
                runner.end_attempt(success=ok, status=status)
            except Exception as exc:
                log.warning("attempt not finished in the session: %s", exc)
