"""Progress reports: the four measures with exact numbers, charts, PNG/PDF, CSV round trip."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from game import reports
from game.storage import ScoreSample, SessionConfig, open_storage
from game.storage.eventlog import StorageEventLog

DAY = 86400.0
T0 = 1_765_000_000.0  # 2025-12-06


def week_of_sessions(db) -> int:
    """Three sessions on three days with known results. Returns the child id."""
    child = db.create_child("Rui")
    log = StorageEventLog(db, clock=lambda: 0.0, child_id=child.id)
    plan = [
        # (mode, emotion, success, seconds to success, best score, created, modified, deleted)
        [
            ("build", "happy", True, 40.0, 70.0, 3, 5, 1),
            ("build", "sad", True, 60.0, 50.0, 4, 8, 2),
            ("mirror", "happy", False, None, 30.0, 0, 0, 0),
            ("mirror", "happy", True, 12.0, 80.0, 0, 0, 0),
        ],
        [
            ("build", "happy", True, 30.0, 80.0, 2, 3, 0),
            ("mimic", "sad", True, 20.0, 60.0, 2, 2, 1),
            ("mirror", "sad", True, 9.0, 75.0, 0, 0, 0),
        ],
        [
            ("build", "happy", True, 20.0, 90.0, 2, 1, 0),
            ("mirror", "happy", True, 5.0, 95.0, 0, 0, 0),
            ("mirror", "sad", True, 6.0, 85.0, 0, 0, 0),
            ("mirror", "angry", False, None, 20.0, 0, 0, 0),
            ("mirror", "angry", True, 7.0, 70.0, 0, 0, 0),
        ],
    ]
    for day, attempts in enumerate(plan):
        t = T0 + day * DAY
        s = db.start_session(child.id, SessionConfig(), now=t)
        log.bind(session_id=s.id)
        for mode, emo, ok, tts, best, cr, mo, de in attempts:
            a = db.start_attempt(s.id, mode, emo, now=t)
            log.bind(attempt_id=a.id)
            for kind, n in (("curve_created", cr), ("curve_modified", mo), ("curve_deleted", de)):
                for _ in range(n):
                    log.record(kind, t=t + 1)
            scores = [ScoreSample(1.0, best / 2, best / 3, None, best), ScoreSample(2.5, best)]
            db.finish_attempt(a.id, success=ok, now=t + 100, scores=scores, time_to_success=tts)
            t += 120
        # an attempt cut short by a crash: listed, never averaged
        db.start_attempt(s.id, "build", "angry", now=t)
        db.backend.execute(
            "UPDATE attempts SET status = 'interrupted' WHERE status = 'in_progress'"
        )
        db.end_session(s.id, now=t + 10)
    return child.id


@pytest.fixture
def progress(db):
    cid = week_of_sessions(db)
    return reports.child_progress(db, cid)


def test_the_four_measures(progress):
    assert progress.child == "Rui" and [n for n, _ in progress.sessions] == [1, 2, 3]
    assert len(progress.rows) == 4 + 3 + 5 + 3  # interrupted attempts are listed
    assert sum(r.status == "interrupted" for r in progress.rows) == 3
    spe = progress.scores_per_emotion()
    assert spe["happy"] == [(1, pytest.approx(60.0)), (2, 80.0), (3, pytest.approx(92.5))]
    assert spe["sad"] == [(1, 50.0), (2, pytest.approx(67.5)), (3, 85.0)]
    assert spe["angry"] == [(3, 45.0)]  # the interrupted "angry" builds do not count
    assert progress.time_to_pose() == [(1, 50.0), (2, 25.0), (3, 20.0)]
    effort = progress.effort_per_pose()
    assert [e[1:] for e in effort] == [(3, 5, 1), (4, 8, 2), (2, 3, 0), (2, 2, 1), (2, 1, 0)]
    rate = progress.mirror_success_rate()
    assert [(s, pytest.approx(r), n) for s, r, n in rate] == [
        (1, 0.5, 2),
        (2, 1.0, 1),
        (3, 0.75, 4),
    ]
    assert len(progress.scores) == 2 * 12


def test_charts_render_into_an_rgba_image(progress):
    img = reports.render_rgba(progress, (1000, 640))
    assert img.shape == (640, 1000, 4) and img.dtype == np.uint8
    assert (img[..., 3] == 255).all()
    # each quadrant holds a chart: coloured (non-grey) pixels in all four
    rgb = img[..., :3].astype(int)
    coloured = (rgb.max(axis=2) - rgb.min(axis=2)) > 60
    h, w = 640, 1000
    for qy in (0, 1):
        for qx in (0, 1):
            q = coloured[qy * h // 2 : (qy + 1) * h // 2, qx * w // 2 : (qx + 1) * w // 2]
            assert q.sum() > 200, (qy, qx, q.sum())
    # the happy line's colour is there (Okabe-Ito orange)
    orange = np.array([0xE6, 0x9F, 0x00])
    assert (np.abs(rgb - orange).sum(axis=2) < 30).sum() > 50


def test_empty_report_still_renders(db):
    child = db.create_child("Nova")
    p = reports.child_progress(db, child.id)
    assert p.rows == () and p.scores_per_emotion() == {} and p.mirror_success_rate() == []
    img = reports.render_rgba(p, (600, 400))
    assert img.shape == (400, 600, 4)


def test_png_and_pdf_exports(progress, tmp_path):
    png = reports.save_png(progress, tmp_path / "out" / "rui.png", size_px=(800, 500))
    with Image.open(png) as im:
        assert im.size == (800, 500)
    pdf = reports.save_pdf(progress, tmp_path / "rui.pdf")
    data = pdf.read_bytes()
    assert data.startswith(b"%PDF-") and b"%%EOF" in data[-64:] and len(data) > 5000


def test_csv_round_trip(progress, tmp_path):
    path = reports.export_csv(progress, tmp_path / "rui.csv")
    back = reports.read_csv(path)
    assert back.rows == progress.rows
    assert back.scores == progress.scores
    assert back.scores_per_emotion() == progress.scores_per_emotion()
    header = path.read_text(encoding="utf-8").splitlines()[0]
    assert header.split(",") == list(reports.ATTEMPT_FIELDS)
    assert reports.scores_path(path).exists()


def test_csv_with_awkward_names_round_trips(db, tmp_path):
    child = db.create_child('João "Jo", o 2º')
    s = db.start_session(child.id, now=T0)
    a = db.start_attempt(s.id, "build", "happy", target_pose="smile, big", now=T0)
    db.finish_attempt(a.id, success=False, now=T0 + 0.1, scores=[ScoreSample(0.1, 1 / 3)])
    p = reports.child_progress(db, child.id)
    back = reports.read_csv(reports.export_csv(p, tmp_path / "j.csv"))
    assert back.rows == p.rows and back.scores[0].overall == 1 / 3


def test_bad_csv_is_refused_with_the_line(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text(",".join(reports.ATTEMPT_FIELDS) + "\n" + "x," * 16 + "x\n", encoding="utf-8")
    with pytest.raises(ValueError, match="line 2"):
        reports.read_csv(path)
    path.write_text("a,b\n1,2\n", encoding="utf-8")
    with pytest.raises(ValueError, match="expected the columns"):
        reports.read_csv(path)


def test_report_of_a_shared_database_sees_both_devices(db_url):
    """Kiosk writes, laptop reads the report (the issue's 'done means')."""
    with open_storage(db_url) as kiosk, open_storage(db_url) as laptop:
        cid = week_of_sessions(kiosk)
        p = reports.child_progress(laptop, cid)
        assert p.time_to_pose() == [(1, 50.0), (2, 25.0), (3, 20.0)]
