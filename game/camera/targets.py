"""What Mirror asks the child to copy: the poses of the Build-a-Face timeline (open, kept, or
the newest saved), then the presets (the session's emotions when a therapist started one)."""

from __future__ import annotations

import logging

from game.camera.attempts import PRESET_EMOTION, therapist_session

log = logging.getLogger(__name__)

PRESET_ORDER = ("joy", "sadness", "anger", "surprise", "fear", "disgust", "neutral")
MAX_TIMELINE_TARGETS = 4


def saved_timeline_poses(app) -> list:
    """The poses of the newest ``<data dir>/timelines/*.json`` (Build-a-Face's save button);
    [] when there is none or it cannot be read."""
    from engine.timeline import load_timeline

    folder = app.data_dir / "timelines"
    try:
        files = sorted(folder.glob("*.json"), key=lambda p: (p.stat().st_mtime, p.name))
    except OSError:
        return []
    for path in reversed(files):
        try:
            return [k.pose for k in load_timeline(path).keys]
        except (OSError, ValueError) as exc:  # a bad file is skipped, never a crash
            log.info("timeline %s not used: %s", path.name, exc)
    return []


def default_targets(app) -> list[tuple[str, object]]:
    """(name, Pose) to copy: the Build-a-Face timeline's poses (open below, or the one it kept
    when the child went back to the menus; else the newest saved timeline), then the presets (the session's emotions when a therapist started one)."""
    out: list[tuple[str, object]] = []
    try:
        from game.scenes.build_a_face import BuildAFaceScene

        face = app.find(BuildAFaceScene)
    except ImportError:
        face = None
    left = app.state.get("face") or {}  # the timeline Build-a-Face keeps when the child leaves
    keys = getattr(face, "keys", []) if face is not None else left.get("keys", [])
    if keys:
        for i, k in enumerate(keys[:MAX_TIMELINE_TARGETS]):
            out.append((f"timeline:{i + 1}", k.pose))
    else:  # the newest timeline the child saved in Build-a-Face
        for i, pose in enumerate(saved_timeline_poses(app)[:MAX_TIMELINE_TARGETS]):
            out.append((f"timeline:{i + 1}", pose))
    try:
        names = list(app.provider.presets())
    except Exception as exc:  # no content: only timeline poses
        log.info("no presets: %s", exc)
        names = []
    runner = therapist_session(app)
    wanted = None
    if runner is not None:
        emotions = set(getattr(runner.config, "emotions", ()))
        wanted = {p for p, e in PRESET_EMOTION.items() if e in emotions}
    ordered = [n for n in PRESET_ORDER if n in names] + [n for n in names if n not in PRESET_ORDER]
    for name in ordered:
        if name == "neutral" and wanted is None:
            continue
        if wanted is not None and name not in wanted:
            continue
        try:
            out.append((name, app.provider.preset(name)))
        except Exception as exc:
            log.info("preset %s unavailable: %s", name, exc)
    return out
