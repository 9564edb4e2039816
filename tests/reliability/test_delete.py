"""Issue 13, case 5: delete means delete. A child's saved timelines and GIF/MP4 exports made
during their session belong to them: the next child is never offered them, the delete card
counts them, deleting removes them, and the deleted name does not survive in the -wal."""

from __future__ import annotations

import sqlite3
import threading
import time

from game.storage import SessionConfig, open_storage
from game.storage.session import SessionRunner
from tests.game.helpers import drag, line, tap_button
from tests.reliability.conftest import tap

NAME = "Zanzibarella"


def session_for(app, name):
    child = app.storage.create_child(name)
    runner = SessionRunner.start(app.storage, child, SessionConfig(), app.event_log, app.clock_)
    app.state["therapist_session"] = runner
    return child, runner


def save_a_timeline(app):
    from game.scenes.build_a_face import BuildAFaceScene

    scene = app.push(BuildAFaceScene(app))
    app.step(1 / 60)
    r = scene.sketch_rect
    drag(app, line((r.x + r.w * 0.3, r.y + r.h * 0.6), (r.x + r.w * 0.7, r.y + r.h * 0.62), 8))
    tap_button(app, scene, "save_pose")
    tap_button(app, scene, "save_timeline")
    assert scene.last_saved.is_file()
    return scene


def test_deleting_a_child_removes_their_timelines_and_exports(make_game, clock, tmp_path):
    data = tmp_path / "data"
    app = make_game(open_storage(data_dir=data))
    app.clock_ = clock
    child, runner = session_for(app, NAME)
    scene = save_a_timeline(app)
    saved = scene.last_saved
    assert saved.parent == data / "timelines" / f"child-{child.id}"
    export = data / "exports" / f"child-{child.id}" / "faces-1.gif"
    export.parent.mkdir(parents=True)
    export.write_bytes(b"GIF89a")
    runner.end()
    app.state.pop("therapist_session")
    app.reset(scene.__class__(app))  # free play: the shared folder has none of them
    assert not list((data / "timelines").glob("*.json"))
    # the next child in a session is not offered them
    other, _r = session_for(app, "Bea")
    bf = app.reset(scene.__class__(app))
    bf.open_timeline()
    assert app.top.files == []
    app.pop()
    app.state.pop("therapist_session").end()
    # the delete card counts them, and deleting removes them
    from game.scenes.therapist_child import DeleteChildScene

    card = app.push(DeleteChildScene(app, child.id))
    text = " ".join(card.lines())
    assert "1 animation" in text and "1 exported file" in text
    tap(app, "confirm_delete")
    assert not saved.exists() and not export.exists()
    assert not (data / "timelines" / f"child-{child.id}").exists()


def test_the_deleted_name_does_not_stay_in_the_wal_while_another_connection_reads(tmp_path):
    path = tmp_path / "buildaface.db"
    db = open_storage(f"sqlite:///{path}")
    child = db.create_child(NAME)
    db.log_events([{"t": 1.0, "kind": "tap", "child_id": child.id, "data": {"who": NAME}}])
    reader = sqlite3.connect(path, isolation_level=None, check_same_thread=False)
    reader.execute("BEGIN")
    reader.execute("SELECT COUNT(*) FROM children").fetchone()  # holds a read snapshot

    def let_go():
        time.sleep(0.6)
        reader.execute("COMMIT")

    t = threading.Thread(target=let_go)
    t.start()
    db.delete_child(child.id)
    t.join()
    try:
        assert db.wal_cleared
        wal = path.with_name(path.name + "-wal")
        blob = path.read_bytes() + (wal.read_bytes() if wal.exists() else b"")
        assert NAME.encode() not in blob
    finally:
        reader.close()
        db.close()
