"""Issue 13, cases 1, 2 and 4, on the real game scenes: the kiosk PIN never falls back to the
default, wrong PINs back off (persisted across restarts), a legacy unsalted record is
re-hashed, and a relative BUILDAFACE_DATA_DIR works at every start."""

from __future__ import annotations

import hashlib
import json

import pytest

from game import security
from game.scenes.pin_pad import PinPadScene
from game.scenes.therapist import TherapistHomeScene
from game.settings import load_settings, save_settings, settings_path
from game.storage import open_storage
from tests.reliability.conftest import type_pin

DEAD_PG = "postgresql://nobody@127.0.0.1:1/none"


def opens(app, digits) -> bool:
    """Open the kiosk's PIN pad, type ``digits``: True when the therapist area opened."""
    if not isinstance(app.top, PinPadScene):
        app.open_pin_pad()
    type_pin(app, digits)
    opened = isinstance(app.top, TherapistHomeScene)
    if opened:
        app.pop()
    return opened


def settings_json(tmp_path):
    return json.loads((tmp_path / "data" / "settings.json").read_text())


# ------------------------------------------------------------------------ 1: no fallback PIN


def test_a_changed_pin_still_holds_when_the_database_cannot_be_opened(
    make_game, tmp_path, monkeypatch, db_url
):
    app = make_game(open_storage(db_url))
    app.open_therapist_area()
    from tests.reliability.conftest import tap

    tap(app, "pin")
    for _ in range(2):
        type_pin(app, "4826")
    assert app.top.done
    # the same salted record in the database and in settings.json
    record = app.storage.get_setting("pin_hash")
    assert record.startswith("scrypt$") and settings_json(tmp_path)["pin_hash"] == record
    app.close()
    app.storage.close()
    # next start: the database is down (a clinic's server)
    monkeypatch.setenv("BUILDAFACE_DB_URL", DEAD_PG)
    app2 = make_game()
    assert app2.storage is None and "cannot reach" in app2.storage_error
    assert not opens(app2, "1234")  # the default never opens it
    assert opens(app2, "4826")


@pytest.mark.parametrize("fault", ["server down", "db path is a folder"])
def test_no_readable_pin_record_refuses_with_a_grown_ups_message(
    make_game, tmp_path, monkeypatch, fault
):
    (tmp_path / "data").mkdir()
    if fault == "server down":
        monkeypatch.setenv("BUILDAFACE_DB_URL", DEAD_PG)
    else:  # set aside (kept), a fresh database: it cannot know the old PIN
        (tmp_path / "data" / "buildaface.db").mkdir()
        (tmp_path / "data" / "buildaface.db" / "photo.jpg").write_bytes(b"family photo")
    app = make_game()
    assert not (tmp_path / "data" / "settings.json").exists()  # not a first start
    for pin in ("1234", "0000", "4826"):
        assert not opens(app, pin)
    pad = app.top
    assert isinstance(pad, PinPadScene)
    msg = pad.status_text()
    assert "PIN cannot be checked" in msg and "settings.json" in msg
    if fault == "server down":
        assert app.storage is None and "cannot reach" in msg
    else:
        moved = app.storage.set_aside.moved_to
        assert (tmp_path / "data" / moved).joinpath("photo.jpg").read_bytes() == b"family photo"
    app.step(1 / 30)  # the message is drawn, no traceback
    app.screenshot(tmp_path / "refused.png")


def test_one_bad_settings_field_resets_only_that_field(make_game, tmp_path, monkeypatch):
    path = settings_path(tmp_path / "data")
    record = security.hash_pin("5173")
    data = {
        "schema": "buildaface.settings/1",
        "sound": "loud",  # bad
        "music": True,
        "language": "pt",
        "idle_minutes": 7.5,
        "pin_hash": record,
        "character": "mia",
    }
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(data))
    s = load_settings(path)
    assert (s.sound, s.music, s.language, s.idle_minutes, s.pin_hash, s.character) == (
        True,
        True,
        "pt",
        7.5,
        record,
        "mia",
    )
    assert json.loads(path.with_name("settings.json.bad").read_text()) == data  # kept aside
    monkeypatch.setenv("BUILDAFACE_DB_URL", DEAD_PG)
    app = make_game()
    assert not opens(app, "1234") and opens(app, "5173")


def test_a_damaged_pin_field_stays_unreadable_after_other_settings_are_saved(
    make_game, tmp_path, monkeypatch
):
    path = settings_path(tmp_path / "data")
    path.parent.mkdir(parents=True)
    path.write_text('{"schema": "buildaface.settings/1", "sound": false, "pin_hash": "1234"}')
    monkeypatch.setenv("BUILDAFACE_DB_URL", DEAD_PG)
    app = make_game()
    assert app.settings.pin_hash is None and app.settings.sound is False
    assert not opens(app, "1234")
    app.set_sound(True)  # saving another setting must not turn "damaged" into "never set"
    app.close()
    assert settings_json(tmp_path)["pin_hash"] is None and load_settings(path).pin_hash is None
    app2 = make_game()
    assert app2.settings.sound is True and not opens(app2, "1234")


def test_first_start_writes_the_default_pin_as_a_salted_record(make_game, tmp_path, db_url):
    app = make_game(connect=False)  # a brand-new install
    record = settings_json(tmp_path)["pin_hash"]
    assert record.startswith("scrypt$") and security.verify_pin("1234", record)
    from game.scenes.therapist import install

    install(app, open_storage(db_url))
    assert opens(app, "1234")


def test_the_databases_record_wins_and_is_mirrored_into_settings(make_game, tmp_path, db_url):
    app = make_game(open_storage(db_url))  # first start: settings.json holds the 1234 record
    other = open_storage(db_url)  # another kiosk changes the PIN in the shared database
    other.set_pin("9081")
    other.close()
    assert not opens(app, "1234") and opens(app, "9081")
    assert security.verify_pin("9081", settings_json(tmp_path)["pin_hash"])


def test_a_legacy_never_set_file_opens_with_the_default_only_if_the_database_has_none(
    make_game, tmp_path, db_url, monkeypatch
):
    path = settings_path(tmp_path / "data")
    path.parent.mkdir(parents=True)
    path.write_text('{"schema": "buildaface.settings/1", "pin_hash": ""}')
    app = make_game(open_storage(db_url))
    assert opens(app, "1234")  # the documented default of an old install...
    record = app.storage.get_setting("pin_hash")  # ...now a real record in both places
    assert record.startswith("scrypt$") and settings_json(tmp_path)["pin_hash"] == record
    app.close()
    app.storage.close()
    monkeypatch.setenv("BUILDAFACE_DB_URL", DEAD_PG)
    path.write_text('{"schema": "buildaface.settings/1", "pin_hash": ""}')
    app2 = make_game()  # database down: "" says nothing about the database's PIN
    assert not opens(app2, "1234")


# -------------------------------------------------------------------- 2: wrong-PIN backoff


def test_the_backoff_schedule():
    waits = [security.delay_after(n) for n in range(1, 10)]
    assert waits == [0, 0, 0, 30, 60, 120, 240, 480, 900]
    # 10,000 PINs at the longest wait: at least ~100 days of trying
    assert 10_000 * security.MAX_DELAY_S / 86_400 > 100


def test_wrong_pins_lock_the_pad_and_a_restart_keeps_the_lock(make_game, clock, tmp_path, db_url):
    app = make_game(open_storage(db_url))
    app.storage.set_pin("2580")
    for pin in ("1111", "2222", "3333"):  # the free tries
        assert not opens(app, pin)
    assert app.top.wait_left() == 0
    assert not opens(app, "4444")  # the 4th wrong PIN: 30 s wait
    assert app.top.wait_left() == 30
    assert "Try again in 0:30" in app.top.status_text()
    app.step(1 / 30)
    app.screenshot(tmp_path / "locked.png")
    assert not opens(app, "2580")  # even the right PIN is not looked at while locked
    app.close()
    app.storage.close()
    clock.t += 10
    app2 = make_game(open_storage(db_url))  # a restart does not reset it
    assert not opens(app2, "2580")
    assert app2.top.wait_left() == 20
    clock.t += 21
    assert not opens(app2, "5555")  # the 5th: 60 s
    assert app2.top.wait_left() == 60
    clock.t += 61
    assert opens(app2, "2580")  # a right PIN after the wait opens and resets the count
    data = json.loads((tmp_path / "data" / "pin-attempts.json").read_text())
    assert data["failures"] == 0


def test_a_damaged_attempts_file_is_not_a_free_reset(make_game, tmp_path, clock):
    app = make_game(connect=False)
    (tmp_path / "data" / "pin-attempts.json").write_text("{not json")
    app.open_pin_pad()
    assert app.top.wait_left() == security.BASE_DELAY_S
    assert not opens(app, "1234")


def test_frantic_guessing_through_the_pad_finds_nothing_in_an_hour(make_game, clock):
    app = make_game(connect=False)
    app.update_settings(pin_hash=security.hash_pin("7391"))
    app.open_pin_pad()
    checked = 0
    start = clock.t
    for guess in range(10_000):
        if clock.t - start > 3600:
            break
        pad = app.top
        if pad.wait_left() > 0:
            clock.t += pad.wait_left()
        pad.submit(f"{guess:04d}")  # straight to the pad: scrypt is the only cost
        checked += 1
        assert isinstance(app.top, PinPadScene)
    assert checked < 15  # 3 free + 30+60+...+900 s waits: a dozen guesses an hour


@pytest.mark.parametrize("where", ["database", "settings"])
def test_a_legacy_unsalted_record_is_rehashed_on_the_first_correct_pin(
    make_game, tmp_path, db_url, where
):
    legacy = hashlib.sha256(b"buildaface-pin:6642").hexdigest()
    storage = open_storage(db_url)
    if where == "database":
        storage.set_setting("pin_hash", legacy)
    app = make_game(storage)
    if where == "settings":
        app.update_settings(pin_hash=legacy)
    assert not opens(app, "6643") and opens(app, "6642")
    new = settings_json(tmp_path)["pin_hash"]
    assert new.startswith("scrypt$") and not security.needs_rehash(new)
    assert app.storage.get_setting("pin_hash") == new
    assert opens(app, "6642")


# ------------------------------------------------------------ 4: relative BUILDAFACE_DATA_DIR


def test_a_relative_data_dir_works_at_the_second_start(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("BUILDAFACE_DATA_DIR", "rel/data")
    for n in range(2):  # the second start inspects the existing file
        with open_storage() as db:
            assert db.set_aside is None
            db.create_child(f"Child {n}")
            assert len(db.children()) == n + 1
    assert (tmp_path / "rel" / "data" / "buildaface.db").is_file()
    with open_storage("sqlite:///rel/data/buildaface.db") as db:  # a relative URL too
        assert db.set_aside is None and len(db.children()) == 2


def test_a_relative_data_dir_in_the_game(make_game, tmp_path, monkeypatch):
    from game.app import App
    from game.eventlog import MemoryEventLog
    from game.scenes.therapist import install

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("BUILDAFACE_DATA_DIR", "reldata")
    for _ in range(2):
        app = App((1024, 768), event_log=MemoryEventLog(), gl="none")
        storage = install(app)
        assert storage is not None and storage.set_aside is None, app.storage_error
        assert app.data_dir.is_absolute()
        storage.create_child("Ana")
        app.close()
        storage.close()
    save_settings  # noqa: B018 - imported for the settings helpers above
