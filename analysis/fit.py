"""Fit the scoring on labelled photos of real faces: ``python -m analysis.fit DATA_DIR``.

DATA_DIR holds ``labels.csv`` (file, emotion, person) and ``images/`` (the layout of
``../shared/data/faces``). Every photo goes once through the still-photo face search and dlib's
68 points (``find_face``); the landmarks are cached outside the repository (the user cache dir,
keyed by the data and the search settings), so refitting costs seconds. Then
``analysis.fitted.fit_model`` fits the human neutral, the descriptor ranges and the mapping into
the avatar's feature space, and the result is written to ``analysis/fitted_params.json``
(``--out``), the only thing the game reads. The photos never ship with the game.

This module is for fitting and benchmarks only (it reads files, uses worker processes)."""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import logging
import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from analysis.fitted import FittedModel

log = logging.getLogger(__name__)

CACHE_VERSION = 3  # 3: still landmarks averaged with the mirror image's (analysis.faces)


@dataclass(frozen=True, eq=False)
class Photo:
    """One labelled photo after the face search. ``points`` (S, 2) semantic points and
    ``landmarks`` (N, 2) in ``layout``, image pixels (None: no face found); ``found_by``: the
    pass that found it (STILL_PASSES)."""

    file: str
    emotion: str
    person: str
    size: tuple[int, int]  # width, height
    found_by: str | None
    points: np.ndarray | None
    landmarks: np.ndarray | None = None
    layout: str = "ibug68"
    yaw: float = float("nan")
    pitch: float = float("nan")
    roll: float = float("nan")
    path: str = ""  # the photo's file (its appearance is read from it)


def read_labels(data_dir: Path) -> list[dict[str, str]]:
    path = Path(data_dir) / "labels.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no labels.csv (expected file,emotion,person)")
    with path.open(newline="") as fh:
        rows = [dict(r) for r in csv.DictReader(fh)]
    missing = {"file", "emotion", "person"} - set(rows[0] if rows else {})
    if missing:
        raise ValueError(f"{path}: missing columns {sorted(missing)}")
    return rows


def default_cache_dir() -> Path:
    override = os.environ.get("BUILDAFACE_FIT_CACHE")
    if override:
        return Path(override)
    from platformdirs import user_cache_dir

    return Path(user_cache_dir("buildaface")) / "fit"


def _cache_key(data_dir: Path, rows: Sequence[dict[str, str]]) -> str:
    from analysis.faces import StillSearch

    h = hashlib.sha1()
    h.update(json.dumps([CACHE_VERSION, asdict(StillSearch())]).encode())
    h.update(str(Path(data_dir).resolve()).encode())
    for r in rows:
        p = Path(data_dir) / "images" / r["file"]
        st = p.stat() if p.exists() else None
        h.update(f"{r['file']}|{r['emotion']}|{r['person']}|{st and st.st_size}".encode())
    return h.hexdigest()[:16]


_WORKER: dict = {}


def _search_one(path: str) -> tuple[str | None, list | None, tuple[int, int], tuple, str]:
    from analysis.faces import DlibDetector, DlibLandmarker, find_face
    from analysis.frames import load_image
    from analysis.headpose import head_pose

    if not _WORKER:
        _WORKER["parts"] = (DlibDetector(), DlibLandmarker())
    detector, landmarker = _WORKER["parts"]
    image = load_image(path)
    h, w = image.shape[:2]
    face, found_by = find_face(image, detector, landmarker)
    if face is None:
        return None, None, (w, h), (np.nan, np.nan, np.nan), landmarker.layout
    pose = head_pose(face.points, w, h)
    lm = np.round(face.landmarks, 3).tolist()
    return found_by, lm, (w, h), (pose.yaw, pose.pitch, pose.roll), face.layout


def load_photos(data_dir: Path, workers: int = 2, cache_dir: Path | None = None) -> list[Photo]:
    """Every labelled photo with its face search result, from the cache when it is current."""
    data_dir = Path(data_dir)
    rows = read_labels(data_dir)
    cache_dir = cache_dir or default_cache_dir()
    cache = cache_dir / f"photos-{_cache_key(data_dir, rows)}.json"
    if cache.is_file():
        stored = json.loads(cache.read_text())
    else:
        paths = [str(data_dir / "images" / r["file"]) for r in rows]
        log.info("searching %d photos for faces (cached in %s)", len(paths), cache)
        if workers > 1:
            with ProcessPoolExecutor(workers) as ex:
                results = list(ex.map(_search_one, paths, chunksize=16))
        else:
            results = [_search_one(p) for p in paths]
        stored = [
            {"found_by": fb, "landmarks": lm, "layout": lay, "size": list(size), "pose": list(pose)}
            for fb, lm, size, pose, lay in results
        ]
        cache_dir.mkdir(parents=True, exist_ok=True)
        tmp = cache.with_suffix(".tmp")
        tmp.write_text(json.dumps(stored))
        tmp.replace(cache)
    from analysis.layouts import semantic_points

    photos = []
    for r, s in zip(rows, stored, strict=True):
        lm = None if s["landmarks"] is None else np.asarray(s["landmarks"], dtype=np.float64)
        pts = None if lm is None else semantic_points(lm, s["layout"])
        yaw, pitch, roll = (float("nan") if v is None else float(v) for v in s["pose"])
        photos.append(
            Photo(
                r["file"],
                r["emotion"],
                r["person"],
                tuple(s["size"]),
                s["found_by"],
                pts,
                lm,
                s["layout"],
                yaw,
                pitch,
                roll,
                str(data_dir / "images" / r["file"]),
            )  # fmt: skip
        )
    return photos


# --- examples -------------------------------------------------------------------------------
EMOTION_PRESET = {
    "happiness": "joy",
    "neutral": "neutral",
    "surprise": "surprise",
    "sadness": "sadness",
    "anger": "anger",
    "disgust": "disgust",
    "fear": "fear",
}
PRESETS = ("neutral", "joy", "sadness", "anger", "fear", "disgust", "surprise")
SIX = ("joy", "neutral", "surprise", "sadness", "anger", "disgust")  # the benchmark's classes

# Which descriptor entries each area's model reads (the area's own points and raw features,
# plus the eyes for the brows: a brow is high or low relative to its eye).
_BROW_PTS = ("brow_inner", "brow_mid", "brow_outer")
_EYE_PTS = ("eye_top", "eye_bottom", "eye_inner", "eye_outer")
_MOUTH_PTS = ("mouth_corner_R", "mouth_corner_L", "lip_top", "lip_bottom", "lip_inner_top",
              "lip_inner_bottom", "chin", "nose_tip", "nose_base")  # fmt: skip


def _pts(names) -> tuple[str, ...]:
    out = []
    for n in names:
        sides = (
            ("",) if n.endswith(("_R", "_L")) or not n.startswith(("brow", "eye")) else ("_R", "_L")
        )
        for side in sides:
            out += [f"{n}{side}.x", f"{n}{side}.y"]
    return tuple(out)


def area_inputs() -> dict[str, tuple[str, ...]]:
    from analysis.scoring import AREAS

    raw = {a: tuple(f"raw.{f}" for f in names) for a, names in AREAS.items()}
    return {
        "brows": _pts(_BROW_PTS + _EYE_PTS) + raw["brows"] + raw["eyes"],
        "eyes": _pts(_EYE_PTS + _BROW_PTS) + raw["eyes"] + raw["brows"],
        "mouth": _pts(_MOUTH_PTS) + raw["mouth"],
    }


def preset_features() -> dict[str, np.ndarray]:
    """Every preset's relative features (F,), the mean over the shipped characters (they agree
    within a few hundredths of a range: each is relative to its own character's range)."""
    import content
    from analysis.avatar import AvatarFeatures

    presets = {n: content.load_preset(n) for n in PRESETS}
    per_char = []
    for cid in content.shipped_ids():
        av = AvatarFeatures(content.load_character(cid), presets)
        per_char.append([av.target(presets[n]).relative for n in PRESETS])
    mean = np.mean(np.array(per_char), axis=0)
    return {n: mean[i] for i, n in enumerate(PRESETS)}


@dataclass(frozen=True, eq=False)
class Examples:
    """Descriptor deltas (N, D) (descriptor - neutral), preset labels (N,), persons (N,) and
    the index of the photo each example comes from (N,)."""

    delta: np.ndarray
    label: np.ndarray
    person: np.ndarray
    photo: np.ndarray


def descriptors(photos: Sequence[Photo], appearance: bool = True) -> np.ndarray:
    """Every photo's human descriptor (N, D) (NaN rows: no face), the appearance read from
    the photo's file (``appearance``=False: landmarks alone, NaN appearance)."""
    from analysis.fitted import descriptor
    from analysis.frames import load_image

    def one(p: Photo) -> np.ndarray:
        if p.points is None:
            return np.full(len(_descriptor_names()), np.nan)
        image = load_image(p.path) if appearance and p.path else None
        return descriptor(p.points, image=image)

    return np.array([one(p) for p in photos])


def _descriptor_names():
    from analysis.fitted import DESCRIPTOR

    return DESCRIPTOR


def prior_examples(photos, desc, neutral, index) -> Examples:
    idx = np.array([i for i in index if photos[i].points is not None], dtype=np.intp)
    return Examples(
        desc[idx] - neutral,
        np.array([EMOTION_PRESET[photos[i].emotion] for i in idx]),
        np.array([photos[i].person for i in idx]),
        idx,
    )


def calibrated_examples(photos, desc, index, every_pair: bool = True, population=None,
                        weight: float = 1.0, calm=None) -> Examples:  # fmt: skip
    """Each photo with a *different* neutral photo of the same person (all of them when
    ``every_pair``, else the first by file name): pairs of two neutral photos are the negatives.
    The neutral is ``weight`` x that photo + (1 - weight) x ``population`` (a shrunk estimate;
    analysis.fitted.own_neutral). ``calm``: photo index -> bool, the game's calm-face check;
    a neutral photo it refuses is not used (the population's neutral is, as in the game when
    a grown-up skips the calm face)."""
    from analysis.fitted import own_neutral

    index = [i for i in index if photos[i].points is not None]
    neutrals: dict[str, list[int]] = {}
    for i in sorted(index, key=lambda i: photos[i].file):
        if photos[i].emotion == "neutral":
            neutrals.setdefault(photos[i].person, []).append(i)
    rows, labels, persons, src = [], [], [], []
    for i in index:
        others = [j for j in neutrals.get(photos[i].person, []) if j != i]
        for j in others if every_pair else others[:1]:
            if population is None:
                own = desc[j]
            elif calm is not None and not calm(j):
                own = population
            else:
                own = own_neutral(population, desc[j], weight)
            rows.append(desc[i] - own)
            labels.append(EMOTION_PRESET[photos[i].emotion])
            persons.append(photos[i].person)
            src.append(i)
    d = len(_descriptor_names())
    return Examples(np.array(rows).reshape(-1, d), np.array(labels), np.array(persons),
                    np.array(src, dtype=np.intp))  # fmt: skip


def person_folds(persons: Sequence[str], k: int = 5) -> np.ndarray:
    """Fold (0..k-1) of each example, no person in two folds; people are dealt largest first
    to the emptiest fold so the folds have similar sizes."""
    counts: dict[str, int] = {}
    for p in persons:
        counts[p] = counts.get(p, 0) + 1
    load = np.zeros(k)
    fold_of = {}
    for p in sorted(counts, key=lambda p: (-counts[p], p)):
        f = int(np.argmin(load))
        fold_of[p] = f
        load[f] += counts[p]
    return np.array([fold_of[p] for p in persons], dtype=np.intp)


# --- fitting ----------------------------------------------------------------------------------
# the calibrated validity uses a calm photo only when the game's calm-face check accepts it
CALM_CHECK = True
BALANCE = 0.5  # class weights ~ count ** -BALANCE (1: every class alike, 0: as the photos come)
# a person's n photos of one emotion weigh n ** -PERSON_BALANCE each (their total ~ sqrt(n)):
# the game meets new people, and a few people posed most photos of some emotions (one man 104
# of the 127 disgust photos, another 31 of the 278 surprised ones); 0: every photo alike
PERSON_BALANCE = 0.5


def _balanced_weights(labels: np.ndarray, power: float | None = None,
                      persons: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """Example weights, mean 1: with ``persons``, each person's photos of a class weigh
    count ** -PERSON_BALANCE; then the classes ~ (their total weight) ** -power (the photos
    are 1/3 happy, 1/3 neutral)."""
    power = BALANCE if power is None else power
    labels = np.asarray(labels)
    own = np.ones(len(labels))
    if persons is not None and PERSON_BALANCE:
        keys = np.char.add(np.char.add(np.asarray(persons, str), "|"), labels.astype(str))
        _k, kinv, kcounts = np.unique(keys, return_inverse=True, return_counts=True)
        own = (kcounts.astype(np.float64) ** -PERSON_BALANCE)[kinv]
    _names, inv = np.unique(labels, return_inverse=True)
    total = np.bincount(inv, weights=own)
    w = own * (total**-power)[inv]
    return w * len(w) / w.sum()


def fit_softmax(
    x: np.ndarray, y: np.ndarray, classes: int, w: np.ndarray, lam: float | np.ndarray
) -> np.ndarray:
    """Multinomial logistic regression, weighted, L2 ``lam`` on the weights (not the biases;
    a scalar, or one penalty per input column (d,)): (d + 1, classes) with the biases in the
    last row."""
    from scipy.optimize import minimize

    n, d = x.shape
    pen = np.broadcast_to(np.asarray(lam, dtype=np.float64), (d,))[:, None]
    onehot = np.eye(classes)[y]
    wsum = w.sum()

    def loss(theta):
        wb = theta.reshape(d + 1, classes)
        logits = x @ wb[:d] + wb[d]
        logits -= logits.max(axis=1, keepdims=True)
        p = np.exp(logits)
        p /= p.sum(axis=1, keepdims=True)
        value = -(w * np.log(p[np.arange(n), y] + 1e-12)).sum() / wsum
        value += 0.5 * float((pen * wb[:d] ** 2).sum())
        g = w[:, None] * (p - onehot) / wsum
        grad = np.vstack([x.T @ g + pen * wb[:d], g.sum(axis=0)])
        return value, grad.ravel()

    res = minimize(loss, np.zeros((d + 1) * classes), jac=True, method="L-BFGS-B",
                   options={"maxiter": 1000})  # fmt: skip
    return res.x.reshape(d + 1, classes)


def basis_poses(presets: dict[str, np.ndarray]) -> tuple[list[str], np.ndarray]:
    """The basis poses of the placement: every preset, and the mirror image of each one-sided
    preset (disgust's sneer) as "NAME~mirror". (names, (K, F))."""
    from analysis.features import MIRROR

    names, rows = [], []
    for n in PRESETS:
        names.append(n)
        rows.append(presets[n])
        flipped = presets[n][list(MIRROR)]
        if not np.allclose(flipped, presets[n], atol=0.05):
            names.append(f"{n}~mirror")
            rows.append(flipped)
    return names, np.array(rows)


def _mirror_label(label: str, names: Sequence[str]) -> str:
    if label.endswith("~mirror"):
        return label[: -len("~mirror")]
    return f"{label}~mirror" if f"{label}~mirror" in names else label


# the softmax's L2 penalties (chosen on the person-disjoint folds: docs/analysis.md): the
# landmark and raw entries, and the appearance entries (6,330 of them: the face window's 1,080
# gradient histograms, the eye band's 2,772 and the face window's 2,478 texture histograms,
# each weakly informative: penalized more, so the landmarks keep their say)
LAMBDA = 0.03
APPEARANCE_LAMBDA = 1.0
LANDMARKS_LAMBDA = 0.003  # the same for the landmarks-only placement (fewer inputs, less penalty)
# the weight of the placement's own emotion posterior in the overall score of an emotion target
# (FittedModel.own_blend; chosen on the person-disjoint folds: docs/analysis.md)
OWN_BLEND = 0.5


def fit_placement(ex: Examples, presets: dict[str, np.ndarray], lam: float = LAMBDA,
                  per_area: bool = False, landmarks_only: bool = False,
                  look_lam: float = APPEARANCE_LAMBDA) -> dict:  # fmt: skip
    """A Placement's parameters fitted on examples: the spread, and a softmax over the basis
    poses on the whole descriptor (``per_area``: one per area on the area's own descriptor;
    ``landmarks_only``: without the appearance entries), each photo also mirrored (left and
    right alike), people and classes balanced (``_balanced_weights``); L2 ``lam`` on the
    landmark and raw entries, ``look_lam`` on the appearance entries."""
    from analysis.appearance import LOOK
    from analysis.features import FEATURES
    from analysis.fitted import DESCRIPTOR_INDEX, mirror_descriptor
    from analysis.scoring import AREAS

    names, basis = basis_poses(presets)
    delta = np.vstack([ex.delta, mirror_descriptor(ex.delta)])
    labels = list(ex.label) + [_mirror_label(lab, names) for lab in ex.label]
    y = np.array([names.index(lab) for lab in labels])
    w = _balanced_weights(np.array([lab.split("~")[0] for lab in labels]), None,
                          np.concatenate([ex.person, ex.person]))  # fmt: skip
    spread = np.std(delta, axis=0)
    spread = np.where(spread > 1e-6, spread, 1.0)
    z = delta / spread
    from analysis.fitted import DESCRIPTOR

    whole = tuple(n for n in DESCRIPTOR if not (landmarks_only and n in LOOK))
    groups = area_inputs() if per_area else {"face": whole}
    areas = []
    for area, inputs in groups.items():
        cols = [DESCRIPTOR_INDEX[n] for n in inputs]
        feats = AREAS[area] if per_area else FEATURES
        fidx = [FEATURES.index(f) for f in feats]
        pen = np.array([look_lam if n in LOOK else lam for n in inputs])
        weights = fit_softmax(z[:, cols], y, len(names), w, pen)
        areas.append({
            "name": area, "inputs": list(inputs), "features": list(feats), "kind": "softmax",
            "weights": np.round(weights, 4).tolist(), "basis": np.round(basis[:, fidx], 5).tolist(),
            "basis_names": names,
        })  # fmt: skip
    return {"spread": [float(f"{v:.5g}") for v in spread], "areas": areas}


def place(params: dict, delta: np.ndarray) -> np.ndarray:
    from analysis.fitted import _placement

    return _placement(params).place(delta)


def posteriors(params: dict, delta: np.ndarray) -> list[dict[str, float]]:
    """The placement's own emotion posterior of every descriptor delta (N, D)."""
    from analysis.fitted import _placement

    placement = _placement(params)
    return [placement.emotions(d) for d in delta]


def out_of_fold(ex: Examples, presets, k: int = 5, **kw) -> tuple[np.ndarray, list[dict]]:
    """Placed features (N, F) and own posteriors (N dicts) of every example by a placement
    fitted without its person."""
    oof = out_of_fold_fits(ex, presets, k, **kw)
    return oof.placed, oof.post


@dataclass(frozen=True, eq=False)
class OutOfFold:
    """Every example placed by a placement fitted without its person (``out_of_fold_fits``)."""

    placed: np.ndarray  # (N, F) placed features
    post: list[dict]  # (N) the placement's own posteriors
    placements: tuple[dict, ...]  # the k placements' parameters
    fold_of: dict[str, int]  # person -> the fold whose placement did not see them


def out_of_fold_fits(ex: Examples, presets, k: int = 5, **kw) -> OutOfFold:
    """``out_of_fold``, keeping the k placements (``k`` person-disjoint folds of ``ex``)."""
    fold = person_folds(ex.person, k)
    placed = np.zeros((len(ex.label), len(presets[PRESETS[0]])))
    post: list[dict] = [{}] * len(ex.label)
    placements = []
    for f in range(k):
        tr = fold != f
        params = fit_placement(_subset(ex, tr), presets, **kw)
        placements.append(params)
        placed[~tr] = place(params, ex.delta[~tr])
        for i, q in zip(np.flatnonzero(~tr), posteriors(params, ex.delta[~tr]), strict=True):
            post[i] = q
    return OutOfFold(placed, post, tuple(placements),
                     dict(zip(ex.person, (int(f) for f in fold), strict=True)))  # fmt: skip


# the calm photo's weights tried (``fit_calibration_weight``)
CALIBRATION_GRID = tuple(round(x, 2) for x in np.linspace(0.0, 1.0, 11))


def fit_calibration_weight(photos, desc, index, neutral, oof: OutOfFold) -> float:
    """The weight of a calm photo against the fitted ``neutral`` (``own_neutral``, landmarks
    and raw features; the look counts 0) under which the placement's own posterior of the
    right emotion is most likely on the calibrated pairs of the photos ``index`` (every pair
    of a photo and a different calm photo of the same person, ``calibrated_examples``), each
    placed by the placement of ``oof`` that did not see that person; the examples weighed as
    the fit weighs them (``_balanced_weights``). The best of ``CALIBRATION_GRID``; with no
    pairs, 0 (the fitted neutral alone)."""
    from analysis.fitted import _placement

    placements = [_placement(p) for p in oof.placements]
    best, best_ll = 0.0, -np.inf
    for w in CALIBRATION_GRID:
        ex = calibrated_examples(photos, desc, index, True, neutral, w)
        if not len(ex.label):
            return 0.0
        fold = np.array([oof.fold_of[p] for p in ex.person])
        ll = np.zeros(len(ex.label))
        for f, placement in enumerate(placements):
            for i in np.flatnonzero(fold == f):
                ll[i] = np.log(max(placement.emotions(ex.delta[i]).get(ex.label[i], 0.0), 1e-9))
        weights = _balanced_weights(ex.label, None, ex.person)
        mean = float((weights * ll).sum() / weights.sum())
        if mean > best_ll:
            best, best_ll = float(w), mean
    return best


def _subset(ex: Examples, mask) -> Examples:
    return Examples(ex.delta[mask], ex.label[mask], ex.person[mask], ex.photo[mask])


LEVELS = tuple(round(x, 2) for x in np.linspace(0.05, 0.95, 19))


def fit_scoring(placed: np.ndarray, labels: np.ndarray, presets) -> dict:
    """The meter's parameters from out-of-fold placements: per-feature weights (inverse
    within-emotion variance of placed - preset, mean 1 in each area), areas alike, and the
    half score (the RMS difference that scores 50): the equal-error point between real photos
    against their own emotion's preset and against the other presets (as many same-emotion
    pairs are further than it as other pairs are closer)."""
    from analysis.features import FEATURES
    from analysis.scoring import AREAS, area_rms

    target = np.array([presets[lab] for lab in labels])
    var = np.var(placed - target, axis=0)
    w = 1.0 / np.maximum(var, 1e-3)
    for names in AREAS.values():
        idx = [FEATURES.index(n) for n in names]
        w[idx] /= w[idx].mean()

    def rms(p, t):
        return float(np.sqrt(np.mean([area_rms(p - t, n, w) ** 2 for n in AREAS.values()])))

    same, other = [], []
    for p, lab in zip(placed, labels, strict=True):
        for name in SIX:
            (same if name == lab else other).append(rms(p, presets[name]))
    same, other = np.sort(same), np.sort(other)
    grid = np.linspace(0.05, 1.5, 291)
    miss = np.searchsorted(same, grid, side="right")  # same pairs within t
    false = np.searchsorted(other, grid, side="right")  # other pairs within t
    gap = np.abs((1 - miss / len(same)) - false / len(other))
    half = float(grid[int(np.argmin(gap))])
    return {
        "feature_weights": {f: round(float(v), 4) for f, v in zip(FEATURES, w, strict=True)},
        "area_weights": dict.fromkeys(AREAS, 1.0),
        "half_score": round(half, 4),
        "active_base": 0.35,
    }


def fit_human(photos: Sequence[Photo]) -> dict:
    """The human neutral (median raw features of the neutral photos) and range (per feature,
    the 90th percentile of |raw - neutral| over the expression photos) for features.py."""
    from analysis.features import FEATURES, raw_features

    faces = [p for p in photos if p.points is not None]
    raw = np.array([raw_features(p.points) for p in faces])
    calm = np.array([p.emotion == "neutral" for p in faces])
    neutral = np.median(raw[calm], axis=0)
    spread = np.quantile(np.abs(raw[~calm] - neutral), 0.9, axis=0)
    # sides alike (the R and L of a feature get their mean): mirroring must not change a score
    from analysis.features import MIRROR

    neutral = 0.5 * (neutral + neutral[list(MIRROR)])
    spread = 0.5 * (spread + spread[list(MIRROR)])
    return {"neutral": {f: round(float(v), 4) for f, v in zip(FEATURES, neutral, strict=True)},
            "range": {f: round(float(v), 4) for f, v in zip(FEATURES, spread, strict=True)}}  # fmt: skip


@dataclass(frozen=True, eq=False)
class Fitted:
    """The scoring fitted on some photos alone (``fit_core``): what ``fit_model`` ships, and
    what every fold of the validity check fits on its training people, by the same steps."""

    neutral: np.ndarray  # (D,) the median descriptor of the neutral photos
    prior: Examples  # the photos as deltas from it
    placement: dict  # the placement fitted on all of them
    placed_oof: np.ndarray  # (N, F) each photo placed by a placement fitted without its person
    post_oof: list[dict]  # and that placement's own posterior of it
    scoring: dict  # the meter, fitted on the out-of-fold placements (as the game meets faces)
    # one calm photo's weight against the fitted neutral (``fit_calibration_weight``)
    calibration_weight: float

    def model(self, presets, own_blend: float = OWN_BLEND) -> FittedModel:
        """A FittedModel of these parameters; its calm-face limit is ``calm_limit``'s on the
        out-of-fold placements, as the shipped one's."""
        from analysis.fitted import SCHEMA, FittedModel

        model = FittedModel({
            "schema": SCHEMA, "neutral": self.neutral.tolist(),
            "placements": {"prior": self.placement, "calibrated": self.placement},
            "scoring": {**self.scoring, "own_blend": own_blend},
            "presets": {n: np.asarray(v).tolist() for n, v in presets.items()},
            "distribution": {"levels": [0, 1], "same": [0, 100], "other": [0, 100]},
            "calm": {"limit": 0}, "calibration_weight": self.calibration_weight,
        })  # fmt: skip
        model.calm_limit = calm_limit(model, self.placed_oof, self.post_oof, self.prior.label)
        return model


def fit_core(photos: Sequence[Photo], desc: np.ndarray, index: Sequence[int], presets,
             k: int = 5) -> Fitted:  # fmt: skip
    """The human neutral, the placement, the meter and a calm photo's weight fitted on the
    photos ``index`` (with a face) alone. The meter and the weight are fitted on out-of-fold
    placements (``k`` person-disjoint folds of these photos): placements of faces the
    placement has not seen, as the game's are."""
    neutral = np.median(desc[[i for i in index if photos[i].emotion == "neutral"]], axis=0)
    prior = prior_examples(photos, desc, neutral, index)
    oof = out_of_fold_fits(prior, presets, k)
    return Fitted(neutral, prior, fit_placement(prior, presets), oof.placed, oof.post,
                  fit_scoring(oof.placed, prior.label, presets),
                  fit_calibration_weight(photos, desc, index, neutral, oof))  # fmt: skip


def calm_limit(model, placed: np.ndarray, post: Sequence[dict], labels: np.ndarray) -> float:
    """The calm-face check's limit: 90 % of the neutral photos among these placed faces (with
    their own posteriors) score at least it against the neutral preset."""
    neutral = model.presets["neutral"]
    s = [model.score(placed[i], neutral, emotions=post[i], emotion="neutral").overall
         for i in np.flatnonzero(np.asarray(labels) == "neutral")]  # fmt: skip
    return float(np.quantile(s, 0.1))


def fit_model(photos: Sequence[Photo], k: int = 5) -> dict:
    """Every parameter of analysis/fitted_params.json (see docs/analysis.md)."""
    from analysis.fitted import SCHEMA, FittedModel

    presets = preset_features()
    desc = descriptors(photos)
    found = [i for i, p in enumerate(photos) if p.points is not None]
    calib = calibrated_examples(photos, desc, found)
    log.info("fitting on %d photos (%d calibrated pairs)", len(found), len(calib.label))
    core = fit_core(photos, desc, found, presets, k)
    prior, placed_oof, post_oof = core.prior, core.placed_oof, core.post_oof
    params = {
        "schema": SCHEMA,
        "fitted_on": {
            "photos": len(photos),
            "faces": len(found),
            "people": len({photos[i].person for i in found}),
            "calibrated_pairs": len(calib.label),
        },  # fmt: skip
        "neutral": [float(f"{v:.5g}") for v in core.neutral],
        "placements": {
            "prior": core.placement,
            # a calibrated face: the prior's placement on (descriptor - the person's own calm
            # descriptor); one fitted on such pairs was worse (few people have them)
            "calibrated": "prior",
            # for a face without an image (its appearance unknown): the landmarks alone
            "landmarks": {
                **fit_placement(prior, presets, LANDMARKS_LAMBDA, landmarks_only=True),
                "spread": "prior",
            },
        },
        "calibration_weight": core.calibration_weight,
        "human": fit_human(photos),
        "scoring": {**core.scoring, "own_blend": OWN_BLEND},
        "presets": {n: np.round(v, 5).tolist() for n, v in presets.items()},
        "distribution": {"levels": list(LEVELS), "same": [], "other": []},
        "geometry_distribution": {"levels": list(LEVELS), "same": [], "other": []},
        "calm": {"limit": 0.0},
    }
    model = FittedModel(params)
    same, other = [], []
    for p, q, lab in zip(placed_oof, post_oof, prior.label, strict=True):
        for name, s in model.match(p, emotions=q):
            (same if name == lab else other).append(s.overall)
    params["distribution"]["same"] = [round(float(np.quantile(same, q)), 2) for q in LEVELS]
    params["distribution"]["other"] = [round(float(np.quantile(other, q)), 2) for q in LEVELS]
    g_same, g_other = [], []
    for p, lab in zip(placed_oof, prior.label, strict=True):
        for name, s in model.match(p):  # the geometry alone (no posterior)
            (g_same if name == lab else g_other).append(s.overall)
    params["geometry_distribution"]["same"] = [round(float(np.quantile(g_same, q)), 2)
                                               for q in LEVELS]  # fmt: skip
    params["geometry_distribution"]["other"] = [round(float(np.quantile(g_other, q)), 2)
                                                for q in LEVELS]  # fmt: skip
    params["calm"]["limit"] = round(calm_limit(model, placed_oof, post_oof, prior.label), 2)
    return params


# --- person-disjoint validity ------------------------------------------------------------------
def _auc(pos: np.ndarray, neg: np.ndarray) -> float:
    pos, neg = np.asarray(pos, dtype=np.float64), np.asarray(neg, dtype=np.float64)
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    order = np.argsort(np.concatenate([pos, neg]), kind="mergesort")
    ranks = np.empty(len(order))
    values = np.concatenate([pos, neg])[order]
    # average ranks for ties
    i = 0
    while i < len(values):
        j = i
        while j + 1 < len(values) and values[j + 1] == values[i]:
            j += 1
        ranks[order[i : j + 1]] = 0.5 * (i + j) + 1
        i = j + 1
    return float((ranks[: len(pos)].sum() - len(pos) * (len(pos) + 1) / 2) / (len(pos) * len(neg)))


@dataclass(frozen=True)
class Validity:
    """Figures of one condition ("prior" or "calibrated") on held-out people."""

    examples: int
    top1: float  # over all photos of the six classes
    top1_balanced: float  # the mean of the six classes' recalls
    per_class: dict[str, float]
    confusion: dict[str, dict[str, int]]  # true emotion -> predicted preset -> count
    auc_joy: float  # joy score: happy vs neutral photos
    auc_surprise: float
    fold_top1: tuple[float, ...]
    fold_auc_joy: tuple[float, ...]
    fold_auc_surprise: tuple[float, ...]


def _scores_against(model, placed: np.ndarray, presets, names, post=None) -> np.ndarray:
    """(N, len(names)) overall scores of placed faces (with their own posteriors ``post``, N
    dicts) against presets (either side)."""
    sub = {n: presets[n] for n in names}
    out = np.zeros((len(placed), len(names)))
    for i, p in enumerate(placed):
        ranked = dict(model.match(p, sub, emotions=None if post is None else post[i]))
        out[i] = [ranked[n].overall for n in names]
    return out


def fold_fits(photos, desc, presets, k: int = 5, inner: int = 5) -> list[Fitted]:
    """The validity check's folds: for each of ``k`` person-disjoint folds, the scoring fitted
    on the other folds' people alone (``fit_core``: as ``fit_model`` fits the shipped one,
    its meter on out-of-fold placements of the training people, ``inner`` folds of them)."""
    found = [i for i, p in enumerate(photos) if p.points is not None]
    fold_of = _fold_of(photos, found, k)
    return [fit_core(photos, desc, [i for i in found if fold_of[photos[i].person] != f], presets,
                     inner) for f in range(k)]  # fmt: skip


def _fold_of(photos, found, k: int) -> dict[str, int]:
    persons = np.array([photos[i].person for i in found])
    return dict(zip(persons, person_folds(persons, k), strict=True))


def _held_out(photos, desc, found, presets, calibrated: bool, k: int, blend=None,
              own_blend: float = OWN_BLEND, fits=None):  # fmt: skip
    """Scores (N, 6) of every held-out example against the six presets, with labels, folds.

    Per fold, everything is fitted on the training people only (``fold_fits``, or ``fits``
    already fitted): the human neutral, the placement, the meter, the calm-face limit.
    ``blend``: an optional hook (example photo indices (N,), labels, scores (N, 6), train
    mask) -> scores, e.g. a classifier's probabilities blended in."""
    fits = fold_fits(photos, desc, presets, k) if fits is None else fits
    fold_of = _fold_of(photos, found, k)
    all_scores, all_labels, all_folds, all_photos = [], [], [], []
    for f, core in enumerate(fits):
        test = [i for i in found if fold_of[photos[i].person] == f]
        model = core.model(presets, own_blend)
        if calibrated:
            # the game's calm-face check (its limit from the training people's neutral photos)
            calm = (lambda j, m=model: m.calm_check_descriptor(desc[j]).ok) if CALM_CHECK else None
            ex_te = calibrated_examples(photos, desc, test, False, core.neutral,
                                        core.calibration_weight, calm)  # fmt: skip
        else:
            ex_te = prior_examples(photos, desc, core.neutral, test)
        keep = np.isin(ex_te.label, SIX)
        placed = place(core.placement, ex_te.delta[keep])
        post = posteriors(core.placement, ex_te.delta[keep])
        all_scores.append(_scores_against(model, placed, presets, SIX, post))
        all_labels.append(ex_te.label[keep])
        all_folds.append(np.full(int(keep.sum()), f))
        all_photos.append(ex_te.photo[keep])
    scores = np.vstack(all_scores)
    labels, folds, src = (np.concatenate(a) for a in (all_labels, all_folds, all_photos))
    if blend is not None:
        scores = blend(src, labels, scores, folds)
    return scores, labels, folds


def validity(photos: Sequence[Photo], calibrated: bool = False, k: int = 5, blend=None,
             presets=None, own_blend: float = OWN_BLEND, desc=None,
             fits=None) -> Validity:  # fmt: skip
    """The issue's figures on person-disjoint folds (see ``_held_out``); ``desc``: the photos'
    descriptors when already computed (``descriptors``), ``fits`` the folds' fits
    (``fold_fits``: both conditions use the same)."""
    presets = presets or preset_features()
    desc = descriptors(photos) if desc is None else desc
    found = [i for i, p in enumerate(photos) if p.points is not None]
    scores, labels, folds = _held_out(photos, desc, found, presets, calibrated, k, blend,
                                      own_blend, fits)  # fmt: skip
    pred = np.array(SIX)[np.argmax(scores, axis=1)]
    per_class = {c: float(np.mean(pred[labels == c] == c)) if np.any(labels == c) else float("nan")
                 for c in SIX}  # fmt: skip
    confusion = {c: {p: int(np.sum((labels == c) & (pred == p))) for p in SIX} for c in SIX}

    def aucs(rows, emotion):
        s = scores[rows, SIX.index(emotion)]
        lab = labels[rows]
        return _auc(s[lab == emotion], s[lab == "neutral"])

    every = np.ones(len(labels), bool)
    return Validity(
        examples=len(labels),
        top1=float(np.mean(pred == labels)),
        top1_balanced=float(np.nanmean(list(per_class.values()))),
        per_class=per_class,
        confusion=confusion,
        auc_joy=aucs(every, "joy"),
        auc_surprise=aucs(every, "surprise"),
        fold_top1=tuple(float(np.mean(pred[folds == f] == labels[folds == f])) for f in range(k)),
        fold_auc_joy=tuple(aucs(folds == f, "joy") for f in range(k)),
        fold_auc_surprise=tuple(aucs(folds == f, "surprise") for f in range(k)),
    )


DEFAULT_OUT = Path(__file__).with_name("fitted_params.json")


def main(argv: Sequence[str] | None = None) -> int:

    parser = argparse.ArgumentParser(
        prog="python -m analysis.fit", description=__doc__.split("\n")[0]
    )
    parser.add_argument("data", type=Path, help="folder with labels.csv and images/")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="the parameter file to write")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    photos = load_photos(args.data, args.workers)
    params = fit_model(photos)
    # compact (one line): the appearance weights are thousands of numbers
    args.out.write_text(json.dumps(params, separators=(",", ":")) + "\n")
    log.info("wrote %s", args.out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
