"""Issue 13, case 7: a damaged character cache entry (truncated, bit-flipped, garbage, empty)
is regenerated, always: `buildaface characters` (the real CLI, in a subprocess) lists every
character as loadable and the entries are rewritten whole."""

from __future__ import annotations

import json
import os
import subprocess
import sys


def characters(env) -> list[dict]:
    r = subprocess.run(
        [sys.executable, "-m", "game", "characters", "--json"],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    return json.loads(r.stdout)


def test_damaged_cache_entries_are_regenerated(tmp_path):
    env = {**os.environ, "BUILDAFACE_CACHE_DIR": str(tmp_path / "cache")}
    env["BUILDAFACE_DATA_DIR"] = str(tmp_path / "data")
    first = characters(env)
    assert len(first) >= 4 and all("error" not in c for c in first)
    entries = sorted((tmp_path / "cache").glob("*.npz"))
    assert len(entries) >= 4
    originals = {p: p.read_bytes() for p in entries}
    damages = ["truncate", "flip", "garbage", "empty"]
    for i, p in enumerate(entries):
        data = bytearray(originals[p])
        kind = damages[i % len(damages)]
        if kind == "truncate":
            data = data[: len(data) // 3]
        elif kind == "flip":
            data[len(data) // 2] ^= 0x40  # inside an array's bytes: zip's CRC-32 catches it
        elif kind == "garbage":
            data = bytearray(b"not a zip file at all" * 100)
        else:
            data = bytearray()
        p.write_bytes(bytes(data))
    again = characters(env)
    assert [c["id"] for c in again] == [c["id"] for c in first]
    assert all("error" not in c for c in again), again
    assert [c["triangles"] for c in again] == [c["triangles"] for c in first]
    for p, original in originals.items():  # rewritten whole (the generator is deterministic)
        assert p.stat().st_size == len(original)
