"""The fitted human -> avatar correspondence (numpy only; parameters in fitted_params.json).

A real face is *placed in the avatar's feature space*: from its semantic points we take a human
descriptor (the face-frame coordinates of every semantic point and the 12 raw features,
analysis.features), subtract a neutral (the fitted human neutral, or the child's own calibrated
one) and standardize it by the fitted spread. Then, area by area (brows, eyes, mouth, as the
meter's stars), a small model fitted on labelled photos (analysis/fit.py) turns that area's
descriptor into the avatar's relative features of that area: a softmax over basis poses (the
preset poses and mirror images of the one-sided ones) blended by their features, or a linear
map. A child who smiles with calm brows lands on a joy mouth and neutral brows; any pose on
screen is then scored by its distance to that placement (``FittedModel.score``), ``match`` is
the nearest preset, and the same placement can drive the avatar live.

``load_model()`` reads the committed parameter file once; ``FittedModel.from_params(dict)``
builds one from a dict (the fitting and the tests)."""

from __future__ import annotations

import json
import logging
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from analysis.appearance import APPEARANCE, APPEARANCE_MIRROR, appearance
from analysis.appearance import SIZE as APPEARANCE_SIZE
from analysis.blend import blend
from analysis.features import FEATURE_INDEX, FEATURES, MIRROR, face_frame, raw_features
from analysis.layouts import SEMANTIC_INDEX
from analysis.scoring import AREAS, Score, compare_weighted
from engine.character import SEMANTIC_POINTS

log = logging.getLogger(__name__)

PARAMS_PATH = Path(__file__).with_name("fitted_params.json")
SCHEMA = "buildaface.fitted-scoring/1"

# The human descriptor: (x, y) of every semantic point in the face frame, the appearance vector
# (analysis.appearance; NaN without an image), then the raw features (always last).
DESCRIPTOR = (
    tuple(f"{n}.{c}" for n in SEMANTIC_POINTS for c in "xy")
    + APPEARANCE
    + tuple(f"raw.{f}" for f in FEATURES)
)
DESCRIPTOR_INDEX = {name: i for i, name in enumerate(DESCRIPTOR)}
_S = len(SEMANTIC_POINTS)
# the descriptor's R <-> L partner (x coordinates change sign when mirrored: MIRROR_SIGN)
_PMIRROR = [
    SEMANTIC_INDEX[n[:-1] + ("L" if n.endswith("R") else "R")] if n[-2:] in ("_R", "_L") else i
    for i, n in enumerate(SEMANTIC_POINTS)
]
DESCRIPTOR_MIRROR = np.array(
    [2 * _PMIRROR[i // 2] + i % 2 for i in range(2 * _S)]
    + [2 * _S + m for m in APPEARANCE_MIRROR]
    + [2 * _S + APPEARANCE_SIZE + m for m in MIRROR]
)
MIRROR_SIGN = np.array(
    [-1.0 if i % 2 == 0 else 1.0 for i in range(2 * _S)] + [1.0] * (APPEARANCE_SIZE + len(FEATURES))
)


def descriptor(
    points: np.ndarray, y_down: bool = True, image: np.ndarray | None = None
) -> np.ndarray:
    """The human descriptor (D,) of semantic points (S, 2) (image pixels, y down by default)
    in ``image`` (grey or BGR, the frame or photo the points come from; None: the appearance
    entries are NaN and the placement reads the landmarks alone)."""
    q = face_frame(points, y_down)
    look = appearance(image if y_down else None, points)
    return np.concatenate([q.reshape(-1), look, raw_features(points, y_down)])


def mirror_descriptor(d: np.ndarray) -> np.ndarray:
    """The descriptor of the mirror image of the face (D,) -> (D,)."""
    d = np.asarray(d, dtype=np.float64)
    return d[..., DESCRIPTOR_MIRROR] * MIRROR_SIGN


@dataclass(frozen=True, eq=False)
class AreaModel:
    """One area's model: ``inputs`` descriptor indices; ``kind`` "softmax" (``weights``
    (d + 1, K) logits over ``basis`` (K, F_area) avatar features) or "linear" (``weights``
    (d + 1, F_area)); ``features`` the avatar features it gives (FEATURES names)."""

    name: str
    inputs: np.ndarray
    features: tuple[str, ...]
    kind: str
    weights: np.ndarray
    basis: np.ndarray | None = None
    basis_names: tuple[str, ...] = ()

    def probabilities(self, z: np.ndarray) -> np.ndarray:
        """Softmax over the basis poses (..., K) from standardized descriptors (..., D)."""
        x = z[..., self.inputs]
        logits = x @ self.weights[:-1] + self.weights[-1]
        logits = logits - logits.max(axis=-1, keepdims=True)
        e = np.exp(logits)
        return e / e.sum(axis=-1, keepdims=True)

    def place(self, z: np.ndarray) -> np.ndarray:
        """This area's avatar features (..., F_area)."""
        if self.kind == "softmax":
            return self.probabilities(z) @ self.basis
        x = z[..., self.inputs]
        return x @ self.weights[:-1] + self.weights[-1]


@dataclass(frozen=True, eq=False)
class Placement:
    """A model for one kind of neutral ("prior": no calibration; "calibrated": the child's own
    calm face): the areas' models over descriptors standardized by ``spread``."""

    spread: np.ndarray
    areas: tuple[AreaModel, ...]

    def place(self, delta: np.ndarray) -> np.ndarray:
        """Avatar relative features (..., F) of descriptor deltas (..., D). Centred: a face
        exactly at its neutral (delta 0) is placed exactly at the avatar's neutral (0)."""
        # an entry that is unknown (NaN: no image for the appearance) counts as "as neutral"
        z = np.nan_to_num(np.asarray(delta, dtype=np.float64) / self.spread, nan=0.0)
        return self._place(z) - self._place(np.zeros(z.shape[-1]))

    def emotions(self, delta: np.ndarray) -> dict[str, float]:
        """The placement's own posterior over the preset emotions (name -> probability) of one
        descriptor delta (D,): its softmax over basis poses, a pose and its mirror image summed
        (several softmax areas: their mean)."""
        z = np.nan_to_num(np.asarray(delta, dtype=np.float64) / self.spread, nan=0.0)
        out: dict[str, float] = {}
        areas = [a for a in self.areas if a.kind == "softmax" and a.basis_names]
        for area in areas:
            for name, p in zip(area.basis_names, area.probabilities(z), strict=True):
                base = name.split("~")[0]
                out[base] = out.get(base, 0.0) + float(p) / len(areas)
        return out

    def _place(self, z: np.ndarray) -> np.ndarray:
        out = np.zeros(z.shape[:-1] + (len(FEATURES),))
        for area in self.areas:
            out[..., [FEATURE_INDEX[f] for f in area.features]] = area.place(z)
        return out


@dataclass(frozen=True, eq=False)
class CalmCheck:
    """Is a "calm" face close enough to the fitted human neutral? ``score`` 0-100 against the
    neutral pose (the same meter as everywhere), ``limit`` the fitted lowest acceptable score,
    ``area`` the area furthest from calm (for a kind "relax your mouth"), ``hint`` its text,
    ``placed`` the face's avatar features (F,)."""

    ok: bool
    score: float
    limit: float
    area: str | None
    hint: str | None
    placed: np.ndarray | None = None


@dataclass(frozen=True)
class ScoreDistribution:
    """Overall scores (0-100) of real photos against presets, out of fold: ``same`` the
    quantiles (at ``levels``) of photos against the preset of their own emotion, ``other``
    against the presets of the other emotions."""

    levels: tuple[float, ...]
    same: tuple[float, ...]
    other: tuple[float, ...]

    def fraction_same_reaching(self, threshold: float) -> float:
        """About what fraction of real same-emotion pairs score at least ``threshold``."""
        return float(1.0 - np.interp(threshold, self.same, self.levels))

    def fraction_other_reaching(self, threshold: float) -> float:
        return float(1.0 - np.interp(threshold, self.other, self.levels))

    def threshold_for(self, fraction_same: float) -> float:
        """The score that ``fraction_same`` of real same-emotion pairs reach."""
        return float(np.interp(1.0 - fraction_same, self.levels, self.same))


class FittedModel:
    """The fitted scoring (see the module docstring). Build with ``load_model()``."""

    def __init__(self, params: Mapping):
        if params.get("schema") != SCHEMA:
            raise ValueError(
                f"not a fitted scoring parameter file (schema {params.get('schema')!r})"
            )
        self.params = params
        self.neutral = np.asarray(params["neutral"], dtype=np.float64)
        self.placements = _placements(params["placements"])
        s = params["scoring"]
        self.feature_weights = np.array([s["feature_weights"][f] for f in FEATURES])
        self.area_weights = dict(s["area_weights"])
        self.half_score = float(s["half_score"])
        self.active_base = float(s.get("active_base", 0.35))
        d = params["distribution"]
        self.distribution = ScoreDistribution(
            tuple(d["levels"]), tuple(d["same"]), tuple(d["other"])
        )
        # the same for the geometry alone (a pose against a photo: Mimic, no posterior blended)
        g = params.get("geometry_distribution", d)
        self.geometry_distribution = ScoreDistribution(
            tuple(g["levels"]), tuple(g["same"]), tuple(g["other"])
        )
        self.calm_limit = float(params["calm"]["limit"])
        self.presets = {k: np.asarray(v, dtype=np.float64) for k, v in params["presets"].items()}
        self.validity = params.get("validity", {})
        # a person's calm face is shrunk towards the fitted human neutral by this weight
        self.calibration_weight = float(params.get("calibration_weight", 1.0))
        # the weight of the placement's own emotion posterior in the overall score of a target
        # that shows an emotion (analysis.blend; 0: geometry alone)
        self.own_blend = float(s.get("own_blend", 0.0))

    @classmethod
    def from_params(cls, params: Mapping) -> FittedModel:
        return cls(params)

    # --- placing a face -------------------------------------------------------------------
    def place_descriptor(self, d: np.ndarray, neutral: np.ndarray | None = None,
                         weight: float | None = None,
                         look_weight: float | None = None) -> np.ndarray:  # fmt: skip
        """Avatar relative features (F,) of a human descriptor (D,) (or (N, D) -> (N, F));
        ``neutral`` the person's own neutral descriptor, or None for the fitted human neutral.
        ``weight``: how much that neutral counts against the fitted one: 1 for a webcam
        calibration (many frames of this very session); by default the fitted
        ``calibration_weight`` for one calm photo taken another time (a noisy estimate).
        ``look_weight``: how much the neutral's appearance counts (``own_neutral``): 0 for a
        photo taken another time (measured), 1 for a webcam calibration of this session; by
        default 1 when ``weight`` is 1 (a webcam calibration), else 0."""
        placement, delta = self.placement_for(d, neutral, weight, look_weight)
        return placement.place(delta)

    def placement_for(self, d: np.ndarray, neutral: np.ndarray | None = None,
                      weight: float | None = None,
                      look_weight: float | None = None) -> tuple[Placement, np.ndarray]:  # fmt: skip
        """The placement for a descriptor (D,) and its delta from the neutral (see
        ``place_descriptor``): the landmarks-only one when the appearance is unknown (NaN: no
        image for the face or for its neutral)."""
        d = np.asarray(d, dtype=np.float64)
        if neutral is None:
            kind, delta = "prior", d - self.neutral
        else:
            w = self.calibration_weight if weight is None else float(weight)
            look = (1.0 if w == 1.0 else 0.0) if look_weight is None else float(look_weight)
            kind, delta = "calibrated", d - own_neutral(self.neutral, neutral, w, look)
        if "landmarks" in self.placements and np.isnan(delta[..., _APPEARANCE_SLICE]).any():
            kind = "landmarks"
        return self.placements[kind], delta

    def emotions_descriptor(self, d: np.ndarray, neutral: np.ndarray | None = None,
                            weight: float | None = None,
                            look_weight: float | None = None) -> dict[str, float]:  # fmt: skip
        """The placement's own posterior over the preset emotions of a descriptor (D,), with
        the same neutral and weights as ``place_descriptor``."""
        placement, delta = self.placement_for(d, neutral, weight, look_weight)
        return placement.emotions(delta)

    def place(self, points: np.ndarray, neutral: np.ndarray | None = None,
              y_down: bool = True, weight: float | None = None,
              image: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
        """Avatar relative features (F,) of a face's semantic points (S, 2) (image pixels) in
        ``image`` (the frame or photo they come from; None: landmarks alone)."""
        return self.place_descriptor(descriptor(points, y_down, image), neutral, weight)

    # --- scoring --------------------------------------------------------------------------
    def score(self, placed: np.ndarray, target: np.ndarray, mirrored: bool = False,
              emotions: Mapping[str, float] | None = None,
              emotion: str | None = None) -> Score:  # fmt: skip
        """The meter: a placed face (F,) against a target's relative features (F,), with
        the fitted per-feature weights and scale (analysis.scoring.compare_weighted). When the
        target shows an ``emotion`` and the face's own posterior ``emotions`` is given
        (``emotions_descriptor``), the overall blends in how clearly the face shows that
        emotion rather than a calm face (``against_calm``) at ``own_blend`` (analysis.blend);
        the areas and the hint stay the geometry's."""
        geometry = compare_weighted(
            placed, target, mirrored, self.feature_weights, self.area_weights,
            self.half_score, self.active_base,
        )  # fmt: skip
        if not emotions or not emotion or emotion not in emotions:
            return geometry
        return blend(geometry, emotion, {emotion: against_calm(emotions, emotion)}, self.own_blend)

    def match(self, placed: np.ndarray, presets: Mapping[str, np.ndarray] | None = None,
              mirrored: bool = False,
              emotions: Mapping[str, float] | None = None) -> list[tuple[str, Score]]:  # fmt: skip
        """Presets (name -> relative features (F,); the fitted ones by default) ranked by the
        meter, best first (each preset's name is its emotion, for ``emotions``: the face's own
        posterior). A one-sided preset also counts in its mirror image (a sneer on the other
        side is the same expression)."""
        presets = self.presets if presets is None else presets
        ranked = []
        for name, rel in presets.items():
            rel = np.asarray(rel, dtype=np.float64)
            best = self.score(placed, rel, mirrored, emotions, name)
            flipped = rel[list(MIRROR)]
            if not np.allclose(flipped, rel):
                other = self.score(placed, flipped, mirrored, emotions, name)
                best = max(best, other, key=lambda s: s.overall)
            ranked.append((name, best))
        return sorted(ranked, key=lambda item: -item[1].overall)

    def calm_check(self, points: np.ndarray, y_down: bool = True,
                   image: np.ndarray | None = None) -> CalmCheck:  # fmt: skip
        """Is this face (semantic points (S, 2), in ``image`` when given) calm enough to be
        the child's neutral? See ``calm_check_descriptor``."""
        return self.calm_check_descriptor(descriptor(points, y_down, image))

    def calm_check_descriptor(self, d: np.ndarray) -> CalmCheck:
        """Is the face of descriptor (D,) calm enough to be the child's neutral? It must be
        placed nearest the neutral preset and score at least the fitted ``calm_limit`` against
        it (90 % of real neutral photos do); otherwise ``area`` and ``hint`` say what is
        furthest from calm."""
        d = np.asarray(d, dtype=np.float64)
        placed = self.place_descriptor(d)
        own = self.emotions_descriptor(d)
        ranked = self.match(placed, emotions=own)
        s = self.score(placed, self.presets.get("neutral", np.zeros(len(FEATURES))),
                       emotions=own, emotion="neutral")  # fmt: skip
        ok = ranked[0][0] == "neutral" and s.overall >= self.calm_limit
        worst = min(s.areas, key=s.areas.get)
        return CalmCheck(ok, s.overall, self.calm_limit, None if ok else worst,
                         None if ok or s.hint is None else s.hint.text, placed)  # fmt: skip


_APPEARANCE_SLICE = slice(2 * _S, 2 * _S + APPEARANCE_SIZE)


def _placements(params: Mapping) -> dict[str, Placement]:
    """Every placement of the parameter file by kind. A kind whose value is another kind's
    name is that placement ("calibrated": "prior"); a placement whose ``spread`` is a kind's
    name shares that one's spread (the file stays small)."""
    raw = dict(params)
    out: dict[str, Placement] = {}
    for kind, p in raw.items():
        if isinstance(p, str):
            continue
        spread = p["spread"]
        if isinstance(spread, str):
            spread = raw[spread]["spread"]
        out[kind] = _placement({**p, "spread": spread})
    for kind, p in raw.items():
        if isinstance(p, str):
            out[kind] = out[p]
    return out


def own_neutral(population: np.ndarray, neutral: np.ndarray, weight: float,
                look_weight: float = 0.0) -> np.ndarray:  # fmt: skip
    """A person's neutral descriptor (D,): their calm face's ``neutral`` (D,) counted at
    ``weight`` against the fitted ``population`` neutral for the landmarks and the raw
    features, and at ``look_weight`` for the appearance. A calm photo taken another time has
    another light and camera: on real photo pairs counting its look made the placement worse
    (docs/analysis.md), so it counts 0; a webcam calibration of this very session counts 1
    (the look of the calm face is then the child's and the room's, not an expression)."""
    pop = np.asarray(population, dtype=np.float64)
    own = np.asarray(neutral, dtype=np.float64)
    out = weight * own + (1.0 - weight) * pop
    look = _APPEARANCE_SLICE
    out[..., look] = look_weight * own[..., look] + (1.0 - look_weight) * pop[..., look]
    return out


def against_calm(posterior: Mapping[str, float], emotion: str) -> float:
    """How clearly a face with this emotion ``posterior`` shows ``emotion`` rather than a calm
    face: p(emotion) / (p(emotion) + p(neutral)); for "neutral" itself, how clearly it is calm
    rather than its likeliest expression: p(neutral) / (p(neutral) + max p(other)). Other
    emotions do not dilute it (a broad smile that the model finds a little surprised is still
    a clear smile), which is what a child making a face against a calm one needs to hear."""
    p = float(posterior.get(emotion, 0.0))
    if emotion == "neutral":
        other = max((v for k, v in posterior.items() if k != "neutral"), default=0.0)
    else:
        other = float(posterior.get("neutral", 0.0))
    return p / (p + other) if p + other > 1e-12 else 0.5


def _placement(p: Mapping) -> Placement:
    areas = []
    for a in p["areas"]:
        inputs = np.array([DESCRIPTOR_INDEX[n] for n in a["inputs"]], dtype=np.intp)
        basis = None if a.get("basis") is None else np.asarray(a["basis"], dtype=np.float64)
        areas.append(
            AreaModel(
                a["name"],
                inputs,
                tuple(a["features"]),
                a["kind"],
                np.asarray(a["weights"], dtype=np.float64),
                basis,
                tuple(a.get("basis_names", ())),
            )  # fmt: skip
        )
    return Placement(np.asarray(p["spread"], dtype=np.float64), tuple(areas))


@cache
def load_model(path: str | None = None) -> FittedModel:
    """The fitted model from ``path`` (default: the committed analysis/fitted_params.json),
    read once per process."""
    p = Path(path) if path else PARAMS_PATH
    try:
        params = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"{p}: unreadable fitted scoring parameters ({exc})") from exc
    return FittedModel(params)


AREA_NAMES = tuple(AREAS)
