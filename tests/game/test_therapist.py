"""The therapist area driven by synthetic pointer events (issue 7): create a child, start a
session, play (attempts through the session runner), read the report, export, rename,
archive, change the PIN, delete the child completely."""

from __future__ import annotations

import numpy as np
import pygame
import pytest

from game import i18n, reports
from game.app import THERAPIST_AREA, App
from game.eventlog import MemoryEventLog
from game.input import DOWN, UP, Pointer
from game.scenes.therapist import StoragePinPadScene, TherapistHomeScene, install
from game.scenes.therapist_child import ChildProfileScene, DeleteChildScene
from game.scenes.therapist_name import NameEntryScene, capitalise
from game.scenes.therapist_report import ReportScene
from game.scenes.therapist_session import SessionSetupScene
from game.storage import ChildSettings, open_storage
from game.storage.eventlog import StorageEventLog
from tests.game.synthetic import SyntheticProvider


class Clock:
    def __init__(self, t: float = 1_765_000_000.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def env(tmp_path, monkeypatch):
    monkeypatch.setenv("BUILDAFACE_DATA_DIR", str(tmp_path / "data"))
    monkeypatch.delenv("BUILDAFACE_DB_URL", raising=False)
    clock = Clock()
    app = App(
        (1280, 720),
        data_dir=tmp_path / "data",
        event_log=MemoryEventLog(),
        provider=SyntheticProvider(subdivisions=2),
        wall_clock=clock,
        gl="none",
    )
    storage = open_storage(data_dir=tmp_path / "data")
    install(app, storage)
    app.clock = clock
    yield app
    THERAPIST_AREA.clear()
    i18n.set_language("en")
    app.close()
    storage.close()


def find(group, name):
    for w in group.widgets:
        if getattr(w, "name", None) == name:
            return w
        if hasattr(w, "widgets"):
            found = find(w, name)
            if found is not None:
                return found
    return None


def tap(app, name):
    w = find(app.top.ui, name)
    assert w is not None, f"no button {name!r} on {app.top.name}"
    x, y = w.rect.center
    app.dispatch(Pointer(DOWN, "mouse", x, y, app.time, 1, True))
    app.dispatch(Pointer(UP, "mouse", x, y, app.time, 1, False))
    app.step(1 / 30)


def type_name(app, text):
    for ch in text:
        tap(app, "key_space" if ch == " " else f"key_{ch.upper()}")
    tap(app, "ok")


def test_full_therapist_flow(env, tmp_path):
    app = env
    db = app.storage
    assert isinstance(app.event_log, StorageEventLog)  # the interaction log moved into the DB
    app.open_therapist_area()
    assert isinstance(app.top, TherapistHomeScene)

    # create a child with the on-screen keyboard
    tap(app, "new_child")
    assert isinstance(app.top, NameEntryScene)
    type_name(app, "ana sofia")
    assert isinstance(app.top, TherapistHomeScene)
    [child] = db.children()
    assert child.display_name == "Ana Sofia"

    # open it, allow photos, start a session with chosen settings
    tap(app, f"child_{child.id}")
    assert isinstance(app.top, ChildProfileScene)
    tap(app, "photos")
    assert db.child(child.id).settings.photo_consent
    tap(app, "start_session")
    setup = app.top
    assert isinstance(setup, SessionSetupScene)
    tap(app, "mode_mimic")  # off
    tap(app, "emotion_afraid")  # on
    tap(app, "photos_allowed")
    slider = setup.sliders["difficulty"]
    x = slider.rect.right - 2  # drag to the top: 95
    app.dispatch(Pointer(DOWN, "mouse", x, slider.rect.centery, app.time, 1, True))
    app.dispatch(Pointer(UP, "mouse", x, slider.rect.centery, app.time, 1, False))
    tap(app, "start")
    [session] = db.sessions(child.id)
    cfg = session.config
    assert cfg.modes == ("build", "mirror", "become") and "afraid" in cfg.emotions
    assert cfg.difficulty == 95 and cfg.photos_allowed
    runner = app.state["therapist_session"]
    assert runner.may_save_photos and app.top.name == "start"

    # play: the game scenes' calls (a build attempt and a mirror attempt)
    runner.begin_attempt("build", "happy")
    for kind in ("tap", "curve_created", "curve_modified", "curve_modified", "curve_deleted"):
        app.event_log.record(kind, region="mouth_upper")
    app.clock.t += 42.0
    build = runner.end_attempt(success=True)
    assert (build.curves_created, build.curves_modified, build.curves_deleted) == (1, 2, 1)
    assert build.success and build.time_to_success == pytest.approx(42.0)
    runner.begin_attempt("mirror", "happy")
    for k, score in enumerate((40.0, 80.0, 96.0, 90.0)):
        app.clock.t += 1.0
        matched = runner.score(score, score, score, score)
        assert matched == (k >= 2)
    mirror = runner.end_attempt()
    assert mirror.success and mirror.time_to_success == pytest.approx(3.0)
    assert len(db.scores(mirror.id)) == 4

    # back to the therapist area: end the session; the report shows both attempts
    app.open_therapist_area()
    tap(app, "end_session")
    assert db.session(session.id).ended_at == app.clock.t and runner.ended
    assert "therapist_session" not in app.state and find(app.top.ui, "end_session") is None
    tap(app, f"child_{child.id}")
    tap(app, "report")
    report = app.top
    assert isinstance(report, ReportScene)
    assert [r.mode for r in report.progress.rows] == ["build", "mirror"]
    assert report.progress.mirror_success_rate() == [(1, 1.0, 1)]
    app.step(1 / 30)
    img = pygame.surfarray.array3d(app.screen)
    cr = report.chart_rect()
    chart = img[cr.left : cr.right, cr.top : cr.bottom]
    assert (chart.max(axis=2).astype(int) - chart.min(axis=2) > 60).sum() > 500  # coloured chart
    for kind in ("png", "pdf", "csv"):
        tap(app, f"export_{kind}")
    assert [p.suffix for p in report.exported] == [".png", ".pdf", ".csv"]
    assert all(
        p.parent == tmp_path / "data" / "exports" / f"child-{child.id}" for p in report.exported
    )
    back = reports.read_csv(report.exported[2])
    assert back.rows == report.progress.rows
    app.screenshot(tmp_path / "shots" / "report.png")
    tap(app, "back")

    # rename and archive
    tap(app, "rename")
    name_scene = app.top
    for _ in range(len(name_scene.value)):
        tap(app, "key_backspace")
    type_name(app, "bia")
    assert db.child(child.id).display_name == "Bia"
    tap(app, "archive")
    assert db.child(child.id).archived and db.children() == []

    # delete: first says what goes, "keep" keeps it, "delete" removes everything
    db.save_photo(child.id, _png())
    tap(app, "delete")
    confirm = app.top
    assert isinstance(confirm, DeleteChildScene)
    text = " ".join(confirm.lines())
    assert "1 session, 2 attempts" in text and "1 photo," in text and "0 saved poses" in text
    assert "4 exported files" in text  # PNG, PDF, CSV and the scores CSV
    tap(app, "keep")
    assert db.child(child.id).display_name == "Bia"
    tap(app, "delete")
    tap(app, "confirm_delete")
    assert isinstance(app.top, TherapistHomeScene)
    assert db.children(include_archived=True) == []
    for table in ("sessions", "attempts", "photos", "scores"):
        assert db.backend.execute(f"SELECT COUNT(*) FROM {table}")[0][0] == 0, table
    left = db.events()  # what remains is the therapist's own navigation, tied to nobody
    assert left and all(e.child_id is None and e.session_id is None for e in left)
    # taps on the name keyboard and the PIN pads are logged without their positions
    typing = [e for e in left if e.kind == "tap" and e.data.get("scene") == "therapist_name"]
    assert typing and all("x" not in e.data and "y" not in e.data for e in typing)
    assert "therapist_session" not in app.state
    assert not (tmp_path / "data" / "exports" / f"child-{child.id}").exists()


def _png() -> bytes:
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.new("RGB", (8, 8), (200, 100, 50)).save(buf, format="PNG")
    return buf.getvalue()


def test_change_pin_then_the_kiosk_pad_needs_it(env):
    app = env
    app.open_therapist_area()
    tap(app, "pin")
    for attempt in ("4826", "4829"):  # two different PINs: start again
        for d in attempt:
            tap(app, f"pin_{d}")
        tap(app, "pin_ok")
    assert app.top.first is None and not app.storage.has_pin()
    for _ in range(2):
        for d in "4826":
            tap(app, f"pin_{d}")
        tap(app, "pin_ok")
    assert app.storage.check_pin("4826") and app.top.done
    stored = app.storage.get_setting("pin_hash")
    assert "4826" not in stored
    # the kiosk's PIN pad (a 3 s press on a corner) now checks the stored PIN
    from game.scenes.start import StartScene

    app.reset(StartScene(app))
    app.dispatch(Pointer(DOWN, "f1", 6, 6, app.time, 1, True, "touch"))
    for _ in range(32):
        app.step(0.1)
    assert isinstance(app.top, StoragePinPadScene)
    app.dispatch(Pointer(UP, "f1", 6, 6, app.time, 1, False, "touch"))
    for d in "1234":  # the old default no longer opens it
        tap(app, f"pin_{d}")
    tap(app, "pin_ok")
    assert isinstance(app.top, StoragePinPadScene)
    for d in "4826":
        tap(app, f"pin_{d}")
    tap(app, "pin_ok")
    assert isinstance(app.top, TherapistHomeScene)


def test_therapist_area_in_portuguese(env, tmp_path):
    app = env
    app.open_therapist_area()
    tap(app, "language")
    assert app.settings.language == "pt" and i18n.language() == "pt"
    assert app.top.heading() == "Área do terapeuta"
    c = app.storage.create_child("Rui", settings=ChildSettings(photo_consent=False))
    app.top.build()
    tap(app, f"child_{c.id}")
    assert find(app.top.ui, "start_session").label == "Iniciar sessão"
    tap(app, "start_session")
    assert not find(app.top.ui, "photos_allowed").enabled  # no consent in the profile
    app.screenshot(tmp_path / "session_pt.png")


def test_capitalise():
    assert capitalise("ana  sofia-maria d'ávila") == "Ana  Sofia-Maria D'Ávila"


def test_a_database_that_cannot_open_keeps_the_game_running(tmp_path, monkeypatch):
    monkeypatch.setenv("BUILDAFACE_DB_URL", "postgresql://nobody@127.0.0.1:1/none")
    app = App(
        (1024, 768),
        data_dir=tmp_path,
        event_log=MemoryEventLog(),
        provider=SyntheticProvider(subdivisions=2),
        gl="none",
    )
    try:
        assert install(app) is None
        assert isinstance(app.event_log, MemoryEventLog)
        scene = app.open_therapist_area()
        assert isinstance(scene, TherapistHomeScene) and "cannot reach" in app.storage_error
        app.step(1 / 30)  # draws the explanation, no traceback
        assert find(scene.ui, "new_child") is None
    finally:
        THERAPIST_AREA.clear()
        app.close()


def test_before_a_pin_is_set_the_game_settings_pin_opens_the_area(env):
    app = env
    assert not app.storage.has_pin()
    app.open_pin_pad()
    for d in "9999":
        tap(app, f"pin_{d}")
    tap(app, "pin_ok")
    assert isinstance(app.top, StoragePinPadScene)  # wrong: still locked
    for d in "1234":  # the game's default PIN (game/settings.py)
        tap(app, f"pin_{d}")
    tap(app, "pin_ok")
    assert isinstance(app.top, TherapistHomeScene)


def test_database_failures_in_the_area_are_a_calm_message(env, monkeypatch):
    from game.storage import StorageUnavailable

    app = env
    c = app.storage.create_child("Tó")
    app.open_therapist_area()

    def down(*a, **k):
        raise StorageUnavailable("server went away")

    monkeypatch.setattr(app.storage, "children", down)
    tap(app, "show_archived")  # rebuilds the list: the database fails
    assert "cannot be reached" in app.top.status
    monkeypatch.undo()
    app.top.build()
    tap(app, f"child_{c.id}")
    monkeypatch.setattr(app.storage, "archive_child", down)
    tap(app, "archive")
    assert "cannot be reached" in app.top.status and not app.storage.child(c.id).archived
    monkeypatch.setattr(app.storage, "delete_child", down)
    tap(app, "delete")
    tap(app, "confirm_delete")
    assert isinstance(app.top, ChildProfileScene) and app.storage.child(c.id)
    app.step(1 / 30)  # draws without raising


def test_many_children_page_by_page(env):
    app = env
    ids = [app.storage.create_child(f"Kid {chr(65 + i)}").id for i in range(9)]
    app.open_therapist_area()
    shown = lambda: [i for i in ids if find(app.top.ui, f"child_{i}") is not None]  # noqa: E731
    assert shown() == ids[:7] and not find(app.top.ui, "prev_page").enabled
    tap(app, "next_page")
    assert shown() == ids[7:] and not find(app.top.ui, "next_page").enabled
    tap(app, "prev_page")
    assert shown() == ids[:7]


def test_closing_the_game_ends_the_running_session_and_its_attempt(env):
    from game.storage.models import SessionConfig
    from game.storage.session import SessionRunner

    app, db = env, env.storage
    child = db.create_child("Rui", now=app.clock())
    runner = SessionRunner.start(db, child, SessionConfig(), None, app.clock)
    app.state["therapist_session"] = runner
    runner.begin_attempt("mirror", "happy")
    app.clock.t += 5.0
    app.close()  # the fixture's close afterwards finds nothing left to end
    assert runner.ended and db.session(runner.session.id).ended_at == app.clock.t
    assert "therapist_session" not in app.state


def test_build_a_face_records_each_saved_pose_as_an_attempt_of_the_session(env):
    from game.scenes.build_a_face import BuildAFaceScene
    from game.storage.models import SessionConfig
    from game.storage.session import SessionRunner
    from tests.game.helpers import canvas_stroke_points, drag, tap_button

    app, db = env, env.storage
    child = db.create_child("Ines", now=app.clock())
    runner = SessionRunner.start(db, child, SessionConfig(), app.event_log, app.clock)
    app.state["therapist_session"] = runner
    scene = app.push(BuildAFaceScene(app))
    app.step(1 / 60)
    assert runner.attempt is not None and runner.attempt.mode == "build"
    # two curves drawn, one redrawn (modified), in 30 s of game-clock time, then saved
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    drag(app, canvas_stroke_points(scene, "brow_R", "smile"))
    app.clock.t += 30.0
    tap_button(app, scene, "save_pose")
    first, *_ = db.attempts(session_id=runner.session.id)
    assert first.mode == "build" and first.success and first.curves_created >= 2
    assert runner.attempt is not None  # the next pose's attempt has begun
    scene.back()  # leaving with that pose unsaved abandons it
    states = [a.status for a in db.attempts(session_id=runner.session.id)]
    assert states == ["done", "abandoned"]


def test_mode_select_shows_only_the_modes_the_session_picked(env):
    from game.scenes.mode_select import ModeSelectScene
    from game.storage.models import SessionConfig
    from game.storage.session import SessionRunner

    app, db = env, env.storage
    child = db.create_child("Tiago", now=app.clock())

    def tiles():
        sel = app.push(ModeSelectScene(app))
        app.step(1 / 60)
        names = {w.name for w in sel.ui.widgets if str(getattr(w, "name", "")).startswith("mode_")}
        app.pop()
        return names

    assert {"mode_build", "mode_mimic", "mode_mirror"} <= tiles()  # no session: every mode
    config = SessionConfig(modes=("build", "mirror"))
    app.state["therapist_session"] = SessionRunner.start(db, child, config, None, app.clock)
    assert tiles() == {"mode_build", "mode_mirror"}


def _top_centre(app):
    """The screen's top band (where the end-of-session badge glows)."""
    app.step(1 / 30)
    img = pygame.surfarray.array3d(app.screen).astype(int)
    return img[:, : int(app.size[1] * 0.14)]


def test_the_planned_length_over_signals_gently_in_the_real_session_loop(env, tmp_path):
    """Issue 14 item 4, through the real loop: the therapist starts a 5-minute session with
    the on-screen controls, the child taps into Build-a-Face and draws; on the wall clock the
    session runs its planned length out: a soft clock badge glows at the top (pixels there
    change, a soft note plays once, the log has one session_time_over), play goes on and the
    badge follows to the next screen; ending the session takes it away."""
    from game.scenes.build_a_face import BuildAFaceScene
    from tests.game.helpers import canvas_stroke_points, drag

    app, db = env, env.storage
    app.open_therapist_area()
    tap(app, "new_child")
    type_name(app, "lia")
    [child] = db.children()
    tap(app, f"child_{child.id}")
    tap(app, "start_session")
    slider = app.top.sliders["length_min"]
    x = slider.rect.left + 2  # to the bottom: 5 minutes
    app.dispatch(Pointer(DOWN, "mouse", x, slider.rect.centery, app.time, 1, True))
    app.dispatch(Pointer(UP, "mouse", x, slider.rect.centery, app.time, 1, False))
    tap(app, "start")
    runner = app.state["therapist_session"]
    assert runner.config.length_min == 5 and app.top.name == "start"
    started = app.clock.t
    start_quiet = _top_centre(app)

    tap(app, "play")
    tap(app, f"char_{app.provider.list()[0]}")
    tap(app, "mode_build")
    scene = app.top
    assert isinstance(scene, BuildAFaceScene)
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    quiet = _top_centre(app)

    def over_count():
        return sum(1 for e in db.events() if e.kind == "session_time_over")

    app.clock.t = started + 5 * 60 - 5  # not yet
    now = _top_centre(app)
    assert (np.abs(now - quiet).sum(axis=2) > 30).sum() < 20
    assert over_count() == 0 and "soft" not in app.sounds.played

    app.clock.t = started + 5 * 60 + 1  # the planned length is over
    glowing = _top_centre(app)
    assert (np.abs(glowing - quiet).sum(axis=2) > 30).sum() > 400
    app.screenshot(tmp_path / "session-over.png")
    for _ in range(30):  # many frames later: still once
        app.clock.t += 1.0
        app.step(1 / 30)
    app.event_log.flush()
    assert over_count() == 1 and app.sounds.played.count("soft") == 1

    drag(app, canvas_stroke_points(scene, "brow_R", "raise"))  # the game goes on
    assert {"mouth_upper", "brow_R"} <= set(scene.editor.pose.curves)
    tap(app, "back")  # the badge follows to the next screen
    assert app.top.name != "build_a_face"
    assert (np.abs(_top_centre(app) - quiet).sum(axis=2) > 30).sum() > 400

    app.open_therapist_area()  # the therapist decides: ends the session
    tap(app, "end_session")
    assert runner.ended
    app.go_start()
    calm = _top_centre(app)
    assert (np.abs(calm - start_quiet).sum(axis=2) > 30).sum() < 20  # no badge any more
