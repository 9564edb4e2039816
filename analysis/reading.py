"""The reading check of the performance mapping (analysis.performance): how a character's
solved pose reads, the preset the fitted meter ranks first against the avatar's features."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from analysis.fitted import FittedModel
from engine.pose import Pose

# The reading check (``Reading``): the classes ``buildaface match`` ranks (analysis.fit.SIX; fear
# is left out as in the validity check), and the bisection steps of the pull towards match's
# first preset (the pull is found to 1 / 2**READ_STEPS)
READ_CLASSES = ("joy", "neutral", "surprise", "sadness", "anger", "disgust")
READ_STEPS = 5


class Reading:
    """How one character's pose reads: the preset (of ``classes``) whose target the fitted
    meter ranks first against the character's features of the solved pose, by geometry alone
    (``analysis.avatar.AvatarFeatures``: what analysis.performance_fit judges a pose by)."""

    def __init__(self, character, presets: Mapping[str, Pose], classes=READ_CLASSES) -> None:
        from analysis.avatar import AvatarFeatures

        self.features = AvatarFeatures(character, presets)
        self.targets = {n: self.features.target(presets[n]).relative for n in classes}
        self._table: tuple | None = None  # (the model, its meter over the targets, at once)

    def answer(self, model: FittedModel, joints: np.ndarray) -> str:
        """The preset the pose solved to ``joints`` reads as (a one-sided preset in either side
        counts, as in ``FittedModel.match``)."""
        scores = self.scores(model, self.features.relative_joints(joints))
        return max(scores, key=scores.get)  # the first of equals, as match's stable sort

    def scores(self, model: FittedModel, relative: np.ndarray) -> dict[str, float]:
        """The fitted meter's overall scores of relative features (F,) against each target,
        the better side of a one-sided one: ``FittedModel.match``'s scores (geometry alone),
        computed for every target at once (the live mode reads every pose; a test checks
        they are match's)."""
        names, rows, owner, weights, den, area_w = self._meter(model)
        diff = rows - np.asarray(relative, np.float64)
        rms = np.sqrt((diff**2) @ weights.T / den)  # (R, A)
        area = 100.0 * np.exp(-np.log(2.0) * (rms / model.half_score) ** 2)
        overall = np.sum(area_w * area, axis=1) / np.sum(area_w, axis=1)
        overall[np.all(diff == 0, axis=1)] = 100.0
        out: dict[str, float] = {}
        for k, name in enumerate(owner):  # each target first, then its mirror image
            if name not in out or overall[k] > out[name]:
                out[name] = float(overall[k])
        return {n: out[n] for n in names}

    def _meter(self, model: FittedModel) -> tuple:
        """The meter's terms that depend on the targets only (``compare_weighted``)."""
        if self._table is not None and self._table[0] is model:
            return self._table[1]
        from analysis.features import FEATURE_INDEX, MIRROR
        from analysis.scoring import AREAS

        names, rows, owner = list(self.targets), [], []
        for name, rel in self.targets.items():
            rows.append(rel)
            owner.append(name)
            flipped = rel[list(MIRROR)]
            if not np.allclose(flipped, rel):  # as FittedModel.match
                rows.append(flipped)
                owner.append(name)
        rows = np.array(rows, np.float64)
        w = np.asarray(model.feature_weights, np.float64)
        weights = np.zeros((len(AREAS), len(w)))
        for a, feats in enumerate(AREAS.values()):
            idx = [FEATURE_INDEX[f] for f in feats]
            weights[a, idx] = w[idx]
        den = weights.sum(axis=1)
        target_rms = np.sqrt((rows**2) @ weights.T / den)
        area_w = np.array([model.area_weights[a] for a in AREAS]) * (
            model.active_base + np.minimum(target_rms, 1.0)
        )
        table = (names, rows, owner, weights, den, area_w)
        self._table = (model, table)
        return table
