"""The storage interface: the same tests on SQLite and PostgreSQL (fixture ``db``)."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from game.storage import (
    SCHEMA_VERSION,
    ChildSettings,
    NotFound,
    PhotoNotAllowed,
    ScoreSample,
    SessionConfig,
    open_storage,
)
from game.storage.eventlog import StorageEventLog

EXPECTED_TABLES = {
    "buildaface_meta",
    "schema_migrations",
    "settings",
    "therapists",
    "children",
    "sessions",
    "attempts",
    "scores",
    "events",
    "poses",
    "timelines",
    "photos",
}


def png_bytes(seed: int = 0) -> bytes:
    rng = np.random.default_rng(seed)
    img = Image.fromarray(rng.integers(0, 255, (24, 32, 3), dtype=np.uint8))
    buf = io.BytesIO()
    img.save(buf, format="PNG")
    return buf.getvalue()


def pose_doc(mouth_y: float) -> dict:
    return {"schema": "buildaface.pose/1", "curves": {"mouth_lower": {"points": [[0, mouth_y]]}}}


def test_fresh_database_has_latest_schema(db):
    assert db.schema_version() == SCHEMA_VERSION == 3
    assert EXPECTED_TABLES <= db.backend.tables()
    assert db.set_aside is None


def test_children_create_rename_archive(db):
    ana = db.create_child("  Ana   Sofia ", avatar="toon", language="pt", now=100.0)
    ben = db.create_child("Ben", now=101.0)
    assert ana.display_name == "Ana Sofia" and ana.language == "pt" and ana.avatar == "toon"
    assert ana.settings == ChildSettings() and not ana.settings.photo_consent
    assert [c.display_name for c in db.children()] == ["Ana Sofia", "Ben"]
    assert db.rename_child(ben.id, "Bento").display_name == "Bento"
    db.archive_child(ana.id)
    assert [c.id for c in db.children()] == [ben.id]
    assert {c.id for c in db.children(include_archived=True)} == {ana.id, ben.id}
    assert db.child(ana.id).archived
    db.archive_child(ana.id, archived=False)
    assert len(db.children()) == 2
    with pytest.raises(ValueError):
        db.create_child("   ")
    with pytest.raises(ValueError):
        db.create_child("x" * 81)
    with pytest.raises(ValueError):
        db.set_child_language(ben.id, "fr")
    with pytest.raises(NotFound):
        db.rename_child(9999, "Nobody")
    assert db.set_child_language(ben.id, "en").language == "en"
    assert db.set_child_avatar(ben.id, "robot").avatar == "robot"


def test_session_attempts_scores_and_effort_counts(db):
    child = db.create_child("Caio")
    config = SessionConfig(modes=("build", "mirror"), emotions=("happy", "sad"), difficulty=70)
    session = db.start_session(child.id, config, now=1000.0, device="kiosk-1")
    assert db.session(session.id).config == config
    assert session.ended_at is None and session.device == "kiosk-1"

    log = StorageEventLog(db, clock=lambda: 1001.0, child_id=child.id, session_id=session.id)
    attempt = db.start_attempt(session.id, "build", "happy", now=1001.0)
    assert attempt.status == "in_progress" and attempt.child_id == child.id
    log.bind(attempt_id=attempt.id)
    for kind in ["tap", "curve_created", "curve_created", "curve_modified", "tap", "tap"]:
        log.record(kind, region="mouth_upper")
    log.record("curve_deleted", region="brow_L", t=1010.5)
    scores = [ScoreSample(0.5, 20.0, 10.0, 30.0, 25.0), ScoreSample(2.0, 75.0, 70.0, 80.0, 77.0)]
    done = db.finish_attempt(attempt.id, success=True, now=1013.0, scores=scores)
    assert done.status == "done" and done.success
    assert done.time_to_success == pytest.approx(12.0)
    assert done.best_score == 75.0 and done.duration == pytest.approx(12.0)
    assert (done.curves_created, done.curves_modified, done.curves_deleted, done.clicks) == (
        2,
        1,
        1,
        3,
    )
    assert db.scores(attempt.id) == scores
    ev = db.events(attempt_id=attempt.id, kinds=["curve_deleted"])
    assert len(ev) == 1 and ev[0].t == 1010.5 and ev[0].data == {"region": "brow_L"}
    assert ev[0].session_id == session.id and ev[0].child_id == child.id

    # explicit counts override the event counts; a failed mirror attempt
    a2 = db.start_attempt(session.id, "mirror", "sad", now=1020.0)
    failed = db.finish_attempt(
        a2.id, success=False, now=1050.0, scores=[ScoreSample(1.0, 40.0)], counts={"clicks": 9}
    )
    assert not failed.success and failed.time_to_success is None and failed.clicks == 9
    assert [a.id for a in db.attempts(child_id=child.id)] == [attempt.id, a2.id]
    assert [a.mode for a in db.attempts(session_id=session.id)] == ["build", "mirror"]
    assert db.end_session(session.id, now=1100.0).ended_at == 1100.0
    with pytest.raises(ValueError):
        db.start_attempt(session.id, "juggling")
    with pytest.raises(ValueError):
        db.finish_attempt(a2.id, success=True, counts={"strokes": 3})


def test_session_config_validation():
    with pytest.raises(ValueError):
        SessionConfig(modes=())
    with pytest.raises(ValueError):
        SessionConfig(emotions=("bored",))
    with pytest.raises(ValueError):
        SessionConfig(difficulty=101)
    with pytest.raises(ValueError):
        SessionConfig(idle_timeout_min=0.1)
    c = SessionConfig(modes=["mimic"], emotions=["angry"], length_min=5, photos_allowed=True)
    assert SessionConfig.from_dict(c.to_dict()) == c


def test_reopen_keeps_everything(db_url):
    with open_storage(db_url) as db:
        child = db.create_child("Duda")
        s = db.start_session(child.id, now=5.0)
        a = db.start_attempt(s.id, "mimic", "surprised", "surprised_01", now=6.0)
        db.finish_attempt(a.id, success=True, now=9.0, scores=[ScoreSample(3.0, 88.0)])
        db.set_setting("language", "pt")
    with open_storage(db_url) as db:
        [c] = db.children()
        [att] = db.attempts(child_id=c.id)
        assert (c.display_name, att.target_pose, att.best_score) == ("Duda", "surprised_01", 88.0)
        assert db.get_setting("language") == "pt" and db.get_setting("missing", 7) == 7
        assert db.interrupted_attempts == 0


def test_unfinished_attempt_becomes_interrupted(db_url):
    with open_storage(db_url) as db:
        child = db.create_child("Eva")
        s = db.start_session(child.id)
        kept = db.start_attempt(s.id, "build", "happy", now=1.0)
        db.finish_attempt(kept.id, success=True, now=2.0)
        lost = db.start_attempt(s.id, "build", "sad", now=3.0)
    with open_storage(db_url) as db:
        assert db.interrupted_attempts == 1
        assert db.attempt(lost.id).status == "interrupted"
        assert db.attempt(kept.id).status == "done"


def test_pin_is_stored_salted_never_in_clear(db):
    assert not db.has_pin() and not db.check_pin("1234")
    db.set_pin("482916")
    assert db.has_pin() and db.check_pin("482916") and not db.check_pin("482917")
    stored = db.get_setting("pin_hash")
    assert "482916" not in stored and stored.startswith("scrypt$")
    rows = db.backend.execute("SELECT key, value FROM settings")
    assert all("482916" not in str(r) for r in rows)


def test_photos_need_consent_and_go_when_it_is_withdrawn(db):
    child = db.create_child("Fabi")
    with pytest.raises(PhotoNotAllowed):
        db.save_photo(child.id, png_bytes())
    db.set_child_settings(child.id, ChildSettings(photo_consent=True))
    p = db.save_photo(child.id, png_bytes(1), note="reference", now=50.0)
    assert db.photo_png(p.id) == png_bytes(1) and db.photos(child.id)[0].size == len(png_bytes(1))
    with pytest.raises(ValueError):
        db.save_photo(child.id, b"GIF89a....")
    db.set_child_settings(child.id, ChildSettings(photo_consent=False, sound=False))
    assert db.photos(child.id) == []
    assert db.child(child.id).settings.sound is False


def test_poses_and_timelines(db):
    child = db.create_child("Gil")
    p1 = db.save_pose(child.id, "big smile", pose_doc(0.7), now=1.0)
    db.save_pose(None, "shared", pose_doc(0.2), now=2.0)
    tl = db.save_timeline(child.id, "story", {"schema": "buildaface.timeline/1", "keys": []})
    assert [p.name for p in db.poses(child.id)] == ["big smile"]
    assert db.poses(child.id)[0].data == pose_doc(0.7)
    assert [p.name for p in db.poses(None)] == ["shared"]
    assert db.timelines(child.id)[0].id == tl.id
    db.delete_pose(p1.id)
    db.delete_timeline(tl.id)
    assert db.poses(child.id) == [] and db.timelines(child.id) == []
    with pytest.raises(ValueError):
        db.save_pose(child.id, "no schema", {"curves": {}})


def _fill_child(db, name: str, n_sessions: int = 2) -> int:
    child = db.create_child(name, settings=ChildSettings(photo_consent=True))
    log = StorageEventLog(db, clock=lambda: 0.0, child_id=child.id)
    for k in range(n_sessions):
        s = db.start_session(child.id, now=100.0 * k)
        log.bind(session_id=s.id)
        a = db.start_attempt(s.id, "build", "happy", now=100.0 * k + 1)
        log.bind(attempt_id=a.id)
        log.record("curve_created", region="mouth_upper")
        log.record("tap")
        db.finish_attempt(
            a.id, success=True, now=100.0 * k + 5, scores=[ScoreSample(1, 50), ScoreSample(2, 80)]
        )
        log.bind(attempt_id=None)
        log.record("session_end")
    db.save_pose(child.id, f"{name} pose", pose_doc(0.5))
    db.save_timeline(child.id, f"{name} story", {"schema": "buildaface.timeline/1"})
    db.save_photo(child.id, png_bytes(3))
    return child.id


def test_delete_child_removes_everything_and_only_that(db):
    gone = _fill_child(db, "ZZUNIQUEZZ")
    kept = _fill_child(db, "Keeper", n_sessions=1)
    before = db.child_footprint(gone)
    assert (before.sessions, before.attempts, before.scores, before.events) == (2, 2, 4, 6)
    assert (before.poses, before.timelines, before.photos) == (1, 1, 1)
    kept_before = db.child_footprint(kept)

    removed = db.delete_child(gone)
    # what _fill_child stored, counted by hand (not by child_footprint, which computed `removed`)
    assert (removed.sessions, removed.attempts, removed.scores, removed.events) == (2, 2, 4, 6)
    assert (removed.poses, removed.timelines, removed.photos) == (1, 1, 1)
    with pytest.raises(NotFound):
        db.child(gone)
    assert db.child_footprint(kept) == kept_before
    # every row left in every table is the kept child's: a foreign key that nulls child_id
    # instead of cascading (rows no WHERE child_id = ? finds) leaves more rows than that
    for table in ("sessions", "attempts", "scores", "poses", "timelines", "photos", "events"):
        total = db.backend.execute(f"SELECT COUNT(*) FROM {table}")[0][0]
        assert total == getattr(kept_before, table), table
    if db.dialect == "sqlite":
        # secure_delete + WAL checkpoint: the name is gone from the file's bytes too
        db.close()
        raw = db.backend.path.read_bytes()
        wal = db.backend.path.with_name(db.backend.path.name + "-wal")
        raw += wal.read_bytes() if wal.exists() else b""
        assert b"ZZUNIQUEZZ" not in raw
        assert b"Keeper" in raw


def test_two_connections_share_one_database(db_url):
    """A kiosk and a therapist laptop on the same database see each other's writes."""
    kiosk, laptop = open_storage(db_url), open_storage(db_url)
    try:
        child = laptop.create_child("Hugo")
        s = kiosk.start_session(child.id, now=10.0, device="kiosk")
        a = kiosk.start_attempt(s.id, "mirror", "happy", now=11.0)
        kiosk.finish_attempt(a.id, success=True, now=14.0, scores=[ScoreSample(3.0, 91.0)])
        [seen] = laptop.attempts(child_id=child.id)
        assert seen.best_score == 91.0 and seen.time_to_success == pytest.approx(3.0)
        laptop.rename_child(child.id, "Hugo M.")
        assert kiosk.child(child.id).display_name == "Hugo M."
    finally:
        kiosk.close()
        laptop.close()


def test_event_log_keeps_events_while_the_database_fails(db):
    child = db.create_child("Iris")
    log = StorageEventLog(db, clock=lambda: 3.0, child_id=child.id)
    real = db.log_events
    from game.storage import StorageUnavailable

    def broken(events):
        raise StorageUnavailable("server went away")

    db.log_events = broken
    log.record("tap", x=np.float32(0.5), where=np.array([0.25, 0.75]))
    log.record("stroke", samples=12)
    assert log.pending == 2  # nothing lost, nothing raised
    db.log_events = real
    log.record("tap")
    assert log.pending == 0
    events = db.events(child_id=child.id)
    assert [e.kind for e in events] == ["tap", "stroke", "tap"]
    assert events[0].data == {"x": 0.5, "where": [0.25, 0.75]}


def test_event_log_drops_events_of_a_deleted_child(db):
    child = db.create_child("Jo")
    log = StorageEventLog(db, clock=lambda: 1.0, child_id=child.id)
    log.record("tap")
    db.delete_child(child.id)
    log.record("tap")  # references a child that no longer exists
    assert log.pending == 0 and log.dropped == 1
    other = db.create_child("Kim")
    log.bind(child_id=other.id)
    log.record("tap")
    assert len(db.events(child_id=other.id)) == 1


def test_open_storage_reads_the_environment(db_url, monkeypatch, tmp_path):
    monkeypatch.setenv("BUILDAFACE_DB_URL", db_url)
    with open_storage() as db:
        db.create_child("Lia")
    with open_storage(db_url) as db:
        assert [c.display_name for c in db.children()] == ["Lia"]


def test_default_sqlite_lives_in_the_data_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("BUILDAFACE_DATA_DIR", str(tmp_path / "kiosk"))
    with open_storage() as db:
        assert db.dialect == "sqlite"
        assert db.backend.path == tmp_path / "kiosk" / "buildaface.db"
        mode = db.backend.execute("PRAGMA journal_mode")[0][0]
        fk = db.backend.execute("PRAGMA foreign_keys")[0][0]
        assert (mode, fk) == ("wal", 1)


def test_shared_server_only_interrupts_attempts_of_gone_devices(pg_url):
    kiosk = open_storage(pg_url)
    child = kiosk.create_child("Nina")
    s = kiosk.start_session(child.id, now=1.0)
    running = kiosk.start_attempt(s.id, "mirror", "happy", now=2.0)
    with open_storage(pg_url) as laptop:  # the kiosk is still connected, mid-attempt
        assert laptop.interrupted_attempts == 0
        assert laptop.attempt(running.id).status == "in_progress"
    kiosk.close()  # the kiosk goes away without finishing (a crash closes it the same way)
    with open_storage(pg_url) as laptop:
        assert laptop.interrupted_attempts == 1
        assert laptop.attempt(running.id).status == "interrupted"


def test_grown_up_taps_never_count_as_the_childs_effort(db):
    child = db.create_child("Olga")
    s = db.start_session(child.id)
    a = db.start_attempt(s.id, "build", "happy")
    log = StorageEventLog(db, clock=lambda: 1.0, child_id=child.id, session_id=s.id)
    log.bind(attempt_id=a.id)
    log.record("tap", x=10, y=20, scene="build_a_face")
    log.record("tap", x=500, y=300, scene="therapist_child")
    log.record("tap", x=40, y=60, scene="pin_pad")
    done = db.finish_attempt(a.id, success=True)
    assert done.clicks == 1
    pin_tap = db.events(kinds=["tap"])[-1]
    assert pin_tap.data == {"scene": "pin_pad"}  # no position: it would give the PIN away


def test_a_dropped_server_connection_fails_once_then_reconnects(pg_url):
    import psycopg

    from game.storage import StorageUnavailable

    with open_storage(pg_url) as db:
        db.create_child("Pia")
        pid = db.backend.execute("SELECT pg_backend_pid()")[0][0]
        with psycopg.connect(pg_url, autocommit=True) as admin:
            admin.execute("SELECT pg_terminate_backend(%s)", (pid,))
        with pytest.raises(StorageUnavailable):
            db.children()
        assert [c.display_name for c in db.children()] == ["Pia"]  # a new connection
        assert db.backend.execute("SELECT pg_backend_pid()")[0][0] != pid
    with pytest.raises(Exception, match="closed"):
        db.children()  # closed on purpose: no silent reconnect


def test_session_runner_attempts(db):
    from game.storage.session import SessionRunner

    t = [100.0]
    child = db.create_child("Quim")
    log = StorageEventLog(db, clock=lambda: t[0])
    run = SessionRunner.start(db, child, SessionConfig(difficulty=70), log, lambda: t[0])
    run.begin_attempt("mirror", "sad")
    for score in (50.0, 71.0, 60.0):
        t[0] += 2.0
        run.score(score)
    a = run.end_attempt()
    assert a.success and a.time_to_success == pytest.approx(4.0) and a.best_score == 71.0
    run.begin_attempt("mirror", "happy")
    t[0] += 9.0
    b = run.end_attempt(success=True, time_to_success=2.5)  # the game's own measure
    assert b.time_to_success == 2.5
    run.begin_attempt("build", "happy")
    run.begin_attempt("build", "sad")  # the previous one is closed as abandoned
    assert [x.status for x in db.attempts(child_id=child.id)] == [
        "done",
        "done",
        "abandoned",
        "in_progress",
    ]
    run.end()
    assert db.attempts(child_id=child.id)[-1].status == "abandoned"
    assert db.session(run.session.id).ended_at == t[0]
    kinds = [e.kind for e in db.events(session_id=run.session.id)]
    assert kinds[0] == "session_start" and kinds[-1] == "session_end"


def test_event_fields_of_any_type_are_stored(db, tmp_path):
    log = StorageEventLog(db, clock=lambda: 1.0)
    log.record("timeline_saved", path=tmp_path / "a.json", keys=(1, 2), ok=True)
    [e] = db.events()
    assert e.data == {"path": str(tmp_path / "a.json"), "keys": [1, 2], "ok": True}
