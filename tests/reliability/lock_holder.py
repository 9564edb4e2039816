"""Hold a database's write lock from another process until stdin closes (issue 13 tests).

    python lock_holder.py sqlite PATH      # BEGIN IMMEDIATE on the SQLite file
    python lock_holder.py postgresql URL   # LOCK TABLE ... IN EXCLUSIVE MODE (reads still work)

Prints "held" once the lock is taken, then waits; closing stdin releases it (commit)."""

from __future__ import annotations

import sqlite3
import sys

kind, where = sys.argv[1], sys.argv[2]
if kind == "sqlite":
    con = sqlite3.connect(where, isolation_level=None, timeout=30)
    con.execute("BEGIN IMMEDIATE")
    con.execute("INSERT INTO settings (key, value) VALUES ('lock_holder', '1')")
else:
    import psycopg

    con = psycopg.connect(where)
    con.execute("LOCK TABLE events, attempts, sessions, scores, photos IN EXCLUSIVE MODE")
print("held", flush=True)
sys.stdin.read()
con.rollback() if kind != "sqlite" else con.execute("ROLLBACK")
con.close()
