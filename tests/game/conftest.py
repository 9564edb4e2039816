import os

os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import pytest  # noqa: E402

from game.app import App  # noqa: E402
from game.avatar_view import DemoProvider  # noqa: E402
from game.eventlog import MemoryEventLog  # noqa: E402


class FakeClock:
    def __init__(self, t=1_700_000_000.0):
        self.t = t

    def __call__(self):
        return self.t


@pytest.fixture(autouse=True)
def data_dir(tmp_path, monkeypatch):
    d = tmp_path / "data"
    monkeypatch.setenv("BUILDAFACE_DATA_DIR", str(d))
    return d


@pytest.fixture
def make_app(data_dir):
    apps = []

    def make(size=(1280, 720), **kw):
        kw.setdefault("event_log", MemoryEventLog())
        kw.setdefault("provider", DemoProvider())
        kw.setdefault("wall_clock", FakeClock())
        app = App(size, data_dir=data_dir, **kw)
        apps.append(app)
        return app

    yield make
    for app in apps:
        app.close()


@pytest.fixture
def app(make_app):
    return make_app()


@pytest.fixture
def face(app):
    """An App showing Build-a-Face; returns (app, scene)."""
    from game.scenes.build_a_face import BuildAFaceScene

    scene = app.push(BuildAFaceScene(app))
    app.step(1 / 60)
    return app, scene
