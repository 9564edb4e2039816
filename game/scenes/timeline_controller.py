"""The Build-a-Face timeline as plain state (no pygame): the saved poses (keys) with their
durations and easings, looping, and playback (play time, the pose being shown). The scene
wires the timeline strip and the buttons to it and does the logging, sounds and widgets."""

from __future__ import annotations

import numpy as np

from engine.pose import Pose
from engine.timeline import Timeline
from game.widgets.timeline_strip import DURATION_RANGE, KeyEntry

EASE_CYCLE = ("cosine", "linear", "catmull-rom")


class TimelineController:
    def __init__(self) -> None:
        self.keys: list[KeyEntry] = []
        self.loop = True
        self.playing = False
        self.play_t = 0.0
        self.anim_pose: Pose | None = None  # the pose playback or scrubbing shows

    # --- keys -----------------------------------------------------------------------------
    def add(self, entry: KeyEntry) -> int:
        self.keys.append(entry)
        return len(self.keys) - 1

    def remove(self, i: int) -> None:
        self.keys.pop(i)
        if len(self.keys) < 2:
            self.stop()

    def reorder(self, i: int, j: int) -> None:
        self.keys.insert(j, self.keys.pop(i))

    def change_duration(self, i: int, delta: float) -> None:
        k = self.keys[i]
        k.duration = float(np.clip(k.duration + delta, *DURATION_RANGE))

    def cycle_ease(self, i: int) -> None:
        k = self.keys[i]
        k.ease = EASE_CYCLE[(EASE_CYCLE.index(k.ease) + 1) % len(EASE_CYCLE)]

    def clear(self) -> None:
        self.keys.clear()
        self.stop()

    def timeline(self) -> Timeline:
        return Timeline.from_durations(
            [k.pose for k in self.keys],
            [k.duration for k in self.keys],
            [k.ease for k in self.keys],
            loop=self.loop,
        )

    # --- playback -------------------------------------------------------------------------
    def play(self, from_fraction: float | None) -> bool:
        """Start playing (from where the playhead is, else the start); False with < 2 keys."""
        if len(self.keys) < 2:
            return False
        tl = self.timeline()
        at_end = from_fraction is None or from_fraction >= 0.999
        self.play_t = 0.0 if at_end else from_fraction * tl.duration
        self.playing = True
        return True

    def pause(self) -> None:
        self.playing = False

    def stop(self) -> None:
        self.playing = False
        self.anim_pose = None

    def scrub(self, fraction: float, rig) -> bool:
        if len(self.keys) < 2:
            return False
        self.playing = False
        tl = self.timeline()
        self.play_t = fraction * tl.duration
        self.anim_pose = Timeline(tl.keys, False).sample(self.play_t, rig)
        return True

    def advance(self, dt: float, rig) -> tuple[float | None, bool]:
        """Move playback on by ``dt``: (playhead fraction or None, whether it just ended)."""
        if not self.playing:
            return None, False
        self.play_t += dt
        tl = self.timeline()
        ended = False
        if not self.loop and self.play_t >= tl.duration:
            self.play_t = tl.duration
            self.playing = False
            ended = True
        self.anim_pose = tl.sample(self.play_t, rig)
        if tl.duration <= 0:
            return None, ended
        return (self.play_t % tl.duration if self.loop else self.play_t) / tl.duration, ended
