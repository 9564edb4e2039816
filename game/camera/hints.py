"""The one hint a camera mode gives (issue 11, item 6): actionable and consistent with the
target on screen.

The analysis layer's Score carries, per feature, how far the face is from the target
(``Score.differences``: target - face, in the face's own sides). From those and the target
itself, :func:`choose_hint` picks the sentence:

1. **The area the target moves most comes first**: areas (brows, eyes, mouth) are taken in
   the order of how far the target moves them from neutral; the first area that still needs a
   change (a difference of at least ``HINT_THRESHOLD`` ranges) gives the hint. Inside it, the
   feature with the largest difference weighed by how much the target moves that feature.
2. **Consistent with the target**: a change back towards neutral on a feature the target does
   not move that way is said as "relax" ("Relax your smile"), never as the opposite
   expression ("Turn the corners of your mouth down" is only for a target whose corners go
   down and whose mouth is closed: with an open mouth they follow the jaw).
3. **Actionable in Mirror**: never "close your eyes" (the child could no longer see the
   screen); relaxing wide-open eyes is fine.

Pure functions over plain mappings: no pygame, no analyzer."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from analysis.scoring import AREAS  # the meter's areas: hints speak of the same ones

HINT_THRESHOLD = 0.2  # differences below this (in ranges) need no hint
SMALL_CHANGE = 0.5  # below this many ranges a hint says "a bit" / "a little"
RELAX_LIMIT = 0.3  # the target moves a feature "that way" when it is beyond this (ranges)
OPEN_MOUTH = 0.5  # a target whose mouth_open is beyond this has an open mouth
ACTIVE_BASE = 0.35  # weighting inside an area: ACTIVE_BASE + how far the target moves it

WEIGHTS = {
    "brow_raise": 1.0,
    "inner_brow_gap": 0.6,
    "brow_tilt": 0.8,
    "eye_open": 1.0,
    "mouth_open": 1.2,
    "mouth_width": 0.7,
    "lip_corner_lift": 1.2,
    "jaw_drop": 0.6,
    "mouth_roundness": 0.6,
}
# features whose way back to neutral has its own "relax" sentence: (base, direction)
RELAX = {("lip_corner_lift", -1), ("lip_corner_lift", 1), ("eye_open", -1), ("mouth_width", -1)}


@dataclass(frozen=True)
class Hint:
    """What to say: ``feature`` (base name, e.g. "lip_corner_lift"), ``direction`` (+1 more,
    -1 less), ``side`` ("left"/"right" of the child, None for both), ``gentle`` ("a bit"),
    ``relax`` (back towards neutral, said as "relax"), ``amount`` (ranges), ``area``."""

    feature: str
    direction: int
    side: str | None
    gentle: bool
    relax: bool
    amount: float
    area: str

    @property
    def key(self) -> str:
        """Stable id for logs, e.g. "mouth_open.more", "lip_corner_lift.relax"."""
        if self.relax:
            return f"{self.feature}.relax"
        word = "more" if self.direction > 0 else "less"
        return f"{self.feature}.{word}" + (f".{self.side}" if self.side else "")


def base_name(feature: str) -> tuple[str, str | None]:
    """("brow_raise", "right") for "brow_raise_R"; (feature, None) without a side."""
    if feature.endswith("_R"):
        return feature[:-2], "right"
    if feature.endswith("_L"):
        return feature[:-2], "left"
    return feature, None


def partner(feature: str) -> str | None:
    if feature.endswith("_R"):
        return feature[:-1] + "L"
    if feature.endswith("_L"):
        return feature[:-1] + "R"
    return None


def area_movement(target: Mapping[str, float], area: str) -> float:
    """How far the target moves an area from neutral (RMS of its features, in ranges)."""
    return float(np.sqrt(np.mean([float(target.get(f, 0.0)) ** 2 for f in AREAS[area]])))


def _allowed(base: str, direction: int, relax: bool, target_mouth_open: float,
             mirror: bool) -> bool:  # fmt: skip
    if mirror and base == "eye_open" and direction < 0 and not relax:
        return False  # never "close your eyes" while the child must watch the screen
    if base == "lip_corner_lift" and direction < 0 and not relax:
        return target_mouth_open < OPEN_MOUTH  # open mouth: the corners follow the jaw
    return True


def choose_hint(
    differences: Mapping[str, float],
    target: Mapping[str, float],
    *,
    mirror: bool = True,
    face: Mapping[str, float] | None = None,
) -> Hint | None:
    """The one hint (see the module docstring), or None when nothing needs changing.

    ``differences``: target - face per feature, in the face's own sides; ``target``: the
    target's relative features in the same sides; ``face`` (optional): the face's, to word a
    change back to neutral (default: target - differences); ``mirror``: the Mirror mode."""
    face = face if face is not None else {f: target.get(f, 0.0) - d for f, d in differences.items()}
    mouth_open = float(target.get("mouth_open", 0.0))
    order = sorted(AREAS, key=lambda a: -area_movement(target, a))
    for area in order:
        best, best_w = None, 0.0
        for f in AREAS[area]:
            d = float(differences.get(f, 0.0))
            if abs(d) < HINT_THRESHOLD:
                continue
            base, side = base_name(f)
            direction = 1 if d > 0 else -1
            t = float(target.get(f, 0.0))
            # back towards neutral on a feature the target does not move that way
            relax = (base, direction) in RELAX and t * direction < RELAX_LIMIT
            if base == "lip_corner_lift" and direction < 0 and mouth_open >= OPEN_MOUTH:
                relax = True  # the corners follow the open jaw: only a smile is undone
            relax = relax and float(face.get(f, 0.0)) * direction < 0
            if not _allowed(base, direction, relax, mouth_open, mirror):
                continue
            w = abs(d) * WEIGHTS[base] * (ACTIVE_BASE + min(abs(t), 1.5))
            if w > best_w:
                best, best_w = (f, base, side, direction, relax, abs(d)), w
        if best is None:
            continue
        f, base, side, direction, relax, amount = best
        other = partner(f)
        if other is not None:
            od = float(differences.get(other, 0.0))
            if relax or (np.sign(od) == direction and abs(od) >= 0.5 * amount):
                side = None  # both sides need the same change
        return Hint(base, direction, side, amount < SMALL_CHANGE, relax, amount, area)
    return None
