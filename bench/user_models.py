"""User ONNX models benchmark: the per-frame cost of each real model in ../shared/models and the
validity of the score with vs without the emotion classifier (docs/analysis.md, "user models").

The models are loaded through the sidecars of docs/analysis.md's worked examples
(``doc_sidecar``), exactly as a user would write them. Without ../shared/models (or
``BUILDAFACE_USER_MODELS``) the group reports ``user_models.skipped``.

Figures:
- ``user_models.<model>_ms``: one call on a 640x480 frame (landmarks / classifier: one face
  crop; detector: the whole frame), median of 30; ``user_models.dlib_landmarks_ms`` and
  ``user_models.hog_detect_ms`` for reference;
- ``user_models.live_classifier_ms_per_frame``: the classifier's share of a live frame at
  ``classify_every`` = 5 (the Analyzer's default);
- validity, on the labelled photos (../shared/data/faces), person-disjoint folds: ``top1`` (the
  labelled emotion's preset ranked first by ``match``, six classes) and ``auc_joy`` (happiness
  vs neutral photos by their joy score), ``geometry`` alone and ``blended`` with the blend
  weight chosen on the training folds (``blend_weights``: each fold's choice). The committed
  fitted parameters saw these photos; ``python -m bench.user_models --fitted-validity`` runs
  bench/validity.py's per-fold refit with and without the classifier instead (minutes)."""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs" / "analysis.md"
MODEL_FILES = {
    "openseeface": "osf_lm0.onnx",
    "fer": "fer_minixception.onnx",
    "retinaface": "retinaface_640x640_opt.onnx",
}
DOC_KEYS = {"openseeface": "OpenSeeFace", "fer": "mini-Xception", "retinaface": "RetinaFace"}
CLASSES = ("happiness", "neutral", "surprise", "sadness", "anger", "disgust")
LABEL_TO_PRESET = {"happiness": "joy", "neutral": "neutral", "surprise": "surprise",
                   "sadness": "sadness", "anger": "anger", "disgust": "disgust", "fear": "fear"}  # fmt: skip
WEIGHTS = tuple(round(w, 2) for w in np.linspace(0.0, 1.0, 11))


def models_dir() -> Path:
    return Path(os.environ.get("BUILDAFACE_USER_MODELS", ROOT.parent / "shared" / "models"))


def faces_dir() -> Path:
    return Path(os.environ.get("BUILDAFACE_FACES", ROOT.parent / "shared" / "data" / "faces"))


def doc_sidecar(key: str) -> dict:
    """The sidecar JSON of docs/analysis.md's worked example whose heading names ``key``
    ("OpenSeeFace", "fer", "RetinaFace")."""
    text = DOCS.read_text(encoding="utf-8")
    for m in re.finditer(r"^#### Example: (.*)$", text, flags=re.M):
        if key.lower() in m.group(1).lower():
            block = re.search(r"```json\n(.*?)\n```", text[m.end() :], flags=re.S)
            if block:
                return json.loads(block.group(1))
    raise LookupError(f"docs/analysis.md has no worked example for {key!r}")


def install(key: str, folder: Path, sidecar: dict | None = None) -> Path:
    """Copy the real model ``key`` into ``folder`` with the docs' sidecar (or ``sidecar``)."""
    src = models_dir() / MODEL_FILES[key]
    dst = Path(folder) / src.name
    shutil.copyfile(src, dst)
    data = sidecar or doc_sidecar(DOC_KEYS[key])
    Path(str(dst) + ".json").write_text(json.dumps(data), encoding="utf-8")
    return dst


# --- validity -----------------------------------------------------------------------------------
def measure_photos(classifier, limit: int | None = None):
    """(labels, persons, placed features (N, F), label probabilities (N, K)) of the labelled
    photos whose face dlib finds (small crops upscaled to ~320 px and padded, as
    the old Become check did); features placed by the fitted scoring (analysis.fitted)
    from the prior neutral, as `buildaface match` does."""
    import csv

    from analysis.faces import DlibDetector, DlibLandmarker, pick_face
    from analysis.fitted import load_model
    from analysis.layouts import semantic_points

    with open(faces_dir() / "labels.csv", encoding="utf-8", newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r["emotion"] in CLASSES]
    if limit:
        rows = rows[:: max(len(rows) // limit, 1)]
    det, det_up, lm = DlibDetector(0, max_width=0), DlibDetector(1, max_width=0), DlibLandmarker()
    fitted = load_model()
    labels, persons, rel, probs = [], [], [], []
    for r in rows:
        img = cv2.imread(str(faces_dir() / "images" / r["file"]))
        if img is None:
            continue
        h, w = img.shape[:2]
        s = max(1.0, 320.0 / max(h, w))
        big = cv2.resize(img, None, fx=s, fy=s, interpolation=cv2.INTER_CUBIC) if s > 1 else img
        pad = int(0.25 * max(big.shape[:2]))
        big = cv2.copyMakeBorder(big, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
        grey = cv2.cvtColor(big, cv2.COLOR_BGR2GRAY)
        boxes = det.detect(grey)
        if len(boxes) == 0:
            boxes = det_up.detect(grey)
        if len(boxes) == 0:
            continue
        box = boxes[pick_face(boxes, grey.shape[1], grey.shape[0])]
        try:
            pts = semantic_points(lm.landmarks(big, grey, box), "ibug68")
            placed = fitted.place(pts, image=grey)
        except ValueError:
            continue
        if not np.all(np.isfinite(placed)):
            continue
        p = classifier.classify(big, box)
        labels.append(r["emotion"])
        persons.append(r["person"])
        rel.append(placed)
        probs.append([p[k] for k in classifier.labels])
    return np.array(labels), np.array(persons), np.array(rel), np.array(probs)


def _auc(pos: np.ndarray, neg: np.ndarray) -> float:
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    greater = (pos[:, None] > neg[None, :]).mean()
    ties = (pos[:, None] == neg[None, :]).mean()
    return float(greater + 0.5 * ties)


def validity(classifier, character: str = "boy", limit: int | None = None, folds: int = 5):
    """Top-1 and joy AUC with vs without the classifier on person-disjoint folds."""
    import content
    from analysis.avatar import AvatarFeatures
    from analysis.blend import blend
    from analysis.fit import person_folds
    from analysis.fitted import load_model
    from analysis.scoring import Score

    labels, persons, rel, probs = measure_photos(classifier, limit)
    presets = {n: content.load_preset(n) for n in content.PRESETS}
    avatar = AvatarFeatures(content.load_character(character), presets)
    targets = {n: avatar.target(p, n) for n, p in presets.items()}
    names = [n for n in targets if n in LABEL_TO_PRESET.values()]
    fitted = load_model()
    rels = {n: targets[n].relative for n in names}
    geometry = np.array([[dict(fitted.match(r, rels))[n].overall for n in names] for r in rel])
    emotion_p = np.array([
        [classifier.emotion_probabilities(dict(zip(classifier.labels, p, strict=True))).get(n, 0.0)
         for n in names] for p in probs
    ])  # fmt: skip

    def scores(w: float) -> np.ndarray:
        out = np.empty_like(geometry)
        for j, n in enumerate(names):
            for i in range(len(geometry)):
                s = Score(geometry[i, j], {}, None)
                out[i, j] = blend(s, targets[n].emotion, {n: emotion_p[i, j]}, w).overall
        return out

    table = {w: scores(w) for w in WEIGHTS}
    want = np.array([names.index(LABEL_TO_PRESET[lab]) for lab in labels])
    fold = person_folds(persons, folds)
    joy = names.index("joy")

    def top1(s, rows):
        return float(np.mean(np.argmax(s[rows], axis=1) == want[rows]))

    def auc(s, rows):
        lab = labels[rows]
        return _auc(s[rows][lab == "happiness", joy], s[rows][lab == "neutral", joy])

    chosen, test_rows = [], []
    blended = np.empty_like(geometry)
    for f in range(folds):
        train, test = fold != f, fold == f
        best = max(WEIGHTS, key=lambda w: (top1(table[w], train), -w))
        chosen.append(best)
        blended[test] = table[best][test]
        test_rows.append(test)
    every = np.ones(len(labels), bool)
    return {
        "user_models.validity_photos": float(len(labels)),
        "user_models.top1_geometry": round(top1(table[0.0], every), 3),
        "user_models.top1_blended": round(top1(blended, every), 3),
        "user_models.top1_classifier_alone": round(top1(table[1.0], every), 3),
        "user_models.auc_joy_geometry": round(auc(table[0.0], every), 3),
        "user_models.auc_joy_blended": round(auc(blended, every), 3),
        "user_models.blend_weights": ",".join(f"{w:g}" for w in chosen),
    }


def fer_on_fitted_validity(classifier) -> dict[str, float | str]:
    """bench/validity.py (the fitted scoring, fitted per fold on the training people only) with
    and without the classifier blended in, on the same folds: the blend weight is chosen on the
    training folds (by top-1) and applied to the held-out one (the ``blend`` hook)."""
    from analysis.faces import DlibDetector, DlibLandmarker, find_face
    from analysis.fit import SIX, load_photos
    from bench import validity as bv

    photos = load_photos(bv.faces_dir())
    det, lm = DlibDetector(), DlibLandmarker()
    cache: dict[int, np.ndarray] = {}
    chosen: list[float] = []

    def probs_of(i: int) -> np.ndarray:
        if i not in cache:
            img = cv2.imread(str(bv.faces_dir() / "images" / photos[i].file))
            face, _ = find_face(img, det, lm) if img is not None else (None, None)
            p = {} if face is None else classifier.emotion_probabilities(
                classifier.classify(img, face.box))  # fmt: skip
            cache[i] = np.array([p.get(n, 0.0) for n in SIX])
        return cache[i]

    def hook(src, labels, scores, folds):
        prob = np.array([probs_of(int(i)) for i in src])
        want = np.array([SIX.index(lab) for lab in labels])
        out = np.array(scores, dtype=np.float64)
        for f in np.unique(folds):
            tr, te = folds != f, folds == f

            def top1(w, rows=tr):
                mixed = (1 - w) * scores[rows] + w * 100.0 * prob[rows]
                return float(np.mean(np.argmax(mixed, axis=1) == want[rows]))

            best = max(WEIGHTS, key=lambda w: (top1(w), -w))
            chosen.append(best)
            out[te] = (1 - best) * scores[te] + best * 100.0 * prob[te]
        return out

    without = bv.figures(photos)
    with_ = bv.figures(photos, hook)
    out: dict[str, float | str] = {}
    for kind in ("prior", "calibrated"):
        for fig in ("top1", "top1_balanced", "auc_joy", "auc_surprise"):
            key = f"validity.{kind}.{fig}"
            out[f"user_models.fitted_{kind}_{fig}_without"] = without[key]
            out[f"user_models.fitted_{kind}_{fig}_with_fer"] = with_[key]
    out["user_models.fitted_blend_weights"] = ",".join(f"{w:g}" for w in chosen)
    return out


def fit_box_convention(limit: int = 400, seed: int = 7) -> dict:
    """RetinaFace box -> dlib box (shift, scale: medians over faces both detectors find) fitted
    on the people with an even name hash, then checked on the others: how many faces the head-pose
    gate turns away with the raw boxes and with the convention (``python -m
    bench.user_models --fit-box``)."""
    import csv
    import zlib
    from dataclasses import replace

    from analysis.detectors import BoxConvention
    from analysis.faces import DlibDetector, FaceTracker, iou
    from analysis.onnx_detector import OnnxDetector
    from analysis.onnx_models import load_model
    from analysis.pipeline import analyze_image

    with open(faces_dir() / "labels.csv", encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    rng = np.random.default_rng(seed)
    rows = [rows[i] for i in rng.choice(len(rows), min(limit, len(rows)), replace=False)]
    with tempfile.TemporaryDirectory() as tmp:
        retina = load_model(install("retinaface", Path(tmp)))
        hog = DlibDetector(upsample=1)
        fit_rows, check_rows = [], []
        shift, scale = [], []
        for r in rows:
            img = cv2.imread(str(faces_dir() / "images" / r["file"]))
            if img is None:
                continue
            odd = zlib.crc32(r["person"].encode()) % 2
            (check_rows if odd else fit_rows).append(img)
            if odd:
                continue
            raw = OnnxDetector(retina.path, replace(retina.spec, detector=replace(
                retina.spec.detector, box=BoxConvention())))  # fmt: skip
            rb, hb = raw.detect(img), hog.detect(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY))
            if len(rb) == 0 or len(hb) == 0:
                continue
            k = int(np.argmax([iou(b, hb[0]) for b in rb]))
            if iou(rb[k], hb[0]) < 0.3:
                continue
            size = rb[k][2:] - rb[k][:2]
            shift.append((0.5 * (hb[0][:2] + hb[0][2:]) - 0.5 * (rb[k][:2] + rb[k][2:])) / size)
            scale.append((hb[0][2:] - hb[0][:2]) / size)
        fitted = BoxConvention(tuple(np.round(np.median(shift, 0), 3)),
                               tuple(np.round(np.median(scale, 0), 3)))  # fmt: skip
        out = {"faces_fitted": len(shift), "shift": list(fitted.shift),
               "scale": list(fitted.scale), "check_photos": len(check_rows)}  # fmt: skip
        for name, conv in (("raw", BoxConvention()), ("fitted", fitted)):
            det = OnnxDetector(retina.path, replace(retina.spec, detector=replace(
                retina.spec.detector, box=conv)))  # fmt: skip
            tracker = FaceTracker(detector=det)
            gates = [analyze_image(img, tracker).gate.value for img in check_rows]
            out[f"gate_{name}"] = {g: gates.count(g) for g in sorted(set(gates))}
    return out


# --- cost -----------------------------------------------------------------------------------------
def _ms(fn, repeat: int = 30) -> float:
    from bench import median_ms

    return median_ms(fn, repeat=repeat, warmup=3)


def costs(folder: Path) -> dict[str, float]:
    from analysis.faces import DlibDetector
    from analysis.onnx_models import load_model
    from bench import count
    from bench.analysis import recorded_sequence

    frames = recorded_sequence(count(40, 5))
    frame = frames[0]
    grey = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
    hog = DlibDetector()
    box = hog.detect(grey)[0]
    out = {
        "user_models.hog_detect_ms": _ms(lambda: hog.detect(grey), 10),
        "user_models.dlib_landmarks_ms": _ms(lambda: DLIB.landmarks(frame, grey, box)),
    }
    osf = load_model(install("openseeface", folder))
    fer = load_model(install("fer", folder))
    retina = load_model(install("retinaface", folder))
    out["user_models.openseeface_ms"] = _ms(lambda: osf.landmarks(frame, grey, box))
    out["user_models.fer_ms"] = _ms(lambda: fer.classify(frame, box))
    out["user_models.retinaface_ms"] = _ms(lambda: retina.detect(frame), 10)
    # the classifier's share of a live frame (Analyzer default classify_every = 5)
    from analysis.pipeline import Analyzer

    def live(classifier):
        analyzer = Analyzer(classifier=classifier, mirrored=True)
        t0 = time.perf_counter()
        for i, f in enumerate(frames):
            analyzer.process(f, i / 30)
        return (time.perf_counter() - t0) * 1000.0 / len(frames), analyzer.classifications

    without, _ = live(None)
    with_, runs = live(fer)
    out["user_models.live_ms_per_frame_without_classifier"] = round(without, 2)
    out["user_models.live_ms_per_frame_with_classifier"] = round(with_, 2)
    out["user_models.live_frames"] = float(len(frames))
    out["user_models.live_classifier_runs"] = float(runs)
    # RetinaFace as the live tracker's detector (full detections; HOG confirms tracked faces)
    from analysis.faces import FaceTracker

    analyzer = Analyzer(FaceTracker(detector=retina), mirrored=True)
    times = []
    from bench import count

    for i, f in enumerate(recorded_sequence(count(120, 5))):
        t0 = time.perf_counter()
        analyzer.process(f, i / 30)
        times.append((time.perf_counter() - t0) * 1000.0)
    out["user_models.live_ms_median_retinaface_detector"] = round(float(np.median(times)), 2)
    out["user_models.live_ms_p95_retinaface_detector"] = round(float(np.percentile(times, 95)), 2)
    return out


DLIB = None


def run(validity_limit: int | None = 600) -> dict[str, float | str]:
    global DLIB
    from analysis.faces import DlibLandmarker

    if not all((models_dir() / f).is_file() for f in MODEL_FILES.values()):
        return {"user_models.skipped": f"no real models in {models_dir()}"}
    cv2.setNumThreads(1)
    DLIB = DlibLandmarker()
    with tempfile.TemporaryDirectory() as tmp:
        out: dict[str, float | str] = dict(costs(Path(tmp)))
        from bench import quick

        if quick():
            out["user_models.validity_skipped"] = "a quick (smoke) run"
        elif (faces_dir() / "labels.csv").is_file():
            from analysis.onnx_models import load_model

            out.update(validity(load_model(install("fer", Path(tmp))), limit=validity_limit))
        else:
            out["user_models.validity_skipped"] = f"no labelled photos in {faces_dir()}"
    return out


if __name__ == "__main__":  # pragma: no cover
    import sys

    if "--fitted-validity" in sys.argv:
        with tempfile.TemporaryDirectory() as tmp:
            from analysis.onnx_models import load_model

            fer = load_model(install("fer", Path(tmp)))
            print(json.dumps(fer_on_fitted_validity(fer), indent=2))
    elif "--fit-box" in sys.argv:
        print(json.dumps(fit_box_convention(), indent=2))
    else:
        print(json.dumps(run(None if "--all" in sys.argv else 600), indent=2))
