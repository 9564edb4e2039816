"""The App does not know concrete scenes (issue 14 #6): game/app.py imports no scene module
(only the scenes package, which registers the screens the App opens by name, and the Scene
base for type hints), and no scene imports Scene from the App's module."""

from __future__ import annotations

import ast
from pathlib import Path

GAME = Path(__file__).resolve().parents[2] / "game"


def _imports(path: Path) -> list[tuple[str, list[str]]]:
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.append((node.module, [a.name for a in node.names]))
        elif isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names]
    return out


def test_the_app_imports_no_concrete_scene():
    found = [m for m, _ in _imports(GAME / "app.py") if m.startswith("game.scenes")]
    assert set(found) <= {"game.scenes", "game.scenes.base"}, found


def test_scenes_take_scene_from_their_base_not_from_the_app():
    for path in sorted((GAME / "scenes").glob("*.py")):
        for module, names in _imports(path):
            assert not (module == "game.app" and "Scene" in names), path.name


def test_the_app_opens_its_screens_by_name(app):
    app.go_start()
    assert app.top.name == "start"
    app.open_pin_pad()
    assert app.top.name == "pin_pad"
    app.open_pin_pad()  # not twice
    assert [s.name for s in app.scenes].count("pin_pad") == 1
    app.go_attract()
    assert [s.name for s in app.scenes] == ["attract"]
