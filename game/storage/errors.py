"""Storage errors: each carries a message a person can act on (shown by the game and the CLI)."""

from __future__ import annotations


class StorageError(Exception):
    """Base of every storage failure the game shows as a friendly message."""


class StorageUnavailable(StorageError):
    """The database cannot be reached right now (server down, disk full, locked)."""


class DatabaseCorrupt(StorageError):
    def __init__(self, where, detail: str) -> None:
        self.where = str(where)
        self.detail = detail
        super().__init__(f"{where}: the database is damaged: {detail}")


class ForeignDatabase(StorageError):
    def __init__(self, where, detail: str) -> None:
        self.where = str(where)
        self.detail = detail
        super().__init__(f"{where}: not a buildaface database: {detail}")


class DatabaseTooNew(StorageError):
    """Written by a newer buildaface: left untouched; update the game."""


class NotFound(StorageError):
    pass


class PhotoNotAllowed(StorageError):
    """The child's settings do not allow saving photos."""
