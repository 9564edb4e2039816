"""Migrations: from an empty database and from every earlier schema version, on both backends."""

from __future__ import annotations

import json

import pytest

from game.storage import SCHEMA_VERSION, DatabaseTooNew, open_storage
from game.storage.migrations import MIGRATIONS
from game.storage.store import raw_backend


def columns(db) -> dict[str, list[tuple[str, str]]]:
    b = db.backend
    out = {}
    for table in sorted(b.tables()):
        if db.dialect == "sqlite":
            rows = b.execute(f"PRAGMA table_info({table})")
            out[table] = [(r[1], r[2].upper(), r[3]) for r in rows]
        else:
            rows = b.execute(
                "SELECT column_name, data_type, is_nullable FROM information_schema.columns "
                "WHERE table_schema = ? AND table_name = ? ORDER BY ordinal_position",
                (b.schema, table),
            )
            out[table] = [tuple(r) for r in rows]
    return out


# Rows written by a game that only knew schema version k (raw SQL of that version).
def write_version_1(b):
    cid = b.execute(
        "INSERT INTO children (display_name, avatar, settings_json, archived, created_at) "
        "VALUES ('Old Ana', 'toon', ?, 0, 10.0) RETURNING id",
        (json.dumps({"photo_consent": True}),),
    )[0][0]
    sid = b.execute(
        "INSERT INTO sessions (child_id, started_at, config_json) VALUES (?, 11.0, ?) RETURNING id",
        (cid, json.dumps({"modes": ["build"], "emotions": ["happy"]})),
    )[0][0]
    aid = b.execute(
        "INSERT INTO attempts (session_id, child_id, mode, emotion, started_at, ended_at, status, "
        "success, time_to_success, best_score, curves_created) "
        "VALUES (?, ?, 'build', 'happy', 12.0, 20.0, 'done', 1, 8.0, 77.0, 4) RETURNING id",
        (sid, cid),
    )[0][0]
    b.execute(
        "INSERT INTO events (t, kind, data_json, child_id, session_id, attempt_id) "
        "VALUES (13.0, 'curve_created', '{}', ?, ?, ?)",
        (cid, sid, aid),
    )
    return cid, sid, aid


def write_version_2(b):
    cid, sid, aid = write_version_1(b)
    b.execute("INSERT INTO scores (attempt_id, t, overall) VALUES (?, 3.0, 77.0)", (aid,))
    b.execute(
        "INSERT INTO poses (child_id, name, data_json, created_at) VALUES (?, 'p', ?, 1.0)",
        (cid, json.dumps({"schema": "buildaface.pose/1"})),
    )
    return cid, sid, aid


WRITERS = {1: write_version_1, 2: write_version_2}


def test_migrations_are_numbered_in_order():
    assert [m.version for m in MIGRATIONS] == list(range(1, SCHEMA_VERSION + 1))
    assert set(WRITERS) == set(range(1, SCHEMA_VERSION))  # a writer for every earlier version


def test_from_empty(db_url):
    with open_storage(db_url) as db:
        assert db.schema_version() == SCHEMA_VERSION
        applied = db.backend.execute("SELECT version FROM schema_migrations ORDER BY version")
        assert [r[0] for r in applied] == list(range(1, SCHEMA_VERSION + 1))
    with open_storage(db_url) as db:  # opening again applies nothing twice
        assert db.backend.execute("SELECT COUNT(*) FROM schema_migrations")[0][0] == SCHEMA_VERSION


@pytest.mark.parametrize("version", sorted(WRITERS))
def test_from_each_earlier_version(db_url, version, request, tmp_path):
    old = open_storage(db_url, target_version=version)
    assert old.schema_version() == version
    cid, sid, aid = WRITERS[version](old.backend)
    old.close()

    with open_storage(db_url) as db:
        assert db.schema_version() == SCHEMA_VERSION
        child = db.child(cid)
        assert (child.display_name, child.language, child.settings.photo_consent) == (
            "Old Ana",
            None,
            True,
        )
        [att] = db.attempts(child_id=cid)
        assert (att.id, att.best_score, att.curves_created, att.time_to_success) == (
            aid,
            77.0,
            4,
            8.0,
        )
        assert [e.kind for e in db.events(attempt_id=aid)] == ["curve_created"]
        assert len(db.scores(aid)) == (1 if version >= 2 else 0)
        assert len(db.poses(cid)) == (1 if version >= 2 else 0)
        db.set_child_language(cid, "pt")  # the new column works
        migrated = columns(db)
    # the migrated schema is exactly the schema of a database created fresh
    fresh_url = (
        f"sqlite:///{tmp_path / 'fresh.db'}"
        if db_url.startswith("sqlite")
        else request.getfixturevalue("pg_url")
    )
    with open_storage(fresh_url) as fresh:
        assert columns(fresh) == migrated


def test_newer_schema_is_refused_untouched(db_url):
    with open_storage(db_url) as db:
        db.create_child("Future")
        db.backend.execute(
            "INSERT INTO schema_migrations (version, description, applied_at) "
            "VALUES (?, 'from the future', 'x')",
            (SCHEMA_VERSION + 1,),
        )
    with pytest.raises(DatabaseTooNew, match="newer buildaface"):
        open_storage(db_url)
    raw = raw_backend(db_url)  # look without the storage layer
    try:
        assert raw.execute("SELECT display_name FROM children")[0][0] == "Future"
        assert raw.execute("SELECT MAX(version) FROM schema_migrations")[0][0] == SCHEMA_VERSION + 1
    finally:
        raw.close()
