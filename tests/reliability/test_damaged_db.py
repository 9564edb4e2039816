"""Issue 13, case 8: damaged databases. Flipped bytes in the -wal are detected at start (the
log kept, the grown-ups told), a db path that is a folder and an undecodable schema are set
aside, and a kill at any point of the very first setup never makes the next start call the
database damaged."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

from game.storage import open_storage
from game.storage.backend import wal_damage

HERE = Path(__file__).parent


def write_then_die(path: Path, n: int) -> None:
    r = subprocess.run(
        [sys.executable, str(HERE / "wal_writer.py"), str(path), str(n)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == -signal.SIGKILL and "written" in r.stdout, r.stderr


def test_an_intact_wal_after_a_crash_is_accepted_and_loses_nothing(tmp_path):
    path = tmp_path / "buildaface.db"
    write_then_die(path, 20)
    assert path.with_name("buildaface.db-wal").stat().st_size > 4096
    assert wal_damage(path) is None
    with open_storage(f"sqlite:///{path}") as db:
        assert db.set_aside is None and len(db.children()) == 20


def test_flipped_bytes_in_the_wal_are_detected_and_the_log_kept(tmp_path):
    path = tmp_path / "buildaface.db"
    write_then_die(path, 20)
    wal = path.with_name("buildaface.db-wal")
    data = bytearray(wal.read_bytes())
    page = int.from_bytes(data[8:12], "big")
    frame = 24 + page
    n = (len(data) - 32) // frame
    assert n >= 20
    data[32 + (n // 3) * frame + 24 + 100] ^= 0x01  # one bit in a frame a third of the way in
    wal.write_bytes(bytes(data))
    damaged = bytes(data)
    with open_storage(f"sqlite:///{path}") as db:
        sa = db.set_aside
        assert sa is not None and sa.reason == "damaged-wal", sa
        assert "committed changes" in sa.detail and str(path) in sa.detail
        assert Path(sa.moved_to).read_bytes() == damaged  # kept for a person, byte for byte
        assert 0 < len(db.children()) < 20  # what SQLite could read is there
        db.create_child("After")  # and the database works
    with open_storage(f"sqlite:///{path}") as again:  # reported once, not at every start
        assert again.set_aside is None


def test_a_torn_tail_without_a_commit_is_not_reported(tmp_path):
    path = tmp_path / "buildaface.db"
    write_then_die(path, 5)
    wal = path.with_name("buildaface.db-wal")
    data = bytearray(wal.read_bytes())
    page = int.from_bytes(data[8:12], "big")
    frame = 24 + page
    # a last frame half written, with no commit after it (a power cut mid-write)
    last = data[-frame:]
    last[4:8] = (0).to_bytes(4, "big")
    last[30:] = bytes(len(last) - 30)
    wal.write_bytes(bytes(data) + bytes(last))
    assert wal_damage(path) is None


def test_a_db_path_that_is_a_folder_is_set_aside_untouched(tmp_path):
    path = tmp_path / "buildaface.db"
    path.mkdir()
    (path / "notes.txt").write_text("kept")
    with open_storage(f"sqlite:///{path}") as db:
        assert db.set_aside.reason == "foreign" and "folder" in db.set_aside.detail
        assert (Path(db.set_aside.moved_to) / "notes.txt").read_text() == "kept"
        db.create_child("Ana")


def test_an_undecodable_schema_is_set_aside(tmp_path):
    path = tmp_path / "buildaface.db"
    with open_storage(f"sqlite:///{path}") as db:
        db.create_child("Ana")
        db.backend.checkpoint()
    path.write_bytes(path.read_bytes().replace(b"therapists", b"ther\xffpists"))
    with open_storage(f"sqlite:///{path}") as db:
        assert db.set_aside.reason == "corrupt" and "decode" in db.set_aside.detail
        assert db.children() == []


KILLER = """
import os, signal, sys
from game.storage import backend, store
n = int(sys.argv[2]); count = [0]
real = backend.SqliteBackend.execute
def execute(self, sql, params=()):
    count[0] += 1
    if count[0] == n:
        os.kill(os.getpid(), signal.SIGKILL)
    return real(self, sql, params)
backend.SqliteBackend.execute = execute
store.open_storage(f"sqlite:///{sys.argv[1]}")
"""


@pytest.mark.parametrize("at", [1, 2, 5, 12, 25])
def test_a_kill_during_the_very_first_setup_is_not_damage(tmp_path, at):
    path = tmp_path / "buildaface.db"
    r = subprocess.run([sys.executable, "-c", KILLER, str(path), str(at)], timeout=120)
    assert r.returncode == -signal.SIGKILL
    with open_storage(f"sqlite:///{path}") as db:
        assert db.set_aside is None and db.schema_version() == 3
        db.create_child("Ana")
    assert not [p for p in tmp_path.iterdir() if ".corrupt-" in p.name or ".foreign-" in p.name]
