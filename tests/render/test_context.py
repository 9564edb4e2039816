"""Contexts: a missing GL stack gives a clear message; a pygame OPENGL window works too."""

from __future__ import annotations

import pytest

from engine.render import DEBIAN_PACKAGES, GLUnavailable, create_offscreen_context


def test_missing_egl_names_the_debian_packages(monkeypatch):
    import moderngl

    def broken(*args, **kwargs):
        raise Exception("libEGL.so.1: cannot open shared object file: No such file or directory")

    monkeypatch.setattr(moderngl, "create_standalone_context", broken)
    with pytest.raises(GLUnavailable) as info:
        create_offscreen_context()
    message = str(info.value)
    for package in ("libegl1", "libgl1", "libegl-mesa0", "libgl1-mesa-dri"):
        assert package in message
    assert set(DEBIAN_PACKAGES) == {"libegl1", "libgl1", "libegl-mesa0", "libgl1-mesa-dri"}
    assert "libEGL.so.1" in message  # the cause is kept


WINDOW_SCRIPT = r"""
import json, os, sys
import numpy as np
import pygame, moderngl
from engine.render import Renderer
from engine.render.synthetic import synthetic_face

pygame.display.init()
try:
    pygame.display.set_mode((160, 120), pygame.OPENGL | pygame.DOUBLEBUF)
except pygame.error as exc:
    print(json.dumps({"skip": str(exc)}))
    sys.exit(0)
ctx = moderngl.create_context()
r = Renderer(ctx, synthetic_face(), size=(160, 120))
ctx.screen.use()
ctx.clear(0.2, 0.3, 0.4, 1.0)
r.draw(None, None, background=None)  # composite over what the window holds
pixels = np.frombuffer(ctx.screen.read(components=3), np.uint8).reshape(120, 160, 3)
fg = (np.abs(pixels.astype(int) - np.array([51, 76, 102])) > 10).any(axis=2)
r.draw(None, None, background=(1.0, 1.0, 1.0, 1.0), viewport=(0, 0, 80, 60))
small = np.frombuffer(ctx.screen.read(components=3), np.uint8).reshape(120, 160, 3)
offscreen = r.render(None, None, background=(0.2, 0.3, 0.4, 1.0))
print(json.dumps({
    "renderer": ctx.info["GL_RENDERER"],
    "coverage": float(fg.mean()),
    "centre": bool(fg[60, 80]),
    "corner_kept": pixels[2, 2].tolist(),
    "viewport_white": small[2, 2].tolist(),  # rows read from GL start at the bottom
    "outside_viewport": small[118, 158].tolist(),
    "offscreen_shape": list(offscreen.shape),
}))
"""


def test_window_context_draws_into_the_screen():
    """The same Renderer class in a pygame OPENGL window (SDL offscreen video driver). Run in a
    fresh process: moderngl's window-context detection fails in a process that already made a
    standalone EGL context (see docs/rendering.md)."""
    import json
    import os
    import subprocess
    import sys

    env = {**os.environ, "SDL_VIDEODRIVER": os.environ.get("SDL_VIDEODRIVER", "offscreen")}
    proc = subprocess.run(
        [sys.executable, "-c", WINDOW_SCRIPT], capture_output=True, text=True, env=env, timeout=60
    )
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    if "skip" in result:
        pytest.skip(f"no OpenGL window on this video driver: {result['skip']}")
    assert 0.15 < result["coverage"] < 0.9
    assert result["centre"]  # the face is in the middle
    assert result["corner_kept"] == [51, 76, 102]  # background None keeps the window's pixels
    # a viewport draws only there (GL's origin is the bottom left)
    assert result["viewport_white"] == [255, 255, 255]
    assert result["outside_viewport"] == [51, 76, 102]
    assert result["offscreen_shape"] == [120, 160, 4]
