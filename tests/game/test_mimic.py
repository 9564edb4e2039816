"""Mimic your picture, driven headless: a file-backed FrameSource stands in for the camera
(scikit-image's astronaut, a real photo of a smiling face), synthetic pointer events sketch.

The game tests' demo face (engine.render.synthetic) has only four semantic points; the
provider here adds the other semantic anchors on the same mesh (brows on the brow joints,
mouth corners and lips on the mouth joints, eyes on the eyeballs), so the analysis layer can
measure its poses like a shipped character's."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from engine.character import PART_ID, SEMANTIC_POINTS, SemanticAnchors
from game.avatar_view import DemoProvider
from tests.game.helpers import DT, drag, tap_button

skimage_data = pytest.importorskip("skimage.data")


def measured(ch):
    """``ch`` (the synthetic demo face) with all SEMANTIC_POINTS anchored on its mesh."""
    v = np.asarray(ch.mesh.vertices)
    joint = {j.name: np.asarray(j.neutral, np.float64) for j in ch.rig.joints}
    pos: dict[str, tuple] = {}
    for s, sign in (("R", -1), ("L", 1)):
        b = f"brow_{s}"
        names = ("outer", "mid", "inner") if s == "R" else ("inner", "mid", "outer")
        for i, part in enumerate(names):
            pos[f"brow_{part}_{s}"] = tuple(joint[f"{b}_{i}"])
        cx = 0.34 * sign
        pos[f"eye_top_{s}"] = (cx, 0.29)
        pos[f"eye_bottom_{s}"] = (cx, -0.01)
        pos[f"eye_inner_{s}"] = (cx - sign * 0.15, 0.14)
        pos[f"eye_outer_{s}"] = (cx + sign * 0.15, 0.14)
    pos["mouth_corner_R"] = tuple(joint["mouth_upper_0"])
    pos["mouth_corner_L"] = tuple(joint["mouth_upper_4"])
    pos["lip_top"] = tuple(joint["mouth_upper_2"])
    pos["lip_bottom"] = tuple(joint["mouth_lower_1"])
    pos["lip_inner_top"] = tuple(joint["mouth_upper_2"] + (0, -0.02, 0))
    pos["lip_inner_bottom"] = tuple(joint["mouth_lower_1"] + (0, 0.02, 0))
    pos["nose_tip"] = (0.0, -0.08)
    pos["nose_base"] = (0.0, -0.2)
    pos["chin"] = tuple(joint["jaw_0"])
    skin = ch.parts == PART_ID["skin"]
    brow = ch.parts == PART_ID["brow"]
    rows = []
    for n in SEMANTIC_POINTS:
        q = np.asarray(pos[n], np.float64)
        if len(q) == 2:  # the front-most vertex at (x, y)
            d = np.linalg.norm(v[:, :2] - q, axis=1) - 0.001 * v[:, 2]
        else:
            d = np.linalg.norm(v - q, axis=1)
            d = np.where(brow if n.startswith("brow") else skin, d, np.inf)
        rows.append(int(np.argmin(d)))
    anchors = SemanticAnchors(
        tuple(SEMANTIC_POINTS),
        np.array([[r, r, r] for r in rows], np.int64),
        np.tile([1.0, 0.0, 0.0], (len(rows), 1)),
    )
    return dataclasses.replace(ch, semantic=anchors)


class MeasuredProvider(DemoProvider):
    """The demo provider whose characters carry every semantic point."""

    def __init__(self) -> None:
        super().__init__()
        self.chars = {k: measured(c) for k, c in self.chars.items()}


def astronaut_bgr() -> np.ndarray:
    return np.ascontiguousarray(skimage_data.astronaut()[..., ::-1])


def astronaut_smiling_less(pull: float = 12.0) -> np.ndarray:
    """The astronaut with her mouth corners pulled ``pull`` px down by a smooth local warp (a
    face whose expression differs from the photo's: a moving face when alternated with it)."""
    import cv2

    from analysis.layouts import SEMANTIC_INDEX
    from analysis.pipeline import analyze_image

    img = astronaut_bgr()
    pts = analyze_image(img).face.points
    h, w = img.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    mx, my = xx.copy(), yy.copy()
    for name in ("mouth_corner_R", "mouth_corner_L"):
        px, py = pts[SEMANTIC_INDEX[name]]
        my -= pull * np.exp(-((xx - px) ** 2 + (yy - py) ** 2) / (2 * 7.0**2))
    return cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)


class FlakySource:
    """A file-backed camera that can be unplugged and plugged back in (state LOST / OK)."""

    def __init__(self, frame) -> None:
        from analysis.frames import SourceState

        self.frame = frame
        self.state = SourceState.OK
        self.closed = False

    def read(self):
        from analysis.frames import SourceState

        return self.frame if self.state is SourceState.OK else None

    def unplug(self) -> None:
        from analysis.frames import SourceState

        self.state = SourceState.LOST

    def plug(self) -> None:
        from analysis.frames import SourceState

        self.state = SourceState.OK

    def close(self) -> None:
        self.closed = True


def no_camera():
    """A real WebcamSource whose driver finds nothing (NO_CAMERA)."""
    from analysis.frames import WebcamSource

    class Nothing:
        def isOpened(self):
            return False

        def release(self):
            pass

    src = WebcamSource(0, capture_factory=lambda i: Nothing(), retry_s=0.05)
    for _ in range(200):
        if src.state.value == "no camera":
            break
        import time

        time.sleep(0.005)
    return src


@pytest.fixture
def mapp(make_app):
    app = make_app(provider=MeasuredProvider())
    app.state["camera_factory"] = lambda: StillSource(astronaut_bgr(), repeat=True)
    app.state["camera_threaded"] = False
    return app


def steps(app, seconds, dt=DT):
    for _ in range(int(round(seconds / dt))):
        app.step(dt)


def take_photo(app):
    """Mode select -> mimic tile -> 3-2-1 -> use the photo; returns the MimicScene."""
    from game.scenes.mimic import MimicScene
    from game.scenes.mode_select import ModeSelectScene
    from game.scenes.photo_capture import PhotoCaptureScene

    sel = app.push(ModeSelectScene(app))
    app.step(DT)
    tap_button(app, sel, "mode_mimic")
    cap = app.top
    assert isinstance(cap, PhotoCaptureScene)
    assert not cap.worker.threaded  # frames pumped with the game time (camera_threaded)
    steps(app, 0.1)
    assert cap.stage == "calibrate"  # "First, make a calm face"
    tap_button(app, cap, "skip_calibration")  # the astronaut has no calm face to give
    assert cap.stage == "live"
    tap_button(app, cap, "take_photo")
    assert cap.stage == "countdown" and cap.countdown.number == 3
    steps(app, 1.5)
    assert cap.stage == "countdown" and cap.countdown.number == 2
    steps(app, 1.6)
    assert cap.stage == "review" and cap.snap is not None
    tap_button(app, cap, "use_photo")
    app.step(DT)
    scene = app.top
    assert isinstance(scene, MimicScene)
    steps(app, 0.1)
    return scene


from analysis.frames import StillSource  # noqa: E402


def test_modes_are_on_the_mode_select_screen(mapp):
    from game.scenes.mode_select import ModeSelectScene

    sel = mapp.push(ModeSelectScene(mapp))
    mapp.step(DT)
    names = {b.name for b in sel.ui.widgets if hasattr(b, "name")}
    assert {"mode_build", "mode_mimic", "mode_mirror"} <= names


def test_countdown_photo_becomes_the_panel_background(mapp):
    scene = take_photo(mapp)
    photo = scene.photo
    assert photo.source == "camera" and photo.mirrored and photo.has_face
    bg = scene.panel.background()
    assert bg.get_size() == scene.sketch_rect.size
    import pygame

    px = pygame.surfarray.array3d(bg).astype(float)  # (w, h, 3)
    # the photo, not the plain face drawing: skin tones and a wide spread of values
    assert px.std() > 25
    assert px[..., 0].mean() > px[..., 2].mean()  # skin is redder than blue
    # aligned: brows on the brow canvases, mouth on the mouth canvases, eyes level, and the
    # photo shown like the mirror the child saw (the subject's right eye on the right)
    from engine.character import SEMANTIC_POINTS
    from game.camera.photo_panel import alignment, shown_points

    rig = scene.editor.rig
    m = alignment(photo, rig, (400, 400))
    pts = shown_points(photo)
    panel = pts @ m[:, :2].T + m[:, 2]
    idx = {n: i for i, n in enumerate(SEMANTIC_POINTS)}
    brows = panel[[i for n, i in idx.items() if n.startswith("brow_")]].mean(axis=0)
    canv = [rig.region(r).canvas for r in ("brow_R", "brow_L")]
    assert brows[1] == pytest.approx(400 * np.mean([(c.y0 + c.y1) / 2 for c in canv]), abs=0.5)
    assert brows[0] == pytest.approx(200, abs=0.5)
    eye_r = panel[[idx["eye_inner_R"], idx["eye_outer_R"]]].mean(axis=0)
    eye_l = panel[[idx["eye_inner_L"], idx["eye_outer_L"]]].mean(axis=0)
    assert abs(eye_r[1] - eye_l[1]) < 6  # levelled
    assert eye_r[0] > 200 > eye_l[0]  # mirrored: the subject's right eye on the screen's right
    for side, eye in (("brow_R", eye_l), ("brow_L", eye_r)):  # each eye under a brow canvas
        c = rig.region(side).canvas
        assert 400 * c.x0 < eye[0] < 400 * c.x1


def test_meter_follows_the_sketch_towards_the_photo(mapp):
    from game.cli.play import canvas_stroke_points

    scene = take_photo(mapp)
    assert scene.score is not None
    start = scene.score.areas["mouth"]
    drag(mapp, canvas_stroke_points(scene, "mouth_upper", "smile"))
    steps(mapp, 0.1)
    smiled = scene.score.areas["mouth"]
    assert smiled > start + 10, (start, smiled)  # the astronaut smiles: a smile gets closer
    assert scene.meter.target["mouth"] == pytest.approx(smiled)
    drag(mapp, canvas_stroke_points(scene, "mouth_upper", "frown"))
    steps(mapp, 0.1)
    frowned = scene.score.areas["mouth"]
    assert frowned < smiled - 10
    steps(mapp, 2.0)  # the bars ease to the score
    assert scene.meter.shown["mouth"] == pytest.approx(frowned, abs=1.0)
    log = mapp.event_log
    assert log.count("attempt_start") == 1
    scores = [e for e in log.events if e["kind"] == "attempt_score" and e["mode"] == "mimic"]
    assert len(scores) >= 2
    assert any(abs(e["mouth"] - round(smiled, 2)) < 0.01 for e in scores)


def test_a_good_match_is_logged_with_its_time(mapp):
    from game.cli.play import canvas_stroke_points

    scene = take_photo(mapp)
    before = scene.score.overall
    scene.threshold = before + 5  # reachable with one smile, not without
    steps(mapp, 1.0)
    assert mapp.event_log.count("attempt_success") == 0
    drag(mapp, canvas_stroke_points(scene, "mouth_upper", "smile"))
    steps(mapp, 0.1)
    assert scene.score.overall >= scene.threshold
    ok = [e for e in mapp.event_log.events if e["kind"] == "attempt_success"]
    assert len(ok) == 1 and ok[0]["time_to_success"] >= 1.0
    assert scene.celebrate > 0
    tap_button(mapp, scene, "back")
    end = [e for e in mapp.event_log.events if e["kind"] == "attempt_end"][-1]
    assert end["success"] is True and end["mode"] == "mimic"
    assert end["time_to_success"] == ok[0]["time_to_success"]
    assert end["best"] >= scene.threshold


def test_no_camera_a_photo_file_is_chosen(make_app, tmp_path, monkeypatch):
    import cv2

    from game.scenes.mimic import MimicScene
    from game.scenes.photo_capture import PhotoCaptureScene
    from game.scenes.photo_picker import PhotoPickerScene

    photos = tmp_path / "photos"
    photos.mkdir()
    cv2.imwrite(str(photos / "me.png"), astronaut_bgr())
    monkeypatch.setenv("BUILDAFACE_PHOTOS_DIR", str(photos))
    app = make_app(provider=MeasuredProvider())
    app.state["camera_factory"] = no_camera
    cap = app.push(PhotoCaptureScene(app, threaded=False))
    steps(app, 0.1)
    assert cap.stage == "no_camera"
    assert not cap.shoot_button.enabled and cap.pick_button.toggled
    tap_button(app, cap, "choose_photo")
    picker = app.top
    assert isinstance(picker, PhotoPickerScene)
    app.step(DT)
    assert picker.items[0].name == "me.png"
    assert picker.tiles[0][1].image is not None  # the thumbnail was loaded
    tap_button(app, picker, "photo_0")
    steps(app, 0.05)
    scene = app.top
    assert isinstance(scene, MimicScene)
    assert scene.photo.source == "me.png" and not scene.photo.mirrored
    assert scene.score is not None
    assert app.event_log.count("photo_taken") == 1


def test_camera_unplugged_mid_countdown_and_back(make_app):
    from game.camera.texts import camera_message
    from game.scenes.photo_capture import PhotoCaptureScene

    app = make_app(provider=MeasuredProvider())
    src = FlakySource(astronaut_bgr())
    cap = app.push(PhotoCaptureScene(app, threaded=False, source=src, calibrate=False))
    steps(app, 0.1)
    tap_button(app, cap, "take_photo")
    steps(app, 1.0)
    src.unplug()
    steps(app, 3.0)
    assert cap.stage == "no_camera" and cap.snap is None  # no photo of nothing
    assert "Plug it back in" in camera_message(src.state)
    app.screenshot(app.data_dir / "lost.png")
    src.plug()
    steps(app, 0.1)
    assert cap.stage == "live"
    states = [e["state"] for e in app.event_log.events if e["kind"] == "camera_state"]
    assert states == ["ok", "camera lost", "ok"]
    tap_button(app, cap, "back")
    assert src.closed


def test_photo_without_a_face_is_kind(make_app, tmp_path):
    import cv2

    from game.scenes.photo_capture import PhotoCaptureScene

    app = make_app(provider=MeasuredProvider())
    wall = np.full((480, 640, 3), 200, np.uint8)
    wall_camera = StillSource(wall, repeat=True)
    cap = app.push(PhotoCaptureScene(app, threaded=False, source=wall_camera, calibrate=False))
    steps(app, 0.1)
    assert cap.result.gate.value == "no face" and cap.stage == "live"  # the prompt is drawn
    steps(app, 0.1)
    tap_button(app, cap, "take_photo")
    steps(app, 3.2)
    tap_button(app, cap, "use_photo")
    steps(app, 0.05)
    assert app.top is cap and cap.stage == "review"  # stays: take another
    assert "can't find a face" in cap.problem
    # a chosen file without a face is still playable: the meter says why it rests
    path = tmp_path / "wall.png"
    cv2.imwrite(str(path), wall)
    cap.use_file(path)
    steps(app, 0.05)
    scene = app.top
    assert scene.name == "mimic" and scene.score is None
    assert scene.meter.waiting and scene.meter.message == "No face in this photo"


class FakeRunner:
    """The storage layer's SessionRunner interface, in memory."""

    def __init__(self, may_save: bool) -> None:
        from game.storage.models import SessionConfig

        self.config = SessionConfig(difficulty=55.0, photos_allowed=may_save)
        self.may_save_photos = may_save
        self.ended = False
        self.calls: list = []

    def begin_attempt(self, mode, emotion=None, target_pose=None):
        self.calls.append(("begin", mode, emotion, target_pose))

    def score(self, overall, brows=None, eyes=None, mouth=None):
        self.calls.append(("score", overall))
        return overall >= self.config.difficulty

    def end_attempt(self, success=None, status="done"):
        self.calls.append(("end", success, status))

    def save_photo(self, png, note=""):
        self.calls.append(("photo", png[:8], note))


@pytest.mark.parametrize("consent", [False, True])
def test_photos_are_saved_only_with_consent(mapp, consent):
    runner = FakeRunner(consent)
    mapp.state["therapist_session"] = runner
    scene = take_photo(mapp)
    assert scene.threshold == 55.0  # the session's difficulty
    saved = [c for c in runner.calls if c[0] == "photo"]
    if consent:
        assert saved == [("photo", b"\x89PNG\r\n\x1a\n", "mimic")]
    else:
        assert saved == []
    assert ("begin", "mimic", "happy", "photo:camera") in runner.calls  # closest preset: joy
    files = [p for p in mapp.data_dir.rglob("*") if p.suffix.lower() in (".png", ".jpg")]
    assert files == []  # never written by the game itself
    tap_button(mapp, scene, "back")
    assert runner.calls[-1][0] == "end"


def test_screenshots(mapp, tmp_path):
    """Both screens at 1280x720 (BUILDAFACE_SHOTS=DIR also copies them there)."""
    import os
    import shutil

    from game.cli.play import canvas_stroke_points

    out = tmp_path / "shots"
    scene = take_photo(mapp)
    drag(mapp, canvas_stroke_points(scene, "mouth_upper", "smile"))
    drag(mapp, canvas_stroke_points(scene, "brow_R", "raise"))
    steps(mapp, 2.0)
    mapp.screenshot(out / "mimic_sketch.png")
    scene.new_photo()
    cap = mapp.top
    assert not cap.worker.threaded
    steps(mapp, 0.1)
    tap_button(mapp, cap, "skip_calibration")
    tap_button(mapp, cap, "take_photo")
    steps(mapp, 1.2)
    mapp.screenshot(out / "mimic_countdown.png")
    cap.open_picker()
    steps(mapp, 0.1)
    mapp.screenshot(out / "mimic_picker.png")
    import pygame

    for p in out.iterdir():
        img = pygame.image.load(str(p))
        assert img.get_size() == (1280, 720)
    dest = os.environ.get("BUILDAFACE_SHOTS")
    if dest:
        for p in out.iterdir():
            shutil.copy(p, dest)


def test_a_calm_face_first_calibrates_the_photo(mapp):
    """With the calibration the photo is measured against the child's own calm face: here the
    calm face is the very smile that is then photographed (a judge that takes any still face),
    so the photo reads as neutral and the unposed avatar matches it (without calibration it
    does not: see the tests above)."""
    from game.camera.calibration import HOLD_STILL_S, INTRO_S
    from game.scenes.mimic import MimicScene
    from game.scenes.photo_capture import PhotoCaptureScene
    from tests.game.test_mirror import accept_any

    cap = mapp.push(PhotoCaptureScene(mapp, threaded=False))
    cap.calibration.judge = accept_any  # the astronaut's smile taken as her calm face
    steps(mapp, INTRO_S + HOLD_STILL_S / 2)
    assert cap.stage == "calibrate" and 0.3 < cap.calibration.progress < 0.7
    assert not cap.shoot_button.visible  # the photo comes after the calm face
    assert cap.preview_rect == cap.calm_preview_rect  # beside the avatar's calm face
    assert cap.avatar_rect.right < cap.preview_rect.left
    steps(mapp, HOLD_STILL_S / 2 + 0.3)
    assert cap.stage == "live" and mapp.event_log.count("calibrated") == 1
    assert cap.preview_rect == cap.full_preview_rect
    tap_button(mapp, cap, "take_photo")
    steps(mapp, 3.2)
    tap_button(mapp, cap, "use_photo")
    steps(mapp, 0.05)
    scene = mapp.top
    assert isinstance(scene, MimicScene)
    from analysis.features import FEATURE_INDEX as F

    rel = scene.photo.relative
    smile = [rel[F["lip_corner_lift_R"]], rel[F["lip_corner_lift_L"]]]
    assert max(abs(v) for v in smile) < 0.1  # 1.3 ranges against the prior neutral
    assert rel[F["mouth_open"]] < 0.4  # a neutral keeps a closed mouth: parted lips stay
    assert scene.score.overall > 80, scene.score.overall
    steps(mapp, 1.0)
    assert mapp.event_log.count("attempt_success") == 0  # nothing done yet: never a success


def test_the_calm_face_step_shows_the_avatar_and_refuses_a_smile(mapp):
    import pygame

    from game.camera.calibration import HOLD_STILL_S, INTRO_S
    from game.scenes.photo_capture import PhotoCaptureScene

    cap = mapp.push(PhotoCaptureScene(mapp, threaded=False))
    steps(mapp, INTRO_S + HOLD_STILL_S / 2)
    assert cap.stage == "calibrate"
    mapp.draw()
    shot = pygame.surfarray.array3d(mapp.screen)
    from game.widgets import theme

    ar = cap.avatar_rect
    panel = shot[ar.x + 30 : ar.right - 30, ar.y + 30 : ar.bottom - 30].astype(int)
    drawn = np.abs(panel - np.array(theme.AVATAR_BG)).max(axis=2) > 30
    assert drawn.mean() > 0.25  # the avatar's face fills the panel beside the camera
    steps(mapp, HOLD_STILL_S / 2 + 0.3)
    assert cap.calibration.state == "refused" and cap.stage == "calibrate"
    assert "calm face" in cap.calibration.message()
    assert not cap.shoot_button.visible  # no photo before a calm face (or a grown-up's skip)
    tap_button(mapp, cap, "skip_calibration")
    assert cap.stage == "live" and not cap.redo_button.visible  # skipped: nothing to redo
    assert cap.worker.neutral.source == "prior"


def test_meter_eases_and_lights_stars_as_the_bar_reaches_them(app):
    from game.widgets.meter import STARS, Meter, stars_for

    assert [stars_for(v) for v in (None, 0, 39.9, 40, 61, 80, 100)] == [0, 0, 0, 1, 2, 3, 3]
    m = Meter((0, 0, 400, 120))
    m.set_scores({"brows": 90, "eyes": 50, "mouth": 10})
    m.update(DT)
    assert 0 < m.shown["brows"] < 20 and m.stars_earned("brows") == 0  # still filling
    for _ in range(120):
        m.update(DT)
    assert m.shown["brows"] == pytest.approx(90, abs=0.5)
    assert [m.stars_earned(a) for a in ("brows", "eyes", "mouth")] == [3, 1, 0]
    assert m.total_stars == 4 and STARS == (40.0, 60.0, 80.0)
    m.wait("I can't see you")
    for _ in range(60):
        m.update(DT)
    assert m.waiting and all(v is None for v in m.target.values())
    assert m.shown["brows"] == pytest.approx(90, abs=0.5)  # rests (dimmed), never drops to 0
    m.draw(app.screen)  # draws without a score
    m.set_scores({"brows": 30, "eyes": 50, "mouth": 10})
    for _ in range(120):
        m.update(DT)
    assert m.stars_earned("brows") == 0  # a star goes out again when the score drops


# --- real labelled faces (../shared/data/faces): the meter follows the expression -----------
def faces_dir():
    import os
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    return Path(os.environ.get("BUILDAFACE_FACES", root.parent / "shared" / "data" / "faces"))


def labelled_faces() -> dict:
    """person -> emotion -> [file], from labels.csv; skips the test when the photos are absent."""
    import csv
    from collections import defaultdict

    labels = faces_dir() / "labels.csv"
    if not labels.is_file():
        pytest.skip(f"the labelled photos are not at {faces_dir()} (set BUILDAFACE_FACES)")
    out: dict = defaultdict(lambda: defaultdict(list))
    with open(labels, encoding="utf-8", newline="") as fh:
        for row in csv.DictReader(fh):
            out[row["person"]][row["emotion"]].append(row["file"])
    return out


def webcam_frame(file: str) -> np.ndarray:
    """A labelled photo as a 640×480 webcam frame (scaled to the frame's height, centred)."""
    import cv2

    img = cv2.imread(str(faces_dir() / "images" / file))
    assert img is not None, file
    h, w = img.shape[:2]
    img = cv2.resize(img, (round(w * 480 / h), 480), interpolation=cv2.INTER_CUBIC)[:, :640]
    frame = np.full((480, 640, 3), 128, np.uint8)
    x0 = (640 - img.shape[1]) // 2
    frame[:, x0 : x0 + img.shape[1]] = img
    return frame


class PhotoCamera:
    """A file-backed camera showing one photo until ``show`` puts up another."""

    def __init__(self, frame) -> None:
        from analysis.frames import SourceState

        self.frame = frame
        self.state = SourceState.OK

    def show(self, frame) -> None:
        self.frame = frame

    def read(self):
        return self.frame

    def close(self) -> None:
        pass


def preset_strokes(scene, name: str) -> list[list[tuple[float, float]]]:
    """Window-pixel strokes along each canvas curve of the preset ``name``: what a child
    drawing that expression on the sketch panel draws."""
    from engine.curve import Curve

    rig = scene.editor.rig
    out = []
    for region, curve in scene.app.provider.preset(name).curves.items():
        if curve.kind != "canvas":
            continue
        pts = Curve(curve.points).sample(24)
        px = scene.panel.canvas_points_px(rig.region(region).canvas, pts)
        out.append([(float(x), float(y)) for x, y in px])
    return out


def draw_preset(app, scene, name: str) -> None:
    tap_button(app, scene, "reset")
    for stroke in preset_strokes(scene, name):
        drag(app, stroke)
    steps(app, 0.1)


@pytest.fixture
def girl_app(make_app):
    from game.app import CharacterProvider

    app = make_app(provider=CharacterProvider())
    app.state["character"] = "girl"
    app.state["camera_factory"] = lambda: StillSource(astronaut_bgr(), repeat=True)
    app.state["camera_threaded"] = False
    return app


def test_the_match_and_the_stars_come_from_the_fitted_distribution(girl_app):
    from analysis.fitted import load_model
    from game.camera.match import MATCH_FRACTION, STAR_FRACTIONS

    # Mimic's meter is the geometry alone (a drawn pose has no posterior): its own distribution
    dist = load_model().geometry_distribution
    scene = take_photo(girl_app)
    assert scene.threshold == pytest.approx(dist.threshold_for(MATCH_FRACTION), abs=0.1)
    assert dist.fraction_same_reaching(scene.threshold) == pytest.approx(2 / 3, abs=0.02)
    assert dist.fraction_other_reaching(scene.threshold) < 0.2  # other emotions rarely do
    stars = scene.meter.stars
    assert stars[1] == scene.threshold  # the second star is the match
    assert [round(dist.fraction_same_reaching(s), 2) for s in stars] == pytest.approx(
        STAR_FRACTIONS, abs=0.02
    )


def test_ordinary_strokes_reproducing_the_photo_reach_the_match(girl_app):
    """The astronaut smiles (a broad open smile, the eyes smiling too): on the shipped girl,
    one ordinary smile stroke comes close with "smile more" as the hint (it scored 32 before
    the fitted scoring), that stroke exaggerated with the slider comes closer, the smiling eyes
    drawn as well reach the match, the joy preset's strokes score well above it, the other
    emotions' strokes stay below it, and doing nothing never counts."""
    from game.cli.play import canvas_stroke_points

    scene = take_photo(girl_app)
    assert scene.score.overall < scene.threshold  # the unposed face is no match for a smile
    steps(girl_app, 1.0)
    assert girl_app.event_log.count("attempt_success") == 0
    drag(girl_app, canvas_stroke_points(scene, "mouth_upper", "smile"))
    steps(girl_app, 0.1)
    one = scene.score.overall  # one smile stroke: 61.8 (it was 32 before the fitted scoring)
    assert 55 < one < scene.threshold, one
    hint = scene.score.hint
    assert hint.feature == "lip_corner_lift" and hint.direction > 0, hint  # "smile more"
    assert girl_app.event_log.count("attempt_success") == 0
    # the exaggeration slider on that smile (at its top): 72.7 (before the fitted scoring the
    # slider's maximum gave 58 < 60: no child could succeed)
    r = scene.slider.rect
    drag(girl_app, [(r.centerx, r.bottom - r.w // 2 - i * (r.h - r.w // 2) / 7) for i in range(8)])
    steps(girl_app, 0.1)
    assert scene.score.overall > one + 8, (scene.score.overall, one)
    # the smiling eyes too (a smile stroke on each lid): 76.1 against the match of 74.5
    for lid in ("lid_R", "lid_L"):
        drag(girl_app, canvas_stroke_points(scene, lid, "smile"))
        steps(girl_app, 0.1)
    assert scene.score.overall >= scene.threshold, scene.score.overall
    assert scene.celebrate > 0 and girl_app.event_log.count("attempt_success") == 1
    scores = {}
    for name in ("joy", "surprise", "sadness", "anger", "fear", "disgust"):
        draw_preset(girl_app, scene, name)
        scores[name] = scene.score.overall
    assert scores["joy"] >= scene.threshold + 10, scores
    assert max(v for k, v in scores.items() if k != "joy") < scene.threshold, scores


def test_the_photos_own_emotion_celebrates_on_real_photos(girl_app):
    """Real people's photos (../shared/data/faces) in Mimic, as photo files (the fitted prior
    neutral): the avatar posed as the preset of the photo's emotion (what the preset-like
    strokes above draw) scores clearly higher than another emotion's pose, and a happy photo
    celebrates the joy pose."""
    from game.camera.photo import load_photo
    from game.scenes.mimic import MimicScene

    faces = labelled_faces()
    people = sorted(p for p, e in faces.items() if e["happiness"] and e["surprise"])[:10]
    provider = girl_app.provider
    results = []
    for person in people:
        for emotion, preset, other in (("happiness", "joy", "surprise"),
                                       ("surprise", "surprise", "joy")):  # fmt: skip
            photo = load_photo(faces_dir() / "images" / faces[person][emotion][0])
            if not photo.has_face:
                continue
            scene = girl_app.push(MimicScene(girl_app, photo))
            girl_app.step(DT)
            scores = {}
            for name in (other, preset):
                scene.editor.load_preset(name, provider.preset(name))
                girl_app.step(DT)
                scores[name] = scene.score.overall
            ok = [e for e in girl_app.event_log.events if e["kind"] == "attempt_success"]
            results.append((person, emotion, scores[preset], scores[other], len(ok)))
            threshold = scene.threshold
            girl_app.pop()
            girl_app.event_log.events.clear()
    happy = [r for r in results if r[1] == "happiness"]
    surprised = [r for r in results if r[1] == "surprise"]
    assert len(happy) >= 8 and len(surprised) >= 8, results  # faces found in most photos
    assert np.mean([r[2] > r[3] + 10 for r in happy]) >= 0.8, happy
    assert np.mean([r[2] >= threshold for r in happy]) >= 0.6, happy  # the joy pose matches
    assert np.mean([r[4] >= 1 for r in happy]) >= 0.6, happy
    # surprise is weaker on these small web photos as stills (noisy labels, the fitted
    # placement: 5 of these 10 measured); the surprise pose still wins on a good share
    assert np.mean([r[2] > r[3] for r in surprised]) >= 0.4, surprised
