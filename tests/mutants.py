"""The mutation check (``make mutants``): plant known bugs, one at a time, in a copy of the tree
and run the tests that should catch each; report the plants that survive.

    python -m tests.mutants [--only ID ...] [--report docs/mutants.md] [--keep]

Every plant is an exact text replacement (``old`` must occur exactly once in ``file``, else
the plant is *stale*: the code moved and the plant needs updating) plus the test files or
node ids relevant to it. The copy is the working tree's tracked and untracked files (not .venv,
not ignored files); each plant runs ``pytest -x`` on its tests there, with bytecode caching
off so a reverted plant can never leave a stale .pyc behind. The untouched copy runs every
plant's tests first (the baseline): a plant counts only against tests that pass without it.

Exit status: 0 when every plant is caught, 1 when one survives or is stale, 2 when the
baseline fails. Not part of ``make test``: it runs each plant's tests (minutes).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Plant:
    id: str
    what: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...]


PERFORMANCE_TESTS = ("tests/analysis/test_performance.py",)
FITTED_TESTS = ("tests/analysis/test_fitted.py", "tests/analysis/test_known_answers.py")
TEXTURE_TESTS = ("tests/analysis/test_texture.py", "tests/analysis/test_appearance.py")

PLANTS = (
    Plant(
        "compare-weights-from-difference",
        "compare: the area weights read from the difference instead of the target",
        "analysis/scoring.py",
        "min(area_rms(target, n, weights), 1.0)",
        "min(area_rms(diff, n, weights), 1.0)",
        ("tests/analysis/test_scoring.py", "tests/analysis/test_known_answers.py"),
    ),
    Plant(
        "compare-100-only-by-shortcut",
        "compare: the overall formula falls short of 100, hidden by the identical-features case",
        "analysis/scoring.py",
        "/ sum(area_w.values())",
        "/ (sum(area_w.values()) + 0.05)",
        ("tests/analysis/test_scoring.py", "tests/analysis/test_known_answers.py"),
    ),
    Plant(
        "left-eye-from-right",
        "raw_features: eye_open_L measured on the right eye (a wink reads as both eyes)",
        "analysis/features.py",
        'y("eye_top_L") - y("eye_bottom_L"),',
        'y("eye_top_R") - y("eye_bottom_R"),',
        ("tests/analysis/test_features.py", "tests/analysis/test_known_answers.py"),
    ),
    Plant(
        "tangent-beyond-p-aux",
        "eq. 3.6: the 'nothing beyond p_aux' limit removed from tangent_project",
        "engine/surface.py",
        "keep = ~outward | (dist <= offset)",
        "keep = ~outward | (dist <= np.inf)",
        ("tests/engine/test_equations.py",),
    ),
    Plant(
        "edit-points-floor",
        "eq. 3.1: edit point indices truncated instead of rounded",
        "engine/curve.py",
        "return np.floor(exact + 0.5).astype(np.int64)",
        "return np.floor(exact).astype(np.int64)",
        ("tests/engine/test_equations.py",),
    ),
    Plant(
        "canvas-no-y-flip",
        "eq. 3.4: the canvas y (down) mapped to model y (up) without the flip",
        "engine/canvas.py",
        """    p = np.array(points, dtype=np.float64)
    p[:, 1] = canvas.y0 + canvas.y1 - p[:, 1]
    return affine_map(""",
        """    p = np.array(points, dtype=np.float64)
    return affine_map(""",
        ("tests/engine/test_equations.py",),
    ),
    Plant(
        "skinning-sign",
        "translation skinning subtracts the joint offsets",
        "engine/skinning.py",
        "    return vertices + weights.matrix @ np.asarray(offsets, dtype=np.float64)",
        "    return vertices - weights.matrix @ np.asarray(offsets, dtype=np.float64)",
        ("tests/engine/test_skinning_camera.py",),
    ),
    Plant(
        "hint-text-missing",
        "a hint sentence missing from HINT_TEXTS (Portuguese would show 'Smile more')",
        "game/camera/texts.py",
        '    ("lip_corner_lift", 1, False, None): N_("Smile more"),\n',
        "",
        ("tests/game/test_mirror.py::test_every_hint_has_a_translatable_sentence",),
    ),
    Plant(
        "timelines-set-null",
        "timelines' foreign key ON DELETE SET NULL: a deleted child's timelines survive",
        "game/storage/migrations.py",
        """CREATE TABLE timelines (
                id {pk},
                child_id {ref} REFERENCES children(id) ON DELETE CASCADE,""",
        """CREATE TABLE timelines (
                id {pk},
                child_id {ref} REFERENCES children(id) ON DELETE SET NULL,""",
        ("tests/storage/test_storage.py",),
    ),
    Plant(
        "time-to-success-none",
        "a successful attempt without a matching score gets no time_to_success",
        "game/storage/store.py",
        "if success and time_to_success is None:",
        "if False and time_to_success is None:",
        ("tests/game/test_therapist.py",),
    ),
    Plant(
        "log-warns-every-event",
        "an unwritable interaction log retries (and warns) at every event",
        "game/eventlog.py",
        """                self._failed = True
                log.warning("interaction log disabled""",
        """                log.warning("interaction log disabled""",
        ("tests/game/test_settings_log_sound.py",),
    ),
    Plant(
        "webcam-close-no-join",
        "WebcamSource.close leaves its thread running",
        "analysis/frames.py",
        "        self._thread.join(timeout=2.0)\n        self.state = SourceState.CLOSED",
        "        self.state = SourceState.CLOSED",
        ("tests/analysis/test_frames.py",),
    ),
    Plant(
        "retarget-neutral",
        "retarget draws every tile in the neutral pose",
        "game/cli/render.py",
        "        joints = _solve(character, pose)\n        tiles.append(",
        "        joints = None\n        tiles.append(",
        ("tests/render/test_cli.py::test_retarget_and_contact_sheet",),
    ),
    Plant(
        "gif-fixed-delay",
        "GIF frames get one rounded delay (15 fps plays at 16.7)",
        "game/cli/render.py",
        "                    gif.add(frame, delay)",
        "                    gif.add(frame, int(round(1000 / args.fps)))",
        ("tests/render/test_cli.py::test_a_gif_at_15_fps_plays_at_15_fps",),
    ),
    Plant(
        "import-parts-ignored",
        "imported characters' auto weights ignore their parts (pupils stretch)",
        "content/package.py",
        "                parts=parts,\n",
        "                parts=None,\n",
        ("tests/content/test_import.py",),
    ),
    Plant(
        "static-parts-weighted",
        "auto weights: the static parts (eyeballs, teeth, hair) keep their distance weights",
        "engine/weights.py",
        "    dense[static] = 0.0\n",
        "",
        ("tests/engine/test_weights_parts.py", "tests/content/test_import.py"),
    ),
    Plant(
        "import-parts-from-cwd",
        "a setup's relative parts path resolved against the current folder",
        "content/importer.py",
        "file = file if file.is_absolute() else setup_path.parent / file",
        "file = file",
        ("tests/content/test_import.py",),
    ),
    Plant(
        "render-may-import-game",
        "engine/render/ may import game (its banned-api list loses 'game')",
        "engine/render/ruff.toml",
        '"game".msg = "lower layers never import game/ (DESIGN §1)."\n',
        "",
        ("tests/test_project.py",),
    ),
    Plant(
        "bench-may-import-pygame",
        "every bench module exempt from the layer rules",
        "pyproject.toml",
        '"bench/*.py" = ["T20"]',
        '"bench/*.py" = ["T20", "TID251"]',
        ("tests/test_project.py",),
    ),
    Plant(
        "pin-fixed-salt",
        "every PIN hashed with the same salt",
        "game/security.py",
        "salt = secrets.token_bytes(16) if salt is None else salt",
        'salt = b"0123456789abcdef" if salt is None else salt',
        ("tests/storage/test_security.py",),
    ),
    # the fitted scoring (issue 11)
    Plant(
        "against-calm-diluted",
        "against_calm: p(emotion) diluted by every other emotion, not only against a calm face",
        "analysis/fitted.py",
        'other = float(posterior.get("neutral", 0.0))',
        "other = 1.0 - p",
        FITTED_TESTS,
    ),
    Plant(
        "calibration-weight-ignored",
        "a calm photo counts fully (weight 1) instead of at the fitted calibration_weight",
        "analysis/fitted.py",
        "w = self.calibration_weight if weight is None else float(weight)",
        "w = 1.0 if weight is None else float(weight)",
        (*FITTED_TESTS, "tests/analysis/test_cli.py"),
    ),
    Plant(
        "calm-look-at-landmark-weight",
        "own_neutral: the calm face's look counts at the landmarks' weight, not its own",
        "analysis/fitted.py",
        "out[..., look] = look_weight * own[..., look] + (1.0 - look_weight) * pop[..., look]",
        "out[..., look] = weight * own[..., look] + (1.0 - weight) * pop[..., look]",
        (*FITTED_TESTS, "tests/analysis/test_cli.py"),
    ),
    Plant(
        "calibration-weight-not-tried",
        "fit_calibration_weight scores every weight of its grid at the fitted neutral alone",
        "analysis/fit.py",
        "ex = calibrated_examples(photos, desc, index, True, neutral, w)",
        "ex = calibrated_examples(photos, desc, index, True, neutral, 0.0)",
        FITTED_TESTS,
    ),
    Plant(
        "person-balance-inverse",
        "a person's n photos of a class weigh 1/n each (every person alike), not n ** -0.5",
        "analysis/fit.py",
        "own = (kcounts.astype(np.float64) ** -PERSON_BALANCE)[kinv]",
        "own = (kcounts.astype(np.float64) ** -1.0)[kinv]",
        FITTED_TESTS,
    ),
    Plant(
        "auc-tie-not-half",
        "the AUC counts a tie as a loss (ranks of tied scores not averaged)",
        "analysis/fit.py",
        "ranks[order[i : j + 1]] = 0.5 * (i + j) + 1",
        "ranks[order[i : j + 1]] = i + 1",
        FITTED_TESTS,
    ),
    Plant(
        "mirror-label-kept",
        "fit_placement: a mirrored one-sided face keeps its pose's label, not the mirrored pose",
        "analysis/fit.py",
        'return f"{label}~mirror" if f"{label}~mirror" in names else label',
        "return label",
        FITTED_TESTS,
    ),
    Plant(
        "meter-weights-from-sd",
        "fit_scoring: the feature weights the inverse spread, not the inverse variance",
        "analysis/fit.py",
        "w = 1.0 / np.maximum(var, 1e-3)",
        "w = 1.0 / np.maximum(np.sqrt(var), 1e-3)",
        FITTED_TESTS,
    ),
    Plant(
        "calm-limit-median",
        "calm_limit: the median neutral photo's score, refusing half the calm faces",
        "analysis/fit.py",
        "return float(np.quantile(s, 0.1))",
        "return float(np.quantile(s, 0.5))",
        FITTED_TESTS,
    ),
    # the performance capture (issue 15, "Become the character")
    Plant(
        "perf-weights-not-centred",
        "the meter's softmax weights not centred at the neutral (a calm face is not the neutral)",
        "analysis/performance.py",
        "return soft(face) - soft(rest)",
        "return soft(face)",
        PERFORMANCE_TESTS,
    ),
    Plant(
        "perf-sharpened-unnormalized",
        "the sharpened probabilities not normalized before they mix",
        "analysis/performance.py",
        "return (1.0 - self.mix) * p + self.mix * q / q.sum(axis=-1, keepdims=True)",
        "return (1.0 - self.mix) * p + self.mix * q",
        PERFORMANCE_TESTS,
    ),
    Plant(
        "perf-lively-not-mirrored",
        "the child's own landmark moves paired face to face in the mirror mode",
        "analysis/performance.py",
        "descriptor_shape(d), descriptor_shape(own), self.joints, mirrored",
        "descriptor_shape(d), descriptor_shape(own), self.joints, False",
        PERFORMANCE_TESTS,
    ),
    Plant(
        "perf-not-clipped",
        "the edit-point moves not clipped to the presets' reach",
        "analysis/performance.py",
        "return np.clip(total, self.low, self.high)",
        "return total",
        PERFORMANCE_TESTS,
    ),
    Plant(
        "perf-first-any-class",
        "the reading's first answer taken among every preset, not the reading's classes",
        "analysis/performance.py",
        'ok = [k for k, n in enumerate(names) if n.split("~")[0] in classes]',
        "ok = list(range(len(names)))",
        PERFORMANCE_TESTS,
    ),
    Plant(
        "still-search-no-pad",
        "the still-photo search pads a tight crop by nothing",
        "analysis/faces.py",
        "    pad: float = 0.3",
        "    pad: float = 0.0",
        FITTED_TESTS,
    ),
    # the appearance's texture (issue 11)
    Plant(
        "lbp-strictly-brighter",
        "a neighbour's bit set only when strictly brighter than the pixel (equal ones dropped)",
        "analysis/texture.py",
        ">= centre).astype(np.intp) << k",
        "> centre).astype(np.intp) << k",
        TEXTURE_TESTS,
    ),
    Plant(
        "lbp-mirror-rotated",
        "the mirror image's code taken as the code turned half a circle, not reflected",
        "analysis/texture.py",
        "<< ((4 - k) % 8) for k in range(8))",
        "<< ((k + 4) % 8) for k in range(8))",
        TEXTURE_TESTS,
    ),
    Plant(
        "lbp-not-rooted",
        "the cells' shares used as they are, not square-rooted",
        "analysis/texture.py",
        "return np.sqrt(cells).reshape(-1)",
        "return cells.reshape(-1)",
        TEXTURE_TESTS,
    ),
)


def _tree_files() -> list[str]:
    out = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout
    return [f for f in out.decode().split("\0") if f and (ROOT / f).is_file()]


def copy_tree(dest: Path) -> None:
    for rel in _tree_files():
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, target)


def run_tests(copy: Path, tests, env) -> tuple[int, float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests],
        cwd=copy,
        env=env,
        capture_output=True,
        text=True,
    )
    tail = (proc.stdout + proc.stderr).strip().splitlines()[-3:]
    return proc.returncode, time.perf_counter() - t0, " / ".join(tail)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.mutants", description=__doc__)
    parser.add_argument("--only", nargs="*", default=[], help="plant ids (default: all)")
    parser.add_argument("--report", type=Path, help="write the results as a Markdown table")
    parser.add_argument("--keep", action="store_true", help="keep the copy of the tree")
    args = parser.parse_args(argv)
    plants = [p for p in PLANTS if not args.only or p.id in args.only]
    unknown = set(args.only) - {p.id for p in PLANTS}
    if unknown:
        parser.error(f"no plant {', '.join(sorted(unknown))}")
    copy = Path(tempfile.mkdtemp(prefix="buildaface-mutants-"))
    cache = Path(tempfile.mkdtemp(prefix="buildaface-mutants-cache-"))
    env = dict(
        os.environ,
        PYTHONPATH=str(copy),
        PYTHONDONTWRITEBYTECODE="1",
        SDL_VIDEODRIVER="offscreen",
        SDL_AUDIODRIVER="dummy",
        BUILDAFACE_CACHE_DIR=str(cache),
    )
    rows = []
    try:
        copy_tree(copy)
        tests = sorted({t for p in plants for t in p.tests})
        rc, secs, tail = run_tests(copy, tests, env)
        print(f"baseline: {len(tests)} test targets, rc {rc} in {secs:.0f} s", flush=True)
        if rc != 0:
            print(f"the tests fail without any plant: {tail}", file=sys.stderr)
            return 2
        for plant in plants:
            path = copy / plant.file
            original = path.read_text(encoding="utf-8")
            if original.count(plant.old) != 1:
                rows.append(
                    (
                        plant,
                        "stale",
                        0.0,
                        f"the text to replace occurs {original.count(plant.old)}×",
                    )
                )
                print(f"{plant.id}: STALE", flush=True)
                continue
            path.write_text(original.replace(plant.old, plant.new), encoding="utf-8")
            try:
                rc, secs, tail = run_tests(copy, plant.tests, env)
            finally:
                path.write_text(original, encoding="utf-8")
            verdict = "caught" if rc == 1 else "survived" if rc == 0 else f"error (rc {rc})"
            rows.append((plant, verdict, secs, tail))
            print(f"{plant.id}: {verdict.upper()} in {secs:.0f} s", flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(copy, ignore_errors=True)
        shutil.rmtree(cache, ignore_errors=True)
    caught = sum(1 for _, v, _, _ in rows if v == "caught")
    print(f"{caught} of {len(rows)} plants caught")
    if args.report:
        lines = [
            "# The mutation check (`make mutants`)",
            "",
            "Written by `python -m tests.mutants --report docs/mutants.md` (tests/mutants.py): each",
            "plant is a known bug put into a copy of the tree, one at a time, with the tests that",
            "should catch it run on that copy. *caught*: a test failed; *survived*: every test",
            "passed with the bug in (a hole in the tests); *stale*: the planted text is no longer in",
            "the code (update the plant). Add a plant for every bug a test should have caught.",
            "",
            "Before issue 16 these survived the suite: `compare-weights-from-difference`,",
            "`compare-100-only-by-shortcut`, `left-eye-from-right`, `tangent-beyond-p-aux`,",
            "`hint-text-missing`, `timelines-set-null` (on PostgreSQL), `time-to-success-none`,",
            "`log-warns-every-event`, `retarget-neutral` (tests that accepted a wrong answer) and",
            "`gif-fixed-delay`, `import-parts-*`, `render-may-import-game`, `bench-may-import-pygame`",
            "(no test at all). The PostgreSQL cases run when `BUILDAFACE_TEST_PG_URL` is set.",
            "The fitted scoring's plants (issue 11, from `against-calm-diluted` on) first ran with",
            "`against-calm-diluted`, `calm-look-at-landmark-weight` and `still-search-no-pad`",
            "surviving (nothing tested against_calm, own_neutral's look weight or the still",
            "search's padding); `mirror-label-kept`, `meter-weights-from-sd` and",
            "`calm-limit-median` came with their known-answer tests. The performance capture's",
            "(issue 15, `perf-*`) first ran with `perf-sharpened-unnormalized` surviving (the",
            "committed meter's mapping never sharpens, so no test reached it).",
            "",
            f"Last run: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
            f"{caught} of {len(rows)} plants caught.",
            "",
            "| plant | the bug | tests run | result |",
            "|---|---|---|---|",
            *(
                f"| `{p.id}` | {p.what} | {', '.join(f'`{t}`' for t in p.tests)} | {v} |"
                for p, v, _, _ in rows
            ),
        ]
        args.report.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return 0 if caught == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
