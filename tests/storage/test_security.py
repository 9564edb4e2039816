"""The therapist PIN: salted scrypt hashes, constant-time verification, validation."""

from __future__ import annotations

import hashlib

import pytest

from game.security import PinError, hash_pin, needs_rehash, validate_pin, verify_pin


def test_same_pin_gives_different_salted_records():
    a, b = hash_pin("2468"), hash_pin("2468")
    assert a != b and "2468" not in a
    assert verify_pin("2468", a) and verify_pin("2468", b)
    assert not verify_pin("2469", a) and not verify_pin("", a)
    parts = a.split("$")
    assert parts[0] == "scrypt" and len(bytes.fromhex(parts[4])) == 16
    assert len(bytes.fromhex(parts[5])) == 32


def test_known_salt_gives_the_scrypt_digest():
    salt = bytes(range(16))
    record = hash_pin("13579", salt=salt)
    expected = hashlib.scrypt(b"13579", salt=salt, n=2**14, r=8, p=1, dklen=32)
    assert record.endswith("$" + expected.hex())


@pytest.mark.parametrize("bad", ["123", "123456789", "12a4", "١٢٣٤", " 1234", ""])
def test_pins_are_4_to_8_ascii_digits(bad):
    with pytest.raises(PinError):
        validate_pin(bad)
    with pytest.raises(PinError):
        hash_pin(bad)


def test_tampered_or_foreign_records_never_verify():
    record = hash_pin("8080")
    digest = record.rsplit("$", 1)[1]
    flipped = record[: -len(digest)] + ("0" if digest[0] != "0" else "1") + digest[1:]
    assert not verify_pin("8080", flipped)
    for junk in ["", "scrypt$", "scrypt$x$8$1$00$00", "plain 8080", "8080", None]:
        assert not verify_pin("8080", junk)
    assert not verify_pin(None, record)


def test_legacy_unsalted_record_still_opens_but_asks_for_a_rehash():
    legacy = hashlib.sha256(b"buildaface-pin:1234").hexdigest()
    assert verify_pin("1234", legacy) and not verify_pin("4321", legacy)
    assert needs_rehash(legacy) and not needs_rehash(hash_pin("1234"))
