"""Error-bounded key reduction (engine.keyreduce): known answers on piecewise-linear signals."""

import numpy as np
import pytest

from engine.keyreduce import max_error, performance_timeline, reduce_keys
from engine.pose import Pose, RegionCurve


def tent(times):
    """0 → 1 at t = 1 s → 0 at t = 2 s, then flat: corners at frames of 0, 1, 2 s."""
    return np.interp(times, [0, 1, 2, 3], [0, 1, 0, 0])[:, None]


def test_a_piecewise_linear_signal_keeps_exactly_its_corners():
    t = np.arange(0, 91) / 30.0
    keys = reduce_keys(t, tent(t), tolerance=1e-6)
    assert [round(t[k], 6) for k in keys] == [0.0, 1.0, 2.0, 3.0]
    assert max_error(t, tent(t), keys) < 1e-9


def test_a_straight_line_needs_only_its_ends():
    t = np.linspace(0, 5, 151)
    assert reduce_keys(t, np.column_stack([t, -2 * t])) == [0, 150]


def test_every_frame_stays_within_the_tolerance():
    rng = np.random.default_rng(3)
    t = np.arange(0, 300) / 30.0
    v = np.cumsum(rng.normal(0, 0.01, (300, 6)), axis=0)
    keys = reduce_keys(t, v, tolerance=0.05, max_rate=30, min_gap=0)
    assert max_error(t, v, keys) <= 0.05
    assert len(keys) < 150  # and it did reduce


def test_the_budget_caps_keys_per_second_and_the_gap():
    rng = np.random.default_rng(5)
    t = np.arange(0, 600) / 30.0  # 20 s of jitter far above the tolerance
    v = rng.normal(0, 1, (600, 3))
    keys = reduce_keys(t, v, tolerance=1e-3, max_rate=4.0, min_gap=0.25)
    assert len(keys) <= 4 * 20 + 1
    assert np.min(np.diff(t[keys])) >= 0.25 - 1e-9
    assert len(reduce_keys(t, v, tolerance=1e-3, max_keys=12)) == 12


def test_the_worst_frame_is_kept_first():
    t = np.arange(0, 61) / 30.0
    v = np.zeros((61, 1))
    v[20], v[45] = 0.5, 1.0  # two spikes: the bigger one is the first key added
    assert reduce_keys(t, v, tolerance=0.1, max_keys=3) == [0, 45, 60]


def test_bad_times_are_refused():
    with pytest.raises(ValueError):
        reduce_keys([0, 2, 1], np.zeros((3, 1)))
    assert reduce_keys([], np.zeros((0, 1))) == []
    assert reduce_keys([0.0], np.zeros((1, 1))) == [0]


def _pose(y):
    pts = np.array([[0.2, 0.5], [0.5, 0.5 + y], [0.8, 0.5]])
    return Pose({"brow": RegionCurve("canvas", 3, pts)}, {"brow": 1.2})


def test_a_recording_becomes_a_timeline_of_linear_keys():
    t = 10.0 + np.arange(0, 91) / 30.0  # recording started at 10 s of game time
    poses = [_pose(float(v)) for v in 0.3 * tent(t - 10.0)[:, 0]]
    tl = performance_timeline(t, poses, tolerance=1e-6)
    assert [round(k.time, 6) for k in tl.keys] == [0.0, 1.0, 2.0, 3.0]
    assert all(k.ease == "linear" for k in tl.keys)
    assert tl.keys[1].pose.curves["brow"].points[1, 1] == pytest.approx(0.8)
    assert tl.keys[1].pose.d_factor("brow") == 1.2
    with pytest.raises(ValueError, match="same regions"):
        performance_timeline([0, 1], [_pose(0.0), Pose()])
