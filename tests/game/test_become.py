"""Become the character, driven headless: a file-backed source of real photos of one person
(neutral, then a smile, then surprise, then nobody) stands in for the webcam and drives the
real scene; time is driven through App.step. Needs the labelled photos in ../shared/data/faces
(skipped with a message when they are absent) and the shipped characters."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.game.helpers import DT, tap_button

FACES = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "faces"
PHOTOS = {  # one person (George W. Bush in the labelled set): neutral, smile, surprise
    "neutral": "George_W_Bush_0049.jpg",  # 0001 (a slight smirk) read as half a smile live
    "smile": "George_W_Bush_0006.jpg",
    "surprise": "George_W_Bush_0003.jpg",
}
SEGMENT = 45  # frames per photo (0.75 s at the game's 60 updates a second)
CALM = 200  # the calm-face step: 1 s of prompt, then 2 s of holding still


def photo_frame(name: str) -> np.ndarray:
    """The photo on a 640×480 'webcam' frame (the face at about webcam size)."""
    import cv2

    img = cv2.imread(str(FACES / "images" / PHOTOS[name]))
    assert img is not None, PHOTOS[name]
    img = cv2.resize(img, (400, 400), interpolation=cv2.INTER_CUBIC)
    frame = np.full((480, 640, 3), 128, np.uint8)
    frame[40:440, 120:520] = img
    return frame


@pytest.fixture(scope="module")
def frames():
    if not (FACES / "labels.csv").exists():
        pytest.skip(f"the labelled photos are not at {FACES} (needed for this test)")
    return {name: photo_frame(name) for name in PHOTOS}


@pytest.fixture
def bapp(make_app):
    from game.app import CharacterProvider

    app = make_app(provider=CharacterProvider())
    app.state["character"] = "boy"
    return app


def sequence(frames, *names, n=SEGMENT):
    out = []
    for name in names:
        out += [frames[name] if name != "nobody" else np.full((480, 640, 3), 150, np.uint8)] * n
    return out


def become(app, source, **kw):
    from game.scenes.become import BecomeScene

    scene = app.push(BecomeScene(app, threaded=False, source=source, **kw))
    app.step(DT)
    return scene


def run(app, frames_count):
    for _ in range(frames_count):
        app.step(DT)


def moved(scene, name):
    rig = scene.character.rig
    i = rig.joint_index[name]
    return scene.performer.joints[i] - rig.neutral[i]


def test_the_avatar_follows_a_real_face(bapp, frames):
    from analysis.frames import ArraySource

    src = ArraySource(
        sequence(frames, "neutral", n=CALM)
        + sequence(frames, "smile", "surprise")
        + sequence(frames, "nobody", n=120)
    )
    scene = become(bapp, src)
    assert scene.stage == "calibrate" and scene.status_text() == "Make a calm face, like me"
    assert scene.performer.at_rest  # the avatar shows its calm face meanwhile
    run(bapp, CALM - 2)
    assert scene.calibration.done and scene.performer.neutral_source == "calibrated"
    assert scene.stage == "play" and scene.performer.face_seen
    size = scene.character.rig.size
    # the calm face: the avatar stays close to its neutral
    assert np.abs(scene.performer.joints - scene.character.rig.neutral).max() < 0.02 * size
    run(bapp, SEGMENT)  # the smile
    for corner in ("mouth_corner_R", "mouth_corner_L"):
        assert moved(scene, corner)[1] > 0.02 * size, corner
    run(bapp, SEGMENT)  # surprise
    assert moved(scene, "lip_lower_mid")[1] < -0.03 * size  # the mouth opens
    assert moved(scene, "chin")[1] < -0.01 * size
    for brow in ("brow_R_mid", "brow_L_mid"):
        assert moved(scene, brow)[1] > 0.01 * size, brow  # the brows rise
    # nobody in front of the camera: a kind message, and the avatar eases back to neutral
    run(bapp, 6)
    assert scene.status_text() == "I can't see you. Come in front of the camera!"
    assert not scene.performer.face_seen
    early = np.abs(scene.performer.joints - scene.character.rig.neutral).max()
    assert early > 0.005 * size  # easing, not snapping
    run(bapp, 100)  # 1.7 s
    assert scene.performer.at_rest
    assert np.abs(scene.performer.joints - scene.character.rig.neutral).max() < 1e-9
    kinds = [e["kind"] for e in bapp.event_log.events]
    assert "calibrated" in kinds


def test_skipping_the_calm_face_keeps_the_fitted_neutral(bapp, frames):
    from analysis.frames import ArraySource

    scene = become(bapp, ArraySource(sequence(frames, "smile")))
    tap_button(bapp, scene, "skip_calibration")
    run(bapp, 20)
    assert scene.stage == "play" and scene.performer.neutral_source == "prior"
    assert moved(scene, "mouth_corner_R")[1] > 0.02 * scene.character.rig.size


def test_recording_opens_build_a_face_with_keys_that_solve_on_every_character(bapp, frames):
    import content
    from analysis.frames import ArraySource
    from engine.solve import solve
    from engine.timeline import load_timeline
    from game.scenes.build_a_face import BuildAFaceScene

    seq = sequence(frames, "neutral", n=CALM) + sequence(frames, "smile", "surprise", n=120)
    scene = become(bapp, ArraySource(seq + sequence(frames, "neutral", n=240)))
    run(bapp, CALM + 5)
    assert scene.stage == "play"
    tap_button(bapp, scene, "record")
    assert scene.stage == "countdown"
    run(bapp, 178)
    assert scene.stage == "countdown" and scene.countdown.number == 1
    run(bapp, 4)
    assert scene.stage == "record"
    run(bapp, 150)  # 2.5 s: the surprise, then the calm face again
    tap_button(bapp, scene, "record")  # stop
    face = bapp.top
    assert isinstance(face, BuildAFaceScene)
    take = scene.take
    assert 3 <= len(take.keys) <= min(face.strip.capacity(), 4 * 2.6 + 1)
    assert [round(k.time, 3) for k in take.keys] == sorted(round(k.time, 3) for k in take.keys)
    gaps = np.diff([k.time for k in take.keys])
    assert gaps.min() >= 0.25 - 1e-9
    # the keys open as the timeline, each a normal editable pose
    assert len(face.keys) == len(take.keys)
    assert [k.ease for k in face.keys] == ["linear"] * len(take.keys)
    assert face.editor.pose.same(face.keys[0].pose)  # the big face shows the take's first key
    saved = sorted((bapp.data_dir / "timelines").glob("take-*.json"))
    assert len(saved) == 1 and len(load_timeline(saved[0]).keys) == len(take.keys)
    # the take moves: its keys differ (a smile, a surprise), and the mouth opens in some key
    rig = scene.character.rig
    lip = rig.joint_index["lip_lower_mid"]
    drops = [solve(rig, k.pose)[lip, 1] - rig.neutral[lip, 1] for k in take.keys]
    assert min(drops) < -0.03 * rig.size
    for cid in content.shipped_ids():
        other = content.load_character(cid).rig
        for k in take.keys:
            j = solve(other, k.pose)
            assert np.all(np.isfinite(j)) and j.shape == other.neutral.shape
    face.editor.load_pose(face.keys[1].pose)  # editable: the editor takes it as it is
    assert face.editor.pose.same(face.keys[1].pose)
    ends = [e for e in bapp.event_log.events if e["kind"] == "become_record_end"]
    assert ends and ends[0]["keys"] == len(take.keys)


def test_a_smile_is_not_taken_for_the_calm_face(bapp):
    from analysis.frames import StillSource
    from tests.game.test_mimic import astronaut_bgr

    scene = become(bapp, StillSource(astronaut_bgr(), repeat=True))  # a broad smile
    run(bapp, CALM)
    assert not scene.calibration.done and scene.calibration.state == "refused"
    assert scene.status_text() == "That's a lovely smile! Now a calm face, like mine."
    assert scene.performer.at_rest and scene.performer.neutral_source == "prior"
    assert not scene.record_button.visible  # nothing to record before the calm face


def test_no_camera_is_a_kind_card_and_the_avatar_rests(bapp):
    from tests.game.test_mimic import no_camera

    scene = become(bapp, no_camera())
    run(bapp, 30)
    assert scene.stage == "camera"
    # Become has no photo to play with (Mirror's and Mimic's sentence would promise one)
    assert scene.status_text() == (
        "I need a camera to copy your face. Ask a grown-up to plug one in!"
    )
    assert scene.performer.at_rest and not scene.record_button.visible
    bapp.step(DT)  # drawing the card never fails
    # the sentence is said once, on the status card; the preview's card shows the camera icon
    import pygame

    from game.widgets import theme

    surface = pygame.Surface(bapp.size)
    scene.draw(surface)
    pr = scene.preview_rect
    card = pygame.surfarray.array3d(surface)[pr.x : pr.right, pr.y : pr.bottom].astype(int)
    ink = np.all(np.abs(card - theme.INK) <= 30, axis=-1)
    assert ink.sum() < 20, ink.sum()  # no words in it
    accent = np.all(np.abs(card - theme.ACCENT) <= 30, axis=-1)
    assert accent.sum() > 200  # the icon


def test_the_tile_opens_become_unless_a_session_leaves_it_out(bapp):
    from game.scenes.become import BecomeScene
    from game.scenes.mode_select import ModeSelectScene, session_allows
    from tests.game.test_mimic import no_camera

    bapp.state["camera_factory"] = no_camera
    sel = bapp.push(ModeSelectScene(bapp))
    bapp.step(DT)
    tap_button(bapp, sel, "mode_become")
    assert isinstance(bapp.top, BecomeScene)

    class Runner:
        ended = False

        class config:  # noqa: N801 (a stand-in for the session's config)
            modes = ("build", "mirror")

    bapp.state["therapist_session"] = Runner()
    assert not session_allows(bapp, "become")
    Runner.config.modes = ("become",)
    assert session_allows(bapp, "become")


def test_closing_the_app_stops_the_analysis_thread(make_app):
    """A camera mode's analysis thread must not outlive its App: the next App's analyzer
    shares the one face tracker, and two threads on it crashed the second one's analysis."""
    from analysis.frames import ArraySource
    from game.app import CharacterProvider
    from game.scenes.become import BecomeScene

    app = make_app(provider=CharacterProvider())
    app.state["character"] = "boy"
    frames = [np.full((480, 640, 3), 120, np.uint8)] * 4
    scene = app.push(BecomeScene(app, source=ArraySource(frames, loop=True)))
    thread = scene.worker._thread
    assert thread is not None and thread.is_alive()
    app.close()
    assert not thread.is_alive()
    assert scene._closed


class _Breaks:
    """A source that delivers a few frames, then raises what no source should (a bug)."""

    def __init__(self, frames, after: int) -> None:
        from analysis.frames import SourceState

        self.frames, self.after, self.reads = frames, after, 0
        self.state = SourceState.OK

    def read(self):
        self.reads += 1
        if self.reads > self.after:
            raise TypeError("'NoneType' object is not subscriptable")
        return self.frames[(self.reads - 1) % len(self.frames)]

    def close(self) -> None:
        pass


def test_an_unexpected_error_in_the_analysis_thread_is_logged_and_said_kindly(bapp, caplog):
    """The analysis thread dying on an unexpected error must not leave a frozen avatar: the
    error is logged with its traceback, the scene says so kindly and the avatar eases to
    neutral (the real thread here)."""
    import logging
    import time

    from analysis.frames import SourceState
    from game.scenes.become import BecomeScene

    faces = [np.full((480, 640, 3), 120, np.uint8)] * 2
    caplog.set_level(logging.ERROR, logger="game.camera.worker")
    scene = bapp.push(BecomeScene(bapp, calibrate=False, source=_Breaks(faces, after=3),
                                  analyzer_factory=lambda: _Analyzer()))  # fmt: skip
    end = time.monotonic() + 10
    while scene.worker._thread.is_alive() and time.monotonic() < end:
        time.sleep(0.01)
    assert not scene.worker._thread.is_alive()  # it stopped...
    assert scene.worker.seq == 3  # after the three good frames
    assert scene.worker.state is SourceState.TROUBLE
    records = [r for r in caplog.records if r.name == "game.camera.worker"]
    assert records and records[0].exc_info[0] is TypeError  # ...and said why, with the trace
    scene.performer.target = scene.performer.pose = _smile(scene)  # the avatar was smiling
    run(bapp, 3)
    assert scene.stage == "camera"
    assert scene.status_text() == "Something went wrong with the camera. Go back and try again."
    assert not scene.record_button.visible
    run(bapp, 120)  # 2 s: eased back to its calm face, not frozen in the smile
    assert scene.performer.at_rest
    bapp.step(DT)  # drawing the card never fails


def test_an_unexpected_error_stops_a_pumped_worker_too():
    """The same without a thread (tests and the photo path pump frames by hand)."""
    from analysis.frames import SourceState
    from game.camera.worker import AnalysisWorker

    faces = [np.full((480, 640, 3), 120, np.uint8)]
    worker = AnalysisWorker(_Breaks(faces, after=1), _Analyzer(), threaded=False)
    assert worker.pump(0.0) and worker.state is SourceState.OK
    assert not worker.pump(0.1) and worker.state is SourceState.TROUBLE
    assert "TypeError" in worker.trouble
    assert not worker.pump(0.2) and worker.seq == 1  # it stays stopped


class _Analyzer:
    """Analyses nothing: every frame has no face (the worker only needs ``process``)."""

    neutral = None

    def process(self, frame, t):
        from analysis.pipeline import FrameResult, Gate

        return FrameResult(Gate.NO_FACE, t)


def _smile(scene):
    from game.camera.match import preset_poses

    return preset_poses(scene.app)["joy"]


def test_the_shift_bound_holds_and_an_invisible_change_is_not_rendered_again(bapp):
    """VISIBLE_PX: a new pose that moves no vertex by a quarter of a pixel on screen is not
    re-rendered. The bound (AvatarView.shift_bound_px) is at least the largest projected vertex
    move (checked against the real projection), and it is tight enough to matter."""
    from analysis.frames import StillSource
    from game.scenes.become import VISIBLE_PX

    scene = become(bapp, StillSource(np.full((480, 640, 3), 150, np.uint8), repeat=True),
                   calibrate=False)  # fmt: skip
    view, ch = scene.view, scene.character
    rest = ch.rig.neutral
    camera = view.camera
    rng = np.random.default_rng(3)

    def exact(a, b):
        pa = camera.project(ch.posed_vertices(a))[:, :2]
        pb = camera.project(ch.posed_vertices(b))[:, :2]
        return float(np.linalg.norm(pa - pb, axis=1).max())

    ratios = []
    for scale in (1e-4, 1e-3, 1e-2, 5e-2):
        for _ in range(5):
            moved = rest + rng.normal(0, scale * ch.rig.size, rest.shape)
            bound, real = view.shift_bound_px(moved, rest), exact(moved, rest)
            assert bound >= real, (scale, bound, real)
            assert abs(view.shift_px(moved, rest) - real) < 1e-9
            ratios.append(real / bound)
    assert max(ratios) > 0.3  # not a uselessly loose bound
    # one joint nudged: just under the tolerance it is not drawn again, just over it is
    i = ch.rig.joint_index["mouth_corner_R"]
    unit = np.zeros_like(rest)
    unit[i, 1] = 1.0
    per_unit = exact(rest + unit * 1e-3, rest) / 1e-3
    assert view.shift_bound_px(rest + unit * 0.9 * VISIBLE_PX / per_unit, rest) > VISIBLE_PX
    run(bapp, 2)
    renders = view.renders
    for step, again in ((0.9, False), (1.2, True)):
        p = scene.performer  # the pose to show now: these joints
        p.pose = p.target = p._joints_of = p.rest
        p._joints = rest + unit * step * VISIBLE_PX / per_unit
        bapp.step(DT)
        assert (view.renders > renders) is again, step
        renders = view.renders
    assert exact(rest + unit * 0.9 * VISIBLE_PX / per_unit, rest) < VISIBLE_PX
