"""The issue's "done means": a week of sessions for three children on a kiosk and a laptop
sharing one database; each child's progress read as charts and exported; one child deleted
completely, the others untouched. Both backends."""

from __future__ import annotations

import numpy as np

from game import reports
from game.storage import ChildSettings, SessionConfig, open_storage
from game.storage.eventlog import StorageEventLog
from game.storage.session import SessionRunner

DAY = 86400.0
T0 = 1_765_000_000.0


class Clock:
    def __init__(self):
        self.t = T0

    def __call__(self):
        return self.t


def play_week(kiosk, children, clock, rng):
    log = StorageEventLog(kiosk, clock)
    expected = {c.id: {"attempts": 0, "mirror_ok": 0, "mirror": 0} for c in children}
    for day in range(7):
        for c in children:
            clock.t = T0 + day * DAY + 3600 * children.index(c)
            config = SessionConfig(modes=("build", "mirror"), emotions=("happy", "sad"))
            run = SessionRunner.start(kiosk, c, config, log, clock, device="kiosk")
            for emotion in ("happy", "sad"):
                run.begin_attempt("build", emotion)
                for _ in range(int(rng.integers(1, 4))):
                    log.record("curve_created", region="mouth_upper")
                log.record("curve_modified", region="mouth_upper")
                clock.t += float(rng.uniform(10, 60))
                run.end_attempt(success=True)
                run.begin_attempt("mirror", emotion)
                for _ in range(5):
                    clock.t += 1.0
                    run.score(float(rng.uniform(20, 100)))
                done = run.end_attempt()
                expected[c.id]["attempts"] += 2
                expected[c.id]["mirror"] += 1
                expected[c.id]["mirror_ok"] += int(done.success)
            run.end()
    return expected


def test_a_week_for_three_children_on_two_devices(db_url, tmp_path):
    rng = np.random.default_rng(11)
    clock = Clock()
    with open_storage(db_url) as laptop, open_storage(db_url) as kiosk:
        names = ["Ana", "Bruno", "Carla"]
        children = [
            laptop.create_child(n, settings=ChildSettings(photo_consent=(n == "Bruno")))
            for n in names
        ]
        expected = play_week(kiosk, [kiosk.child(c.id) for c in children], clock, rng)
        for c in children:
            p = reports.child_progress(laptop, c.id)
            assert len(p.sessions) == 7 and len(p.rows) == expected[c.id]["attempts"] == 28
            rate = p.mirror_success_rate()
            assert sum(round(r * n) for _, r, n in rate) == expected[c.id]["mirror_ok"]
            assert [s for s, _ in p.time_to_pose()] == list(range(1, 8))
            assert all(
                created >= 1 and modified == 1 for _, created, modified, _ in p.effort_per_pose()
            )
            assert set(p.scores_per_emotion()) == {"happy", "sad"}
            png = reports.save_png(p, tmp_path / f"{c.display_name}.png", size_px=(900, 600))
            csv_path = reports.export_csv(p, tmp_path / f"{c.display_name}.csv")
            assert png.stat().st_size > 10_000
            assert reports.read_csv(csv_path).rows == p.rows
        bruno = children[1]
        before = {c.id: laptop.child_footprint(c.id) for c in children}
        removed = laptop.delete_child(bruno.id)
        # Bruno played 7 sessions of 4 attempts (play_week); nothing of his is left in any table
        assert (removed.sessions, removed.attempts) == (7, expected[bruno.id]["attempts"])
        assert removed.scores == 7 * 2 * 5 and removed.photos == 0
        assert removed.events > 0
        for table in ("sessions", "attempts", "scores", "poses", "timelines", "photos", "events"):
            total = laptop.backend.execute(f"SELECT COUNT(*) FROM {table}")[0][0]
            assert total == sum(getattr(before[c.id], table) for c in children if c != bruno)
        assert [c.display_name for c in kiosk.children()] == ["Ana", "Carla"]
        for c in (children[0], children[2]):
            assert kiosk.child_footprint(c.id) == before[c.id]
        assert kiosk.attempts(child_id=bruno.id) == []
        assert kiosk.events(child_id=bruno.id) == []
