import json
import logging

import numpy as np
import pytest

from engine.files import FileFormatError
from game.eventlog import JsonLinesEventLog, MemoryEventLog, read_events
from game.settings import SCHEMA, Settings, load_settings, save_settings, user_data_dir
from game.sound import EFFECTS, RATE, Sounds, synthesize


def test_settings_round_trip_atomic(tmp_path):
    path = tmp_path / "settings.json"
    s = Settings(sound=False, language="pt", idle_minutes=5.0).with_pin("4321")
    save_settings(path, s)
    data = json.loads(path.read_text())
    assert data["schema"] == SCHEMA and "4321" not in path.read_text()
    back = load_settings(path)
    assert back == s and back.check_pin("4321") and not back.check_pin("1234")
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize(
    "bad",
    [
        "not json",
        '{"schema": "buildaface.settings/9"}',
        '{"schema": "buildaface.settings/1", "sound": "yes"}',
        '{"schema": "buildaface.settings/1", "idle_minutes": 0}',
        '{"schema": "buildaface.settings/1", "language": "xx"}',
        '{"schema": "buildaface.settings/1", "pin_hash": "1234"}',
    ],
)
def test_bad_settings_give_defaults_and_keep_the_file_aside(tmp_path, bad):
    path = tmp_path / "settings.json"
    path.write_text(bad)
    assert load_settings(path) == Settings()
    assert (tmp_path / "settings.json.bad").read_text() == bad


def test_settings_validation_names_the_field():
    with pytest.raises(FileFormatError, match="idle_minutes"):
        Settings.from_dict({"idle_minutes": "soon"}, "s.json")
    with pytest.raises(ValueError):
        Settings().with_pin("12a4")


def test_data_dir_override(monkeypatch, tmp_path):
    monkeypatch.setenv("BUILDAFACE_DATA_DIR", str(tmp_path / "x"))
    assert user_data_dir() == tmp_path / "x"


def test_json_lines_log_uses_the_injected_clock(tmp_path):
    t = [100.0]
    log = JsonLinesEventLog(tmp_path / "logs" / "s.jsonl", lambda: t[0], session="abc")
    log.record("tap", x=3, y=4)
    t[0] = 101.5
    log.record("curve_created", region="mouth_upper", points=np.array([[0.1, 0.2]]))
    log.record("d_changed", region="jaw", d=1.5, t=99.0)
    log.close()
    events = read_events(tmp_path / "logs" / "s.jsonl")
    assert [e["kind"] for e in events] == ["tap", "curve_created", "d_changed"]
    assert [e["t"] for e in events] == [100.0, 101.5, 99.0]
    assert events[1]["points"] == [[0.1, 0.2]] and events[0]["session"] == "abc"


def test_a_torn_last_line_is_skipped(tmp_path):
    p = tmp_path / "s.jsonl"
    p.write_text('{"t": 1, "kind": "tap"}\n{"t": 2, "ki')
    assert read_events(p) == [{"t": 1, "kind": "tap"}]


def test_unwritable_log_never_stops_the_game(tmp_path, caplog):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    log = JsonLinesEventLog(blocker / "logs" / "s.jsonl", lambda: 0.0)
    with caplog.at_level(logging.WARNING, logger="game.eventlog"):
        log.record("tap")  # logged as a warning, not raised
        log.record("tap")
        log.close()
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "interaction log disabled" in warnings[0]  # logged once
    assert blocker.read_text() == "x" and list(tmp_path.iterdir()) == [blocker]


def test_memory_log_counts():
    log = MemoryEventLog(lambda: 5.0)
    log.record("tap")
    log.record("tap")
    assert log.count("tap") == 2 and log.events[0]["t"] == 5.0


@pytest.mark.parametrize("name", sorted(EFFECTS))
def test_effects_are_gentle(name):
    s = synthesize(EFFECTS[name])
    assert s.dtype == np.float32 and 0.05 < len(s) / RATE < 1.0
    assert np.abs(s).max() <= 0.6 + 1e-6  # quiet
    assert abs(s[0]) < 0.01 and np.abs(s[-50:]).max() < 0.02  # no clicks at either end
    spec = np.abs(np.fft.rfft(s))
    freqs = np.fft.rfftfreq(len(s), 1 / RATE)
    assert freqs[np.argmax(spec)] < 1200  # soft, low tones


def test_sound_toggle():
    snd = Sounds(enabled=False)
    snd.play("tap")
    assert snd.played == []
    snd.set_enabled(True)
    snd.play("tap")
    assert snd.played == ["tap"]


def test_sound_toggle_button_saves_the_setting(app, data_dir):
    from game.scenes.start import StartScene
    from tests.game.helpers import tap_button

    scene = app.push(StartScene(app))
    app.step(1 / 60)
    assert app.sounds.enabled
    tap_button(app, scene, "sound")
    assert not app.sounds.enabled and scene.find_button("sound").icon_name == "sound_off"
    assert load_settings(data_dir / "settings.json").sound is False


def test_music_loop_is_calm_and_loops_without_a_click():
    from game.sound import music_loop

    m = music_loop()
    assert 8 < len(m) / RATE < 30
    assert np.abs(m).max() <= 0.35 + 1e-6
    assert abs(m[0]) < 1e-3 and abs(m[-1]) < 1e-3
    np.testing.assert_array_equal(m, music_loop())  # deterministic


def test_music_toggle_saves_the_setting(app, data_dir):
    from game.scenes.start import StartScene
    from tests.game.helpers import tap_button

    scene = app.push(StartScene(app))
    app.step(1 / 60)
    assert not app.sounds.music
    tap_button(app, scene, "music")
    assert app.sounds.music and scene.find_button("music").icon_name == "music_on"
    assert load_settings(data_dir / "settings.json").music is True


def test_the_settings_pin_is_a_salted_hash_never_the_pin(tmp_path):
    a, b = Settings().with_pin("4321"), Settings().with_pin("4321")
    assert a.pin_hash != b.pin_hash  # a fresh salt each time
    assert a.pin_hash.startswith("scrypt$") and "4321" not in a.pin_hash
    assert a.check_pin("4321") and b.check_pin("4321") and not a.check_pin("1234")
    # no record, no PIN: the default exists only as a record written at the very first start
    assert not Settings().check_pin("1234") and not Settings(pin_hash="").check_pin("1234")
