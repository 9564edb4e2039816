"""Contexts: a missing GL stack gives a clear message; a pygame OPENGL window works too."""

from __future__ import annotations

import numpy as np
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


def test_window_context_draws_into_the_screen(face):
    """The same Renderer class in a pygame OPENGL window (SDL offscreen video driver)."""
    pygame = pytest.importorskip("pygame")
    import moderngl

    from engine.render import Renderer

    pygame.display.init()
    try:
        try:
            pygame.display.set_mode((160, 120), pygame.OPENGL | pygame.DOUBLEBUF)
        except pygame.error as exc:
            pytest.skip(f"no OpenGL window on this video driver: {exc}")
        ctx = moderngl.create_context()
        r = Renderer(ctx, face, size=(160, 120))
        r.draw(None, None, background=(0.2, 0.3, 0.4, 1.0))
        pixels = np.frombuffer(ctx.screen.read(components=3), np.uint8).reshape(120, 160, 3)
        bg = np.array([51, 76, 102])
        fg = (np.abs(pixels.astype(int) - bg) > 10).any(axis=2)
        assert 0.15 < fg.mean() < 0.9
        assert fg[60, 80]  # the face is in the middle
        offscreen = r.render(None, None, background=(0.2, 0.3, 0.4, 1.0))
        assert offscreen.shape == (120, 160, 4)
        r.release()
        ctx.release()
    finally:
        pygame.display.quit()
