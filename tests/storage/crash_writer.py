"""Run by test_durability.py in a subprocess that gets SIGKILLed at a random moment.

Writes attempts forever: start, 5 events, finish with 20 scores; prints ``done <id>`` only after
finish_attempt returned (i.e. after the commit)."""

from __future__ import annotations

import sys

from game.storage import ScoreSample, open_storage
from game.storage.eventlog import StorageEventLog


def main(url: str) -> None:
    db = open_storage(url)
    children = db.children()
    child = children[0] if children else db.create_child("Crash Test")
    session = db.start_session(child.id, now=0.0)
    clock = [0.0]
    log = StorageEventLog(db, clock=lambda: clock[0], child_id=child.id, session_id=session.id)
    print(f"ready {db.interrupted_attempts}", flush=True)
    i = 0
    while True:
        i += 1
        clock[0] = float(i)
        a = db.start_attempt(session.id, "build", "happy", now=float(i))
        print(f"start {a.id}", flush=True)
        log.bind(attempt_id=a.id)
        for k in range(5):
            log.record("curve_created", k=k, region="mouth_upper")
        scores = [ScoreSample(j * 0.1, float(j)) for j in range(20)]
        db.finish_attempt(a.id, success=True, now=i + 0.5, scores=scores)
        print(f"done {a.id}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
