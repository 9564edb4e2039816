"""Every launch shows a window or says within seconds why it cannot (issue: 2 launches in 22
showed no window and printed nothing useful)."""

from __future__ import annotations

import os
import socket
import stat
import subprocess
import sys
import tempfile
import time

from bench.xwindow import Game, XServer
from game import window


def run_play(env: dict, timeout: float = 60.0) -> tuple[int, str, float]:
    t0 = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-m", "game", "play"],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return done.returncode, done.stdout + done.stderr, time.monotonic() - t0


def bare_env(**extra: str) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("SDL_VIDEO")}
    for k in ("DISPLAY", "WAYLAND_DISPLAY", "XDG_RUNTIME_DIR"):
        env.pop(k, None)
    env["BUILDAFACE_DATA_DIR"] = tempfile.mkdtemp(prefix="buildaface-start-")
    env.update(extra)
    return env


def test_prepare_forces_the_software_window_and_a_private_runtime_dir():
    env = {"SDL_FRAMEBUFFER_ACCELERATION": "1"}
    changed = window.prepare(env)
    assert env["SDL_FRAMEBUFFER_ACCELERATION"] == "0"
    assert set(changed) == {
        "SDL_FRAMEBUFFER_ACCELERATION",
        "SDL_NO_SIGNAL_HANDLERS",
        "XDG_RUNTIME_DIR",
    }
    st = os.stat(env["XDG_RUNTIME_DIR"])
    assert stat.S_IMODE(st.st_mode) == 0o700 and st.st_uid == os.getuid()
    # a usable one is kept as it is; nothing changes the second time
    assert window.prepare(env) == []
    other = {**window.FORCED_HINTS, "XDG_RUNTIME_DIR": "/nonexistent/run"}
    assert window.prepare(other) == ["XDG_RUNTIME_DIR"]


def test_without_a_display_play_says_so_at_once():
    code, out, took = run_play(bare_env())
    assert code == 2, out
    assert "DISPLAY" in out and "could not open the game's window" in out
    assert took < 20


def test_an_x_server_that_never_answers_is_reported_within_seconds():
    number = 90 + os.getpid() % 9  # a display number no Xvfb of ours uses at this moment
    srv = socket.socket(socket.AF_UNIX)
    srv.bind(f"\0/tmp/.X11-unix/X{number}")  # Linux abstract socket: no file left behind
    srv.listen(4)
    try:
        code, out, took = run_play(bare_env(DISPLAY=f":{number}"))
    finally:
        srv.close()
    assert code == 2, out
    assert f"the X server on DISPLAY=:{number} did not answer" in out
    assert took < 25


def test_a_stuck_audio_device_never_keeps_the_window_away(tmp_path):
    fifo = tmp_path / "audio"
    os.mkfifo(fifo)  # SDL's disk audio opens it for writing: blocks for ever, like a dead server
    with XServer() as xs:
        game = Game(xs, env={"SDL_AUDIODRIVER": "disk", "SDL_DISKAUDIOFILE": str(fifo)})
        try:
            game.wait_window(timeout=30)
            shown = game.wait_content(timeout=30)
            assert shown < 30
            end = time.monotonic() + 20
            while time.monotonic() < end and "did not open within" not in game.output():
                time.sleep(0.2)
            assert "no sound: the audio device did not open within" in game.output()
            assert game.alive()
        finally:
            game.cleanup()


def test_every_launch_shows_a_window():
    """XDG_RUNTIME_DIR unset, SDL's default audio: each of 10 launches shows content (the
    measured loop of 24 is in docs/rendering.md)."""
    shown = []
    with XServer() as xs:
        for _ in range(10):
            game = Game(xs, unset=("XDG_RUNTIME_DIR", "SDL_AUDIODRIVER"))
            try:
                game.wait_window(timeout=30)
                shown.append(game.wait_content(timeout=30))
            finally:
                game.cleanup()
    assert len(shown) == 10 and max(shown) < 30
