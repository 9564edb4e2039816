"""Fit and check the performance mapping (analysis.performance) on labelled photos.

``python -m analysis.performance_fit ../shared/data/faces`` finds the face in every photo,
measures each photo's face-frame shape, and writes ``analysis/performance.json``: the human
neutral shape (median of the neutral photos) and, per emotion, the statistics of the joints'
driver displacements. The game never needs the photos.

``python -m analysis.performance_fit ../shared/data/faces --check`` runs the person-disjoint
cross-validation of issue 15 (5 folds, no person in two folds): each held-out photo becomes a
pose with the mapping fitted on the other folds, the pose is solved on a character, and the
preset whose target scores highest against the avatar's features (``analysis.scoring``) is
that photo's answer. Printed: how often it is the photo's label, per class, and the confusion.
``bench/become.py`` reports the same figures (``buildaface bench --only become``)."""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import logging
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from analysis.performance import (
    LABEL_PRESET,
    PARAMS_PATH,
    HumanModel,
    Performance,
    face_shape,
    joint_displacements,
    neutral_shape,
)

log = logging.getLogger(__name__)

CLASSES = ("happiness", "neutral", "surprise", "sadness", "anger", "disgust")  # as issue 11
FOLDS = 5


# --- photos --------------------------------------------------------------------------------------
def find_points(image: np.ndarray, detector, detector_up, landmarker) -> np.ndarray | None:
    """Semantic points (S, 2) of the main face of a photo (BGR), or None.

    Small web crops are upscaled to ~320 px and padded by a quarter (edge pixels repeated) so
    dlib's detector finds tight crops; a second pass upsamples inside dlib."""
    import cv2

    from analysis.faces import pick_face
    from analysis.layouts import semantic_points

    h, w = image.shape[:2]
    s = max(1.0, 320.0 / max(h, w))
    big = cv2.resize(image, None, fx=s, fy=s, interpolation=cv2.INTER_CUBIC) if s > 1 else image
    pad = int(0.25 * max(big.shape[:2]))
    big = cv2.copyMakeBorder(big, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
    grey = cv2.cvtColor(big, cv2.COLOR_BGR2GRAY)
    boxes = detector.detect(grey)
    if len(boxes) == 0:
        boxes = detector_up.detect(grey)
    if len(boxes) == 0:
        return None
    k = pick_face(boxes, grey.shape[1], grey.shape[0])
    landmarks = (landmarker.landmarks(big, grey, boxes[k]) - pad) / s
    return semantic_points(landmarks, landmarker.layout)


@dataclass(frozen=True, eq=False)
class PhotoSet:
    """Labelled photos measured once: ``shapes`` (N, S, 2) face-frame shapes (NaN where no face
    was found), ``labels`` and ``persons`` (N,), ``files`` (N,)."""

    files: np.ndarray
    labels: np.ndarray
    persons: np.ndarray
    shapes: np.ndarray
    found: np.ndarray = field(default=None)

    def __post_init__(self) -> None:
        object.__setattr__(self, "found", np.all(np.isfinite(self.shapes), axis=(1, 2)))


def _cache_path(root: Path, rows: Sequence[dict]) -> Path:
    import platformdirs

    key = hashlib.sha1(
        ("performance/1\n" + "\n".join(f"{r['file']},{r['emotion']}" for r in rows)).encode()
    ).hexdigest()[:16]
    return Path(platformdirs.user_cache_dir("buildaface")) / f"faces-{key}.npz"


def load_photos(root: str | Path, cache: bool = True, limit: int | None = None) -> PhotoSet:
    """Every photo of ``root/labels.csv`` (the first ``limit``) measured (cached in the user
    cache folder)."""
    import cv2

    from analysis.faces import DlibDetector, DlibLandmarker

    root = Path(root)
    with open(root / "labels.csv", encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))[:limit]
    path = _cache_path(root, rows)
    if cache and path.exists():
        try:
            with np.load(path, allow_pickle=False) as z:
                return PhotoSet(z["files"], z["labels"], z["persons"], z["shapes"])
        except (OSError, ValueError, KeyError) as exc:
            log.info("photo cache %s not used: %s", path, exc)
    det, det_up, lm = DlibDetector(0, max_width=0), DlibDetector(1, max_width=0), DlibLandmarker()
    shapes = np.full((len(rows), 23, 2), np.nan)
    for i, r in enumerate(rows):
        img = cv2.imread(str(root / "images" / r["file"]))
        if img is None:
            continue
        pts = find_points(img, det, det_up, lm)
        if pts is None:
            continue
        try:
            shapes[i] = face_shape(pts)
        except ValueError:
            continue
    photos = PhotoSet(
        np.array([r["file"] for r in rows]),
        np.array([r["emotion"] for r in rows]),
        np.array([r["person"] for r in rows]),
        shapes,
    )
    if cache:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            np.savez(path, files=photos.files, labels=photos.labels, persons=photos.persons,
                     shapes=photos.shapes)  # fmt: skip
        except OSError as exc:
            log.info("photo cache not written: %s", exc)
    return photos


# --- fitting -------------------------------------------------------------------------------------
def fit(photos: PhotoSet, joints: tuple[str, ...], rows=None, source: str = "") -> HumanModel:
    """The human statistics from the photos ``rows`` (default: all with a face)."""
    rows = np.flatnonzero(photos.found) if rows is None else np.asarray(rows)
    rows = rows[photos.found[rows]]
    neutral_rows = rows[photos.labels[rows] == "neutral"]
    if len(neutral_rows) == 0:
        raise ValueError("fitting needs neutral photos")
    neutral = neutral_shape(photos.shapes[neutral_rows])
    disp = np.stack([joint_displacements(photos.shapes[i], neutral, joints) for i in rows])
    return HumanModel.from_displacements(neutral, joints, disp, photos.labels[rows], source)


def person_folds(persons: np.ndarray, k: int = FOLDS) -> np.ndarray:
    """A fold index (N,) per photo, no person in two folds; folds balanced by photo count
    (people sorted by photo count, each given to the emptiest fold)."""
    names, counts = np.unique(persons, return_counts=True)
    order = sorted(range(len(names)), key=lambda i: (-counts[i], names[i]))
    sizes = np.zeros(k)
    fold_of = {}
    for i in order:
        f = int(np.argmin(sizes))
        fold_of[names[i]] = f
        sizes[f] += counts[i]
    return np.array([fold_of[p] for p in persons])


def calibration_neutrals(photos: PhotoSet) -> dict[int, int]:
    """For each photo, a *different* neutral photo of the same person (what a calibration
    gives), when the person has one: photo index -> neutral photo index."""
    out = {}
    by_person: dict[str, list[int]] = {}
    for i in np.flatnonzero(photos.found & (photos.labels == "neutral")):
        by_person.setdefault(str(photos.persons[i]), []).append(int(i))
    for i in np.flatnonzero(photos.found):
        others = [j for j in by_person.get(str(photos.persons[i]), []) if j != i]
        if others:
            out[int(i)] = others[0]
    return out


# --- checking -------------------------------------------------------------------------------------
@dataclass
class Check:
    """Cross-validated figures for one character and one neutral kind."""

    character: str
    calibrated: bool
    total: int = 0
    right: int = 0
    confusion: dict = field(default_factory=dict)  # label -> answer -> count

    def add(self, label: str, answer: str) -> None:
        self.total += 1
        self.right += int(LABEL_PRESET[label] == answer)
        row = self.confusion.setdefault(label, {})
        row[answer] = row.get(answer, 0) + 1

    @property
    def top1(self) -> float:
        """The share of photos whose answer is their label."""
        return self.right / self.total if self.total else float("nan")

    @property
    def balanced(self) -> float:
        """The mean over classes of each class's top-1 (chance: 1 / classes)."""
        vals = list(self.per_class().values())
        return float(np.mean(vals)) if vals else float("nan")

    def per_class(self) -> dict[str, float]:
        out = {}
        for label, row in self.confusion.items():
            n = sum(row.values())
            out[label] = row.get(LABEL_PRESET[label], 0) / n if n else float("nan")
        return out

    def as_dict(self) -> dict:
        return {
            "character": self.character,
            "calibrated": self.calibrated,
            "photos": self.total,
            "top1": round(self.top1, 4),
            "per_class": {k: round(v, 4) for k, v in sorted(self.per_class().items())},
            "confusion": self.confusion,
        }


def nearest_preset(perf: Performance, avatar, targets: Mapping[str, np.ndarray], pose) -> str:
    """The preset whose target scores highest against the avatar posed with ``pose``."""
    from analysis.scoring import compare
    from engine.solve import solve

    rel = avatar.relative_joints(solve(perf.rig, pose))
    scores = {n: compare(rel, t, mirrored=False).overall for n, t in targets.items()}
    return max(scores, key=scores.get)


def check(
    photos: PhotoSet,
    characters: Mapping[str, object],
    presets: Mapping[str, object],
    classes: Sequence[str] = CLASSES,
    k: int = FOLDS,
    keep=None,
    gain_scale: float | None = None,
) -> list[Check]:
    """Person-disjoint k-fold check on every character, uncalibrated and calibrated.

    ``keep(character_id, photo_index, pose, answer)`` is called for every answer (for the
    contact sheet)."""
    from analysis.avatar import AvatarFeatures

    folds = person_folds(photos.persons, k)
    in_class = np.isin(photos.labels, list(classes)) & photos.found
    cal = calibration_neutrals(photos)
    answer_names = [LABEL_PRESET[c] for c in classes]
    results = {(cid, c): Check(cid, c) for cid in characters for c in (False, True)}
    for cid, ch in characters.items():
        avatar = AvatarFeatures(ch, presets)
        targets = {n: avatar.target(presets[n]).relative for n in answer_names if n in presets}
        for f in range(k):
            train = np.flatnonzero((folds != f) & photos.found)
            human = fit(photos, tuple(j.name for j in ch.rig.joints), train)
            perf = (
                Performance(ch.rig, presets, human)
                if gain_scale is None
                else Performance(ch.rig, presets, human, gain_scale)
            )
            for i in np.flatnonzero((folds == f) & in_class):
                for calibrated in (False, True):
                    if calibrated and i not in cal:
                        continue
                    neutral = photos.shapes[cal[i]] if calibrated else None
                    pose = perf.pose(photos.shapes[i], neutral)
                    answer = nearest_preset(perf, avatar, targets, pose)
                    results[(cid, calibrated)].add(str(photos.labels[i]), answer)
                    if keep is not None and not calibrated:
                        keep(cid, int(i), pose, answer)
    return list(results.values())


def summary(checks: Sequence[Check]) -> dict[str, float]:
    """Bench figures: mean top-1 over characters, uncalibrated and calibrated, and per class."""
    out: dict[str, float] = {}
    for calibrated, tag in ((False, "prior"), (True, "calibrated")):
        sel = [c for c in checks if c.calibrated == calibrated and c.total]
        if not sel:
            continue
        out[f"become.top1_{tag}"] = round(float(np.mean([c.top1 for c in sel])), 4)
        labels = sorted({lab for c in sel for lab in c.confusion})
        for lab in labels:
            vals = [c.per_class().get(lab, np.nan) for c in sel]
            out[f"become.top1_{tag}.{lab}"] = round(float(np.nanmean(vals)), 4)
        out[f"become.photos_{tag}"] = sel[0].total
    return out


def _load_content():
    import content

    chars = {c.id: content.load_character(c.id) for c in content.list_characters()}
    presets = {n: content.load_preset(n) for n in content.PRESETS}
    return chars, presets


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.performance_fit")
    parser.add_argument("faces", help="the labelled photos folder (labels.csv, images/)")
    parser.add_argument("--out", default=str(PARAMS_PATH), help="the parameter file to write")
    parser.add_argument("--check", action="store_true", help="cross-validate instead")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    photos = load_photos(args.faces)
    chars, presets = _load_content()
    if args.check:
        checks = check(photos, chars, presets)
        if args.json:
            sys.stdout.write(json.dumps([c.as_dict() for c in checks], indent=2) + "\n")
        else:
            for c in checks:
                sys.stdout.write(json.dumps(c.as_dict()) + "\n")
            sys.stdout.write(json.dumps(summary(checks), indent=2) + "\n")
        return 0
    rig = next(iter(chars.values())).rig
    human = fit(photos, tuple(j.name for j in rig.joints), source=Path(args.faces).name)
    Path(args.out).write_text(json.dumps(human.to_dict(), indent=1) + "\n", encoding="utf-8")
    log.info("wrote %s (%d photos with a face of %d)", args.out, int(photos.found.sum()),
             len(photos.files))  # fmt: skip
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
