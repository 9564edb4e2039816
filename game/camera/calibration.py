"""The "make a calm face" step before a camera mode scores anything (issue 11, item 5).

A visible step, not an automatic second: the avatar shows a calm face, the prompt stays on
screen for :data:`INTRO_S` before anything is collected, then a ring fills while the child
holds still (:data:`HOLD_STILL_S` of a still face; moving drains it). The median of the still
frames is judged against the fitted human neutral (:func:`judge_calm`): a face that is clearly
an expression (a smile, an open mouth, raised brows) is refused kindly and the ring starts
again; an accepted one becomes the neutral every later frame (or photo) is measured against.
A grown-up can skip it (the analysis layer's fitted prior neutral stays) or redo it.

The step never reads a clock: it is told each new FrameResult (:meth:`CalibrationStep.observe`)
and uses the frames' own times. It drives the analyzer through an
:class:`~game.camera.worker.AnalysisWorker` (``set_neutral``), so it works the same with the
analysis on its own thread or pumped in tests."""

from __future__ import annotations

import logging
from collections import deque
from dataclasses import dataclass

import numpy as np

from game.i18n import N_, _

log = logging.getLogger(__name__)

INTRO_S = 1.0  # the prompt is read before the ring starts filling
HOLD_STILL_S = 2.0  # seconds of a still, calm face that fill the ring
DRAIN_RATE = 1.5  # moving drains the ring this many times faster than it fills
STILL_WINDOW_S = 0.5  # stillness is judged over this much of the latest frames
STILL_LIMIT = 0.25  # the most a feature may move (in ranges) within the window: "still"
REFUSED_S = 2.5  # a refusal's kind words stay this long before the ring fills again
MAX_DT = 0.2  # a frame gap longer than this counts as this (a stalled camera is no hold)

# Why a "calm" face was refused, and what the child is asked then (kind, never "wrong").
REFUSAL_TEXT = {
    "smile": N_("That's a lovely smile! Now a calm face, like mine."),
    "mouth": N_("Close your mouth softly, like mine."),
    "brows": N_("Let your eyebrows rest, like mine."),
    "face": N_("Let your face rest, like mine."),
}


@dataclass(frozen=True)
class CalmVerdict:
    """What :func:`judge_calm` made of a calm-face candidate: ``ok``; ``reason`` (a key of
    :data:`REFUSAL_TEXT`) when refused; ``distance``: how far from the human neutral (in the
    units of the rule, 1.0 = the limit)."""

    ok: bool
    reason: str | None
    distance: float


# Without the fitted scoring (no parameter file): per-feature limits in feature ranges
# (relative to the prior neutral) beyond which a calm face reads as an expression; (feature
# names, reason, limit): the mean of the features, upwards only.
CALM_RULES = (
    (("lip_corner_lift_R", "lip_corner_lift_L"), "smile", 1.0),
    (("mouth_width",), "smile", 1.4),
    (("mouth_open",), "mouth", 0.8),
    (("brow_raise_R", "brow_raise_L"), "brows", 1.6),
)


def _reason(placed: np.ndarray, worst_area: str) -> str:
    """Which kind words fit a refused face placed in the avatar's features (F,)."""
    from analysis.features import FEATURE_INDEX as F

    if worst_area == "mouth":
        corners = 0.5 * (placed[F["lip_corner_lift_R"]] + placed[F["lip_corner_lift_L"]])
        return "smile" if corners > placed[F["mouth_open"]] else "mouth"
    return "brows" if worst_area == "brows" else "face"


def judge_calm(raw: np.ndarray, descriptor: np.ndarray | None = None, model=None) -> CalmVerdict:
    """Is this face a calm face? With the fitted scoring (the default): the rule of
    ``analysis.fitted.FittedModel.calm_check`` on the calm frames' median ``descriptor``: the
    face, placed in the avatar's features against the fitted human neutral, must be nearest
    the neutral preset and score at least the fitted calm limit against it (90 % of real
    neutral photos do). ``distance``: (100 - score) / (100 - limit), 1.0 at the limit.
    Without a fitted model (or a descriptor): :data:`CALM_RULES` on ``raw`` (F,)."""
    if model is None:
        from game.camera.match import fitted_model

        model = fitted_model()
    if model is not None and descriptor is not None:
        check = model.calm_check_descriptor(np.asarray(descriptor, np.float64))
        distance = (100.0 - check.score) / max(100.0 - check.limit, 1e-6)
        if check.ok:
            return CalmVerdict(True, None, float(distance))
        worst = check.area or "face"
        return CalmVerdict(False, _reason(check.placed, worst), float(max(distance, 1.0)))
    from analysis.features import FEATURE_INDEX, Neutral

    prior = Neutral.prior()
    rel = (np.asarray(raw, np.float64) - prior.values) / np.maximum(prior.scale, 1e-9)
    worst, reason = 0.0, None
    for names, why, limit in CALM_RULES:
        d = float(np.mean([rel[FEATURE_INDEX[n]] for n in names])) / limit
        if d > worst:
            worst, reason = d, why
    return CalmVerdict(worst <= 1.0, None if worst <= 1.0 else reason, float(worst))


def movement(raws: np.ndarray, scale: np.ndarray) -> float:
    """How much a face moved over a few frames' raw features (N, F): the largest distance (in
    feature ranges) of any feature of any frame from the frames' median. The eyes are left
    out: a blink is no change of expression."""
    from analysis.features import FEATURES

    raws = np.asarray(raws, np.float64)
    if len(raws) < 2:
        return 0.0
    keep = [i for i, f in enumerate(FEATURES) if not f.startswith("eye_open")]
    dev = (raws[:, keep] - np.median(raws[:, keep], axis=0)) / np.maximum(scale[keep], 1e-9)
    return float(np.abs(dev).max())


class CalibrationStep:
    """The calm-face step of one camera scene.

    ``state``: "intro" (prompt shown, nothing collected yet), "hold" (the ring fills while
    still), "moving" (draining), "no_face", "refused" (kind words for a moment), "done"
    (calibrated, skipped, or ``enabled`` False). ``progress`` 0..1 fills the ring."""

    def __init__(
        self,
        app,
        worker,
        mode: str,
        *,
        enabled: bool = True,
        hold_s: float = HOLD_STILL_S,
        intro_s: float = INTRO_S,
        judge=judge_calm,
    ) -> None:
        self.app = app
        self.worker = worker
        self.mode = mode
        self.hold_s = hold_s
        self.intro_s = intro_s
        self.judge = judge
        self.done = not enabled
        self.skipped = False
        self.neutral = None  # the accepted Neutral (None: the prior)
        self.verdict: CalmVerdict | None = None
        self.refusals = 0
        self.attempts = 0  # calibrations run (1 + redos)
        self._restart()

    def _restart(self) -> None:
        self.state = "done" if self.done else "intro"
        self.held = 0.0
        self.waited = 0.0
        self.refused_left = 0.0
        self.reason: str | None = None
        self._samples: list[np.ndarray] = []
        self._descriptors: list[np.ndarray] = []  # the fitted placement's view of each sample
        self._window: deque = deque()
        self._last_t: float | None = None

    # --- the child's frames ---------------------------------------------------------------
    @property
    def progress(self) -> float:
        """0..1: how full the ring is."""
        if self.done:
            return 1.0
        return float(min(1.0, self.held / self.hold_s)) if self.hold_s > 0 else 1.0

    def observe(self, result) -> bool:
        """A new FrameResult; True on the one that completes the step (an accepted calm face)."""
        if self.done or result is None:
            return False
        t = float(result.t)
        dt = 0.0 if self._last_t is None else float(np.clip(t - self._last_t, 0.0, MAX_DT))
        self._last_t = t
        if self.state == "refused":
            self.refused_left -= dt
            if self.refused_left > 0:
                return False
            self.state = "hold"
        if result.gate.value != "ok" or result.raw is None:
            self.state = "no_face"
            self._drain(dt)
            self._window.clear()
            return False
        if self.waited < self.intro_s:
            self.waited += dt
            self.state = "intro"
            return False
        from analysis.features import Neutral

        self._window.append((t, np.asarray(result.raw, np.float64)))
        while self._window and t - self._window[0][0] > STILL_WINDOW_S:
            self._window.popleft()
        moved = movement(np.stack([r for _t, r in self._window]), Neutral.prior().scale)
        if moved > STILL_LIMIT:
            self.state = "moving"
            self._drain(dt)
            return False
        self.state = "hold"
        self.held += dt
        self._samples.append(self._window[-1][1])
        if getattr(result, "descriptor", None) is not None:
            self._descriptors.append(np.asarray(result.descriptor, np.float64))
        if self.held < self.hold_s:
            return False
        return self._finish()

    def _drain(self, dt: float) -> None:
        self.held = max(0.0, self.held - DRAIN_RATE * dt)
        if self.held == 0.0:
            self._samples.clear()
            self._descriptors.clear()

    def _finish(self) -> bool:
        from analysis.features import Neutral

        candidate = np.median(np.stack(self._samples), axis=0)
        desc = None
        if self._descriptors and len(self._descriptors) == len(self._samples):
            desc = np.median(np.stack(self._descriptors), axis=0)
        verdict = self.judge(candidate, desc)
        self.verdict = verdict
        if not verdict.ok:
            self.refusals += 1
            self.reason = verdict.reason
            self.state = "refused"
            self.refused_left = REFUSED_S
            self.held = 0.0
            self._samples.clear()
            self._descriptors.clear()
            self.app.event_log.record(
                "calibration_refused",
                mode=self.mode,
                reason=verdict.reason,
                distance=round(verdict.distance, 3),
            )
            self.app.sounds.play("soft")
            return False
        neutral = Neutral.from_raw(candidate, "calibrated", desc)
        self.neutral = neutral
        self.worker.control(lambda a: a.set_neutral(neutral))
        self.done = True
        self.state = "done"
        self.attempts += 1
        self.app.event_log.record(
            "calibrated",
            mode=self.mode,
            frames=len(self._samples),
            distance=round(verdict.distance, 3),
        )
        self.app.sounds.play("soft")
        return True

    # --- a grown-up's buttons -------------------------------------------------------------
    def skip(self) -> None:
        """Play without a calm face: the fitted prior neutral is used."""
        from analysis.features import Neutral

        prior = Neutral.prior()
        self.worker.control(lambda a: a.set_neutral(prior))
        self.neutral = None
        self.done = True
        self.skipped = True
        self.state = "done"
        self.app.event_log.record("calibration_skipped", mode=self.mode)

    def redo(self) -> None:
        """Make the calm face again (the neutral in use stays until a new one is accepted)."""
        self.done = False
        self.skipped = False
        self._restart()
        self.app.event_log.record("calibration_redo", mode=self.mode)

    # --- words ----------------------------------------------------------------------------
    def message(self) -> str:
        """What the child is told now (translated)."""
        if self.state == "refused":
            return _(REFUSAL_TEXT.get(self.reason or "face", REFUSAL_TEXT["face"]))
        if self.state == "moving":
            return _("Hold still, like a statue...")
        if self.state == "hold" and self.held > 0:
            return _("Hold still...")
        return _("Make a calm face, like me")
