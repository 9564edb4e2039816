"""The project's own rules: the layer boundaries fail lint, the CLI answers --version/--help."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RUFF = Path(sys.executable).with_name("ruff")


@pytest.mark.parametrize(
    "path, source, allowed",
    [
        ("engine/bad.py", "import pygame\n", False),
        ("engine/bad.py", "import moderngl\n", False),
        ("analysis/bad.py", "import pygame\n", False),
        ("content/bad.py", "from game import app\n", False),
        ("engine/render/ok.py", "import moderngl\n", True),
        ("game/ok.py", "import pygame\n", True),
    ],
)
def test_layer_rules_are_enforced_by_ruff(path, source, allowed):
    result = subprocess.run(
        [str(RUFF), "check", "--no-cache", "--select", "TID251", "--stdin-filename", path, "-"],
        input=source,
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert (result.returncode == 0) == allowed, result.stdout + result.stderr
    if not allowed:
        assert "TID251" in result.stdout


def test_cli_version_and_help():
    run = [sys.executable, "-m", "game"]
    version = subprocess.run([*run, "--version"], capture_output=True, text=True, cwd=ROOT)
    assert version.returncode == 0 and version.stdout.startswith("buildaface 0.")
    helptext = subprocess.run([*run, "--help"], capture_output=True, text=True, cwd=ROOT)
    assert helptext.returncode == 0 and "bench" in helptext.stdout
