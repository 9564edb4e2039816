"""Scores: how close a face's relative features are to a target's (DESIGN §5).

``compare(face, target, mirrored)`` -> ``Score``: 0-100 overall and for brows, eyes and mouth,
plus the one hint that would help most.

Mirroring (a decision, tested in tests/analysis/test_scoring.py): the avatar is seen from the
front, so its right (R) side is on the screen's left. A webcam preview is shown mirrored, so the
child's own left side is on the screen's left too. We pair features by *screen side as the
child sees it*:

- ``mirrored=True`` (the preview is a mirror: the Mirror mode): the child's LEFT brow is
  compared with the avatar's RIGHT brow (both on the screen's left). Copying the avatar like a
  mirror scores 100.
- ``mirrored=False`` (an unmirrored photo, as in `buildaface score`/`match`): the photo's
  subject faces the viewer like the avatar, so R is compared with R.

Hints speak of the child's own sides ("raise your left eyebrow")."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from analysis.features import FEATURE_INDEX, FEATURES, MIRROR

AREAS: dict[str, tuple[str, ...]] = {
    "brows": ("brow_raise_R", "brow_raise_L", "inner_brow_gap", "brow_tilt"),
    "eyes": ("eye_open_R", "eye_open_L"),
    "mouth": (
        "mouth_open",
        "mouth_width",
        "lip_corner_lift_R",
        "lip_corner_lift_L",
        "jaw_drop",
        "mouth_roundness",
    ),
}
# weight of each feature inside its area
WEIGHTS = {
    "brow_raise_R": 1.0,
    "brow_raise_L": 1.0,
    "inner_brow_gap": 0.6,
    "brow_tilt": 0.8,
    "eye_open_R": 1.0,
    "eye_open_L": 1.0,
    "mouth_open": 1.2,
    "mouth_width": 0.7,
    "lip_corner_lift_R": 1.2,
    "lip_corner_lift_L": 1.2,
    "jaw_drop": 0.6,
    "mouth_roundness": 0.6,
}
AREA_WEIGHTS = {"brows": 1.0, "eyes": 0.8, "mouth": 1.4}
# the overall score weighs each area by AREA_WEIGHTS x (ACTIVE_BASE + how far the target moves
# that area, in ranges, at most 1): the areas the target expression moves count more
ACTIVE_BASE = 0.35
HALF_SCORE_RMS = 0.45  # a weighted RMS difference of this many ranges scores 50
HINT_THRESHOLD = 0.2  # differences below this (in ranges) need no hint


@dataclass(frozen=True)
class Hint:
    """The one change that would help most. ``key`` is stable (for translations and logs),
    e.g. "mouth_open.more"; ``side`` is the child's own "left"/"right" or None for both;
    ``text`` is the English sentence."""

    key: str
    feature: str
    direction: int  # +1: more of the feature, -1: less
    side: str | None
    text: str
    amount: float  # how far off, in feature ranges


@dataclass(frozen=True, eq=False)
class Score:
    overall: float
    areas: Mapping[str, float]
    hint: Hint | None
    differences: Mapping[str, float] = field(default_factory=dict)  # target - face, per feature

    def __post_init__(self) -> None:
        object.__setattr__(self, "areas", MappingProxyType(dict(self.areas)))
        object.__setattr__(self, "differences", MappingProxyType(dict(self.differences)))

    def as_dict(self) -> dict:
        return {
            "overall": round(self.overall, 2),
            "areas": {k: round(v, 2) for k, v in self.areas.items()},
            "hint": None
            if self.hint is None
            else {"key": self.hint.key, "side": self.hint.side, "text": self.hint.text},
        }


# (feature base, direction) -> texts: (both sides, big change), (both, small change), and the
# same for one side (with {side}; None when the feature has no side)
_TEXTS = {
    ("eye_open", 1): ("open your eyes wide", "open your eyes a bit wider",
                      "open your {side} eye wide", "open your {side} eye a bit wider"),
    ("eye_open", -1): ("close your eyes", "close your eyes a little",
                       "close your {side} eye", "close your {side} eye a little"),
    ("brow_raise", 1): ("raise your eyebrows", "raise your eyebrows a bit more",
                        "raise your {side} eyebrow", "raise your {side} eyebrow a bit more"),
    ("brow_raise", -1): ("lower your eyebrows", "lower your eyebrows a little",
                         "lower your {side} eyebrow", "lower your {side} eyebrow a little"),
    ("inner_brow_gap", 1): ("relax your eyebrows apart", "relax your eyebrows a little",
                            None, None),
    ("inner_brow_gap", -1): ("pull your eyebrows together", "pull your eyebrows together a little",
                             None, None),
    ("brow_tilt", 1): ("lift the inner ends of your eyebrows",
                       "lift the inner ends of your eyebrows a little", None, None),
    ("brow_tilt", -1): ("push the inner ends of your eyebrows down",
                        "push the inner ends of your eyebrows down a little", None, None),
    ("mouth_open", 1): ("open your mouth", "open your mouth a bit more", None, None),
    ("mouth_open", -1): ("close your mouth", "close your mouth a little", None, None),
    ("mouth_width", 1): ("stretch your lips wide", "stretch your lips a bit wider", None, None),
    ("mouth_width", -1): ("make your mouth small", "make your mouth a bit smaller", None, None),
    ("lip_corner_lift", 1): ("smile more", "smile a bit more",
                             "lift the {side} corner of your mouth",
                             "lift the {side} corner of your mouth a little"),
    ("lip_corner_lift", -1): ("turn the corners of your mouth down",
                              "turn the corners of your mouth down a little",
                              "lower the {side} corner of your mouth",
                              "lower the {side} corner of your mouth a little"),
    ("jaw_drop", 1): ("drop your chin", "drop your chin a little", None, None),
    ("jaw_drop", -1): ("close your jaw", "close your jaw a little", None, None),
    ("mouth_roundness", 1): ("make your lips round, like an O", "make your lips a bit rounder",
                             None, None),
    ("mouth_roundness", -1): ("relax your lips", "relax your lips a little", None, None),
}  # fmt: skip
SMALL_CHANGE = 0.5  # below this many ranges a hint says "a bit"/"a little"


def _sentence(text: str) -> str:
    return text[0].upper() + text[1:]


def hint_sentences() -> tuple[str, ...]:
    """Every sentence a Hint's ``text`` can be (English source strings, e.g. for a translation
    catalogue: the game translates ``hint.text`` with ``_()``)."""
    out = []
    for big, small, side_big, side_small in _TEXTS.values():
        out += [_sentence(big), _sentence(small)]
        for template in (side_big, side_small):
            if template is not None:
                out += [_sentence(template.format(side=side)) for side in ("left", "right")]
    return tuple(dict.fromkeys(out))


def _base(feature: str) -> tuple[str, str | None]:
    if feature.endswith("_R"):
        return feature[:-2], "right"
    if feature.endswith("_L"):
        return feature[:-2], "left"
    return feature, None


def _hint(
    diff_face: np.ndarray, target_face: np.ndarray | None = None, weights=None
) -> Hint | None:
    """The most helpful hint from per-feature differences (target - face) in the *face's own*
    side convention (F,); ``target_face`` (F,) the target in that convention."""
    w = np.array([WEIGHTS[f] for f in FEATURES]) if weights is None else np.asarray(weights)
    weighted = np.abs(np.asarray(diff_face)) * w
    i = int(np.argmax(weighted))
    amount = float(abs(diff_face[i]))
    if amount < HINT_THRESHOLD:
        return None
    feature = FEATURES[i]
    direction = 1 if diff_face[i] > 0 else -1
    base, side = _base(feature)
    big, small, side_big, side_small = _TEXTS[(base, direction)]
    if side is not None:
        partner = MIRROR[i]
        other = diff_face[partner]
        if np.sign(other) == direction and abs(other) >= 0.5 * amount:
            side = None  # both sides need the same change
    gentle = amount < SMALL_CHANGE
    if base == "eye_open" and direction < 0 and target_face is not None:
        # "close your eyes" only when the target's eyes are (nearly) shut; a squint is gentle
        gentle = gentle or target_face[i] > -0.9
    if side is None or side_big is None:
        side = None
        text = small if gentle else big
    else:
        text = (side_small if gentle else side_big).format(side=side)
    key = f"{base}.{'more' if direction > 0 else 'less'}" + (f".{side}" if side else "")
    return Hint(key, base, direction, side, _sentence(text), amount)


def pair_sides(face: np.ndarray, mirrored: bool) -> np.ndarray:
    """Face features (F,) re-ordered so index i is compared with the target's index i."""
    return np.asarray(face)[list(MIRROR)] if mirrored else np.asarray(face)


def area_rms(values: np.ndarray, names: tuple[str, ...], weights=None) -> float:
    """Weighted RMS of ``values`` (F,) over one area's features (``weights`` (F,): per-feature
    weights, WEIGHTS by default)."""
    idx = [FEATURE_INDEX[n] for n in names]
    w = np.array([WEIGHTS[n] for n in names]) if weights is None else np.asarray(weights)[idx]
    return float(np.sqrt(np.sum(w * np.asarray(values)[idx] ** 2) / np.sum(w)))


def area_score(
    diff: np.ndarray, names: tuple[str, ...], weights=None, half=HALF_SCORE_RMS
) -> float:
    rms = area_rms(diff, names, weights)
    return float(100.0 * np.exp(-np.log(2.0) * (rms / half) ** 2))


def compare(face: np.ndarray, target: np.ndarray, mirrored: bool = False) -> Score:
    """Score of relative features ``face`` (F,) against ``target`` (F,) (see module docstring),
    with the default weights (the game uses the fitted ones: analysis.fitted).

    Identical features score exactly 100."""
    weights = np.array([WEIGHTS[f] for f in FEATURES])
    return compare_weighted(face, target, mirrored, weights, AREA_WEIGHTS, HALF_SCORE_RMS)


def compare_weighted(
    face: np.ndarray,
    target: np.ndarray,
    mirrored: bool,
    weights: np.ndarray,
    area_weights: Mapping[str, float],
    half: float,
    active_base: float = ACTIVE_BASE,
) -> Score:
    """``compare`` with explicit per-feature ``weights`` (F,), ``area_weights`` (area ->
    weight), ``half`` (the weighted RMS difference, in ranges, that scores 50) and
    ``active_base``. Identical features score exactly 100."""
    face = np.asarray(face, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    diff = target - pair_sides(face, mirrored)  # in the target's side convention
    areas = {name: area_score(diff, names, weights, half) for name, names in AREAS.items()}
    area_w = {a: area_weights[a] * (active_base + min(area_rms(target, n, weights), 1.0))
              for a, n in AREAS.items()}  # fmt: skip
    overall = sum(area_w[a] * s for a, s in areas.items()) / sum(area_w.values())
    if np.all(diff == 0):
        overall = 100.0
    # back to the face's own sides for the hint (MIRROR is its own inverse)
    diff_face = diff[list(MIRROR)] if mirrored else diff
    return Score(
        overall=float(overall),
        areas=areas,
        # the hint weighs features by how much each matters to a child (WEIGHTS), not by
        # how reliably it is measured
        hint=_hint(diff_face, target[list(MIRROR)] if mirrored else target),
        differences={f: float(d) for f, d in zip(FEATURES, diff_face, strict=True)},
    )


class HoldTimer:
    """ "Hold a good match for a second": ``update(overall_or_None, t)`` returns True once the
    score has stayed at or above ``threshold`` for ``hold_s`` seconds of passed-in time.
    A frame without a score (no face, head turned) pauses nothing: it breaks the hold."""

    def __init__(self, threshold: float = 75.0, hold_s: float = 1.0):
        self.threshold = threshold
        self.hold_s = hold_s
        self.reset()

    def reset(self) -> None:
        self._since: float | None = None
        self._last_t: float | None = None

    def update(self, overall: float | None, t: float) -> bool:
        self._last_t = t
        if overall is None or overall < self.threshold:
            self._since = None
            return False
        if self._since is None:
            self._since = t
        return t - self._since >= self.hold_s

    @property
    def progress(self) -> float:
        """0..1: how much of the hold is done (for a filling gauge)."""
        if self._since is None or self._last_t is None:
            return 0.0
        return float(min((self._last_t - self._since) / self.hold_s, 1.0))
