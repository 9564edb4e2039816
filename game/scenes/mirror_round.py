"""One target at a time in Mirror (mirror.py): the pose the avatar shows, its
attempt log, the held match, and the score and hint of the latest analysed frame.

No drawing here: the scene lays out the widgets and draws; this decides what counts."""

from __future__ import annotations

import numpy as np

from game.camera.attempts import PRESET_EMOTION, AttemptLog
from game.camera.hints import choose_hint
from game.camera.match import HoldMatch
from game.scenes.face_editor import fit_pose


class MirrorRound:
    """``features`` (game.camera.match.avatar_features) turns the avatar's pose into the
    analyser's target; ``worker`` (game.camera.worker.AnalysisWorker) gets that target."""

    def __init__(self, app, character, features, worker, threshold: float, mode: str = "mirror"):
        self.app = app
        self.character = character
        self.features = features
        self.worker = worker
        self.mode = mode
        self.match = HoldMatch(threshold)
        self.name = ""
        self.joints = None  # the target's posed joints (the avatar shows them)
        self.target = None  # analysis Target of the pose on screen
        self.attempt: AttemptLog | None = None
        self.score = None
        self.hint = None  # game.camera.hints.Hint: the one change that matters most now

    @property
    def done(self) -> bool:
        """The target on screen was matched (its attempt has a time to success)."""
        return self.attempt is not None and self.attempt.time_to_success is not None

    def set_target(self, name: str, pose, started: bool) -> None:
        """Show ``pose`` as the target ``name``; the attempt starts now when ``started`` (the
        calm face is done), else when ``begin`` is called."""
        self.name = name
        if self.character is not None:
            from engine.solve import solve

            self.joints = solve(self.character.rig, fit_pose(self.character.rig, pose))
        self.target = None
        if self.features is not None and self.joints is not None:
            target = self.features.target_joints(self.joints, name)
            self.target = target
            self.worker.control(lambda a: a.set_target(target))
        self.end("abandoned")
        self.attempt = None
        if started:
            self.begin()
        self.match.reset()

    def begin(self) -> None:
        self.attempt = AttemptLog(self.app, self.mode, self.name, PRESET_EMOTION.get(self.name))
        self.attempt.begin(self.app.time)

    def end(self, status: str) -> None:
        if self.attempt is not None and not self.attempt.ended:
            self.attempt.end(self.app.time, status if not self.done else "done")

    def abandon(self) -> None:
        """The attempt ends unfinished and the next starts afresh (a new calm face)."""
        self.end("abandoned")
        self.attempt = None
        self.score = None
        self.match.reset()

    def observe(self, result) -> None:
        """A frame analysed after the calm face: its score and hint (none without a face)."""
        if result.gate.value != "ok" or result.score is None:
            self.score = None
            self.hint = None
            return
        self.score = result.score
        self.hint = self.choose_hint(result.score)
        if self.attempt is not None:
            self.attempt.score(self.app.time, result.score)

    def choose_hint(self, score):
        """The hint for ``score`` against the target on screen (game.camera.hints)."""
        from analysis.features import FEATURES, MIRROR

        if self.target is None:
            return None
        target = np.asarray(self.target.relative)[list(MIRROR)]  # the child's own sides
        return choose_hint(score.differences, dict(zip(FEATURES, target, strict=True)), mirror=True)

    def hold(self, dt: float, face_ok: bool) -> bool:
        """Advance the held match; True when it was reached just now (the success is logged)."""
        overall = None if self.score is None else self.score.overall
        reached = self.match.update(dt, overall, face_ok)
        if reached and not self.done and self.attempt is not None:
            self.attempt.score(self.app.time, self.score, force=True)
            self.attempt.success(self.app.time)
            self.attempt.end(self.app.time)
            return True
        return False
