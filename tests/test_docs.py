"""The docs check: every `buildaface …` command line shown in README.md and docs/*.md runs.

Each line is taken as written, in a temp folder with small real inputs:

- ``[optional parts]`` are left out (the shortest form of the line runs), ``a|b`` runs ``a``;
- placeholders (``IMG``, ``C``, ``face.glb``, ``M.onnx``… see PLACEHOLDERS) become real files
  made here (the astronaut photo, the boy's surface, a tiny ONNX model);
- every ``--option`` the line names, optional ones and other alternatives included, must be in
  the command's ``--help``;
- a bare ``buildaface NAME`` that needs arguments names a command, and ``buildaface NAME
  --option`` with no value names an option: its ``--help`` must work and list it;
- ``play`` and ``kiosk`` must still be running after a few seconds (offscreen, a fresh data
  folder), then their process group gets SIGTERM (not stopped within 30 s: a failure);
- ``bench`` runs once, every default group, with ``BUILDAFACE_BENCH_QUICK=1`` (a smoke run),
  and must report no failed group; a line naming a module outside the default groups runs it
  the same way.

A line that cannot be made runnable fails with what is missing: fix the doc or add the
placeholder here."""

from __future__ import annotations

import json
import os
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```.*?^```", re.S | re.M)
SPAN = re.compile(r"`(buildaface [^`]+)`")
PLAY_ALIVE_S = 6.0
TIMEOUT_S = 300


def documented_lines() -> list[tuple[str, str]]:
    """(where, command line) for every `buildaface …` in a code span or a fenced block."""
    found = []
    for doc in DOCS:
        text = doc.read_text(encoding="utf-8")
        for block in FENCE.findall(text):
            joined = re.sub(r"\\\n\s*", " ", block)  # shell continuation lines
            for line in joined.splitlines()[1:-1]:
                line = line.strip()
                if line.startswith("buildaface "):
                    found.append((doc.name, re.split(r"\s+#\s", line)[0].strip()))
        for span in SPAN.findall(FENCE.sub("", text)):
            found.append((doc.name, " ".join(span.split())))
    unique = {}
    for where, line in found:
        unique.setdefault(line, where)
    return [(where, line) for line, where in unique.items()]


LINES = documented_lines()


def test_the_docs_show_commands():
    assert len(LINES) >= 25, LINES  # the extraction itself works


# ------------------------------------------------------------------------------- inputs
def _astronaut(path: Path) -> Path:
    from PIL import Image
    from skimage import data

    Image.fromarray(data.astronaut()).save(path)
    return path


def _landmark_model(folder: Path) -> Path:
    """A tiny 98-point (WFLW) ONNX model with its sidecar: it always answers the synthetic
    face of tests/analysis/conftest.py, placed in the crop (onnx.helper, no download)."""
    import onnx
    from onnx import TensorProto, helper

    from analysis.layouts import LAYOUTS, SEMANTIC_INDEX
    from analysis.onnx_models import sidecar_path
    from tests.analysis.conftest import synthetic_face

    template = np.full((98, 2), 0.5)
    face = synthetic_face(mouth_open=0.2)
    unit = np.stack([0.5 + 0.4 * face[:, 0], 0.25 - 0.4 * face[:, 1]], axis=1)
    for name, idx in LAYOUTS["wflw98"][1].items():
        template[list(idx)] = unit[SEMANTIC_INDEX[name]]
    nodes = [  # landmarks = 0 · mean(input) + template
        helper.make_node("ReduceMean", ["input"], ["m"], axes=[1, 2, 3], keepdims=1),
        helper.make_node("Reshape", ["m", "shape"], ["m2"]),
        helper.make_node("MatMul", ["m2", "W"], ["z"]),
        helper.make_node("Add", ["z", "B"], ["landmarks"]),
    ]
    inits = [
        helper.make_tensor("shape", TensorProto.INT64, [2], [1, 1]),
        helper.make_tensor("W", TensorProto.FLOAT, [1, 196], [0.0] * 196),
        helper.make_tensor("B", TensorProto.FLOAT, [196], template.reshape(-1).tolist()),
    ]
    graph = helper.make_graph(
        nodes,
        "docs",
        [helper.make_tensor_value_info("input", TensorProto.FLOAT, [1, 3, 112, 112])],
        [helper.make_tensor_value_info("landmarks", TensorProto.FLOAT, [1, 196])],
        inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    path = folder / "M.onnx"
    onnx.save(model, str(path))
    sidecar = {
        "schema": "buildaface.onnx-model/1",
        "role": "landmarks",
        "name": "tiny 98-point model",
        "input": {"name": "input", "layout": "NCHW", "colour": "rgb", "size": [112, 112],
                  "scale": 1 / 255, "mean": [0.5] * 3, "std": [0.5] * 3, "crop": 1.0},
        "output": {"name": "landmarks", "kind": "points", "space": "crop_unit", "layout": "wflw98"},
    }  # fmt: skip
    sidecar_path(path).write_text(json.dumps(sidecar))
    return path


def _face_setup(folder: Path) -> tuple[Path, Path]:
    """The boy's reference surface as face.glb and a setup naming his joints."""
    import content
    from content.importer import SETUP_SCHEMA

    boy = content.load_character("boy")
    glb = folder / "face.glb"
    boy.rig.surface.export(glb)
    setup = {
        "schema": SETUP_SCHEMA,
        "id": "docs_face",
        "joints": {j.name: list(j.neutral) for j in boy.rig.joints},
    }
    (folder / "setup.json").write_text(json.dumps(setup))
    return glb, folder / "setup.json"


def _timeline(path: Path) -> Path:
    import content
    from engine.timeline import Timeline, save_timeline

    poses = [content.load_preset("neutral"), content.load_preset("joy")]
    save_timeline(path, Timeline.from_durations(poses, [0.2, 0.0]))
    return path


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A temp folder holding every input the documented lines name, and their environment."""
    folder = tmp_path_factory.mktemp("docs_check")
    (folder / "docs").mkdir()
    image = _astronaut(folder / "IMG.png")
    glb, setup = _face_setup(folder)
    pose = folder / "POSE.json"
    import content
    from engine.pose import save_pose

    save_pose(pose, content.load_preset("surprise"))
    places = {
        "IMG": image.name,
        "IMAGE": image.name,
        "M.onnx": _landmark_model(folder).name,
        "C": "boy",
        "POSE.json": pose.name,
        "PRESET": "joy",
        "face.glb": glb.name,
        "setup.json": setup.name,
        "DIR": "imported",
        "t.json": _timeline(folder / "t.json").name,
        "WxH": "480x320",
        "OUT.png": "annotated.png",
        "NAME": "docs pose",
    }
    env = dict(
        os.environ,
        SDL_VIDEODRIVER="offscreen",
        SDL_AUDIODRIVER="dummy",
        BUILDAFACE_DATA_DIR=str(folder / "data"),
        BUILDAFACE_BENCH_QUICK="1",
        PYTHONPATH=str(ROOT),
    )
    return folder, places, env


# ------------------------------------------------------------------------------- running
PLACEHOLDER = re.compile(r"^[A-Z][A-Z0-9_]*(\.[a-z]+)?$|^[A-Z]x[A-Z]$")


def runnable(line: str, places: dict[str, str]) -> list[str]:
    """The argv of the shortest form of ``line`` (see the module docstring)."""
    bare = re.sub(r"\[[^\]]*\](\.\.\.)?", " ", line)
    argv = []
    for token in shlex.split(bare)[1:]:
        token = token.split("|")[0] if "|" in token and not token.startswith("-") else token
        if token in places:
            token = places[token]
        elif PLACEHOLDER.match(token):
            pytest.fail(f"{line!r}: no input for the placeholder {token!r} (add it to workdir)")
        argv.append(token)
    return argv


def _cli(argv, folder, env, timeout=TIMEOUT_S):
    return subprocess.run(
        [sys.executable, "-m", "game", *argv],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _command(argv: list[str]) -> list[str]:
    """The (sub)command words of argv: ["pose", "solve"], ["render"], []."""
    words = []
    for token in argv:
        if token.startswith("-") or (words and words[0] != "pose") or len(words) == 2:
            break
        words.append(token)
    return words


def _options_are_in_help(line, argv, folder, env):
    words = _command(argv)
    alternatives = [words]
    if len(words) == 2 and "|" in line.split()[2]:
        alternatives = [[words[0], w] for w in line.split()[2].split("|")]
    for cmd in alternatives:
        helptext = _cli([*cmd, "--help"], folder, env, timeout=60)
        assert helptext.returncode == 0, f"{line!r}: {' '.join(cmd)} --help\n{helptext.stderr}"
        if cmd == words:
            for option in re.findall(r"(?<![\w-])--[a-z][a-z-]*", line):
                assert option in helptext.stdout, f"{line!r}: {option} is not an option"


_bench_groups: set[str] = set()


def _bench_modules() -> set[str]:
    """Every benchmark `--only` accepts: the modules of bench/ with a run()."""
    return {
        p.stem
        for p in (ROOT / "bench").glob("*.py")
        if p.stem != "__init__" and "\ndef run(" in p.read_text(encoding="utf-8")
    }


def _bench_json(groups: list[str], folder, env) -> dict:
    argv = ["bench", "--json", *(["--only", ",".join(groups)] if groups else [])]
    run = _cli(argv, folder, env)
    assert run.returncode == 0, f"{argv} (quick)\n{run.stdout[-2000:]}{run.stderr[-3000:]}"
    figures = json.loads(run.stdout)
    assert not [k for k in figures if k.endswith(".error")], figures
    return figures


def _run_bench(line, argv, folder, env):
    from bench import GROUPS

    named = re.search(r"--only\s+([\w,]+)", line)
    groups = set(named.group(1).split(",")) if named else set(GROUPS)
    unknown = groups - set(GROUPS) - _bench_modules()
    assert not unknown, f"{line!r}: no bench group {unknown}"
    if not _bench_groups:  # every default group once, quick
        _bench_groups.update(k.split(".")[0] for k in _bench_json([], folder, env))
    extra = sorted(groups - _bench_groups)  # a module outside the default set: its own run
    if extra:
        _bench_groups.update(k.split(".")[0] for k in _bench_json(extra, folder, env))
    assert groups <= _bench_groups, f"{line!r}: the bench run gave no figures for {groups}"


def _run_long(line, argv, folder, env):
    """A command that runs until stopped (the game, the kiosk supervisor and its game): it
    must still be running after PLAY_ALIVE_S; then its whole process group is stopped."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "game", *argv],
        cwd=folder,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group: a supervisor's game goes with it
    )
    try:
        deadline = time.monotonic() + PLAY_ALIVE_S
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"{line!r} stopped (rc {proc.returncode}) within {PLAY_ALIVE_S} s:\n{err}")
    finally:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass  # the group is gone already
        try:
            proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)  # never leave a game running (CI waits for it)
            proc.communicate()
            pytest.fail(f"{line!r} did not stop within 30 s of SIGTERM")


@pytest.mark.parametrize("where, line", LINES, ids=[f"{w}: {ln}" for w, ln in LINES])
def test_documented_command_runs(where, line, workdir):
    folder, places, env = workdir
    argv = runnable(line, places)
    if argv and argv[0] not in ("--help", "--version"):
        _options_are_in_help(line, argv, folder, env)
    if argv[:1] == ["bench"]:
        return _run_bench(line, argv, folder, env)
    if argv[:1] in (["play"], ["kiosk"]):
        return _run_long(line, argv, folder, env)
    run = _cli(argv, folder, env)
    words = _command(argv)
    if run.returncode == 2 and argv == words and "required" in run.stderr:
        return  # a bare command name (its --help ran above)
    if run.returncode == 2 and all(t.startswith("--") for t in argv[len(words) :]):
        return  # `buildaface match --neutral` in prose names an option (checked in --help)
    assert run.returncode == 0, f"{where}: {line!r} → {argv}\n{run.stdout[-2000:]}{run.stderr}"


# ------------------------------------------------------------------------------- tables
MATCH_PHOTOS = {
    "scikit-image's astronaut": lambda folder: _astronaut(folder / "astronaut.png"),
    "matplotlib's Grace Hopper": lambda folder: Path(
        __import__("matplotlib.cbook").cbook.get_sample_data("grace_hopper.jpg", asfileobj=False)
    ),
}


def _match_table() -> tuple[list[str], dict[str, list[list[tuple[str, int]]]]]:
    """docs/analysis.md's `buildaface match` table: characters, photo -> top three per one."""
    text = (ROOT / "docs" / "analysis.md").read_text(encoding="utf-8")
    rows = [ln for ln in text.splitlines() if ln.startswith("| ")]
    header = next(ln for ln in rows if ln.startswith("| photo |"))
    characters = [c.strip() for c in header.strip("|").split("|")[1:]]
    table = {}
    for ln in rows:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        label = next((p for p in MATCH_PHOTOS if cells[0].startswith(p)), None)
        if label:
            table[label] = [
                [(pose, int(v)) for pose, v in re.findall(r"(\w+) (\d+)", cell)]
                for cell in cells[1:]
            ]
    return characters, table


def test_the_match_table_in_analysis_md_reproduces(tmp_path, capsys):
    from game.cli import main

    characters, table = _match_table()
    assert characters == ["boy", "girl", "cat", "blu"] and set(table) == set(MATCH_PHOTOS)
    for label, cells in table.items():
        image = MATCH_PHOTOS[label](tmp_path)
        for character, documented in zip(characters, cells, strict=True):
            assert main(["match", "--image", str(image), "--character", character, "--json"]) == 0
            ranking = json.loads(capsys.readouterr().out)["ranking"][:3]
            got = [(r["pose"], round(r["overall"])) for r in ranking]
            stale = f"docs/analysis.md's match table, {label} on {character}: now {got}"
            assert [p for p, _ in got] == [p for p, _ in documented], stale
            for (_, value), (_, shown) in zip(got, documented, strict=True):
                assert abs(value - shown) <= 1, stale
