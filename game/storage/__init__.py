"""Durable storage of the game (issue 7): one interface, SQLite by default, PostgreSQL for a
clinic's shared database. See docs/storage.md.

    from game.storage import open_storage
    with open_storage() as db:          # $BUILDAFACE_DB_URL or buildaface.db in the data dir
        child = db.create_child("Ana")
"""

from game.storage.errors import (
    DatabaseCorrupt,
    DatabaseTooNew,
    ForeignDatabase,
    NotFound,
    PhotoNotAllowed,
    StorageError,
    StorageUnavailable,
)
from game.storage.migrations import LATEST as SCHEMA_VERSION
from game.storage.models import (
    EMOTIONS,
    MODES,
    Attempt,
    Child,
    ChildFootprint,
    ChildSettings,
    Event,
    PhotoInfo,
    SavedItem,
    ScoreSample,
    Session,
    SessionConfig,
    SetAside,
    Therapist,
)
from game.storage.store import ENV_DB_URL, Storage, default_db_path, open_storage

__all__ = [
    "EMOTIONS",
    "ENV_DB_URL",
    "MODES",
    "SCHEMA_VERSION",
    "Attempt",
    "Child",
    "ChildFootprint",
    "ChildSettings",
    "DatabaseCorrupt",
    "DatabaseTooNew",
    "Event",
    "ForeignDatabase",
    "NotFound",
    "PhotoInfo",
    "PhotoNotAllowed",
    "SavedItem",
    "ScoreSample",
    "Session",
    "SessionConfig",
    "SetAside",
    "Storage",
    "StorageError",
    "StorageUnavailable",
    "Therapist",
    "default_db_path",
    "open_storage",
]
