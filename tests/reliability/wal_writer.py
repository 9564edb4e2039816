"""Write N children in N transactions, then die without closing (the -wal stays on disk)."""

import os
import signal
import sys

from game.storage import open_storage

db = open_storage(f"sqlite:///{sys.argv[1]}")
db.backend.checkpoint()  # the schema in the main file: what follows lives in the -wal only
db.backend.execute("PRAGMA wal_autocheckpoint = 0")
for i in range(int(sys.argv[2])):
    db.create_child(f"Child {i:03d}")
print("written", flush=True)
os.kill(os.getpid(), signal.SIGKILL)
