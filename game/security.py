"""The therapist PIN, stored as a salted, slow hash (hashlib.scrypt), never in clear.

Stored form: ``scrypt$<n>$<r>$<p>$<salt hex>$<hash hex>`` (a fresh 16-byte salt per PIN, so two
kiosks with the same PIN store different strings). :func:`verify_pin` compares in constant time.
An older unsalted SHA-256 form (64 hex digits) is still accepted by :func:`verify_pin` so an
existing settings file keeps working; :func:`needs_rehash` says when to store the new form.

Wrong PINs: :class:`Backoff` (the first :data:`FREE_TRIES` are free, then a wait of
:data:`BASE_DELAY_S` doubling up to :data:`MAX_DELAY_S`), persisted in ``pin-attempts.json``
in the data folder so restarting the game does not reset it.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import logging
import math
import secrets
from dataclasses import asdict, dataclass
from pathlib import Path

log = logging.getLogger(__name__)

PIN_LENGTHS = (4, 8)
SCRYPT_N = 2**14  # 16 MiB of memory with r=8: slow enough to make guessing 10^4..10^8 PINs costly
SCRYPT_R = 8
SCRYPT_P = 1
_PREFIX = "scrypt"
_LEGACY_SALT = "buildaface-pin:"


class PinError(ValueError):
    """A PIN that is not 4 to 8 digits."""


def validate_pin(pin: str) -> str:
    if not isinstance(pin, str) or not pin.isascii() or not pin.isdigit():
        raise PinError("a PIN is made of digits only")
    if not PIN_LENGTHS[0] <= len(pin) <= PIN_LENGTHS[1]:
        raise PinError(f"a PIN has {PIN_LENGTHS[0]} to {PIN_LENGTHS[1]} digits")
    return pin


def _scrypt(pin: str, salt: bytes, n: int, r: int, p: int) -> bytes:
    return hashlib.scrypt(
        pin.encode("utf-8"), salt=salt, n=n, r=r, p=p, maxmem=256 * 1024 * 1024, dklen=32
    )


def hash_pin(pin: str, *, salt: bytes | None = None) -> str:
    """The stored form of ``pin`` (validated: 4-8 digits)."""
    validate_pin(pin)
    salt = secrets.token_bytes(16) if salt is None else salt
    digest = _scrypt(pin, salt, SCRYPT_N, SCRYPT_R, SCRYPT_P)
    return f"{_PREFIX}${SCRYPT_N}${SCRYPT_R}${SCRYPT_P}${salt.hex()}${digest.hex()}"


def verify_pin(pin: str, stored: str) -> bool:
    """True when ``pin`` matches ``stored``; False for any wrong PIN or unreadable record."""
    if not isinstance(pin, str) or not isinstance(stored, str):
        return False
    parts = stored.split("$")
    if len(parts) == 6 and parts[0] == _PREFIX:
        try:
            n, r, p = int(parts[1]), int(parts[2]), int(parts[3])
            salt, expected = bytes.fromhex(parts[4]), bytes.fromhex(parts[5])
        except ValueError:
            return False
        if not (2 <= n <= 2**20 and 1 <= r <= 32 and 1 <= p <= 16 and len(expected) == 32):
            return False
        return hmac.compare_digest(_scrypt(pin, salt, n, r, p), expected)
    if len(stored) == 64 and all(c in "0123456789abcdef" for c in stored):
        legacy = hashlib.sha256((_LEGACY_SALT + pin).encode("utf-8")).hexdigest()
        return hmac.compare_digest(legacy, stored)
    return False


def is_pin_record(stored: str) -> bool:
    """True when ``stored`` has the shape of a PIN record (scrypt, or the legacy SHA-256 hex)."""
    parts = stored.split("$")
    if len(parts) == 6 and parts[0] == _PREFIX:
        return all(parts[1:4]) and all(c in "0123456789abcdef" for c in parts[4] + parts[5])
    return len(stored) == 64 and all(c in "0123456789abcdef" for c in stored)


def needs_rehash(stored: str) -> bool:
    """True for records in an older or weaker form: re-store after the next correct PIN."""
    parts = stored.split("$")
    if len(parts) != 6 or parts[0] != _PREFIX:
        return True
    try:
        return (int(parts[1]), int(parts[2]), int(parts[3])) < (SCRYPT_N, SCRYPT_R, SCRYPT_P)
    except ValueError:
        return True


# ------------------------------------------------------------------------ the default PIN

DEFAULT_PIN = "1234"  # written as a salted record at the very first start only


class PinUnavailable(Exception):
    """No PIN record can be read: the PIN pad refuses (the message is for grown-ups)."""


# ------------------------------------------------------------------- wrong-PIN backoff

FREE_TRIES = 3  # typos: the first wrong PINs cost nothing
BASE_DELAY_S = 30.0  # then a wait that doubles with each further wrong PIN
MAX_DELAY_S = 15 * 60.0
BACKOFF_SCHEMA = "buildaface.pin-attempts/1"


@dataclass(frozen=True)
class Backoff:
    """Wrong PINs in a row and the wall-clock time before which no PIN is checked."""

    failures: int = 0
    locked_until: float = 0.0

    def wait_left(self, now: float) -> float:
        """Seconds to wait before the next PIN is checked (0: go ahead). A lock further away
        than the longest wait (the clock was set back) counts as the longest wait."""
        return max(0.0, min(self.locked_until - now, MAX_DELAY_S))

    def failed(self, now: float) -> Backoff:
        failures = self.failures + 1
        extra = failures - FREE_TRIES
        if extra <= 0:
            return Backoff(failures, 0.0)
        delay = min(BASE_DELAY_S * 2 ** min(extra - 1, 30), MAX_DELAY_S)
        return Backoff(failures, now + delay)


def delay_after(failures: int) -> float:
    """The wait that follows ``failures`` wrong PINs in a row (for the docs and the tests)."""
    return Backoff(failures - 1).failed(0.0).locked_until if failures > 0 else 0.0


def load_backoff(path: Path, now: float) -> Backoff:
    """The persisted backoff (``pin-attempts.json``). A missing file: no failures. A damaged
    or unreadable one is not a free reset: it counts as the free tries used up, locked for
    the first wait from ``now``."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        if not isinstance(data, dict) or data.get("schema") != BACKOFF_SCHEMA:
            raise ValueError("not a PIN attempts file")
        failures, until = data["failures"], data["locked_until"]
        if isinstance(failures, bool) or not isinstance(failures, int) or failures < 0:
            raise ValueError("failures")
        if isinstance(until, bool) or not isinstance(until, int | float):
            raise ValueError("locked_until")
        if not math.isfinite(until):
            raise ValueError("locked_until")
        return Backoff(min(failures, 10_000), float(until))
    except FileNotFoundError:
        return Backoff()
    except (OSError, ValueError, KeyError, RecursionError) as exc:
        log.warning("%s unreadable (%s): treated as too many wrong PINs", path, exc)
        return Backoff(FREE_TRIES, now + BASE_DELAY_S)


def save_backoff(path: Path, backoff: Backoff) -> bool:
    """Persist ``backoff`` atomically; False (logged) when the disk refuses: the backoff still
    holds in memory for this run."""
    from engine.files import write_atomic

    data = {"schema": BACKOFF_SCHEMA, **asdict(backoff)}
    try:
        write_atomic(path, json.dumps(data) + "\n")
    except OSError as exc:
        log.warning("PIN attempts not saved (%s): the wait holds until the game restarts", exc)
        return False
    return True
