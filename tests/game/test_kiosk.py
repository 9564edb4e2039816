"""The kiosk supervisor (game/kiosk.py) and how a stopped or crashed game ends a therapist's
session: the parts without an X server (tests/x11/test_kiosk.py runs the real thing)."""

from __future__ import annotations

import sys

import pytest

from game import kiosk
from game.app import THERAPIST_AREA, App
from game.eventlog import MemoryEventLog
from game.storage import open_storage
from game.storage.models import SessionConfig
from game.storage.session import SessionRunner


class Clock:
    def __init__(self, t: float = 1_765_000_000.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def data(tmp_path, monkeypatch):
    monkeypatch.setenv("BUILDAFACE_DATA_DIR", str(tmp_path / "data"))
    monkeypatch.delenv("BUILDAFACE_DB_URL", raising=False)
    return tmp_path / "data"


def test_a_stopped_game_ends_the_session_and_marks_the_attempt_interrupted(data):
    from game.scenes.therapist import install

    clock = Clock()
    app = App((1280, 720), data_dir=data, event_log=MemoryEventLog(), wall_clock=clock, gl="none")
    storage = open_storage(data_dir=data)
    try:
        install(app, storage)
        child = storage.create_child("Ana", now=clock())
        runner = SessionRunner.start(storage, child, SessionConfig(), None, clock, device="kiosk")
        app.state["therapist_session"] = runner
        runner.begin_attempt("mirror", "happy")
        clock.t += 2.0
        runner.score(61.0, brows=50.0, eyes=55.0, mouth=70.0)
        clock.t += 3.0
        app.interrupted, app.running = True, False  # what SIGTERM's handler in play does
        app.close()
        attempts = storage.attempts(session_id=runner.session.id)
        assert [a.status for a in attempts] == ["interrupted"]
        assert [s.overall for s in storage.scores(attempts[0].id)] == [61.0]  # nothing lost
        assert storage.session(runner.session.id).ended_at == clock.t
    finally:
        THERAPIST_AREA.clear()
        storage.close()


def test_recover_sessions_ends_what_a_dead_game_left_open(data):
    storage = open_storage(data_dir=data)
    child = storage.create_child("Rui", now=100.0)
    left = storage.start_session(child.id, SessionConfig(), now=100.0, device="kiosk")
    storage.start_attempt(left.id, "mirror", "happy", now=130.0)
    desk = storage.start_session(child.id, SessionConfig(), now=150.0, device="")
    done = storage.start_session(child.id, SessionConfig(), now=50.0, device="kiosk")
    storage.end_session(done.id, now=60.0)
    storage.close()

    assert kiosk.recover_sessions(data) == 1
    storage = open_storage(data_dir=data)
    try:
        assert storage.session(left.id).ended_at == 130.0  # its last known activity
        assert [a.status for a in storage.attempts(session_id=left.id)] == ["interrupted"]
        assert storage.session(desk.id).ended_at is None  # not a kiosk's: left alone
        assert storage.session(done.id).ended_at == 60.0
    finally:
        storage.close()
    assert kiosk.recover_sessions(data) == 0  # nothing left to do the second time


def test_backoff_doubles_up_to_its_limit():
    b = kiosk.Backoff(first_s=1.0, max_s=30.0)
    assert [b.delay(n) for n in range(7)] == [1.0, 2.0, 4.0, 8.0, 16.0, 30.0, 30.0]


def test_exit_statuses_in_words():
    assert kiosk.describe_exit(-9) == "killed by SIGKILL"
    assert kiosk.describe_exit(-15) == "killed by SIGTERM"
    assert "no X server" in kiosk.describe_exit(2)
    assert "window was destroyed" in kiosk.describe_exit(1)
    assert kiosk.describe_exit(0).startswith("exit status 0")


def test_the_supervisor_restarts_with_back_off_until_a_deliberate_quit(data, tmp_path):
    """A real child process: fails twice quickly, then quits with status 0."""
    counter = tmp_path / "runs"
    script = (
        "import pathlib, sys; p = pathlib.Path(sys.argv[1]); "
        "n = int(p.read_text()) if p.exists() else 0; p.write_text(str(n + 1)); "
        "print('run', n + 1, flush=True); sys.exit(0 if n >= 2 else 1)"
    )
    waits = []
    sup = kiosk.Supervisor(
        [sys.executable, "-c", script, str(counter)],
        data_dir=data,
        backoff=kiosk.Backoff(first_s=0.5, max_s=4.0),
        stable_s=60.0,
        sleep=lambda s: waits.append(s) or False,
    )
    assert sup.run() == 0
    assert sup.starts == 3 and sup.exits == [1, 1, 0]
    assert waits == [0.5, 1.0]
    assert counter.read_text() == "3"
    assert list(sup.tail) == ["run 3"]


def test_a_long_run_resets_the_back_off(data):
    waits = []
    sup = kiosk.Supervisor(
        [sys.executable, "-c", "import sys, time; time.sleep(0.3); sys.exit(1)"],
        data_dir=data,
        backoff=kiosk.Backoff(first_s=1.0, max_s=8.0),
        stable_s=0.2,  # every run counts as stable: the next start is at once
        sleep=lambda s: waits.append(s) or len(waits) >= 3,
    )
    assert sup.run() == 0
    assert waits == [0.0, 0.0, 0.0] and sup.starts == 3


def test_a_stop_that_a_library_swallowed_still_ends_the_game_cleanly(monkeypatch):
    """SIGTERM raises GameStopped wherever the game is; inside trimesh's optional imports it is
    kept (any exception is) and comes back later as a TypeError. That is still a stop: the game
    closes (its session saved) and exits 0, as the kiosk's supervisor expects."""
    import argparse
    import os
    import signal
    import threading

    import game.app
    from game.cli import play

    closed = []

    class SwallowingApp:
        def __init__(self, *a, **kw):
            try:  # what trimesh does with an import the signal interrupts
                os.kill(os.getpid(), signal.SIGTERM)
            except BaseException as exc:  # noqa: BLE001
                self.kept = exc

        def close(self):
            closed.append(True)

        def show_splash(self, scene):
            raise TypeError("unsupported operand type(s) for |: 'ExceptionWrapper' and 'NoneType'")

    holders = []
    real = play.stop_on_signals

    def keep(holder):
        holders.append(holder)
        real(holder)

    saved = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
    monkeypatch.setattr(play, "stop_on_signals", keep)
    # no start-up watchdog: a run that raises before its first frame never sets it, and it
    # would end this very process (os._exit) a minute later
    monkeypatch.setattr(play, "start_watchdog", lambda _s: play._Started(threading.Event()))
    monkeypatch.setattr(game.app, "App", SwallowingApp)
    monkeypatch.setattr("game.scenes.start.StartScene", lambda app: object())
    args = argparse.Namespace(screenshots=None, size=(640, 480), fullscreen=False, kiosk=False,
                              startup_probe=False)  # fmt: skip
    try:
        assert play.run(args) == 0
    finally:
        for s, h in saved.items():
            signal.signal(s, h)
    assert holders[0]["stopping"] == "SIGTERM" and isinstance(
        holders[0]["app"].kept, play.GameStopped
    )
    assert closed == [True]
    # without a stop the same error is a real fault and is not hidden
    holders.clear()
    closed.clear()

    class FaultyApp(SwallowingApp):
        def __init__(self, *a, **kw):
            pass

    monkeypatch.setattr(game.app, "App", FaultyApp)
    try:
        with pytest.raises(TypeError):
            play.run(args)
    finally:
        for s, h in saved.items():
            signal.signal(s, h)
    assert closed == []
