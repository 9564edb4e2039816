"""`buildaface kiosk` for real: the game's window destroyed (xdotool windowclose), the game
killed, the X server restarted — it comes back each time; a session the killed game left
open is ended with its attempt interrupted; stopping the supervisor stops the game cleanly."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.xwindow import XServer
from game.storage import open_storage
from game.storage.models import SessionConfig


def start_kiosk(xs: XServer, data: Path, log: Path) -> subprocess.Popen:
    env = xs.env(BUILDAFACE_DATA_DIR=str(data), SDL_AUDIODRIVER="dummy")
    env.pop("BUILDAFACE_DB_URL", None)
    return subprocess.Popen(
        [sys.executable, "-m", "game", "kiosk", "--first-backoff", "0.3", "--max-backoff", "2"],
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=log.open("wb"),
        stderr=subprocess.STDOUT,
    )


def test_the_kiosk_comes_back_after_window_close_kill_and_x_restart():
    data = Path(tempfile.mkdtemp(prefix="buildaface-kiosk-"))
    out = data / "supervisor.txt"
    xs = XServer()
    number = int(xs.display.lstrip(":"))
    sup = start_kiosk(xs, data, out)
    try:
        first = xs.wait_game_window(timeout=40)
        assert first is not None, out.read_text()[-2000:]
        win, pid = first
        g = xs.xdotool("getwindowgeometry", "--shell", win)
        assert "WIDTH=1600" in g and "HEIGHT=1000" in g  # a kiosk fills the screen

        # 1. the window destroyed: the game dies of the X error, the supervisor starts another
        time.sleep(1.0)
        xs.xdotool("windowclose", win)
        again = xs.wait_game_window(timeout=40, not_pid=pid)
        assert again is not None, out.read_text()[-2000:]
        _win, pid = again

        # 2. a session in progress in this game (written as the game writes it) ...
        storage = open_storage(data_dir=data)
        child = storage.create_child("Lia")
        session = storage.start_session(child.id, SessionConfig(), device="kiosk")
        attempt = storage.start_attempt(session.id, "mirror", "happy")
        storage.close()
        # ... and the game killed outright
        os.kill(pid, signal.SIGKILL)
        again = xs.wait_game_window(timeout=40, not_pid=pid)
        assert again is not None, out.read_text()[-2000:]
        _win, pid = again
        storage = open_storage(data_dir=data)
        try:
            assert storage.attempt(attempt.id).status == "interrupted"
            assert storage.session(session.id).ended_at is not None
        finally:
            storage.close()

        # 3. the X server restarted on the same display: the game waits for it and comes back
        xs.stop()
        time.sleep(2.0)
        assert sup.poll() is None, out.read_text()[-2000:]
        xs = XServer(number=number)
        again = xs.wait_game_window(timeout=60, not_pid=pid)
        assert again is not None, out.read_text()[-3000:]
        _win, pid = again
        assert sup.poll() is None

        # 4. stopping the supervisor stops the game, which exits cleanly (status 0)
        time.sleep(1.0)
        sup.terminate()
        assert sup.wait(40) == 0
        text = out.read_text()
        assert "stopping on signal 15" in text
        assert "the game stopped (exit status 0)" in text
        for why in ("X Error", "killed by SIGKILL"):
            assert why in text, f"{why!r} not in the supervisor's log:\n{text[-3000:]}"
        # the X server going away was seen (the game died of it, or could not start without it)
        assert "XIO" in text or "no X server" in text, text[-3000:]
        kiosk_log = (data / "logs" / "kiosk.log").read_text()
        assert kiosk_log.count("game started") >= 4
        assert "Traceback" not in text, text[-3000:]
    finally:
        if sup.poll() is None:
            sup.kill()
            sup.wait(10)
        xs.stop()
