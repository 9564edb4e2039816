"""A damaged or foreign database is detected at start, set aside, and never overwritten."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest

from game.storage import ForeignDatabase, ScoreSample, open_storage


def make_real_db(path, n_events: int = 3000) -> None:
    with open_storage(f"sqlite:///{path}") as db:
        child = db.create_child("Ana")
        s = db.start_session(child.id, now=1.0)
        a = db.start_attempt(s.id, "build", "happy", now=2.0)
        db.finish_attempt(a.id, success=True, now=3.0, scores=[ScoreSample(1.0, 90.0)])
        db.log_events(
            {"t": float(i), "kind": "tap", "data": {"i": i}, "child_id": child.id}
            for i in range(n_events)
        )
        db.backend.checkpoint()


def reopen_fresh(path):
    db = open_storage(f"sqlite:///{path}")
    assert db.children() == []  # a new, empty database is in use
    return db


def test_garbage_file_is_set_aside_byte_for_byte(tmp_path):
    path = tmp_path / "buildaface.db"
    junk = b"these are a child's notes, not a database\n" * 50
    path.write_bytes(junk)
    db = reopen_fresh(path)
    try:
        sa = db.set_aside
        assert sa is not None and sa.reason == "foreign"
        assert sa.original == str(path) and ".foreign-" in sa.moved_to
        assert "not an SQLite database" in sa.detail and str(path) in sa.detail
        assert open(sa.moved_to, "rb").read() == junk  # kept, unchanged
    finally:
        db.close()


def test_another_applications_sqlite_is_set_aside_intact(tmp_path):
    path = tmp_path / "buildaface.db"
    con = sqlite3.connect(path)
    con.execute("CREATE TABLE contacts (name TEXT, phone TEXT)")
    con.execute("INSERT INTO contacts VALUES ('Dr. Silva', '555-0101')")
    con.commit()
    con.close()
    db = reopen_fresh(path)
    try:
        assert db.set_aside.reason == "foreign" and "contacts" in db.set_aside.detail
        moved = sqlite3.connect(db.set_aside.moved_to)
        assert moved.execute("SELECT * FROM contacts").fetchall() == [("Dr. Silva", "555-0101")]
        assert moved.execute("SELECT name FROM sqlite_master WHERE type='table'").fetchall() == [
            ("contacts",)
        ]  # nothing of ours was added to it
        moved.close()
    finally:
        db.close()


@pytest.mark.parametrize("damage", ["pages", "truncated"])
def test_damaged_database_is_detected_and_set_aside(tmp_path, damage):
    path = tmp_path / "buildaface.db"
    make_real_db(path)
    data = bytearray(path.read_bytes())
    assert len(data) > 8 * 4096
    if damage == "pages":
        rng = np.random.default_rng(7)
        start = 2 * 4096  # keep the header page: the damage is inside
        data[start : start + 6 * 4096] = rng.integers(0, 256, 6 * 4096, dtype=np.uint8).tobytes()
    else:
        data = data[: len(data) // 2]
    path.write_bytes(bytes(data))
    damaged = bytes(data)
    db = reopen_fresh(path)
    try:
        sa = db.set_aside
        assert sa is not None and sa.reason == "corrupt", sa
        assert "damaged" in sa.detail
        assert open(sa.moved_to, "rb").read() == damaged
        c = db.create_child("After")  # the new database works
        assert db.child(c.id).display_name == "After"
    finally:
        db.close()
    with open_storage(f"sqlite:///{path}") as again:  # and is accepted next time
        assert again.set_aside is None and len(again.children()) == 1


def test_wal_companions_travel_with_the_set_aside_file(tmp_path):
    path = tmp_path / "buildaface.db"
    path.write_bytes(b"not sqlite at all" * 10)
    path.with_name("buildaface.db-wal").write_bytes(b"wal bytes")
    with open_storage(f"sqlite:///{path}") as db:
        moved = db.set_aside.moved_to
    assert open(moved + "-wal", "rb").read() == b"wal bytes"


def test_empty_file_is_simply_initialised(tmp_path):
    path = tmp_path / "buildaface.db"
    path.touch()
    with open_storage(f"sqlite:///{path}") as db:
        assert db.set_aside is None and db.schema_version() == 3
    assert not [p for p in tmp_path.iterdir() if ".corrupt-" in p.name or ".foreign-" in p.name]


def test_healthy_database_is_not_set_aside(tmp_path):
    path = tmp_path / "buildaface.db"
    make_real_db(path, n_events=10)
    with open_storage(f"sqlite:///{path}") as db:
        assert db.set_aside is None and [c.display_name for c in db.children()] == ["Ana"]
    assert not [p for p in tmp_path.iterdir() if ".corrupt-" in p.name or ".foreign-" in p.name]


def test_foreign_postgresql_schema_is_refused_untouched(pg_url):
    import psycopg

    with psycopg.connect(pg_url, autocommit=True) as con:
        con.execute("CREATE TABLE invoices (id int, total numeric)")
        con.execute("INSERT INTO invoices VALUES (1, 9.5)")
    with pytest.raises(ForeignDatabase, match="invoices"):
        open_storage(pg_url)
    with psycopg.connect(pg_url, autocommit=True) as con:
        tables = {
            r[0]
            for r in con.execute(
                "SELECT table_name FROM information_schema.tables WHERE table_schema = current_schema()"
            )
        }
        assert tables == {"invoices"}
        assert con.execute("SELECT total FROM invoices").fetchone()[0] == 9.5
