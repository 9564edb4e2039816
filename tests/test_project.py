"""The project's own rules: the layer boundaries fail lint, the CLI answers --version/--help."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RUFF = Path(sys.executable).with_name("ruff")


# What each layer may import of the three banned modules (README "A tour of the layers").
ALLOWED = {
    "engine/core.py": set(),
    "engine/render/renderer.py": {"moderngl"},
    "engine/render/deeper/module.py": {"moderngl"},
    "content/face.py": set(),
    "content/characters/module.py": set(),
    "analysis/scoring.py": set(),
    "bench/__init__.py": set(),
    "bench/engine.py": set(),
    "bench/render.py": set(),
    "bench/analysis.py": set(),
    "bench/game.py": {"pygame", "moderngl", "game"},
    "game/app.py": {"pygame", "moderngl", "game"},
    "game/scenes/mirror.py": {"pygame", "moderngl", "game"},
}
IMPORTS = {
    "pygame": ["import pygame\n", "from pygame import Surface\n", "import pygame.freetype\n"],
    "moderngl": ["import moderngl\n", "from moderngl import Context\n"],
    "game": ["import game\n", "from game import app\n", "from game.scenes.base import Scene\n"],
}
CASES = [
    (path, module, source)
    for path in ALLOWED
    for module, sources in IMPORTS.items()
    for source in sources
]


def _ruff(path: str, source: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(RUFF), "check", "--no-cache", "--select", "TID251", "--stdin-filename", path, "-"],
        input=source,
        capture_output=True,
        text=True,
        cwd=ROOT,
    )


@pytest.mark.parametrize("path, module, source", CASES)
def test_layer_rules_are_enforced_by_ruff(path, module, source):
    result = _ruff(path, source)
    if module in ALLOWED[path]:
        assert result.returncode == 0, result.stdout + result.stderr
    else:
        assert result.returncode == 1, result.stdout + result.stderr
        assert f"TID251 `{module}" in result.stdout, result.stdout


@pytest.mark.parametrize(
    "path, source",
    [
        # a lazy import inside a function is still an import
        ("engine/render/context.py", "def f():\n    import pygame\n"),
        ("analysis/pipeline.py", "def f():\n    from game.storage import Store\n"),
        ("content/importer.py", "def f():\n    import moderngl\n"),
    ],
)
def test_lazy_imports_are_banned_too(path, source):
    assert _ruff(path, source).returncode == 1


def test_every_package_is_covered_by_the_layer_table():
    packages = {p.parent.name for p in ROOT.glob("*/__init__.py") if p.parent.name not in {"tests"}}
    covered = {path.split("/")[0] for path in ALLOWED}
    assert packages == covered, f"add the new package's layer rules to ALLOWED: {packages}"
    assert "render" in {p.parent.name for p in (ROOT / "engine").glob("*/__init__.py")}


def test_cli_version_and_help():
    run = [sys.executable, "-m", "game"]
    version = subprocess.run([*run, "--version"], capture_output=True, text=True, cwd=ROOT)
    assert version.returncode == 0 and version.stdout.startswith("buildaface 0.")
    helptext = subprocess.run([*run, "--help"], capture_output=True, text=True, cwd=ROOT)
    assert helptext.returncode == 0 and "bench" in helptext.stdout
