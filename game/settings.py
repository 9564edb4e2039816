"""Game settings: one ``buildaface.settings/1`` JSON file in the user data directory.

Loading validates every field on its own: a bad field falls back to its default and only that
field (the others keep their values); the file as it was is kept aside as ``settings.json.bad``
(never overwritten silently) and a warning is logged. Writes are atomic
(engine.files.write_atomic).

The PIN (``pin_hash``) is a salted record (game.security), the same one the database keeps, so
the PIN pad works without the database. It never silently becomes the default PIN: a damaged
``pin_hash`` field or an unreadable file leaves ``pin_hash = None`` ("no readable record"),
and the PIN pad then refuses with a grown-ups' message unless the database has a record. Only
the very first start (no settings file, no database) writes the default PIN, as a salted record
like any other (:func:`first_start_settings`).
"""

from __future__ import annotations

import json
import logging
import os
import shutil
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

from game import security

log = logging.getLogger(__name__)

SCHEMA = "buildaface.settings/1"
ENV_DATA_DIR = "BUILDAFACE_DATA_DIR"
ENV_DB_URL = "BUILDAFACE_DB_URL"
DB_FILENAME = "buildaface.db"
DEFAULT_PIN = security.DEFAULT_PIN
IDLE_RANGE = (1.0, 120.0)


def user_data_dir() -> Path:
    """The per-user data folder: ``$BUILDAFACE_DATA_DIR`` or platformdirs' user data dir.

    Always an absolute path: a relative ``BUILDAFACE_DATA_DIR`` is taken from the folder the
    game was started in (once, here), so later ``chdir``s and SQLite URIs see the same folder."""
    override = os.environ.get(ENV_DATA_DIR)
    if override:
        return Path(override).expanduser().absolute()
    from platformdirs import user_data_dir as _dir

    return Path(_dir("buildaface", appauthor=False)).absolute()


@dataclass(frozen=True)
class Settings:
    sound: bool = True
    music: bool = False
    language: str = "en"
    idle_minutes: float = 3.0
    # A salted scrypt record (game.security). None = no readable record (no file, a damaged
    # field or file): no PIN opens from this file. "" = a file from before PINs were mirrored
    # that never had one: the default PIN, accepted only when the database agrees it has none
    # (game/scenes/pin_pad.py), and then written as a real record.
    pin_hash: str | None = None
    character: str = ""  # last chosen character id ("" = first one)

    def check_pin(self, pin: str) -> bool:
        """True when ``pin`` matches this file's record. A missing ("") or unreadable (None)
        record never accepts anything: the default PIN exists only as a written record."""
        return bool(self.pin_hash) and security.verify_pin(pin, self.pin_hash)

    def with_pin(self, pin: str) -> Settings:
        """A copy with ``pin`` (4–8 digits, else ValueError) stored as a salted hash."""
        return replace(self, pin_hash=security.hash_pin(pin))

    def to_dict(self) -> dict:
        # pin_hash None is written as null and read back as unreadable: saving other settings
        # never turns a damaged PIN record into "never set".
        return {"schema": SCHEMA, **asdict(self)}

    @classmethod
    def from_dict(cls, data: dict, path=None) -> Settings:
        """Every field validated; the first bad field raises FileFormatError naming it."""
        settings, errors = cls.from_dict_lenient(data, path)
        if errors:
            raise errors[0]
        return settings

    @classmethod
    def from_dict_lenient(cls, data: dict, path=None) -> tuple[Settings, list]:
        """``(settings, errors)``: each bad field is reset to its default alone (the PIN's to
        None, "unreadable") and its FileFormatError is returned in ``errors``."""
        from engine.files import FileFormatError

        kw: dict = {}
        errors: list[FileFormatError] = []

        def bad(key: str, expected: str) -> None:
            errors.append(FileFormatError(path, key, expected))

        for key in ("sound", "music"):
            if key in data:
                if isinstance(data[key], bool):
                    kw[key] = data[key]
                else:
                    bad(key, "true or false")
        if "language" in data:
            if data["language"] in ("en", "pt"):
                kw["language"] = data["language"]
            else:
                bad("language", '"en" or "pt"')
        if "idle_minutes" in data:
            v = data["idle_minutes"]
            if isinstance(v, bool) or not isinstance(v, int | float):
                bad("idle_minutes", "a number of minutes")
            elif not IDLE_RANGE[0] <= v <= IDLE_RANGE[1]:
                bad("idle_minutes", f"a number in {IDLE_RANGE}")
            else:
                kw["idle_minutes"] = float(v)
        if "pin_hash" in data:
            v = data["pin_hash"]
            if isinstance(v, str) and (v == "" or security.is_pin_record(v)):
                kw["pin_hash"] = v
            else:
                bad("pin_hash", "a salted PIN hash (never the PIN)")
                kw["pin_hash"] = None
        if "character" in data:
            if isinstance(data["character"], str):
                kw["character"] = data["character"]
            else:
                bad("character", "a character id string")
        return cls(**kw), errors


FIELDS = tuple(f.name for f in fields(Settings))


def settings_path(data_dir: Path | None = None) -> Path:
    return (data_dir or user_data_dir()) / "settings.json"


def _keep_aside(path: Path) -> None:
    """Keep a copy of the file as it was (``settings.json.bad``), never overwriting one."""
    bad = path.with_name(path.name + ".bad")
    try:
        if not bad.exists():
            shutil.copyfile(path, bad)
    except OSError as exc:
        log.warning("could not keep %s aside: %s", path, exc)


def load_settings(path: Path) -> Settings:
    """Settings from ``path`` (never raises). Missing file: the defaults (no PIN record).
    A bad field: that field's default (the PIN: None, unreadable); an unreadable file: the
    defaults with the PIN unreadable. The damaged file is kept aside as ``settings.json.bad``."""
    path = Path(path)
    if not path.exists():  # the first start: no need to load the engine's file helpers
        return Settings()
    from engine.files import FileFormatError, load_json

    try:
        data = load_json(path, SCHEMA)
    except FileNotFoundError:
        return Settings()
    except FileFormatError as exc:
        log.warning("settings unreadable, using defaults (no PIN record): %s", exc)
        _keep_aside(path)
        return Settings(pin_hash=None)
    settings, errors = Settings.from_dict_lenient(data, path)
    for exc in errors:
        log.warning("settings field reset to its default: %s", exc)
    if errors:
        _keep_aside(path)
    return settings


def save_settings(path: Path, settings: Settings) -> None:
    from engine.files import write_atomic

    write_atomic(path, json.dumps(settings.to_dict(), indent=2) + "\n")


def is_first_start(data_dir: Path) -> bool:
    """No settings file, no SQLite database, no clinic database configured: a new install."""
    data_dir = Path(data_dir)
    return (
        not settings_path(data_dir).exists()
        and not (data_dir / DB_FILENAME).exists()
        and not os.environ.get(ENV_DB_URL)
    )


def first_start_settings(settings: Settings, data_dir: Path) -> Settings:
    """On a new install, the default PIN written as a salted record (the grown-ups change it
    in the therapist area); otherwise ``settings`` unchanged. Saved when it changes."""
    if settings.pin_hash is not None or not is_first_start(data_dir):
        return settings
    settings = replace(settings, pin_hash=security.hash_pin(DEFAULT_PIN))
    try:
        save_settings(settings_path(data_dir), settings)
    except OSError as exc:  # the record still works for this run
        log.warning("settings not saved: %s", exc)
    return settings
