"""Fixtures of the reliability tests (issue 13): the storage fixtures (SQLite and the real
PostgreSQL of ``BUILDAFACE_TEST_PG_URL``), a headless SDL, and a game App factory."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import pytest  # noqa: E402

from tests.storage.conftest import PG_ENV, PG_SKIP, db, db_url, pg_schema_url, pg_url  # noqa: E402,F401


class Clock:
    """A wall clock the test moves by hand."""

    def __init__(self, t: float = 1_765_000_000.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


@pytest.fixture(autouse=True)
def _isolated(tmp_path, monkeypatch):
    monkeypatch.setenv("BUILDAFACE_DATA_DIR", str(tmp_path / "data"))
    monkeypatch.delenv("BUILDAFACE_DB_URL", raising=False)
    yield
    from game import i18n
    from game.app import THERAPIST_AREA

    THERAPIST_AREA.clear()
    i18n.set_language("en")


@pytest.fixture
def clock():
    return Clock()


@pytest.fixture
def make_game(tmp_path, clock):
    """``make_game(storage=None, connect=True)``: a real App on ``tmp_path/data`` with the
    therapist area installed (the database opened as the game opens it when ``storage`` is
    None). Closed at the end."""
    from game.app import App
    from game.eventlog import MemoryEventLog
    from game.scenes.therapist import install
    from tests.game.synthetic import SyntheticProvider

    made = []

    def make(storage=None, connect=True, size=(1024, 768)):
        app = App(
            size,
            data_dir=tmp_path / "data",
            event_log=MemoryEventLog(),
            provider=SyntheticProvider(subdivisions=2),
            wall_clock=clock,
            gl="none",
        )
        if connect:
            install(app, storage)
        made.append(app)
        return app

    yield make
    for app in made:
        app.close()
        storage = getattr(app, "storage", None)
        if storage is not None:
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
    from game.input import DOWN, UP, Pointer

    w = find(app.top.ui, name)
    assert w is not None, f"no button {name!r} on {app.top.name}"
    x, y = w.rect.center
    app.dispatch(Pointer(DOWN, "mouse", x, y, app.time, 1, True))
    app.dispatch(Pointer(UP, "mouse", x, y, app.time, 1, False))
    app.step(1 / 30)


def type_pin(app, digits):
    for d in digits:
        tap(app, f"pin_{d}")
    tap(app, "pin_ok")
