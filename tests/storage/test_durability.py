"""kill -9 at a random moment loses at most the attempt in progress (both backends)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from game.storage import open_storage
from game.storage.store import raw_backend

WRITER = Path(__file__).with_name("crash_writer.py")
ROOT = Path(__file__).resolve().parents[2]


def run_and_kill(url: str, done_before_kill: int, delay_s: float) -> tuple[set[int], set[int]]:
    """Start the writer, SIGKILL it after ``done_before_kill`` finished attempts + ``delay_s``."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, str(WRITER), url], stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT
    )
    done, started = set(), set()
    try:
        for line in proc.stdout:
            word, _, value = line.strip().partition(" ")
            if word == "done":
                done.add(int(value))
                if len(done) >= done_before_kill:
                    break
            elif word == "start":
                started.add(int(value))
        time.sleep(delay_s)
        os.kill(proc.pid, signal.SIGKILL)
        rest = proc.stdout.read()  # lines printed before the kill were after their commit
    finally:
        proc.wait(timeout=30)
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL
    for line in rest.splitlines():
        word, _, value = line.strip().partition(" ")
        if word == "done":
            done.add(int(value))
        elif word == "start":
            started.add(int(value))
    return done, started


def test_kill_9_loses_at_most_the_attempt_in_progress(db_url):
    rng = np.random.default_rng(2026)
    all_done: set[int] = set()
    interrupted = 0
    for round_ in range(4):
        done, started = run_and_kill(
            db_url, int(rng.integers(3, 12)), float(rng.uniform(0.0, 0.03))
        )
        all_done |= done
        with open_storage(db_url) as db:
            interrupted += db.interrupted_attempts
            attempts = {a.id: a for a in db.attempts()}
            # every attempt reported finished is complete: result, 20 scores, 5 events
            for aid in all_done:
                a = attempts[aid]
                assert a.status == "done" and a.success and a.curves_created == 5, a
                assert len(db.scores(aid)) == 20
                assert len(db.events(attempt_id=aid)) == 5
            unfinished = [a for a in attempts.values() if a.status != "done"]
            # at most the one attempt in progress per crash is lost, and it is marked
            assert len(unfinished) <= round_ + 1
            assert all(a.status == "interrupted" for a in unfinished)
            assert all(a.id not in all_done for a in unfinished)
            # nothing half-written: an unfinished attempt has no scores
            assert all(db.scores(a.id) == [] for a in unfinished)
            # an attempt committed just before the kill (its "done" line unprinted) is complete
            for a in attempts.values():
                if a.status == "done":
                    assert len(db.scores(a.id)) == 20 and a.curves_created == 5
            assert started <= set(attempts)  # every started attempt is on record
    assert interrupted >= 1  # some kills did land inside an attempt (and were recovered)
    if db_url.startswith("sqlite"):
        b = raw_backend(db_url)
        try:
            assert b.execute("PRAGMA integrity_check") == [("ok",)]
        finally:
            b.close()
