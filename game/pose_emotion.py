"""What emotion a Build-a-Face pose was built for, for the therapist's report.

The target, when the session gave one; otherwise the preset pose nearest to it by the same
scorer the camera modes use (analysis.scoring.compare on the avatar's features), marked as
estimated. A pose saved straight from a preset tap is a preset, not a created pose."""

from __future__ import annotations

import logging
from dataclasses import dataclass

log = logging.getLogger(__name__)

NEAREST = "nearest:"  # target_pose of an estimated emotion: "nearest:<preset>"
PRESET = "preset:"  # target_pose of a pose saved unchanged from a preset tap


@dataclass(frozen=True)
class PoseEmotion:
    emotion: str | None
    target_pose: str  # "<preset>" (the target), "nearest:<preset>" or "preset:<preset>"
    score: float | None  # 0-100: how close the pose is to that emotion's preset


def _score(features, pose_joints, preset_pose) -> float | None:
    from analysis.scoring import compare

    try:
        return float(
            compare(
                features.relative_joints(pose_joints), features.target(preset_pose).relative
            ).overall
        )
    except (ValueError, KeyError, IndexError) as exc:
        log.info("pose not scored: %s", exc)
        return None


def pose_emotion(character, joints, presets: dict, target: str | None = None, preset_tap=None):
    """The PoseEmotion of a saved pose (``joints`` on ``character``); ``presets``: name →
    Pose; ``target``: the emotion the child was asked for; ``preset_tap``: the preset it was
    loaded from, unchanged."""
    from game.camera.attempts import EMOTION_PRESET, PRESET_EMOTION
    from game.camera.match import avatar_features

    features = avatar_features(character, presets) if presets else None
    if preset_tap is not None:
        emo = PRESET_EMOTION.get(preset_tap)
        return PoseEmotion(emo, PRESET + preset_tap, None)
    if target is not None:
        name = EMOTION_PRESET.get(target)
        score = _score(features, joints, presets[name]) if features and name in presets else None
        return PoseEmotion(target, name or target, score)
    if features is None:
        return PoseEmotion(None, "", None)
    best, best_s = None, -1.0
    for name, pose in presets.items():
        if name == "neutral" or name not in PRESET_EMOTION:
            continue
        s = _score(features, joints, pose)
        if s is not None and s > best_s:
            best, best_s = name, s
    if best is None:
        return PoseEmotion(None, "", None)
    return PoseEmotion(PRESET_EMOTION[best], NEAREST + best, best_s)
