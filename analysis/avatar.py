"""An avatar's features: a character's posed semantic points in the front view (DESIGN §5).

The same features as for a real face, relative to the character's own neutral (its rest pose)
and scaled by the character's own range (how far its preset poses move each feature), so a
cartoon's big eyes or wide mouth do not bias the comparison with a child's face."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from analysis.blend import EMOTIONS, nearest_emotion
from analysis.features import Neutral, range_from_samples, raw_features
from analysis.layouts import points_array
from engine.character import SEMANTIC_POINTS, Character
from engine.pose import Pose
from engine.solve import solve


@dataclass(frozen=True, eq=False)
class Target:
    """What a face is scored against: relative features (F,) (in the avatar's R/L)."""

    relative: np.ndarray
    name: str = ""
    raw: np.ndarray | None = None
    emotion: str | None = None  # the emotion it shows (a user classifier's score blends it in)


def front_points(points: Mapping[str, np.ndarray]) -> np.ndarray:
    """Posed semantic points (name -> (3,) model space, y up, face toward +z) -> (S, 2) (x, y)
    as seen from the front."""
    return points_array(points)


class AvatarFeatures:
    """Features of one character. ``presets`` (name -> Pose) give its range; without them the
    human range is used."""

    def __init__(self, character: Character, presets: Mapping[str, Pose] | None = None):
        self.character = character
        # skin only the vertices the semantic anchors sit on (tens, not the whole mesh)
        anchors = character.semantic
        rows, inverse = np.unique(np.asarray(anchors.vertices).ravel(), return_inverse=True)
        self._rows = rows
        self._inverse = inverse.reshape(np.asarray(anchors.vertices).shape)
        self._rest = np.asarray(character.mesh.vertices, dtype=np.float64)[rows]
        self._weights = character.rig.skin.matrix[rows]
        self._order = [anchors.names.index(n) for n in SEMANTIC_POINTS]
        self.neutral_raw = raw_features(front_points(character.semantic_points(None)), y_down=False)
        self._cache: dict[int, tuple[Pose, np.ndarray]] = {}
        samples = [self.raw_pose(p) for p in (presets or {}).values()]
        self._preset_raw = dict(zip(presets or {}, samples, strict=True))
        scale = range_from_samples(self.neutral_raw, samples) if samples else None
        base = Neutral.prior()
        self.neutral = Neutral(self.neutral_raw, base.scale if scale is None else scale, "avatar")

    def points(self, joints: np.ndarray) -> np.ndarray:
        """Posed semantic points (S, 3) in SEMANTIC_POINTS order, model space; the same as
        ``character.semantic_points(joints)`` at a fraction of the cost."""
        offsets = np.asarray(joints, dtype=np.float64) - self.character.rig.neutral
        verts = self._rest + self._weights @ offsets
        bary = np.asarray(self.character.semantic.barycentric, dtype=np.float64)
        pos = np.einsum("sk,skc->sc", bary, verts[self._inverse])
        return pos[self._order]

    def raw_joints(self, joints: np.ndarray) -> np.ndarray:
        """Raw features (F,) of the character posed with joints (J, 3)."""
        return raw_features(self.points(joints)[:, :2], y_down=False)

    def raw_pose(self, pose: Pose) -> np.ndarray:
        """Raw features (F,) of ``pose`` solved on the character (cached per Pose object)."""
        hit = self._cache.get(id(pose))
        if hit is not None and hit[0] is pose:
            return hit[1]
        raw = self.raw_joints(solve(self.character.rig, pose))
        if len(self._cache) >= 64:
            self._cache.pop(next(iter(self._cache)))
        self._cache[id(pose)] = (pose, raw)  # the pose is kept, so its id is not reused
        return raw

    def relative_joints(self, joints: np.ndarray) -> np.ndarray:
        return self.neutral.relative(self.raw_joints(joints))

    def target(self, pose: Pose, name: str | None = None) -> Target:
        raw = self.raw_pose(pose)
        name = name if name is not None else pose.name
        relative = self.neutral.relative(raw)
        return Target(relative, name, raw, self.emotion_of(relative, name))

    def target_joints(self, joints: np.ndarray, name: str = "") -> Target:
        raw = self.raw_joints(joints)
        relative = self.neutral.relative(raw)
        return Target(relative, name, raw, self.emotion_of(relative, name))

    def emotion_of(self, relative: np.ndarray, name: str = "") -> str | None:
        """The emotion a target shows: its own name when that is an emotion preset, else the
        nearest preset's when it is clear (analysis.blend.nearest_emotion), else None."""
        if name in EMOTIONS:
            return name
        presets = {n: self.neutral.relative(r) for n, r in self._preset_raw.items()}
        return nearest_emotion(relative, presets, EMOTIONS)
