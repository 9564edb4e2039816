"""The timeline controller on its own (no window): keys, durations, easing, playback."""

import pytest

from engine.pose import Pose
from game.scenes.timeline_controller import TimelineController
from game.widgets.timeline_strip import DURATION_RANGE, KeyEntry


def _tl(n=3):
    tl = TimelineController()
    for i in range(n):
        tl.add(KeyEntry(Pose(name=f"p{i}"), 1.0, "cosine", None))
    return tl


def test_keys_reorder_remove_duration_ease():
    tl = _tl()
    tl.reorder(0, 2)
    assert [k.pose.name for k in tl.keys] == ["p1", "p2", "p0"]
    tl.change_duration(1, 100.0)
    assert tl.keys[1].duration == DURATION_RANGE[1]
    tl.change_duration(1, -100.0)
    assert tl.keys[1].duration == DURATION_RANGE[0]
    tl.cycle_ease(0)
    assert tl.keys[0].ease == "linear"
    # key i holds for its duration until the next key: the last one's does not count
    assert [k.duration for k in tl.keys] == [1.0, 0.25, 1.0]
    assert tl.timeline().duration == pytest.approx(1.25)
    tl.remove(0)
    tl.remove(0)
    assert len(tl.keys) == 1 and not tl.playing


def test_playback_once_ends_and_looping_wraps(face):
    app, scene = face
    rig = scene.editor.rig
    tl = _tl()
    tl.loop = False
    assert tl.play(None) and tl.playing and tl.play_t == 0.0
    head, ended = tl.advance(1.0, rig)
    assert head == pytest.approx(0.5) and not ended and tl.anim_pose is not None
    head, ended = tl.advance(5.0, rig)
    assert ended and not tl.playing and head == pytest.approx(1.0)
    tl.loop = True
    assert tl.play(0.5)
    assert tl.play_t == pytest.approx(1.0)  # half of the 2 s timeline
    head, _ = tl.advance(1.5, rig)
    assert head == pytest.approx(0.25)  # 2.5 s wraps to 0.5 s
    assert tl.scrub(0.0, rig) and not tl.playing and tl.play_t == 0.0
    assert not _tl(1).play(None)
