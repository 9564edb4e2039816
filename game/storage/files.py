"""Files that stay files but belong to a child (issue 13: delete means delete).

During a therapist's session a child's saved timelines go to ``timelines/child-<id>/`` and
their GIF/MP4 exports to ``exports/child-<id>/`` (the report exports already live there), so
another child is never offered them and deleting the child removes them with everything else.
Outside a session (free play, no profile) they stay in the shared ``timelines/`` and
``exports/`` folders.
"""

from __future__ import annotations

import logging
import shutil
from pathlib import Path

log = logging.getLogger(__name__)

KINDS = ("timelines", "exports")


def child_folder(data_dir: Path, kind: str, child_id: int | None) -> Path:
    """``<data_dir>/<kind>/child-<id>`` for a child, ``<data_dir>/<kind>`` without one."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}")
    base = Path(data_dir) / kind
    return base if child_id is None else base / f"child-{int(child_id)}"


def child_files(data_dir: Path, child_id: int, kind: str | None = None) -> list[Path]:
    """Every file kept for ``child_id`` (of one ``kind``, or all)."""
    files: list[Path] = []
    for k in (kind,) if kind else KINDS:
        folder = child_folder(data_dir, k, child_id)
        if folder.is_dir():
            files.extend(sorted(p for p in folder.rglob("*") if p.is_file()))
    return files


def remove_child_files(data_dir: Path, child_id: int) -> int:
    """Delete every file kept for ``child_id``; returns how many. A file that cannot be
    removed is logged (the caller says so) and counted as left."""
    files = child_files(data_dir, child_id)
    for kind in KINDS:
        folder = child_folder(data_dir, kind, child_id)
        if folder.exists():
            shutil.rmtree(folder, onerror=_log_error)
    left = child_files(data_dir, child_id)
    return len(files) - len(left)


def _log_error(func, path, exc_info) -> None:
    log.warning("could not delete %s: %s", path, exc_info[1])
