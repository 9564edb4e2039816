"""Timeline files for Build-a-Face: where they go, saving one, reading one back as the strip's
keys. During a therapist's session the child's own folder is used (deleted with the child),
else the shared one (game/storage/files.py)."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from engine.timeline import Timeline, load_timeline, save_timeline
from game.widgets.timeline_strip import DURATION_RANGE, KeyEntry

log = logging.getLogger(__name__)


def timelines_dir(app) -> Path:
    from game.storage.files import child_folder

    runner = app.state.get("therapist_session")
    child = runner.child.id if runner is not None and not runner.ended else None
    return child_folder(app.data_dir, "timelines", child)


def new_timeline_path(app, folder: Path, prefix: str = "timeline") -> Path:
    """A free file name in ``folder``: PREFIX-YYYYmmdd-HHMMSS.json (the app's wall clock), with
    -2, -3 ... when that one exists."""
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(app.wall_clock()))
    path = folder / f"{prefix}-{stamp}.json"
    n = 1
    while path.exists():
        n += 1
        path = folder / f"{prefix}-{stamp}-{n}.json"
    return path


def save_timeline_file(app, timeline: Timeline) -> Path | None:
    """Write ``timeline`` to a new timestamped file; None (logged) when it cannot be written."""
    path = new_timeline_path(app, timelines_dir(app))
    try:
        save_timeline(path, timeline)
    except OSError as exc:
        log.warning("timeline not saved: %s", exc)
        return None
    return path


def read_timeline_keys(path, capacity: int, thumbnail) -> tuple[list[KeyEntry], bool] | None:
    """A timeline file as the strip's keys (at most ``capacity``; each key lasts until the next,
    the last one second) and its loop flag; None (logged) when the file cannot be read."""
    try:
        tl = load_timeline(path)
    except (OSError, ValueError) as exc:
        log.warning("timeline %s not opened: %s", path, exc)
        return None
    keys = list(tl.keys)
    entries = []
    for i, k in enumerate(keys[:capacity]):
        dur = keys[i + 1].time - k.time if i + 1 < len(keys) else 1.0
        dur = float(np.clip(dur, *DURATION_RANGE))
        entries.append(KeyEntry(k.pose, dur, k.ease, thumbnail(k.pose)))
    return entries, tl.loop
