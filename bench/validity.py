"""Validity benchmark (issue 11): how right the fitted scoring is about real faces of people it
was not fitted on. ``buildaface bench --only validity --json``.

On the labelled photos (``../shared/data/faces``, or ``BUILDAFACE_FACES_DIR``), with five
person-disjoint folds (no person in both): for each fold the human neutral, the placement, the
meter and the calm-face limit are fitted on the other folds' people only, by the same steps as
the shipped fit (analysis.fit.fit_core: the meter on out-of-fold placements of those people,
so a fold costs six placement fits), then the held-out photos are scored against the six
presets (joy, neutral, surprise, sadness, anger, disgust).

Figures (``validity.``): ``face_found`` (the still-photo search; ``face_found_plain`` the photo
as it is, the old path), then for ``prior`` (a lone photo, the fitted human neutral) and
``calibrated`` (each photo with a different neutral photo of the same person; two neutral
photos are the negatives): ``top1`` (right emotion ranked first, all photos of the six classes),
``top1_balanced`` (the mean of the six classes' recalls), ``top1_<class>``, ``auc_joy`` (the joy
score, happy vs neutral photos), ``auc_surprise``, their spread over the folds (``*_fold_sd``),
and ``confusion`` (true -> predicted counts, a JSON string); ``calibration_weight_folds``
the weight of a calm photo each fold fitted (a JSON list).

An optional emotion classifier can be blended in (the ``blend`` hook of analysis.fit.validity:
``run(blend=fn)``, fn(photo indices, labels, scores (N, 6), folds) -> scores)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np


def faces_dir() -> Path:
    env = os.environ.get("BUILDAFACE_FACES_DIR")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "shared" / "data" / "faces"


def figures(photos, blend=None, k: int = 5) -> dict[str, float | str]:
    from analysis.fit import SIX, descriptors, fold_fits, preset_features, validity

    out: dict[str, float | str] = {}
    found = [p.found_by is not None for p in photos]
    out["validity.photos"] = float(len(photos))
    out["validity.face_found"] = round(float(np.mean(found)), 4)
    out["validity.face_found_plain"] = round(
        float(np.mean([p.found_by == "plain" for p in photos])), 4
    )
    presets = preset_features()
    desc = descriptors(photos)
    fits = fold_fits(photos, desc, presets, k)  # the same fits for both conditions
    # each fold's fitted weight of a calm photo (analysis.fit.fit_calibration_weight)
    out["validity.calibration_weight_folds"] = json.dumps([f.calibration_weight for f in fits])
    for kind in ("prior", "calibrated"):
        v = validity(photos, kind == "calibrated", k, blend, presets, desc=desc, fits=fits)
        pre = f"validity.{kind}."
        out[pre + "examples"] = float(v.examples)
        out[pre + "top1"] = round(v.top1, 4)
        out[pre + "top1_balanced"] = round(v.top1_balanced, 4)
        for c in SIX:
            out[pre + f"top1_{c}"] = round(v.per_class[c], 4)
        out[pre + "auc_joy"] = round(v.auc_joy, 4)
        out[pre + "auc_surprise"] = round(v.auc_surprise, 4)
        out[pre + "top1_fold_sd"] = round(float(np.std(v.fold_top1)), 4)
        out[pre + "auc_joy_fold_sd"] = round(float(np.nanstd(v.fold_auc_joy)), 4)
        out[pre + "auc_surprise_fold_sd"] = round(float(np.nanstd(v.fold_auc_surprise)), 4)
        out[pre + "confusion"] = json.dumps(v.confusion, separators=(",", ":"))
    return out


def run(blend=None) -> dict[str, float | str]:
    from bench import quick

    data = faces_dir()
    if not (data / "labels.csv").is_file():
        return {"validity.skipped": f"no labelled photos in {data}"}
    if quick():
        return {"validity.skipped": "a quick (smoke) run"}
    from analysis.fit import load_photos

    return figures(load_photos(data), blend)


if __name__ == "__main__":  # pragma: no cover
    print(json.dumps(run(), indent=2))
