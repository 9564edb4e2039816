"""Issue 13, case 3: a full disk or a write lock held by another program never crashes or
freezes the game. The real game (App, the therapist area installed as `play` installs it, a
therapist's session, Build-a-Face driven by synthetic pointer events) plays on while the
database cannot be written; the child's play waits in memory, a small grown-ups' sign shows,
and everything is written once the database is back."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from game.storage import SessionConfig, StorageUnavailable, open_storage
from game.storage.session import SessionRunner
from tests.game.helpers import drag, line, tap_button

HOLDER = Path(__file__).with_name("lock_holder.py")


def hold_lock(kind: str, where: str) -> subprocess.Popen:
    proc = subprocess.Popen(
        [sys.executable, str(HOLDER), kind, where],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout.readline().strip() == "held"
    return proc


def release(proc: subprocess.Popen) -> None:
    proc.stdin.close()
    proc.wait(timeout=30)


def start_session(app):
    """A therapist's session for a new child, as the session setup scene starts one."""
    child = app.storage.create_child("Ana")
    runner = SessionRunner.start(app.storage, child, SessionConfig(), app.event_log, app.clock_)
    app.state["therapist_session"] = runner
    return runner


def play_build_a_face(app, poses: int, timings: list[float]):
    """Draw a stroke and save it as a pose, ``poses`` times; each step's wall time recorded."""
    from game.scenes.build_a_face import BuildAFaceScene

    real_step = app.step

    def timed(dt, events=None, draw=True):
        t0 = time.perf_counter()
        real_step(dt, events, draw)
        timings.append(time.perf_counter() - t0)

    app.step = timed
    try:
        scene = app.push(BuildAFaceScene(app))
        app.step(1 / 60)
        r = scene.sketch_rect
        for i in range(poses):
            y = r.y + r.h * (0.3 + 0.1 * (i % 4))
            drag(app, line((r.x + r.w * 0.25, y), (r.x + r.w * 0.75, y + 10), 10))
            tap_button(app, scene, "save_pose")
        return scene
    finally:
        app.step = real_step


def make_playing_game(make_game, clock):
    app = make_game()  # opens the database as `play` does: a writer thread, short timeouts
    assert app.storage is not None, app.storage_error
    app.clock_ = clock
    return app


def indicator_shown(app) -> bool:
    """The orange dot of the grown-ups' sign in the bottom-left corner."""
    from game.scenes.therapist import STORAGE_WAIT_COLOR

    app.step(1 / 60)
    h = app.screen.get_height()
    px = tuple(app.screen.get_at((12, h - 12)))[:3]
    return all(abs(a - b) <= 6 for a, b in zip(px, STORAGE_WAIT_COLOR, strict=True))


# ------------------------------------------------------------------- a write lock held


@pytest.mark.parametrize("kind", ["sqlite", "postgresql"])
def test_a_held_write_lock_never_freezes_the_game(make_game, clock, tmp_path, monkeypatch, kind):
    if kind == "postgresql":
        from tests.storage.conftest import PG_ENV, PG_SKIP

        if not os.environ.get(PG_ENV):
            pytest.skip(PG_SKIP)
    app = None
    if kind == "postgresql":
        # a fresh schema on the test server (tests/storage/conftest.py's pg_url)
        import uuid

        import psycopg

        from tests.storage.conftest import pg_schema_url

        base = os.environ["BUILDAFACE_TEST_PG_URL"]
        schema = "bf_lock_" + uuid.uuid4().hex[:10]
        with psycopg.connect(base, autocommit=True) as con:
            con.execute(f'CREATE SCHEMA "{schema}"')
        url = pg_schema_url(base, schema)
        monkeypatch.setenv("BUILDAFACE_DB_URL", url)
        where = url
    else:
        where = str(tmp_path / "data" / "buildaface.db")
    try:
        app = make_playing_game(make_game, clock)
        runner = start_session(app)
        holder = hold_lock(kind, where)
        timings: list[float] = []
        held_from = time.perf_counter()
        try:
            play_build_a_face(app, poses=3, timings=timings)
            deadline = time.perf_counter() + 20
            while time.perf_counter() < deadline and (
                not app.event_log.writer.unavailable or time.perf_counter() - held_from < 4.0
            ):
                app.step(1 / 60)
            assert "lock" in app.event_log.writer.unavailable
            assert indicator_shown(app)
            held = time.perf_counter() - held_from
        finally:
            release(holder)
        # no frame waited for the lock: each step took a small part of the time it was held
        # (before: the first tap waited until the lock went, the whole time it was held)
        assert held >= 4.0 and max(timings) < held / 2, (sorted(timings)[-5:], held)
        assert app.event_log.writer.flush(30)  # the lock is gone: everything is written
        assert not indicator_shown(app)
        attempts = app.storage.attempts(session_id=runner.session.id)
        assert [a.status for a in attempts] == ["done", "done", "done", "in_progress"]
        assert all(a.success for a in attempts[:3])
        kinds = [e.kind for e in app.storage.events(session_id=runner.session.id)]
        assert kinds.count("pose_saved") == 3 or kinds.count("tap") >= 3
        assert attempts[0].clicks >= 1  # the events reached their attempt
    finally:
        if app is not None:
            app.close()
            app.storage.close()
            app.storage = None
        if kind == "postgresql":
            with psycopg.connect(base, autocommit=True) as con:
                con.execute(f'DROP SCHEMA "{schema}" CASCADE')


# ------------------------------------------------------------------------- a full disk


@pytest.fixture(params=["filesystem", "page_limit"])
def small_disk(tmp_path, request):
    """A 2 MiB filesystem (tmpfs, as root) holding the data folder; when mounting is not
    allowed (and always in the "page_limit" case), SQLite's max_page_count makes the same
    "database or disk is full" error."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    mounted = False
    if (
        request.param == "filesystem"
        and hasattr(os, "geteuid")
        and os.geteuid() == 0
        and shutil.which("mount")
    ):
        r = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)], capture_output=True
        )
        mounted = r.returncode == 0
    yield mnt, mounted
    if mounted:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def fill(folder: Path) -> Path:
    """Fill the filesystem of ``folder`` to the last byte."""
    filler = folder / "filler.bin"
    fd = os.open(filler, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    try:
        for size in (1 << 16, 4096, 512, 1):
            while True:
                try:
                    os.write(fd, b"\0" * size)
                except OSError:
                    break
    finally:
        os.close(fd)
    return filler


def test_a_full_disk_never_crashes_the_game_and_loses_nothing(
    make_game, clock, tmp_path, monkeypatch, small_disk
):
    mnt, mounted = small_disk
    data = mnt / "data"
    monkeypatch.setenv("BUILDAFACE_DATA_DIR", str(data))
    limit = {"pages": None}
    if not mounted:  # SQLite's own "disk is full": a page limit on every connection
        from game.storage import backend

        real_init = backend.SqliteBackend.__init__

        def limited(self, path, busy_timeout=15.0):
            real_init(self, path, busy_timeout)
            if limit["pages"]:
                self._con.execute(f"PRAGMA max_page_count = {limit['pages']}")

        monkeypatch.setattr(backend.SqliteBackend, "__init__", limited)
    from game.app import App
    from game.eventlog import MemoryEventLog
    from game.scenes.therapist import install
    from tests.game.synthetic import SyntheticProvider

    app = App(
        (1024, 768),
        data_dir=data,
        event_log=MemoryEventLog(),
        provider=SyntheticProvider(subdivisions=2),
        wall_clock=clock,
        gl="none",
    )
    try:
        assert install(app) is not None, app.storage_error
        if not mounted:  # the writer's connection (opened at its first write): no room to grow
            limit["pages"] = 1  # (clamped to the current size)
        app.clock_ = clock
        runner = start_session(app)
        filler = fill(mnt) if mounted else None
        timings: list[float] = []
        play_build_a_face(app, poses=4, timings=timings)
        for _ in range(400):  # keep playing: enough events to need new pages
            app.step(1 / 60)
            drag(app, line((300, 300), (400, 320), 4))
            if app.event_log.writer.unavailable:
                break
        assert "full" in app.event_log.writer.unavailable, app.event_log.writer.unavailable
        assert indicator_shown(app)
        assert app.running and app.top.name == "build_a_face"
        # space again: everything kept in memory is written
        if filler is not None:
            filler.unlink()
        else:
            limit["pages"] = None
            app.event_log.writer._storage.backend._con.execute("PRAGMA max_page_count = 1000000")
        assert app.event_log.writer.flush(30)
        attempts = app.storage.attempts(session_id=runner.session.id)
        assert [a.status for a in attempts][:4] == ["done"] * 4 and attempts[-1].status in (
            "in_progress",
            "done",
        )
        assert app.event_log.dropped == 0
    finally:
        app.close()
        if app.storage is not None:
            app.storage.close()


def test_storage_errors_are_storage_unavailable_on_a_full_database(tmp_path):
    """The raw driver errors of COMMIT / BEGIN / executemany become StorageUnavailable
    (SQLite's page limit: the same SQLITE_FULL a full disk gives)."""
    db = open_storage(f"sqlite:///{tmp_path / 'buildaface.db'}")
    try:
        child = db.create_child("Ana")
        s = db.start_session(child.id)
        n = db.backend.execute("PRAGMA page_count")[0][0]
        db.backend.execute(f"PRAGMA max_page_count = {n}")
        with pytest.raises(StorageUnavailable, match="disk is full"):
            db.log_events({"t": 1.0, "kind": "tap", "data": {"x": "y" * 9000}} for _ in range(50))
        with pytest.raises(StorageUnavailable, match="disk is full"):
            for _ in range(50):
                db.start_attempt(s.id, "build")
                db.save_pose(child.id, "p", {"schema": "x", "pad": "z" * 5000})
        db.backend.execute("PRAGMA max_page_count = 1000000")
        db.log_events([{"t": 1.0, "kind": "tap"}])  # a clean transaction state afterwards
        assert len(db.events(child_id=None)) >= 1
    finally:
        db.close()


def test_queued_events_of_a_deleted_child_do_not_take_the_others_down(db):
    """Events queued while the database was away are written in one transaction; when one of
    them belongs to a child deleted meanwhile, the others are still written (one by one)."""
    from game.storage.eventlog import StorageEventLog

    ana, bea = db.create_child("Ana"), db.create_child("Bea")
    log = StorageEventLog(db, clock=lambda: 5.0)
    real = db.log_events

    def away(events):
        raise StorageUnavailable("server went away")

    db.log_events = away
    for child in (ana, bea, ana, bea):
        log.record("tap", child_id=child.id)
    assert log.pending == 4 and log.writer.unavailable
    db.delete_child(ana.id)
    db.log_events = real
    assert log.flush()
    assert len(db.events(child_id=bea.id)) == 2 and log.dropped == 2 and log.pending == 0
