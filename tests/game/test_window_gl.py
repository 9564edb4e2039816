"""The window and GL parts of the App (game/window.py, App.gl_lost, minimise/restore) that run
without an X server; tests/x11 runs the real window."""

from __future__ import annotations

import numpy as np
import pygame
import pytest

from game.app import App
from game.eventlog import MemoryEventLog
from game.scenes.build_a_face import BuildAFaceScene
from tests.game.synthetic import SyntheticProvider


@pytest.fixture
def gl_app(tmp_path):
    app = App(
        (1024, 768),
        data_dir=tmp_path,
        event_log=MemoryEventLog(),
        provider=SyntheticProvider(subdivisions=2),
    )
    yield app
    app.close()


def test_a_lost_gl_context_is_rebuilt_and_draws_the_same_avatar(gl_app):
    app = gl_app
    scene = app.push(BuildAFaceScene(app))
    for _ in range(3):
        app.step(1 / 60)
    if scene.view.backend != "gl":
        pytest.fail("no EGL context here: the renderer tests need Mesa's EGL (see Makefile)")
    joints = scene.display_joints()
    before = scene.view.image(joints)
    lost = app.gl_context()
    lost.release()  # what a GPU reset or a dying driver leaves behind
    scene.view._key = None
    for _ in range(3):
        app.step(1 / 60)  # must not raise
    assert app.gl_losses == 1 and app.gl_context() is not lost
    assert scene.view.backend == "gl"
    after = scene.view.image(joints)
    assert after.shape == before.shape and np.abs(after.astype(int) - before).max() <= 1


def test_three_losses_leave_the_simple_preview(gl_app):
    app = gl_app
    scene = app.push(BuildAFaceScene(app))
    app.step(1 / 60)
    for _ in range(3):
        app.gl_lost(RuntimeError("gone"), app.gl_context())
    assert app.gl_mode == "none" and app.gl_context() is None
    scene.view._make_renderer()
    app.step(1 / 60)
    assert scene.view.backend == "software"


def test_a_failure_on_an_old_context_does_not_drop_the_new_one(gl_app):
    app = gl_app
    old = app.gl_context()
    app.gl_lost(RuntimeError("gone"), old)
    new = app.gl_context()
    app.gl_lost(RuntimeError("late news from the old context"), old)
    assert app.gl_context() is new and app.gl_losses == 1


def test_minimised_draws_nothing_and_restored_draws_again(tmp_path):
    app = App((1024, 768), data_dir=tmp_path, event_log=MemoryEventLog(), gl="none")
    try:
        from game.scenes.start import StartScene

        app.push(StartScene(app))
        app.step(1 / 60, [pygame.event.Event(pygame.WINDOWMINIMIZED)])
        assert not app.visible
        frames = app.frames
        app.step(1 / 60, draw=app.visible)
        assert app.frames == frames
        app.step(1 / 60, [pygame.event.Event(pygame.WINDOWRESTORED)], draw=True)
        assert app.visible and app.frames == frames + 1
    finally:
        app.close()


def test_the_window_is_never_presented_through_gl(tmp_path):
    import os

    app = App((640, 480), data_dir=tmp_path, event_log=MemoryEventLog(), gl="none")
    try:
        assert os.environ["SDL_FRAMEBUFFER_ACCELERATION"] == "0"
        assert not (app.screen.get_flags() & pygame.OPENGL)
    finally:
        app.close()


def test_closing_while_the_audio_device_opens_never_crashes(tmp_path):
    """The audio device opens on a thread; an App closed at once (pygame.quit) must wait for
    it. Thirty Apps made and closed back to back, music on, in a child process (a crash there
    would be a segfault)."""
    import subprocess
    import sys

    script = f"""
import pathlib
from game.app import App
from game.eventlog import MemoryEventLog
from game.settings import Settings
for i in range(30):
    d = pathlib.Path({str(tmp_path)!r}) / str(i)
    app = App((320, 240), data_dir=d, event_log=MemoryEventLog(), gl="none",
              settings=Settings(music=True))
    app.step(1 / 60)
    app.close()
print("ok")
"""
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0 and done.stdout.strip().endswith("ok"), done.stderr[-2000:]
