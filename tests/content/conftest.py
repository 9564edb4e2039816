import os

import pytest


@pytest.fixture(scope="session", autouse=True)
def _content_dirs(tmp_path_factory):
    """Generated meshes go to a per-session cache, imported characters to a temp data dir."""
    old = {k: os.environ.get(k) for k in ("BUILDAFACE_CACHE_DIR", "BUILDAFACE_DATA_DIR")}
    os.environ["BUILDAFACE_CACHE_DIR"] = str(tmp_path_factory.mktemp("cache"))
    os.environ["BUILDAFACE_DATA_DIR"] = str(tmp_path_factory.mktemp("data"))
    yield
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


@pytest.fixture(scope="session")
def characters(_content_dirs):
    import content

    return {i: content.load_character(i) for i in content.shipped_ids()}
