"""Check the performance mapping (analysis.performance) on labelled photos, person-disjoint.

``python -m analysis.performance_fit ../shared/data/faces [--json]`` runs the cross-validation
of issue 15 on the folds of the scoring's validity check (analysis.fit: the same photos, the
same face search, the same 5 person-disjoint folds). Per fold, everything is fitted on the
other folds' people exactly as ``analysis.fit.validity`` fits it (``analysis.fit.fit_core``:
the human neutral, the placement, the meter on out-of-fold placements); then each held-out
photo

- is placed by that fold's model and ranked against the six presets: the ``match`` answer
  (its top-1 is ``analysis.fit.validity``'s figure, recomputed in the same run);
- becomes a pose with this mapping on that fold's model, the pose is solved on a character,
  and the preset whose target the fitted meter ranks first against the avatar's features is
  the ``become`` answer. The pose is made as the live mode makes it, with the reading check
  (``Performance.solved``); the mapping's own pose before it is kept too (``CHARACTER~unread``).

The mapping's weights (``analysis.performance.fitted_weights``: LIVELY, BLEND, SHARPEN, MIX,
TEMPERATURE) are chosen per fold on the *other* folds' photos (:func:`pick` over
:data:`GRID` on the selection character), so no photo's answer depends on a weight picked with
its own label. Printed: top-1, the mean of
the classes' figures, per class, the confusion, and the weights picked. ``bench/become.py``
reports the same figures (``buildaface bench --only become``). ``--morph`` prints only the
continuity figures (:func:`continuity`: does the avatar follow a face morphing from calm)."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

FOLDS = 5
# (LIVELY, BLEND, SHARPEN, MIX, TEMPERATURE) candidates (analysis.performance), chosen per fold
# on the other folds: the placement's probabilities as they are, sharpened, or the meter's
# scores at a temperature (the last follows a meter that blends in the placement's posterior)
GRID = (
    tuple((a, b, 1.0, 1.0, None) for b in (1.0, 1.3, 1.6) for a in (0.0, 0.1, 0.2, 0.3))
    + tuple((a, 1.0, 2.0, 1.0, None) for a in (0.1, 0.2))
    + tuple((a, b, 1.0, 1.0, t) for t in (2.0, 4.0) for b in (0.8, 1.0) for a in (0.1, 0.2))
)
SELECT_ON = "boy"  # the character the weights are chosen on (the presets' reference)
# The weights with the best top-1 on the training folds win; among exact ties (as many photos
# right) the livelier. (A first rule took the livelier weights while their top-1 was within
# half a point of the best: a child sees blinks and a raised brow; it cost 0.2 points on the
# held-out folds, below match's figure, docs/become.md.)
TOLERANCE = 0.0
UNREAD = "~unread"  # a character's answers before the reading check: Check("boy~unread", ...)


def pick(top1: Mapping[tuple, float], tolerance: float = TOLERANCE):
    """The weights to use (a GRID entry, LIVELY first) from each candidate's top-1: the largest
    LIVELY, then the best top-1, among those within ``tolerance`` of the best (0: the best,
    ties to the livelier)."""
    best = max(top1.values())
    near = [g for g, v in top1.items() if v >= best - tolerance]
    return max(near, key=lambda g: (g[0], top1[g]))


@dataclass
class Check:
    """Held-out answers of one kind (``what``: "match" or a character id) and neutral."""

    what: str
    calibrated: bool
    labels: list = field(default_factory=list)
    answers: list = field(default_factory=list)
    folds: list = field(default_factory=list)

    def add(self, label: str, answer: str, fold: int) -> None:
        self.labels.append(label)
        self.answers.append(answer)
        self.folds.append(fold)

    @property
    def total(self) -> int:
        return len(self.labels)

    @property
    def top1(self) -> float:
        """The share of photos whose answer is their label."""
        if not self.labels:
            return float("nan")
        return float(np.mean(np.array(self.labels) == np.array(self.answers)))

    def per_class(self) -> dict[str, float]:
        lab, ans = np.array(self.labels), np.array(self.answers)
        return {c: float(np.mean(ans[lab == c] == c)) for c in dict.fromkeys(self.labels)}

    @property
    def balanced(self) -> float:
        """The mean over classes of each class's top-1 (chance: 1 / classes)."""
        vals = list(self.per_class().values())
        return float(np.mean(vals)) if vals else float("nan")

    def confusion(self, classes: Sequence[str]) -> dict[str, dict[str, int]]:
        lab, ans = np.array(self.labels), np.array(self.answers)
        return {c: {p: int(np.sum((lab == c) & (ans == p))) for p in classes} for c in classes}

    def as_dict(self, classes: Sequence[str]) -> dict:
        return {
            "what": self.what,
            "calibrated": self.calibrated,
            "photos": self.total,
            "top1": round(self.top1, 4),
            "balanced": round(self.balanced, 4),
            "per_class": {k: round(v, 4) for k, v in self.per_class().items()},
            "confusion": self.confusion(classes),
        }


@dataclass
class Result:
    """Every check of one run, and the weights picked per fold."""

    checks: list[Check]
    picked: list[tuple]  # per fold, chosen on the other folds
    grid: dict  # GRID entry -> top-1 over every fold (the selection character)
    picked_all: tuple  # the same rule on every fold: what the constants should be
    pulls: dict = field(default_factory=dict)  # (character, calibrated) -> each photo's pull

    def get(self, what: str, calibrated: bool = False) -> Check:
        return next(c for c in self.checks if c.what == what and c.calibrated == calibrated)


def fold_model(photos, desc, train, presets, inner: int = 5):
    """The scoring fitted on the photos ``train`` only, as ``analysis.fit.validity`` fits a
    fold (``analysis.fit.fit_core``: its neutral, placement, meter and calm limit; the meter
    on ``inner`` person-disjoint folds of those photos), as a FittedModel."""
    from analysis import fit

    return fit.fit_core(photos, desc, train, presets, inner).model(presets)


def match_answer(model, d, neutral, presets) -> str:
    """``buildaface match``'s answer for a descriptor: the placed face ranked against the
    presets by the meter, with the placement's own posterior when the model blends it in."""
    placed = model.place_descriptor(d, neutral)
    own = getattr(model, "emotions_descriptor", None)
    if own is None:
        return model.match(placed, presets)[0][0]
    return model.match(placed, presets, emotions=own(d, neutral))[0][0]


def calibration_neutrals(photos, index) -> dict[int, int]:
    """For each photo, a *different* neutral photo of the same person (the first by file name,
    as analysis.fit's calibrated check pairs them): photo index -> neutral photo index."""
    by_person: dict[str, list[int]] = {}
    for i in sorted(index, key=lambda i: photos[i].file):
        if photos[i].emotion == "neutral":
            by_person.setdefault(photos[i].person, []).append(i)
    out = {}
    for i in index:
        others = [j for j in by_person.get(photos[i].person, []) if j != i]
        if others:
            out[i] = others[0]
    return out


def check(
    photos,
    characters: Mapping[str, object],
    poses: Mapping[str, object],
    k: int = FOLDS,
    grid: Sequence[tuple] = GRID,
    select_on: str = SELECT_ON,
    keep: Callable | None = None,
    read: bool = True,
    inner: int = 5,
) -> Result:
    """The person-disjoint check (see the module docstring) on every character, prior and
    calibrated. ``keep(character_id, photo_index, pose, answer)`` is called for every prior
    answer (the contact sheet). ``read``: the poses with the reading check (as the live mode
    makes them; the weights are chosen on the mapping's own poses, before it), their own
    answers before it kept as ``CHARACTER~unread``. ``inner``: the folds of each training set
    its meter is fitted on (out-of-fold placements: ``analysis.fit.fit_core``)."""
    from analysis import fit
    from analysis.avatar import AvatarFeatures
    from analysis.performance import Performance
    from analysis.reading import Reading
    from engine.solve import solve

    presets = fit.preset_features()
    desc = fit.descriptors(photos)
    found = [i for i, p in enumerate(photos) if p.points is not None]
    persons = np.array([photos[i].person for i in found])
    fold_of = dict(zip(persons, fit.person_folds(persons, k), strict=True))
    six = {n: presets[n] for n in fit.SIX}
    avatars = {cid: AvatarFeatures(ch, poses) for cid, ch in characters.items()}
    targets = {
        cid: {n: av.target(poses[n]).relative for n in fit.SIX} for cid, av in avatars.items()
    }
    select = select_on if select_on in characters else next(iter(characters))
    readings = {cid: Reading(ch, poses) for cid, ch in characters.items()} if read else {}
    kinds = ("match", *characters, *(c + UNREAD for c in readings))
    checks = {(w, c): Check(w, c) for w in kinds for c in (False, True)}
    pulls: dict[tuple[str, bool], list[float]] = {
        (w, c): [] for w in readings for c in (False, True)
    }
    # the selection character's answers for every candidate, per fold: (fold, label, answer)
    trial: dict[tuple, list[tuple[int, str, str]]] = {g: [] for g in grid}
    per_fold = []
    for f in range(k):
        train = [i for i in found if fold_of[photos[i].person] != f]
        test = [i for i in found if fold_of[photos[i].person] == f
                and fit.EMOTION_PRESET[photos[i].emotion] in fit.SIX]  # fmt: skip
        model = fold_model(photos, desc, train, presets, inner)
        cal = calibration_neutrals(photos, [i for i in found if fold_of[photos[i].person] == f])
        per_fold.append((f, test, model, cal))
        ch, av = characters[select], avatars[select]
        for g in grid:
            perf = Performance(ch.rig, poses, model, g)
            for i in test:
                rel = av.relative_joints(solve(ch.rig, perf.pose(desc[i])))
                answer = model.match(rel, targets[select])[0][0]
                trial[g].append((f, fit.EMOTION_PRESET[photos[i].emotion], answer))
    picked = []
    for f, test, model, cal in per_fold:
        # the weights picked on the other folds' photos
        g = pick({h: _top1([(lab, a) for ff, lab, a in trial[h] if ff != f]) for h in grid})
        picked.append(g)
        for i in test:
            label = fit.EMOTION_PRESET[photos[i].emotion]
            for calibrated in (False, True):
                if calibrated and i not in cal:
                    continue
                neutral = desc[cal[i]] if calibrated else None
                answer = match_answer(model, desc[i], neutral, six)
                checks[("match", calibrated)].add(label, answer, f)
        for cid, ch in characters.items():
            perf = Performance(ch.rig, poses, model, g, reading=readings[cid] if read else None)
            for i in test:
                label = fit.EMOTION_PRESET[photos[i].emotion]
                for calibrated in (False, True):
                    if calibrated and i not in cal:
                        continue
                    out = perf.solved(desc[i], desc[cal[i]] if calibrated else None)
                    rel = avatars[cid].relative_joints(out.joints)
                    answer = model.match(rel, targets[cid])[0][0]
                    checks[(cid, calibrated)].add(label, answer, f)
                    if out.read is not None:  # the mapping's own pose, before the pull
                        checks[(cid + UNREAD, calibrated)].add(label, out.read, f)
                        pulls[(cid, calibrated)].append(out.pull)
                    if keep is not None and not calibrated:
                        keep(cid, i, out.pose, answer)
        log.info("fold %d: %d photos, weights %s", f, len(test), g)
    table = {g: _top1([(lab, a) for _f, lab, a in trial[g]]) for g in grid}
    return Result(list(checks.values()), picked, table, pick(table), pulls)


def morph_pairs(photos) -> list[tuple[int, int]]:
    """(neutral photo, expressive photo) of the same person: each person's first neutral photo
    (by file name) with their first photo of each other class of the six."""
    from analysis.fit import EMOTION_PRESET, SIX

    order = sorted(range(len(photos)), key=lambda i: photos[i].file)
    first: dict[str, int] = {}
    for i in order:
        if photos[i].points is not None and photos[i].emotion == "neutral":
            first.setdefault(photos[i].person, i)
    pairs, seen = [], set()
    for i in order:
        p = photos[i]
        label = EMOTION_PRESET.get(p.emotion)
        if p.points is None or p.person not in first or label not in SIX or label == "neutral":
            continue
        if (p.person, label) not in seen:
            seen.add((p.person, label))
            pairs.append((first[p.person], i))
    return pairs


def pose_change(a, b) -> float:
    """The largest edit-point difference between two poses of the same canvas curves (as
    ``game.camera.performer.Performer.pose_distance``)."""
    return max(float(np.max(np.abs(c.points - b.curves[r].points))) for r, c in a.curves.items())


def morph_steps(perf, descriptors, pairs, steps: int = 40) -> dict[str, np.ndarray]:
    """Does the avatar follow a face continuously? Each pair's descriptors morphed linearly in
    ``steps`` steps (the prior neutral, mirrored as in the live mode): per sequence the largest
    change of any edit point from one step to the next (canvas units), and how many of its
    poses the reading check pulled."""
    largest, pulled = [], []
    for a, b in pairs:
        prev, worst, n = None, 0.0, 0
        for k in range(steps + 1):
            d = descriptors[a] + (descriptors[b] - descriptors[a]) * (k / steps)
            out = perf.solved(d, None, None, True)
            n += out.pull > 0
            if prev is not None:
                worst = max(worst, pose_change(prev, out.pose))
            prev = out.pose
        largest.append(worst)
        pulled.append(n)
    return {"largest": np.array(largest), "pulled": np.array(pulled)}


def continuity(photos, character, poses, model=None, steps: int = 40) -> dict[str, float]:
    """Bench figures of :func:`morph_steps` on the committed model, with the reading check and
    without it (``unread``), on :func:`morph_pairs` of the photos."""
    from analysis import fit
    from analysis.fitted import load_model
    from analysis.performance import Performance
    from analysis.reading import Reading

    model = model if model is not None else load_model()
    desc, pairs = fit.descriptors(photos), morph_pairs(photos)
    out: dict[str, float] = {"become.morph_sequences": float(len(pairs))}
    for tag, reading in (("", Reading(character, poses)), ("unread_", None)):
        m = morph_steps(
            Performance(character.rig, poses, model, reading=reading), desc, pairs, steps
        )
        out[f"become.morph_{tag}largest_step_max"] = round(float(m["largest"].max()), 4)
        out[f"become.morph_{tag}largest_step_median"] = round(float(np.median(m["largest"])), 4)
        if reading is not None:
            out["become.morph_pulled_sequences"] = round(float(np.mean(m["pulled"] > 0)), 4)
            out["become.morph_pulled_frames"] = round(
                float(m["pulled"].sum() / (len(pairs) * (steps + 1))), 4
            )
            largest = m["largest"]
        else:
            grew = largest / np.maximum(m["largest"], 1e-12)
            out["become.morph_step_growth_max"] = round(float(grew.max()), 3)
            out["become.morph_step_grew_1.5x"] = float(np.sum(grew >= 1.5))
    return out


def _top1(rows) -> float:
    return float(np.mean([lab == ans for lab, ans in rows])) if rows else float("nan")


def summary(result: Result, characters: Sequence[str]) -> dict[str, float | str]:
    """Bench figures: the match top-1 and the mapping's (mean over characters), prior and
    calibrated, per class, and the pooled confusion (a JSON string)."""
    from analysis.fit import SIX

    out: dict[str, float | str] = {}
    for calibrated, tag in ((False, "prior"), (True, "calibrated")):
        m = result.get("match", calibrated)
        sel = [result.get(c, calibrated) for c in characters]
        out[f"become.photos_{tag}"] = float(sel[0].total)
        out[f"become.match_top1_{tag}"] = round(m.top1, 4)
        out[f"become.top1_{tag}"] = round(float(np.mean([c.top1 for c in sel])), 4)
        out[f"become.balanced_{tag}"] = round(float(np.mean([c.balanced for c in sel])), 4)
        out[f"become.match_balanced_{tag}"] = round(m.balanced, 4)
        for lab in SIX:
            vals = [c.per_class().get(lab, np.nan) for c in sel]
            out[f"become.top1_{tag}.{lab}"] = round(float(np.nanmean(vals)), 4)
            out[f"become.match_top1_{tag}.{lab}"] = round(m.per_class().get(lab, np.nan), 4)
        pooled = Check("all", calibrated)
        for c in sel:
            for lab, ans, f in zip(c.labels, c.answers, c.folds, strict=True):
                pooled.add(lab, ans, f)
        out[f"become.confusion_{tag}"] = json.dumps(pooled.confusion(SIX), separators=(",", ":"))
        out[f"become.match_confusion_{tag}"] = json.dumps(m.confusion(SIX), separators=(",", ":"))
        for c in characters:
            out[f"become.top1_{tag}.{c}"] = round(result.get(c, calibrated).top1, 4)
        unread = [c for c in characters if any(k.what == c + UNREAD for k in result.checks)]
        if unread:  # before the reading check, and how far it pulled the poses
            vals = [result.get(c + UNREAD, calibrated).top1 for c in unread]
            out[f"become.unread_top1_{tag}"] = round(float(np.mean(vals)), 4)
            pulls = np.concatenate([result.pulls[(c, calibrated)] for c in unread])
            out[f"become.pulled_{tag}"] = round(float(np.mean(pulls > 0)), 4)
            out[f"become.pull_max_{tag}"] = round(float(pulls.max()), 4)
            out[f"become.pull_median_pulled_{tag}"] = (
                round(float(np.median(pulls[pulls > 0])), 4) if np.any(pulls > 0) else 0.0
            )
    out["become.weights_picked"] = json.dumps(result.picked)
    out["become.weights_all_folds"] = json.dumps(result.picked_all)
    out["become.grid_top1"] = json.dumps(
        {",".join(str(x) for x in g): round(v, 4) for g, v in result.grid.items()}
    )
    return out


def load_content():
    import content

    chars = {c: content.load_character(c) for c in content.shipped_ids()}
    poses = {n: content.load_preset(n) for n in content.PRESETS}
    return chars, poses


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.performance_fit")
    parser.add_argument("faces", help="the labelled photos folder (labels.csv, images/)")
    parser.add_argument("--json", action="store_true", help="every check in full")
    parser.add_argument("--morph", action="store_true",
                        help="only the continuity figures (continuity: morphs on the boy)")  # fmt: skip
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    from analysis.fit import SIX, load_photos

    photos = load_photos(Path(args.faces))
    chars, poses = load_content()
    if args.morph:
        figures = continuity(photos, chars.get(SELECT_ON) or next(iter(chars.values())), poses)
        sys.stdout.write(json.dumps(figures, indent=2) + "\n")
        return 0
    result = check(photos, chars, poses)
    if args.json:
        sys.stdout.write(json.dumps([c.as_dict(SIX) for c in result.checks], indent=2) + "\n")
    sys.stdout.write(json.dumps(summary(result, list(chars)), indent=2) + "\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
