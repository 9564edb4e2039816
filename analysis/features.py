"""Expression features from semantic points (DESIGN §5), the same way for a real face and an avatar.

Pipeline: semantic points (S, 2) -> a face frame (origin between the eyes, x from the subject's
right eye to the left one, y up, the eye line levelled, unit = inter-ocular distance) -> raw
features (F,) -> relative features ``(raw - neutral) / range`` (F,), where neutral and range are
the subject's own (a calibrated or prior neutral for a real face; the character's neutral and its
presets' range for an avatar), so a cartoon's big eyes do not bias the comparison.

Sides are the subject's own (``_R`` = the subject's right), like the rig's. How sides are paired
between a child and the avatar (mirroring) is decided in analysis.scoring."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from analysis.layouts import SEMANTIC_INDEX

FEATURES = (
    "eye_open_R",
    "eye_open_L",
    "brow_raise_R",
    "brow_raise_L",
    "inner_brow_gap",
    "brow_tilt",
    "mouth_open",
    "mouth_width",
    "lip_corner_lift_R",
    "lip_corner_lift_L",
    "jaw_drop",
    "mouth_roundness",
)
FEATURE_INDEX = {name: i for i, name in enumerate(FEATURES)}
# R <-> L partner of every feature (itself when it has no side)
MIRROR = tuple(
    FEATURE_INDEX[f[:-1] + ("L" if f.endswith("R") else "R")] if f[-2:] in ("_R", "_L") else i
    for i, f in enumerate(FEATURES)
)

# The first guesses (one portrait, anthropometric proportions), kept as the fallback when the
# fitted parameter file cannot be read; HUMAN_NEUTRAL / HUMAN_RANGE below are the fitted ones.
_GUESSED_NEUTRAL = np.array(
    [
        0.10,  # eye_open_R
        0.10,  # eye_open_L
        0.29,  # brow_raise_R
        0.29,  # brow_raise_L
        0.46,  # inner_brow_gap
        0.10,  # brow_tilt
        0.00,  # mouth_open
        0.85,  # mouth_width
        -0.32,  # lip_corner_lift_R
        -0.32,  # lip_corner_lift_L
        0.90,  # jaw_drop
        0.00,  # mouth_roundness
    ]
)
_GUESSED_RANGE = np.array(
    [
        0.06,  # eye_open: wide open ~ +0.06, closed ~ -0.09
        0.06,
        0.10,  # brow_raise
        0.10,
        0.10,  # inner_brow_gap
        0.10,  # brow_tilt
        0.45,  # mouth_open
        0.25,  # mouth_width
        0.14,  # lip_corner_lift
        0.14,
        0.35,  # jaw_drop
        0.60,  # mouth_roundness
    ]
)
RELATIVE_LIMIT = 1.5  # relative features are clipped to [-1.5, 1.5]
# an avatar's range is never below this (its presets may barely move a feature)
AVATAR_RANGE_FLOOR = 0.5 * _GUESSED_RANGE


def _fitted_human() -> tuple[np.ndarray, np.ndarray]:
    """(neutral, range) fitted on labelled photos (analysis/fit.py -> fitted_params.json,
    "human"): the median raw features of the neutral photos, and per feature how far real
    expressions move it (the 90th percentile of |raw - neutral| over the other photos)."""
    import json
    from pathlib import Path

    try:
        human = json.loads(Path(__file__).with_name("fitted_params.json").read_text())["human"]
        neutral = np.array([float(human["neutral"][f]) for f in FEATURES])
        spread = np.array([float(human["range"][f]) for f in FEATURES])
    except (OSError, ValueError, KeyError, TypeError):
        return _GUESSED_NEUTRAL, _GUESSED_RANGE
    return neutral, spread


# A typical adult neutral face in face-frame units (inter-ocular distances) for the dlib
# 68-point model, used when there is no calibration (a still photo), and how far each feature
# typically moves from it in an expression (FITTED_RANGE): fitted (see _fitted_human). A prior, not a
# measurement of the child; calibrate when you can.
HUMAN_NEUTRAL, FITTED_RANGE = _fitted_human()
# The unit of the (unfitted) relative features and of the camera modes' calm-face and
# stillness rules stays the first guess: the fitted range (FITTED_RANGE, ~1.6x wider for the
# lip corners, ~0.6x for mouth opening) is what the fitted placement standardizes with.
HUMAN_RANGE = _GUESSED_RANGE


def _p(points: np.ndarray, name: str) -> np.ndarray:
    return points[..., SEMANTIC_INDEX[name], :]


def face_frame(points: np.ndarray, y_down: bool = True) -> np.ndarray:
    """Semantic points (S, 2) -> the same points in the face frame (S, 2).

    ``y_down``: True for image pixels (y grows downward), False for model space (y up, the
    avatar's front view). Origin at the midpoint of the eye centres, x axis from the subject's
    right eye centre to the left one (roll removed), y up, unit = inter-ocular distance."""
    p = np.asarray(points, dtype=np.float64)
    if y_down:
        p = p * np.array([1.0, -1.0])
    eye_r = 0.5 * (_p(p, "eye_inner_R") + _p(p, "eye_outer_R"))
    eye_l = 0.5 * (_p(p, "eye_inner_L") + _p(p, "eye_outer_L"))
    axis = eye_l - eye_r
    iod = float(np.hypot(*axis))
    if not np.isfinite(iod) or iod < 1e-9:
        raise ValueError("degenerate face: the two eyes coincide")
    u = axis / iod
    v = np.array([-u[1], u[0]])
    q = p - 0.5 * (eye_r + eye_l)
    return np.stack([q @ u, q @ v], axis=-1) / iod


def raw_features(points: np.ndarray, y_down: bool = True) -> np.ndarray:
    """Raw features (F,) in FEATURES order from semantic points (S, 2)."""
    q = face_frame(points, y_down)

    def y(n):
        return _p(q, n)[1]

    def x(n):
        return _p(q, n)[0]

    eye_y_r = 0.5 * (y("eye_inner_R") + y("eye_outer_R"))
    eye_y_l = 0.5 * (y("eye_inner_L") + y("eye_outer_L"))
    brow_r = (y("brow_inner_R") + y("brow_mid_R") + y("brow_outer_R")) / 3.0
    brow_l = (y("brow_inner_L") + y("brow_mid_L") + y("brow_outer_L")) / 3.0
    tilt = 0.5 * ((y("brow_inner_R") - y("brow_outer_R")) + (y("brow_inner_L") - y("brow_outer_L")))
    mouth_open = max(y("lip_inner_top") - y("lip_inner_bottom"), 0.0)
    width = float(np.hypot(*(_p(q, "mouth_corner_L") - _p(q, "mouth_corner_R"))))
    return np.array(
        [
            y("eye_top_R") - y("eye_bottom_R"),
            y("eye_top_L") - y("eye_bottom_L"),
            brow_r - eye_y_r,
            brow_l - eye_y_l,
            x("brow_inner_L") - x("brow_inner_R"),
            tilt,
            mouth_open,
            width,
            y("mouth_corner_R") - y("nose_base"),
            y("mouth_corner_L") - y("nose_base"),
            y("nose_base") - y("chin"),
            mouth_open / max(width, 1e-6),
        ]
    )


def relative_features(raw: np.ndarray, neutral: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """(raw - neutral) / scale, clipped to ±RELATIVE_LIMIT. All (F,)."""
    rel = (np.asarray(raw) - np.asarray(neutral)) / np.maximum(np.asarray(scale), 1e-9)
    return np.clip(rel, -RELATIVE_LIMIT, RELATIVE_LIMIT)


def as_dict(values: np.ndarray) -> dict[str, float]:
    return {name: round(float(v), 6) for name, v in zip(FEATURES, values, strict=True)}


@dataclass(frozen=True, eq=False)
class Neutral:
    """A subject's neutral raw features (F,) and the range (F,) that scales them.

    ``source``: "prior" (HUMAN_NEUTRAL, no calibration), "calibrated" (median of a webcam
    calibration), "image" (one neutral photo) or "avatar" (a character's rest pose)."""

    values: np.ndarray
    scale: np.ndarray
    source: str = "prior"
    # the person's neutral human descriptor (analysis.fitted.descriptor), which the fitted
    # placement needs for a calibrated face; None: the fitted human neutral is used
    descriptor: np.ndarray | None = None

    def __post_init__(self) -> None:
        for name in ("values", "scale"):
            a = np.array(getattr(self, name), dtype=np.float64).reshape(len(FEATURES))
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if self.descriptor is not None:
            d = np.array(self.descriptor, dtype=np.float64).reshape(-1)
            d.setflags(write=False)
            object.__setattr__(self, "descriptor", d)

    @classmethod
    def prior(cls) -> Neutral:
        return cls(HUMAN_NEUTRAL, HUMAN_RANGE, "prior")

    @classmethod
    def from_raw(cls, raw: np.ndarray, source: str = "image", descriptor=None) -> Neutral:
        """A neutral from one neutral face's raw features, with the human range (and, for
        the fitted placement, the face's descriptor (D,) when known).

        Mouth opening and roundness keep a closed-mouth neutral (a relaxed face can have
        slightly parted lips, which must not count as negative opening later)."""
        values = np.array(raw, dtype=np.float64)
        for name in ("mouth_open", "mouth_roundness"):
            values[FEATURE_INDEX[name]] = min(values[FEATURE_INDEX[name]], 0.05)
        return cls(values, HUMAN_RANGE, source, descriptor)

    @classmethod
    def from_descriptor(cls, descriptor: np.ndarray, source: str = "calibrated") -> Neutral:
        """A neutral from a calm face's human descriptor (D,) (its last F entries are the raw
        features), e.g. the median of a calibration's FrameResult.descriptor."""
        d = np.asarray(descriptor, dtype=np.float64)
        return cls.from_raw(d[-len(FEATURES) :], source, d)

    def relative(self, raw: np.ndarray) -> np.ndarray:
        return relative_features(raw, self.values, self.scale)


class Calibration:
    """Collects raw features of "a calm face" over a few frames; the median becomes the
    subject's Neutral. Feed ``add(raw)`` for frames whose gate is ok."""

    def __init__(self, frames: int = 30):
        if frames < 1:
            raise ValueError("a calibration needs at least one frame")
        self.frames = frames
        self._samples: list[np.ndarray] = []
        self._descriptors: list[np.ndarray] = []

    def add(self, raw: np.ndarray, descriptor: np.ndarray | None = None) -> None:
        if not self.done:
            self._samples.append(np.asarray(raw, dtype=np.float64))
            if descriptor is not None:
                self._descriptors.append(np.asarray(descriptor, dtype=np.float64))

    @property
    def progress(self) -> float:
        return min(len(self._samples) / self.frames, 1.0)

    @property
    def done(self) -> bool:
        return len(self._samples) >= self.frames

    def result(self) -> Neutral:
        if not self._samples:
            return Neutral.prior()
        descriptor = None
        if len(self._descriptors) == len(self._samples):
            descriptor = np.median(np.stack(self._descriptors), axis=0)
        return Neutral.from_raw(
            np.median(np.stack(self._samples), axis=0), "calibrated", descriptor
        )


def range_from_samples(
    neutral: np.ndarray, samples: Iterable[np.ndarray], floor: np.ndarray | None = None
) -> np.ndarray:
    """Per-feature range (F,): the largest |sample - neutral| over ``samples`` (e.g. a
    character's preset poses), never below ``floor`` (default half the human range)."""
    floor = AVATAR_RANGE_FLOOR if floor is None else np.asarray(floor)
    dev = [np.abs(np.asarray(s) - neutral) for s in samples]
    spread = np.max(np.stack(dev), axis=0) if dev else np.zeros(len(FEATURES))
    return np.maximum(spread, floor)


def mirror_features(values: np.ndarray) -> np.ndarray:
    """Swap every R feature with its L partner (F,) -> (F,)."""
    return np.asarray(values)[list(MIRROR)]


def named(values: Mapping[str, float]) -> np.ndarray:
    """(F,) from a name -> value mapping (all FEATURES required)."""
    return np.array([float(values[n]) for n in FEATURES])
