"""Storage fixtures: every storage test runs on SQLite and on a real PostgreSQL server.

PostgreSQL: ``BUILDAFACE_TEST_PG_URL`` names a server (.ci/run starts one on loopback); each test
gets its own fresh schema (dropped afterwards). Unset, the PostgreSQL cases skip and say why.
"""

from __future__ import annotations

import os
import uuid
from urllib.parse import quote

import pytest

from game.storage import open_storage

PG_ENV = "BUILDAFACE_TEST_PG_URL"
PG_SKIP = (
    f"{PG_ENV} is not set: no PostgreSQL server to test against "
    "(.ci/run starts one; see docs/storage.md to run one locally)"
)


def pg_schema_url(base: str, schema: str) -> str:
    options = quote(f"-csearch_path={schema}")
    return f"{base}{'&' if '?' in base else '?'}options={options}"


@pytest.fixture
def pg_url():
    """A URL whose search_path is a fresh, empty schema on the test server."""
    base = os.environ.get(PG_ENV)
    if not base:
        pytest.skip(PG_SKIP)
    import psycopg

    schema = "bf_test_" + uuid.uuid4().hex[:12]
    with psycopg.connect(base, autocommit=True) as con:
        con.execute(f'CREATE SCHEMA "{schema}"')
    yield pg_schema_url(base, schema)
    with psycopg.connect(base, autocommit=True) as con:
        con.execute(f'DROP SCHEMA "{schema}" CASCADE')


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request, tmp_path):
    """A database URL: a file in tmp_path, or a fresh PostgreSQL schema."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'data' / 'buildaface.db'}"
    return request.getfixturevalue("pg_url")


@pytest.fixture
def db(db_url):
    storage = open_storage(db_url)
    yield storage
    storage.close()


@pytest.fixture(autouse=True)
def _isolated_data_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("BUILDAFACE_DATA_DIR", str(tmp_path / "userdata"))
    monkeypatch.delenv("BUILDAFACE_DB_URL", raising=False)
