"""Game settings: one ``buildaface.settings/1`` JSON file in the user data directory.

Loading validates every field; a bad or unreadable file never crashes the game: the defaults are
used, the bad file is kept aside as ``settings.json.bad`` (never overwritten silently) and a
warning is logged. Writes are atomic (engine.files.write_atomic).
"""

from __future__ import annotations

import json
import logging
import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from game import security

log = logging.getLogger(__name__)

SCHEMA = "buildaface.settings/1"
ENV_DATA_DIR = "BUILDAFACE_DATA_DIR"
DEFAULT_PIN = "1234"
IDLE_RANGE = (1.0, 120.0)


def user_data_dir() -> Path:
    """The per-user data folder: ``$BUILDAFACE_DATA_DIR`` or platformdirs' user data dir."""
    override = os.environ.get(ENV_DATA_DIR)
    if override:
        return Path(override)
    from platformdirs import user_data_dir as _dir

    return Path(_dir("buildaface", appauthor=False))


@dataclass(frozen=True)
class Settings:
    sound: bool = True
    music: bool = False
    language: str = "en"
    idle_minutes: float = 3.0
    pin_hash: str = ""  # a salted scrypt record (game.security); "" = the default PIN
    character: str = ""  # last chosen character id ("" = first one)

    def check_pin(self, pin: str) -> bool:
        if not self.pin_hash:
            return pin == DEFAULT_PIN
        return security.verify_pin(pin, self.pin_hash)

    def with_pin(self, pin: str) -> Settings:
        """A copy with ``pin`` (4–8 digits, else ValueError) stored as a salted hash."""
        return replace(self, pin_hash=security.hash_pin(pin))

    def to_dict(self) -> dict:
        return {"schema": SCHEMA, **asdict(self)}

    @classmethod
    def from_dict(cls, data: dict, path=None) -> Settings:
        from engine.files import FileFormatError

        kw = {}
        for key in ("sound", "music"):
            if key in data:
                if not isinstance(data[key], bool):
                    raise FileFormatError(path, key, "true or false")
                kw[key] = data[key]
        if "language" in data:
            if data["language"] not in ("en", "pt"):
                raise FileFormatError(path, "language", '"en" or "pt"')
            kw["language"] = data["language"]
        if "idle_minutes" in data:
            v = data["idle_minutes"]
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise FileFormatError(path, "idle_minutes", "a number of minutes")
            if not IDLE_RANGE[0] <= v <= IDLE_RANGE[1]:
                raise FileFormatError(path, "idle_minutes", f"a number in {IDLE_RANGE}")
            kw["idle_minutes"] = float(v)
        if "pin_hash" in data:
            v = data["pin_hash"]
            if not (isinstance(v, str) and (v == "" or security.is_pin_record(v))):
                raise FileFormatError(path, "pin_hash", "a salted PIN hash (never the PIN)")
            kw["pin_hash"] = v
        if "character" in data:
            if not isinstance(data["character"], str):
                raise FileFormatError(path, "character", "a character id string")
            kw["character"] = data["character"]
        return cls(**kw)


def settings_path(data_dir: Path | None = None) -> Path:
    return (data_dir or user_data_dir()) / "settings.json"


def load_settings(path: Path) -> Settings:
    """Settings from ``path``; defaults when the file is missing or invalid (never raises)."""
    if not Path(path).exists():  # the first start: no need to load the engine's file helpers
        return Settings()
    from engine.files import FileFormatError, load_json

    try:
        return Settings.from_dict(load_json(path, SCHEMA), path)
    except FileNotFoundError:
        return Settings()
    except FileFormatError as exc:
        log.warning("settings ignored, using defaults: %s", exc)
        bad = path.with_name(path.name + ".bad")
        try:
            if not bad.exists():
                os.replace(path, bad)
        except OSError:
            pass
        return Settings()


def save_settings(path: Path, settings: Settings) -> None:
    from engine.files import write_atomic

    write_atomic(path, json.dumps(settings.to_dict(), indent=2) + "\n")
