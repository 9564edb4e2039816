"""Mirror, driven headless: a file-backed FrameSource (scikit-image's astronaut, a real photo of
a smiling face) stands in for the webcam; time is driven through update(dt) (App.step)."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.frames import ArraySource, StillSource
from engine.pose import Pose
from tests.game.helpers import DT, tap_button
from tests.game.test_mimic import FlakySource, MeasuredProvider, astronaut_bgr, no_camera, steps


@pytest.fixture
def mapp(make_app):
    return make_app(provider=MeasuredProvider())


def mirror(app, source=None, **kw):
    from game.scenes.mirror import MirrorScene

    kw.setdefault("calibrate", False)
    src = source if source is not None else StillSource(astronaut_bgr(), repeat=True)
    scene = app.push(MirrorScene(app, threaded=False, source=src, **kw))
    app.step(DT)
    return scene


def events(app, kind):
    return [e for e in app.event_log.events if e["kind"] == kind]


def test_holding_a_match_for_a_second_celebrates(mapp):
    scene = mirror(mapp, threshold=50)
    assert scene.target_name == "joy"  # the astronaut smiles
    steps(mapp, 0.5)
    assert scene.stage == "play" and scene.score.overall > 55
    assert scene.status_text() == "Great! Hold it..."
    assert not events(mapp, "attempt_success")  # not held long enough yet
    steps(mapp, 1.0)
    ok = events(mapp, "attempt_success")
    assert len(ok) == 1 and 1.0 <= ok[0]["time_to_success"] < 1.6
    assert scene.stage == "celebrate" and scene.status_text() == "You did it!"
    assert scene.next_button.toggled  # the next face is one tap away
    end = events(mapp, "attempt_end")[-1]
    assert end["success"] is True and end["target"] == "joy" and end["emotion"] == "happy"
    scores = [e for e in events(mapp, "attempt_score") if e["target"] == "joy"]
    assert len(scores) >= 4  # scores over time, about 4 a second
    assert all(0 <= e["overall"] <= 100 for e in scores)
    assert [e["elapsed"] for e in scores] == sorted(e["elapsed"] for e in scores)
    steps(mapp, 3.1)
    assert scene.stage == "play"  # the celebration ends by itself


def test_a_different_face_does_not_match_and_gets_a_hint(mapp):
    scene = mirror(mapp, threshold=50)
    tap_button(mapp, scene, "target_surprise")
    assert scene.target_name == "surprise"
    steps(mapp, 2.5)
    assert scene.score is not None and scene.score.overall < 40
    assert not events(mapp, "attempt_success")
    hint = scene.hint
    # this demo face's surprise moves only the brows: the hint is about the brows, not about
    # the astronaut's smile, which differs more but is not what the target is about
    assert (hint.feature, hint.direction, hint.area) == ("brow_raise", 1, "brows")
    assert scene.status_text() == "Raise your eyebrows"
    # the abandoned joy attempt and the running surprise attempt are both in the log
    starts = [e["target"] for e in events(mapp, "attempt_start")]
    assert starts == ["joy", "surprise"]
    assert events(mapp, "attempt_end")[0]["status"] == "abandoned"


def test_no_face_is_a_kind_prompt_never_a_low_score(mapp):
    wall = np.full((480, 640, 3), 190, np.uint8)
    scene = mirror(mapp, source=StillSource(wall, repeat=True), threshold=50)
    steps(mapp, 1.0)
    assert scene.result is not None and scene.result.gate.value == "no face"
    assert scene.score is None
    assert scene.status_text() == "I can't see you. Come in front of the camera!"
    assert scene.meter.waiting and all(v is None for v in scene.meter.target.values())
    assert not events(mapp, "attempt_score")


def test_a_turned_head_asks_to_look_at_the_camera(mapp):
    from analysis.pipeline import Analyzer, GateLimits
    from game.camera.source import shared_tracker

    def strict():  # the astronaut's head is a few degrees off frontal: beyond these limits
        return Analyzer(tracker=shared_tracker(), limits=GateLimits(0.5, 0.5, 0.5))

    scene = mirror(mapp, threshold=50, analyzer_factory=strict)
    steps(mapp, 1.0)
    assert scene.result.gate.value == "look at the camera"
    assert scene.score is None and scene.status_text() == "Look at the camera"
    assert not events(mapp, "attempt_score") and not events(mapp, "attempt_success")


def test_camera_unplugged_and_back(mapp):
    src = FlakySource(astronaut_bgr())
    scene = mirror(mapp, source=src, threshold=50)
    steps(mapp, 0.5)
    assert scene.stage == "play" and scene.score is not None
    src.unplug()
    steps(mapp, 1.5)
    assert scene.stage == "camera"
    assert scene.status_text() == "The camera went away. Plug it back in and we carry on."
    assert scene.meter.waiting  # no score while it is away
    assert not events(mapp, "attempt_success")  # the hold did not run on without a camera
    src.plug()
    steps(mapp, 1.5)
    assert scene.stage in ("play", "celebrate")
    assert events(mapp, "attempt_success")  # carried on where it was
    states = [e["state"] for e in events(mapp, "camera_state")]
    assert states == ["ok", "camera lost", "ok"]


def test_no_camera_at_all(mapp):
    mapp.state["camera_factory"] = no_camera  # for the photo mode it offers
    scene = mirror(mapp, source=no_camera())
    steps(mapp, 0.5)
    assert scene.stage == "camera"
    assert scene.status_text() == "I can't find a camera. You can play with a photo!"
    tap_button(mapp, scene, "play_with_photo")  # the photo mode is one tap away
    assert mapp.top.name == "mimic_photo"
    assert scene.worker.state.value == "closed"  # leaving closed the camera thread


def accept_any(raw, descriptor=None):
    """A calibration judge that takes any still face as calm (the flow, not the judgement:
    the judgement is tested on real photos below and on the astronaut's smile)."""
    from game.camera.calibration import CalmVerdict

    return CalmVerdict(True, None, 0.0)


def test_a_smile_is_no_calm_face_and_the_target_waits(mapp):
    """The calm-face step is visible: the avatar shows a calm face, the ring fills while the
    child holds still, a smile offered as the calm face is refused kindly, and the target (and
    its attempt) appear only after the step."""
    from game.camera.calibration import HOLD_STILL_S, INTRO_S, REFUSED_S

    scene = mirror(mapp, calibrate=True, threshold=50)
    steps(mapp, 0.5)
    assert scene.stage == "calibrate" and scene.calibration.state == "intro"
    assert scene.status_text() == "Make a calm face, like me"
    assert scene.shown_joints is scene._calm_joints  # the avatar shows the calm face
    assert not any(b.visible for b in scene.target_buttons)  # no target yet
    assert scene.calibration.progress == 0.0  # the prompt is read first
    steps(mapp, INTRO_S - 0.5 + HOLD_STILL_S / 2)
    assert 0.35 < scene.calibration.progress < 0.65  # filling while still
    assert scene.status_text() == "Hold still..."
    steps(mapp, HOLD_STILL_S / 2 + 0.2)
    assert scene.calibration.state == "refused" and scene.calibration.reason == "smile"
    assert scene.status_text() == "That's a lovely smile! Now a calm face, like mine."
    assert not scene.calibrated and scene.score is None
    (refused,) = events(mapp, "calibration_refused")
    assert refused["reason"] == "smile" and refused["distance"] > 1.0
    assert not events(mapp, "attempt_start") and not events(mapp, "attempt_score")
    steps(mapp, REFUSED_S + 0.3)
    assert scene.calibration.state == "hold" and scene.calibration.progress > 0  # again
    steps(mapp, HOLD_STILL_S + REFUSED_S)
    assert scene.calibration.refusals == 2 and scene.skip_button.toggled  # a grown-up helps
    t_skip = mapp.time
    tap_button(mapp, scene, "skip_calibration")
    assert scene.calibrated and scene.shown_joints is scene._joints
    assert all(b.visible for b in scene.target_buttons)
    (start,) = events(mapp, "attempt_start")
    assert start["target"] == "joy" and scene.attempt.started == pytest.approx(t_skip, abs=0.1)
    steps(mapp, 2.0)
    (ok,) = events(mapp, "attempt_success")
    assert ok["time_to_success"] >= 1.0  # held for a second, never a success at t = 0


def test_an_accepted_calm_face_is_the_neutral(mapp):
    # the judge takes the astronaut's smile as her calm face: then the smile is her neutral,
    # the neutral pose matches, and the attempt begins when the step ends
    from game.camera.calibration import HOLD_STILL_S, INTRO_S

    scene = mirror(mapp, calibrate=True, threshold=50, targets=[("neutral", Pose())])
    scene.calibration.judge = accept_any
    steps(mapp, INTRO_S + HOLD_STILL_S + 0.2)
    (cal,) = events(mapp, "calibrated")
    assert cal["frames"] >= 0.9 * HOLD_STILL_S / DT
    assert scene.stage in ("play", "celebrate") and scene.calibration.neutral is not None
    assert len(events(mapp, "attempt_start")) == 1
    assert scene.attempt.started >= INTRO_S + HOLD_STILL_S - DT
    steps(mapp, 1.5)
    assert scene.score.overall > 90
    (ok,) = events(mapp, "attempt_success")
    assert ok["time_to_success"] >= 1.0


def test_a_moving_face_does_not_fill_the_ring(mapp):
    from tests.game.test_mimic import astronaut_smiling_less

    smile, less = astronaut_bgr(), astronaut_smiling_less()
    scene = mirror(mapp, source=ArraySource([smile] * 5 + [less] * 5, loop=True), calibrate=True)
    scene.calibration.judge = accept_any
    steps(mapp, 4.0)
    assert not scene.calibrated and scene.calibration.progress < 0.5
    assert scene.status_text() == "Hold still, like a statue..."
    assert not events(mapp, "calibrated")


def test_a_grown_up_can_redo_the_calm_face(mapp):
    scene = mirror(mapp, calibrate=True, threshold=50)
    scene.calibration.judge = accept_any
    steps(mapp, 3.5)
    assert scene.stage in ("play", "celebrate") and scene.redo_button.visible
    tap_button(mapp, scene, "redo_calibration")
    assert scene.stage == "calibrate" and not scene.redo_button.visible
    assert scene.shown_joints is scene._calm_joints
    assert events(mapp, "attempt_end")[-1]["status"] in ("abandoned", "done")
    assert events(mapp, "calibration_redo")
    steps(mapp, 3.5)
    assert len(events(mapp, "calibrated")) == 2 and scene.stage in ("play", "celebrate")
    assert len(events(mapp, "attempt_start")) == 2


def test_calibration_can_be_skipped(mapp):
    scene = mirror(mapp, calibrate=True, threshold=50)
    steps(mapp, 0.1)
    assert scene.find_button("skip_calibration").visible
    tap_button(mapp, scene, "skip_calibration")
    steps(mapp, 0.5)
    assert scene.stage == "play" and scene.score.overall > 50  # the prior neutral: joy matches
    assert events(mapp, "calibration_skipped")


def test_timeline_poses_are_targets(mapp):
    from game.camera.targets import default_targets
    from game.scenes.build_a_face import BuildAFaceScene

    face = mapp.push(BuildAFaceScene(mapp))
    mapp.step(DT)
    face.use_preset("sadness")
    face.save_pose()
    names = [n for n, _p in default_targets(mapp)]
    assert names[0] == "timeline:1" and "joy" in names and "neutral" not in names


def test_the_timeline_build_a_face_kept_gives_targets(mapp):
    from game.camera.targets import default_targets
    from game.scenes.build_a_face import BuildAFaceScene

    face = mapp.push(BuildAFaceScene(mapp))
    mapp.step(DT)
    face.use_preset("sadness")
    face.save_pose()
    face.back()  # the child goes back to the menus: the timeline waits in app.state
    assert mapp.find(BuildAFaceScene) is None
    targets = default_targets(mapp)
    assert targets[0][0] == "timeline:1"
    assert targets[0][1].curves.keys() == mapp.provider.preset("sadness").curves.keys()


def test_the_newest_saved_timeline_gives_targets(mapp):
    from engine.timeline import Timeline, save_timeline
    from game.camera.targets import default_targets

    provider = mapp.provider
    folder = mapp.data_dir / "timelines"
    folder.mkdir(parents=True)
    poses = [provider.preset("joy"), provider.preset("surprise")]
    save_timeline(folder / "timeline-1.json", Timeline.from_durations(poses, [1.0, 1.0]))
    (folder / "timeline-2.json").write_text("{not json", encoding="utf-8")  # newest, broken
    targets = default_targets(mapp)
    assert [n for n, _p in targets][:3] == ["timeline:1", "timeline:2", "joy"]
    assert targets[1][1].curves.keys() == poses[1].curves.keys()
    scene = mirror(mapp, threshold=50)
    assert scene.find_button("target_timeline:2").image is not None  # a thumbnail, no icon
    tap_button(mapp, scene, "target_timeline:1")  # the saved joy: the astronaut matches
    steps(mapp, 1.6)
    assert [e["target"] for e in events(mapp, "attempt_success")] == ["timeline:1"]


def test_session_emotions_and_difficulty(mapp):
    from game.camera.targets import default_targets
    from tests.game.test_mimic import FakeRunner

    runner = FakeRunner(False)  # emotions happy, sad, angry, surprised; difficulty 55
    mapp.state["therapist_session"] = runner
    assert [n for n, _p in default_targets(mapp)] == ["joy", "sadness", "surprise"]
    scene = mirror(mapp)
    assert scene.threshold == 55.0
    steps(mapp, 2.0)
    assert ("begin", "mirror", "happy", "joy") in runner.calls
    assert any(c[0] == "score" for c in runner.calls)
    assert ("end", True, "done") in runner.calls


def test_threaded_worker_keeps_the_ui_free():
    """The real path: analysis on its own thread; the UI only reads the newest result."""
    import time

    from game.camera.source import make_analyzer
    from game.camera.worker import AnalysisWorker

    frames = [astronaut_bgr()] * 5
    worker = AnalysisWorker(ArraySource(frames, loop=True), make_analyzer, max_fps=30)
    end = time.monotonic() + 20
    while worker.seq < 10 and time.monotonic() < end:
        time.sleep(0.01)
    seq, frame, result = worker.latest()
    worker.close()
    assert seq >= 10 and frame is not None and result.gate.value == "ok"
    assert not worker._thread.is_alive()
    assert worker.source.state.value == "closed"


def test_screenshots(mapp, tmp_path):
    import os
    import shutil

    import pygame

    out = tmp_path / "shots"
    scene = mirror(mapp, threshold=50)
    steps(mapp, 0.8)
    mapp.screenshot(out / "mirror_match.png")
    steps(mapp, 0.9)
    mapp.screenshot(out / "mirror_celebrate.png")
    tap_button(mapp, scene, "target_surprise")
    steps(mapp, 2.0)
    mapp.screenshot(out / "mirror_hint.png")
    mapp.pop()
    wall = np.full((480, 640, 3), 190, np.uint8)
    mirror(mapp, source=StillSource(wall, repeat=True))
    steps(mapp, 0.3)
    mapp.screenshot(out / "mirror_no_face.png")
    mapp.pop()
    mirror(mapp, source=no_camera())
    steps(mapp, 0.3)
    mapp.screenshot(out / "mirror_no_camera.png")
    for p in out.iterdir():
        assert pygame.image.load(str(p)).get_size() == (1280, 720)
    dest = os.environ.get("BUILDAFACE_SHOTS")
    if dest:
        for p in out.iterdir():
            shutil.copy(p, dest)


def _hint_case(target, face):
    from analysis.features import FEATURES

    t = {f: float(target.get(f, 0.0)) for f in FEATURES}
    fc = {f: float(face.get(f, 0.0)) for f in FEATURES}
    return {f: t[f] - fc[f] for f in FEATURES}, t, fc


def test_hints_follow_the_target_not_the_largest_difference():
    from game.camera.hints import choose_hint
    from game.camera.texts import choice_text

    smile = {"lip_corner_lift_R": 1.3, "lip_corner_lift_L": 1.3, "mouth_width": 0.8}
    surprise = {"brow_raise_R": 1.0, "brow_raise_L": 1.0, "eye_open_R": 0.7, "eye_open_L": 0.8,
                "mouth_open": 1.2, "jaw_drop": 0.9, "mouth_roundness": 1.0,
                "lip_corner_lift_R": -0.4, "lip_corner_lift_L": -0.4}  # fmt: skip
    diff, t, f = _hint_case(surprise, smile)
    hint = choose_hint(diff, t, face=f)
    # the mouth moves most in this surprise: open it; never "turn the corners down" for an
    # open-mouth target (the corners follow the jaw)
    assert hint.area == "mouth" and choice_text(hint) == "Open your mouth"
    with_mouth = dict(smile, mouth_open=1.2, jaw_drop=0.9, mouth_roundness=1.0)
    diff, t, f = _hint_case(surprise, with_mouth)  # mouth open, still smiling
    hint = choose_hint(diff, t, face=f)
    assert choice_text(hint) == "Relax your smile"  # back to neutral, said as "relax"
    # a sad target (closed mouth, corners down) may ask for the corners down
    sad = {"lip_corner_lift_R": -0.8, "lip_corner_lift_L": -0.8, "brow_tilt": 0.3}
    diff, t, f = _hint_case(sad, {})
    assert choice_text(choose_hint(diff, t, face=f)) == "Turn the corners of your mouth down"
    # nothing to change: no hint
    diff, t, f = _hint_case(sad, sad)
    assert choose_hint(diff, t, face=f) is None


def test_mirror_never_asks_to_close_the_eyes():
    from analysis.features import FEATURES
    from game.camera.hints import choose_hint
    from game.camera.texts import choice_text

    rng = np.random.default_rng(11)
    said = set()
    for _ in range(3000):
        t = dict(zip(FEATURES, rng.uniform(-1.5, 1.5, len(FEATURES)), strict=True))
        f = dict(zip(FEATURES, rng.uniform(-1.5, 1.5, len(FEATURES)), strict=True))
        diff = {k: t[k] - f[k] for k in FEATURES}
        hint = choose_hint(diff, t, face=f, mirror=True)
        text = choice_text(hint)
        assert hint is None or text, hint  # every hint has a sentence
        assert "eye" not in text or "Close" not in text, (hint, text)
        assert not (hint and hint.feature == "eye_open" and hint.direction < 0 and not hint.relax)
        said.add(text)
        photo = choose_hint(diff, t, face=f, mirror=False)  # Mimic's photo may squint
        assert photo is None or choice_text(photo)
    assert len(said) > 25  # many different hints were given, none of them "close your eyes"
    squint = {"eye_open_R": -1.2, "eye_open_L": -1.2}
    diff, t, f = _hint_case(squint, {})
    assert choose_hint(diff, t, face=f, mirror=True) is None  # said nothing rather than that
    assert choice_text(choose_hint(diff, t, face=f, mirror=False)) == "Close your eyes"


def test_every_hint_has_a_translatable_sentence():
    """The game's extractable copy of each hint equals the analysis layer's English text, and
    Portuguese has its own sentence for every one (hint_text's English fallback hides neither)."""
    import itertools

    from analysis.features import FEATURES, MIRROR
    from analysis.scoring import SMALL_CHANGE, _hint
    from game.camera.texts import HINT_TEXTS, hint_text
    from game.i18n import language, set_language

    seen, hints = set(), []
    for i, sign, amount, other in itertools.product(
        range(len(FEATURES)), (1, -1), (0.3, 0.9), (0.0, 1.0)
    ):
        diff = np.zeros(len(FEATURES))
        diff[i] = sign * amount
        if MIRROR[i] != i:
            diff[MIRROR[i]] = sign * amount * other  # the other side: the same change or none
        hint = _hint(diff)
        assert hint is not None
        key = (hint.feature, hint.direction, hint.amount < SMALL_CHANGE, hint.side)
        assert HINT_TEXTS.get(key) == hint.text, hint
        hints.append(hint)
        seen.add(hint.text)
    assert len(seen) >= 60
    was = language()
    try:
        set_language("pt")
        untranslated = {h.text for h in hints if hint_text(h) == h.text}
    finally:
        set_language(was)
    assert untranslated == set()


def save_docs_screenshots(out, character: str = "girl") -> None:
    """docs/screenshots/mimic_*.png and mirror_*.png with the shipped characters (content/);
    the astronaut stands in for the webcam: ``python -m tests.game.test_mirror docs/screenshots``.
    (Mirror at difficulty 50: this cartoon's joy squints, the astronaut's eyes are wide.)"""
    import os
    import tempfile
    from pathlib import Path

    os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
    os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
    from game.app import App
    from game.cli.play import canvas_stroke_points
    from game.eventlog import MemoryEventLog
    from game.scenes.mirror import MirrorScene
    from game.scenes.photo_capture import PhotoCaptureScene
    from tests.game.helpers import drag
    from tests.game.test_mimic import take_photo

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = Path(tempfile.mkdtemp())
    app = App((1280, 720), data_dir=data, event_log=MemoryEventLog(), wall_clock=lambda: 1.7e9)
    app.state.update(character=character, camera_threaded=False)
    app.state["camera_factory"] = lambda: StillSource(astronaut_bgr(), repeat=True)
    cap = app.push(PhotoCaptureScene(app, threaded=False))
    steps(app, 2.0)  # the ring half full
    app.screenshot(out / "mimic_calibrate.png")
    app.pop()
    scene = take_photo(app)
    app.screenshot(out / "mimic_photo_background.png")
    drag(app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    steps(app, 2.0)
    app.screenshot(out / "mimic_sketching.png")
    scene.new_photo()
    cap = app.top
    steps(app, 0.1)
    tap_button(app, cap, "skip_calibration")
    tap_button(app, cap, "take_photo")
    steps(app, 1.3)
    app.screenshot(out / "mimic_countdown.png")
    cap.open_picker()
    steps(app, 0.2)
    app.screenshot(out / "mimic_picker.png")
    while app.scenes:
        app.pop()
    app.state["camera_factory"] = no_camera
    app.push(PhotoCaptureScene(app, threaded=False))
    steps(app, 0.3)
    app.screenshot(out / "mimic_no_camera.png")
    app.pop()
    camera = StillSource(astronaut_bgr(), repeat=True)
    m = app.push(MirrorScene(app, threaded=False, threshold=50, source=camera))
    steps(app, 2.0)  # the avatar's calm face, the ring half full
    app.screenshot(out / "mirror_calibrate.png")
    steps(app, 1.3)  # the astronaut's smile is no calm face
    app.screenshot(out / "mirror_calm_refused.png")
    m.skip_calibration()
    steps(app, 0.8)
    app.screenshot(out / "mirror_match.png")
    steps(app, 1.0)
    app.screenshot(out / "mirror_celebrate.png")
    tap_button(app, m, "target_surprise")
    steps(app, 2.0)
    app.screenshot(out / "mirror_hint.png")
    app.pop()
    wall = StillSource(np.full((480, 640, 3), 190, np.uint8), repeat=True)
    app.push(MirrorScene(app, threaded=False, calibrate=False, source=wall))
    steps(app, 0.3)
    app.screenshot(out / "mirror_no_face.png")
    app.pop()
    app.push(MirrorScene(app, threaded=False, calibrate=False, source=no_camera()))
    steps(app, 0.3)
    app.screenshot(out / "mirror_no_camera.png")
    app.pop()
    app.close()


def measure_frame_time(threaded: bool = True, frames: int = 600, character: str = "girl") -> dict:
    """UI frame time in Mirror with a file-backed camera (docs/mimic_modes.md): the shipped
    character, a looped 640x480 astronaut sequence moving sideways, the loop paced at 60 fps.
    ``python -m tests.game.test_mirror frametime``. Milliseconds."""
    import os
    import tempfile
    import time
    from pathlib import Path

    import cv2

    os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
    os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
    from game.app import App
    from game.camera.source import shared_tracker
    from game.eventlog import MemoryEventLog
    from game.scenes.mirror import MirrorScene

    shared_tracker()  # loading the model (seconds) is not a frame
    img = cv2.resize(astronaut_bgr(), (640, 480))
    camera = ArraySource([np.roll(img, dx, axis=1) for dx in range(0, 40, 2)], loop=True)
    data = Path(tempfile.mkdtemp())
    app = App((1280, 720), data_dir=data, event_log=MemoryEventLog(), wall_clock=lambda: 1.7e9)
    app.state["character"] = character
    scene = app.push(
        MirrorScene(app, threaded=threaded, calibrate=False, source=camera, threshold=101)
    )
    for _ in range(30):
        app.step(1 / 60)
    ms = []
    for _ in range(frames):
        t0 = time.perf_counter()
        app.step(1 / 60)
        took = time.perf_counter() - t0
        ms.append(took * 1000)
        time.sleep(max(0.0, 1 / 60 - took))
    analysis = list(scene.worker.process_ms)
    scene.close()
    app.close()
    ms = np.array(ms)
    return {
        "frame_ms_median": float(np.median(ms)),
        "frame_ms_p95": float(np.percentile(ms, 95)),
        "frame_ms_max": float(ms.max()),
        "frames_over_16_7ms_pct": float((ms > 1000 / 60).mean() * 100),
        "analysis_ms_median": float(np.median(analysis)),
    }


if __name__ == "__main__":
    import sys

    if sys.argv[1:2] == ["frametime"]:
        for threaded in (True, False):
            print("threaded" if threaded else "on the UI thread", measure_frame_time(threaded))
    else:
        save_docs_screenshots(*sys.argv[1:])


@pytest.mark.parametrize(
    "state, text",
    [
        ("camera busy", "The camera is busy with another program."),
        ("starting", "Starting the camera..."),
        ("no camera", "I can't find a camera. You can play with a photo!"),
    ],
)
def test_each_camera_state_has_its_kind_words(mapp, state, text):
    from analysis.frames import SourceState

    src = FlakySource(astronaut_bgr())
    src.state = SourceState(state)
    scene = mirror(mapp, source=src)
    steps(mapp, 0.2)
    assert scene.stage == "camera" and scene.status_text() == text
    assert scene.find_button("play_with_photo").visible
    mapp.screenshot(mapp.data_dir / "state.png")  # draws without a frame


# --- real labelled faces: the meter follows the expression ---------------------------------
def real_people(n: int = 8) -> list[tuple[str, dict]]:
    """The first ``n`` people (by name) with a neutral, a happy and a surprised photo."""
    from tests.game.test_mimic import labelled_faces

    faces = labelled_faces()
    people = sorted(p for p, e in faces.items() if all(e[k] for k in EXPRESSIONS + ("neutral",)))
    return [(p, faces[p]) for p in people[:n]]


EXPRESSIONS = ("happiness", "surprise")
TARGET_OF = {"happiness": "joy", "surprise": "surprise"}


def meter_on_real_faces(make_app, calibrate: bool, n: int = 8) -> list[dict]:
    """Mirror on the shipped girl, a file-backed camera showing each person's photos: (the
    neutral photo as the calm face when ``calibrate``) then the happy and the surprised
    photo, each against the joy and the surprise target. One row per person and photo:
    {person, expression, joy, surprise (overall scores), hint (on the other target)}."""
    from game.app import CharacterProvider
    from game.scenes.mirror import MirrorScene
    from tests.game.test_mimic import PhotoCamera, webcam_frame

    app = make_app(provider=CharacterProvider())
    app.state["character"] = "girl"
    rows = []
    for person, photos in real_people(n):
        camera = PhotoCamera(webcam_frame(photos["neutral"][0]))
        scene = app.push(MirrorScene(app, threaded=False, calibrate=calibrate, source=camera))
        names = [name for name, _pose in scene.targets]
        if calibrate:
            scene.calibration.intro_s, scene.calibration.hold_s = 0.0, 0.5  # quick, same rule
            steps(app, 0.75)
            if not scene.calibrated:  # a refused calm face: the grown-up skips
                tap_button(app, scene, "skip_calibration")
        for expression in EXPRESSIONS:
            camera.show(webcam_frame(photos[expression][0]))
            row = {"person": person, "expression": expression, "calibrated": scene.calibrated}
            for target in ("joy", "surprise"):
                scene.select(names.index(target))
                steps(app, 0.35)
                row[target] = None if scene.score is None else scene.score.overall
                if target != TARGET_OF[expression]:
                    row["hint"] = scene.hint
            rows.append(row)
        app.pop()
    return rows


def _margins(rows):
    out = {}
    for expression in EXPRESSIONS:
        right, wrong = TARGET_OF[expression], "surprise" if expression == "happiness" else "joy"
        out[expression] = [
            r[right] - r[wrong] for r in rows
            if r["expression"] == expression and r[right] is not None and r[wrong] is not None
        ]  # fmt: skip
    return out


def test_the_meter_follows_real_faces_without_a_calm_face(make_app):
    """Photos of real people (../shared/data/faces) driven through the real Mirror scene: the
    target of the photo's own expression scores clearly higher than the other target, and
    the hint on the wrong target names what matters most for it."""
    rows = meter_on_real_faces(make_app, calibrate=False)
    margins = _margins(rows)
    for expression, m in margins.items():
        assert len(m) >= 6, (expression, rows)  # the face was found in most photos
        assert np.median(m) >= 25, (expression, m)
        assert np.mean(np.array(m) > 5) >= 2 / 3, (expression, m)  # the labels are noisy
    # on the surprise target, a happy face hears about the mouth (the area surprise moves
    # most here), never "turn the corners of your mouth down"
    hints = [r["hint"] for r in rows if r["expression"] == "happiness" and r["hint"]]
    assert hints and all(h.area == "mouth" for h in hints), hints
    assert not any(h.feature == "lip_corner_lift" and not h.relax for h in hints), hints


def test_the_calm_face_judge_on_real_photos():
    """The calm-face judge on labelled photos (../shared/data/faces): most real neutral faces
    are accepted, smiles and surprise are refused far more often (the astronaut's broad smile
    always: see the scene tests above)."""
    from game.camera.calibration import judge_calm
    from game.camera.photo import load_photo
    from tests.game.test_mimic import faces_dir, labelled_faces

    faces = labelled_faces()
    rng = np.random.default_rng(5)
    accepted = {}
    for emotion in ("neutral", "happiness", "surprise"):
        files = sorted(f for e in faces.values() for f in e[emotion])
        verdicts = []
        for f in rng.choice(files, 60, replace=False):
            photo = load_photo(faces_dir() / "images" / f)
            if photo.has_face:
                verdicts.append(judge_calm(photo.result.raw, photo.result.descriptor).ok)
        assert len(verdicts) >= 45, emotion
        accepted[emotion] = float(np.mean(verdicts))
    print("calm faces accepted", accepted)  # for docs/mimic_modes.md (pytest -s)
    assert accepted["neutral"] >= 0.8, accepted
    assert accepted["happiness"] <= accepted["neutral"] - 0.15, accepted
    assert accepted["surprise"] <= accepted["neutral"] - 0.3, accepted


def test_the_meter_follows_real_faces_after_a_calm_face(make_app):
    """The same with each person's neutral photo as the calm face first (the real flow: the
    calm-face step, then the faces)."""
    rows = meter_on_real_faces(make_app, calibrate=True, n=16)
    # here the calm face is another photo (another day and light) shown as the webcam, and the
    # game counts a webcam calibration fully, its look included (one session): the pessimistic
    # case. Measured on 16 people (15 with a surprised face found): happiness 35-94 (median
    # 84), surprise -26-81 (median 29), 10 of 15 above 5: on real photo pairs a calm photo
    # from another time helps less than it does within one session (docs/analysis.md:
    # calibrated validity). (On the first 8 people, one pair decided the share: a "calm"
    # photo caught talking against a "surprised" one caught talking louder.)
    for expression, m in _margins(rows).items():
        assert len(m) >= 12, (expression, rows)
        assert np.median(m) >= (40 if expression == "happiness" else 8), (expression, m)
        assert np.mean(np.array(m) > 5) >= 0.6, (expression, m)
