"""A user's emotion classifier in the score (docs/analysis.md, "user models").

Where the target is an emotion (a preset, or a pose whose nearest preset is clear), the overall
score blends the geometry with the classifier's probability of that emotion::

    overall = (1 - w) x geometry + w x 100 x p(target emotion)

The per-area stars and the hint stay the geometry's (they say what to change; a probability
cannot). ``w`` is the sidecar's ``blend`` or ``DEFAULT_BLEND``, chosen by the validity
benchmark (bench/validity.py, "with vs without the classifier")."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from analysis.scoring import Score, compare

# the emotions of the preset poses, which a classifier's labels are mapped onto
EMOTIONS = ("neutral", "joy", "sadness", "anger", "fear", "disgust", "surprise")
# the weight chosen on every person-disjoint fold (bench/user_models.py --fitted-validity)
DEFAULT_BLEND = 0.4
# a pose takes the emotion of its nearest preset when that preset scores at least CLEAR_SCORE
# against it and beats the second nearest by CLEAR_MARGIN points
CLEAR_SCORE = 60.0
CLEAR_MARGIN = 10.0


@dataclass(frozen=True, eq=False)
class BlendedScore(Score):
    """A Score whose ``overall`` blends ``geometry`` (the geometry's overall) with the
    classifier's ``probability`` of ``emotion`` at ``weight``."""

    geometry: float = 0.0
    emotion: str = ""
    probability: float = 0.0
    weight: float = 0.0

    def as_dict(self) -> dict:
        out = super().as_dict()
        out["blend"] = {
            "geometry": round(self.geometry, 2),
            "emotion": self.emotion,
            "probability": round(self.probability, 4),
            "weight": round(self.weight, 3),
        }
        return out


def blend(score: Score, emotion: str | None, emotions: Mapping[str, float] | None,
          weight: float) -> Score:  # fmt: skip
    """``score`` with its overall blended (see the module docstring); unchanged when there is no
    target emotion, no probabilities, the classifier has no label for the emotion or w = 0."""
    if not emotion or not emotions or emotion not in emotions or weight <= 0:
        return score
    p = float(np.clip(emotions[emotion], 0.0, 1.0))
    base = {f.name: getattr(score, f.name) for f in fields(Score)}
    geometry = float(score.overall)
    base["overall"] = (1.0 - weight) * geometry + weight * 100.0 * p
    return BlendedScore(**base, geometry=geometry, emotion=emotion, probability=p, weight=weight)


def nearest_emotion(relative: np.ndarray, presets: Mapping[str, np.ndarray],
                    emotions=None) -> str | None:  # fmt: skip
    """The emotion of a pose with relative features (F,): the nearest preset (name -> relative
    features) when it is clear (CLEAR_SCORE, CLEAR_MARGIN), else None. ``emotions``: the preset
    names that are emotions (all by default)."""
    scores = sorted(
        ((compare(relative, rel).overall, name) for name, rel in presets.items()
         if emotions is None or name in emotions),
        reverse=True,
    )  # fmt: skip
    if not scores or scores[0][0] < CLEAR_SCORE:
        return None
    if len(scores) > 1 and scores[0][0] - scores[1][0] < CLEAR_MARGIN:
        return None
    return scores[0][1]
