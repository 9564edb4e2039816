"""Mimic your picture (thesis §4.5): take a photo of your own face, then sketch the avatar
into the same expression. The photo is the sketch panel's background (the reference image of
§3.6.2), aligned so its brows and mouth sit on the brow and mouth canvases; a meter shows how
close the avatar is to the photo, per area, with stars.

Three scenes:
- :class:`PhotoCaptureScene`: a live (mirrored) preview and a 3-2-1 countdown that takes the
  photo; with no camera (or the camera busy or unplugged) a kind card and the photo picker.
- :class:`PhotoPickerScene`: big thumbnails of the image files in the photo folders
  (``$BUILDAFACE_PHOTOS_DIR``, ``<data dir>/photos``, the user's Pictures folder) and a sample
  photo when scikit-image is installed.
- :class:`MimicScene`: Build-a-Face (the same sketch interface) with the photo as background
  and the meter in the top bar instead of the preset buttons.

Photos stay in memory. A photo is written only when a therapist's session allows it (the
session's "photos allowed" and the child's photo consent, ``SessionRunner.may_save_photos``)."""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pygame

from game.i18n import _
from game.scenes.base import UIScene
from game.scenes.build_a_face import BuildAFaceScene
from game.scenes.camera_common import (
    PRESET_EMOTION,
    AnalysisWorker,
    AttemptLog,
    Countdown,
    Job,
    camera_message,
    camera_threaded,
    draw_card,
    draw_wrapped,
    face_message,
    frame_surface,
    make_analyzer,
    match_threshold,
    open_camera,
    shared_tracker,
    source_ok,
    therapist_session,
)
from game.widgets import theme
from game.widgets.icons import icon
from game.widgets.meter import Meter
from game.widgets.sketch_panel import SketchPanel

log = logging.getLogger(__name__)

ENV_PHOTOS = "BUILDAFACE_PHOTOS_DIR"
SAMPLE = "sample:astronaut"
PHOTO_LIMIT = 48  # the newest this many photos are offered
BACKGROUND_FADE = 0.28  # the photo is blended this much towards the panel colour
CALIBRATION_FRAMES = 30  # "make a calm face" before the photo (about a second)


# --- photos -----------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Photo:
    """A photo in memory. ``image`` is BGR (H, W, 3) uint8 as taken (never flipped);
    ``mirrored``: it is shown flipped (a webcam photo looks like the mirror the child saw),
    which also decides how sides are paired in the score; ``result`` the analysis
    (FrameResult: face, relative features) or None when no face was found."""

    image: np.ndarray
    mirrored: bool
    source: str  # "camera", "sample" or a file name
    result: object | None = None

    @property
    def has_face(self) -> bool:
        r = self.result
        return r is not None and r.face is not None and r.relative is not None

    @property
    def relative(self) -> np.ndarray | None:
        return self.result.relative if self.has_face else None


def analyze_photo(image: np.ndarray, mirrored: bool, source: str, neutral=None) -> Photo:
    """Find the face in ``image`` (BGR) and its features, relative to ``neutral`` (the child's
    calibrated calm face) or, for a lone photo, the prior neutral."""
    from analysis.pipeline import analyze_image

    result = analyze_image(image, tracker=shared_tracker(), neutral=neutral, mirrored=mirrored)
    return Photo(image, mirrored, source, result if result.face is not None else None)


def sample_photo() -> np.ndarray | None:
    """scikit-image's astronaut (BGR), or None when scikit-image is not installed."""
    try:
        from skimage import data
    except ImportError:
        return None
    try:
        return np.ascontiguousarray(data.astronaut()[..., ::-1])
    except (OSError, ValueError) as exc:
        log.info("sample photo unavailable: %s", exc)
        return None


def load_photo(path: str | Path) -> Photo:
    """Load and analyse a photo file (or :data:`SAMPLE`). Raises ValueError / OSError with a
    message naming the file when it cannot be read."""
    from analysis.frames import load_image

    if str(path) == SAMPLE:
        img = sample_photo()
        if img is None:
            raise ValueError("the sample photo needs scikit-image")
        return analyze_photo(img, False, "sample")
    img = load_image(path)
    return analyze_photo(img, False, Path(path).name)


def photo_folders(app) -> list[Path]:
    out = []
    env = os.environ.get(ENV_PHOTOS, "").strip()
    if env:
        out.append(Path(env))
    out.append(Path(app.data_dir) / "photos")
    if not env:
        try:
            from platformdirs import user_pictures_dir

            out.append(Path(user_pictures_dir()))
        except (ImportError, OSError, ValueError) as exc:
            log.info("no Pictures folder: %s", exc)
    return out


def list_photos(folders, limit: int = PHOTO_LIMIT) -> list[Path]:
    """Image files directly inside ``folders``, newest first (unreadable folders skipped)."""
    from analysis.frames import IMAGE_SUFFIXES

    found: dict[Path, float] = {}
    for folder in folders:
        try:
            for p in Path(folder).iterdir():
                if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file():
                    found[p.resolve()] = p.stat().st_mtime
        except OSError:
            continue
    return sorted(found, key=lambda p: (-found[p], p.name))[:limit]


def thumbnail(path, size: tuple[int, int]) -> np.ndarray:
    """A small RGB (h, w, 3) image of a photo file (or the sample), centre-cropped."""
    import cv2

    if str(path) == SAMPLE:
        img = sample_photo()
        if img is None:
            raise ValueError("no sample photo")
    else:
        data = np.fromfile(str(path), dtype=np.uint8)
        img = cv2.imdecode(data, cv2.IMREAD_REDUCED_COLOR_4) if data.size else None
        if img is None or min(img.shape[:2]) < 8:
            img = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
        if img is None:
            raise ValueError(f"{path}: not an image")
    w, h = size
    fh, fw = img.shape[:2]
    scale = max(w / fw, h / fh)
    cw, ch = min(fw, int(w / scale)), min(fh, int(h / scale))
    x0, y0 = (fw - cw) // 2, (fh - ch) // 2
    small = cv2.resize(img[y0 : y0 + ch, x0 : x0 + cw], (w, h), interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(small[..., ::-1])


def _region_centre(rig, words: tuple[str, ...]) -> np.ndarray | None:
    cs = [
        ((r.canvas.x0 + r.canvas.x1) / 2, (r.canvas.y0 + r.canvas.y1) / 2)
        for r in rig.regions
        if any(w in r.name for w in words)
    ]
    return np.mean(cs, axis=0) if cs else None


def shown_points(photo: Photo) -> np.ndarray | None:
    """The photo's semantic points (S, 2) in the pixels of the image as shown (flipped when
    ``mirrored``), or None without a face."""
    if not photo.has_face:
        return None
    pts = np.asarray(photo.result.face.points, np.float64).copy()
    if photo.mirrored:
        pts[:, 0] = photo.image.shape[1] - 1 - pts[:, 0]
    return pts


def alignment(photo: Photo, rig, size: tuple[int, int]) -> np.ndarray:
    """The (2, 3) similarity from the shown photo's pixels to the panel's pixels: the mean of
    the brow points lands on the centre of the brow canvases, the mouth's centre on the centre
    of the mouth canvases, both on the panel's middle line (so the face is upright). Without a
    face: the photo centre-cropped."""
    from engine.character import SEMANTIC_POINTS

    w, h = int(size[0]), int(size[1])
    fh, fw = photo.image.shape[:2]
    brow_c = _region_centre(rig, ("brow",))
    mouth_c = _region_centre(rig, ("mouth", "lip"))
    pts = shown_points(photo)
    if pts is not None and brow_c is not None and mouth_c is not None:
        idx = {n: i for i, n in enumerate(SEMANTIC_POINTS)}
        brows = pts[[i for n, i in idx.items() if n.startswith("brow_")]].mean(axis=0)
        mouth = pts[[idx[n] for n in ("mouth_corner_R", "mouth_corner_L", "lip_top", "lip_bottom")]]
        p1, p2 = complex(*brows), complex(*mouth.mean(axis=0))
        q1 = complex(0.5 * w, brow_c[1] * h)
        q2 = complex(0.5 * w, mouth_c[1] * h)
        if abs(p2 - p1) > 1e-6:
            z = (q2 - q1) / (p2 - p1)
            t = q1 - z * p1
            return np.array([[z.real, -z.imag, t.real], [z.imag, z.real, t.imag]], np.float64)
    scale = max(w / fw, h / fh)
    return np.array([[scale, 0, (w - fw * scale) / 2], [0, scale, (h - fh * scale) / 2]])


def photo_background(photo: Photo, rig, size: tuple[int, int]) -> np.ndarray:
    """The sketch panel's background: the photo (flipped when shown mirrored) placed by
    :func:`alignment`, softened towards the panel colour so canvases and curves stay clear.
    RGBA (h, w, 4) uint8."""
    import cv2

    w, h = int(size[0]), int(size[1])
    img = np.ascontiguousarray(photo.image[:, ::-1] if photo.mirrored else photo.image)
    m = alignment(photo, rig, size)
    panel = tuple(int(c) for c in theme.PANEL[::-1])  # BGR
    out = cv2.warpAffine(img, m, (w, h), flags=cv2.INTER_AREA, borderMode=cv2.BORDER_CONSTANT,
                         borderValue=panel)  # fmt: skip
    soft = out.astype(np.float32) * (1 - BACKGROUND_FADE) + np.array(panel) * BACKGROUND_FADE
    rgba = np.empty((h, w, 4), np.uint8)
    rgba[..., :3] = np.clip(soft[..., ::-1], 0, 255).astype(np.uint8)
    rgba[..., 3] = 255
    return rgba


def closest_emotion(photo: Photo, features, presets: dict) -> str | None:
    """The preset pose whose avatar features are closest to the photo's (its emotion name)."""
    from analysis.scoring import compare

    if features is None or not photo.has_face or not presets:
        return None
    best, best_s = None, -1.0
    for name, pose in presets.items():
        try:
            s = compare(features.target(pose).relative, photo.relative, photo.mirrored).overall
        except (ValueError, KeyError) as exc:
            log.info("preset %s not compared: %s", name, exc)
            continue
        if s > best_s:
            best, best_s = name, s
    return best


def photo_png(image: np.ndarray) -> bytes:
    import cv2

    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise ValueError("the photo could not be encoded")
    return buf.tobytes()


# --- taking the photo ------------------------------------------------------------------------
class PhotoCaptureScene(UIScene):
    """Live preview + 3-2-1. ``on_photo(photo)``: what to do with the photo (default: open
    :class:`MimicScene` in this scene's place)."""

    name = "mimic_photo"

    def __init__(
        self, app, on_photo=None, *, threaded: bool = True, source=None, calibrate: bool = True
    ) -> None:
        self.on_photo = on_photo
        self.threaded = threaded
        self.worker = AnalysisWorker(
            source if source is not None else open_camera(app),
            lambda: make_analyzer(mirrored=True),
            threaded=threaded,
        )
        if calibrate:
            self.worker.control(lambda a: a.start_calibration(CALIBRATION_FRAMES))
        self.calibrated = not calibrate
        self.countdown = Countdown()
        self.frame: np.ndarray | None = None
        self.result = None
        self.snap: np.ndarray | None = None
        self.job: Job | None = None
        self.problem = ""
        self._surf = None
        self._surf_id = None
        self._closed = False
        self._camera_state = None
        super().__init__(app)

    @property
    def source(self):
        return self.worker.source

    @property
    def camera_ok(self) -> bool:
        return source_ok(self.source)

    @property
    def face_ok(self) -> bool:
        return self.result is not None and self.result.gate.value == "ok"

    @property
    def stage(self) -> str:
        if self.job is not None:
            return "working"
        if self.snap is not None:
            return "review"
        if self.countdown.running:
            return "countdown"
        if not self.camera_ok:
            return "no_camera"
        if self.frame is None:
            return "starting"
        return "live" if self.calibrated else "calibrate"

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        m = self.px(16)
        b = self.px(72)
        big = self.px(104)
        self.back_button(m, b)
        top = b + 2 * m
        ph = h - top - big - 3 * m
        pw = min(w - 2 * m, ph * 4 // 3)
        self.preview_rect = pygame.Rect((w - pw) // 2, top, pw, ph)
        y = self.preview_rect.bottom + m + self.px(4)
        cx = w // 2
        self.shoot_button = self.button(
            pygame.Rect(cx - big - m, y, big, big), "camera", self.start_countdown,
            name="take_photo", fill=theme.PEACH_SOFT, radius=big // 2, sound="tap",
        )  # fmt: skip
        self.pick_button = self.button(
            pygame.Rect(cx + m, y, big, big), "folder", self.open_picker, name="choose_photo",
            radius=big // 2,
        )  # fmt: skip
        self.again_button = self.button(
            pygame.Rect(cx - big - m, y, big, big), "reset", self.again, name="again",
            radius=big // 2,
        )  # fmt: skip
        self.use_button = self.button(
            pygame.Rect(cx + m, y, big, big), "check", self.use_snap, name="use_photo",
            fill=theme.GREEN_SOFT, radius=big // 2, sound="save",
        )  # fmt: skip
        self.skip_button = self.button(
            pygame.Rect(cx - big // 2, y, big, big), "next", self.skip_calibration,
            name="skip_calibration", radius=big // 2,
        )  # fmt: skip
        self._sync()

    def _sync(self) -> None:
        stage = self.stage
        review = stage in ("review", "working")
        self.skip_button.visible = stage == "calibrate"
        self.shoot_button.visible = not review and stage != "calibrate"
        self.pick_button.visible = not review and stage != "calibrate"
        self.again_button.visible = review
        self.use_button.visible = review
        self.shoot_button.enabled = stage == "live"
        self.pick_button.enabled = stage != "countdown"
        self.pick_button.toggled = stage == "no_camera"  # the way on without a camera
        self.use_button.enabled = stage == "review"
        self.again_button.enabled = stage == "review"

    # --- actions ----------------------------------------------------------------------------
    def start_countdown(self) -> None:
        if self.stage == "live":
            self.countdown.start()
            self.app.event_log.record("photo_countdown", mode="mimic")
            self._sync()

    def skip_calibration(self) -> None:
        def stop(a):
            a._calibration = None  # the prior neutral stays

        self.worker.control(stop)
        self.calibrated = True
        self.app.event_log.record("calibration_skipped", mode="mimic")
        self._sync()

    def again(self) -> None:
        self.snap = None
        self.problem = ""
        self._sync()

    def use_snap(self) -> None:
        if self.snap is None or self.job is not None:
            return
        neutral = self.worker.neutral if self.calibrated else None
        self.job = Job(self.worker.call, analyze_photo, self.snap, True, "camera", neutral,
                       threaded=self.threaded)  # fmt: skip

    def open_picker(self) -> None:
        self.countdown.cancel()
        self.app.push(PhotoPickerScene(self.app, self.use_file, threaded=self.threaded))

    def use_file(self, path) -> None:
        """A photo file (or the sample) was chosen in the picker."""
        self.snap = None
        self.job = Job(self.worker.call, load_photo, path, threaded=self.threaded)
        self._sync()

    def deliver(self, photo: Photo) -> None:
        saved = False
        runner = therapist_session(self.app)
        if photo.source == "camera" and runner is not None and runner.may_save_photos:
            try:
                runner.save_photo(photo_png(photo.image), note="mimic")
                saved = True
            except Exception as exc:  # a refused or failed save never loses the game
                log.warning("photo not saved: %s", exc)
        self.app.event_log.record(
            "photo_taken", mode="mimic", source=photo.source, face=photo.has_face, saved=saved
        )
        self.close()
        if self.on_photo is not None:
            self.app.pop()
            self.on_photo(photo)
        else:
            self.app.replace(MimicScene(self.app, photo))

    # --- lifecycle --------------------------------------------------------------------------
    def leave(self) -> None:
        if self not in self.app.scenes:
            self.close()

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.worker.close()

    def update(self, dt: float) -> None:
        super().update(dt)
        state = self.source.state
        if state is not self._camera_state:
            self._camera_state = state
            self.app.event_log.record("camera_state", mode="mimic", state=state.value)
        if not self._closed:
            if not self.worker.threaded:
                self.worker.pump(self.app.time)
            _seq, frame, result = self.worker.latest()
            if frame is not None:
                self.frame, self.result = frame, result
            if (
                not self.calibrated
                and result is not None
                and result.calibration is None
                and result.gate.value == "ok"
            ):
                self.calibrated = True
                self.app.event_log.record("calibrated", mode="mimic", frames=CALIBRATION_FRAMES)
                self.app.sounds.play("soft")
        if not self.camera_ok and self.countdown.running:
            self.countdown.cancel()
        if self.countdown.update(dt) and self.frame is not None:
            self.snap = self.frame.copy()
            self.app.sounds.play("save")
        if self.job is not None and self.job.done:
            job, self.job = self.job, None
            if job.error is not None or job.result is None:
                self.problem = _("I can't open this photo. Let's try another one!")
            elif not job.result.has_face and job.result.source == "camera":
                self.problem = _("I can't find a face in this photo. Let's try again!")
            else:
                self.deliver(job.result)
                return
        self._sync()

    # --- drawing ----------------------------------------------------------------------------
    def draw(self, surface) -> None:
        self.draw_background(surface)
        pr = self.preview_rect
        stage = self.stage
        theme.rounded(surface, pr.inflate(10, 10), theme.PANEL_EDGE, 26)
        shown = self.snap if self.snap is not None else self.frame
        if stage == "no_camera" and self.snap is None:
            draw_card(surface, pr, camera_message(self.source.state), "camera", self.s)
        elif shown is None:
            draw_card(surface, pr, _("Starting the camera..."), "camera", self.s)
        else:
            if self._surf_id is not shown:
                self._surf = frame_surface(shown, pr.size, mirrored=True)
                self._surf_id = shown
            surface.blit(self._surf, pr)
            if stage in ("live", "calibrate") and self.result is not None and not self.face_ok:
                veil = pygame.Surface(pr.size, pygame.SRCALPHA)
                veil.fill((251, 249, 243, 150))
                surface.blit(veil, pr)
                img = icon("person", self.px(96), theme.ACCENT)
                surface.blit(img, img.get_rect(center=(pr.centerx, pr.centery - self.px(30))))
                draw_wrapped(surface, face_message(self.result.gate), pr.inflate(-40, 0),
                             pr.centery + self.px(60), self.s, 34)  # fmt: skip
            if stage == "calibrate" and self.result is not None:
                prog = self.result.calibration or 0.0
                bar = pygame.Rect(pr.x + self.px(40), pr.bottom - self.px(30),
                                  pr.w - self.px(80), self.px(12))  # fmt: skip
                theme.rounded(surface, bar, (222, 232, 230), self.px(6))
                if prog > 0:
                    theme.rounded(surface, pygame.Rect(bar.x, bar.y, int(bar.w * prog), bar.h),
                                  theme.ACCENT, self.px(6))  # fmt: skip
        title = {
            "live": _("Make a face, then press the camera!"),
            "countdown": _("Hold your face..."),
            "review": _("Do you like this photo?"),
            "working": _("Looking at your photo..."),
            "no_camera": _("Choose a photo"),
            "starting": _("Starting the camera..."),
            "calibrate": _("First, make a calm face"),
        }[stage]
        if self.problem and stage == "review":
            title = self.problem
        if self.problem and stage in ("no_camera", "live"):
            title = self.problem
        draw_wrapped(surface, title, pygame.Rect(self.px(110), 0, self.size[0] - self.px(220), 10),
                     self.px(52), self.s, 36)  # fmt: skip
        if stage == "countdown":
            self._draw_count(surface)
        self.ui.draw(surface)

    def _draw_count(self, surface) -> None:
        import math

        pr = self.preview_rect
        r = self.px(86)
        c = pr.center
        disc = pygame.Surface((2 * r + 20, 2 * r + 20), pygame.SRCALPHA)
        pygame.draw.circle(disc, (251, 249, 243, 200), (r + 10, r + 10), r)
        a0 = math.pi / 2
        frac = self.countdown.fraction
        if frac > 0:
            pygame.draw.arc(disc, (*theme.ACCENT, 230), disc.get_rect().inflate(-8, -8),
                            a0, a0 + 2 * math.pi * frac, self.px(8))  # fmt: skip
        surface.blit(disc, disc.get_rect(center=c))
        theme.text(surface, str(self.countdown.number), c, self.px(130), theme.INK)


class PhotoPickerScene(UIScene):
    """Big thumbnails of the photos on this computer (and the sample photo); tap one."""

    name = "mimic_picker"
    COLS, ROWS = 4, 2

    def __init__(self, app, on_file, *, threaded: bool = True, folders=None) -> None:
        self.on_file = on_file
        self.threaded = threaded
        self.folders = list(folders) if folders is not None else photo_folders(app)
        self.items: list = list_photos(self.folders)
        if sample_photo() is not None:
            self.items.append(SAMPLE)
        self.page = 0
        self.thumbs: dict = {}
        self.jobs: dict = {}
        super().__init__(app)

    @property
    def per_page(self) -> int:
        return self.COLS * self.ROWS

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        m = self.px(16)
        b = self.px(72)
        self.back_button(m, b)
        top = b + 2 * m
        gw = w - 2 * (b + 2 * m)
        gh = h - top - m
        tw = (gw - (self.COLS - 1) * m) // self.COLS
        th = min((gh - (self.ROWS - 1) * m) // self.ROWS, tw * 3 // 4)
        self.tile_size = (tw, th)
        x0 = (w - (self.COLS * tw + (self.COLS - 1) * m)) // 2
        self.tiles = []
        start = self.page * self.per_page
        for k, item in enumerate(self.items[start : start + self.per_page]):
            r = pygame.Rect(x0 + (k % self.COLS) * (tw + m), top + (k // self.COLS) * (th + m),
                            tw, th)  # fmt: skip
            btn = self.button(r, "face", lambda it=item: self.choose(it), name=f"photo_{k}",
                              radius=18, icon_scale=0.4)  # fmt: skip
            btn.image = self.thumbs.get(item)
            self.tiles.append((item, btn))
        mid = top + gh // 2 - b // 2
        self.prev_button = self.button(pygame.Rect(m, mid, b, b), "back", self.prev_page,
                                       name="prev_page")  # fmt: skip
        self.next_button = self.button(pygame.Rect(w - m - b, mid, b, b), "next",
                                       self.next_page, name="next_page")  # fmt: skip
        self.prev_button.visible = self.page > 0
        self.next_button.visible = start + self.per_page < len(self.items)
        self._load_page()

    def _load_page(self) -> None:
        for item, _btn in self.tiles:
            if item not in self.thumbs and item not in self.jobs:
                self.jobs[item] = Job(thumbnail, item, self.tile_size, threaded=self.threaded)

    def prev_page(self) -> None:
        self.page = max(0, self.page - 1)
        self.build()

    def next_page(self) -> None:
        if (self.page + 1) * self.per_page < len(self.items):
            self.page += 1
            self.build()

    def choose(self, item) -> None:
        self.app.event_log.record(
            "photo_chosen", mode="mimic", photo="sample" if item == SAMPLE else Path(item).name
        )
        self.app.pop()
        self.on_file(item)

    def update(self, dt: float) -> None:
        super().update(dt)
        for item, job in list(self.jobs.items()):
            if job.done:
                del self.jobs[item]
                if job.result is not None:
                    img = job.result
                    surf = pygame.image.frombuffer(img.tobytes(), img.shape[1::-1], "RGB").copy()
                    self.thumbs[item] = surf
                    for it, btn in self.tiles:
                        if it == item:
                            btn.image = surf

    def draw(self, surface) -> None:
        self.draw_background(surface)
        w, _h = self.size
        if not self.items:
            folder = str(self.folders[0]) if self.folders else ""
            r = pygame.Rect(0, 0, min(w - 80, self.px(760)), self.px(360))
            r.center = (w // 2, self.size[1] // 2)
            draw_card(surface, r, _("No photos yet. Put some photos in this folder: {folder}").format(
                folder=folder), "folder", self.s)  # fmt: skip
        else:
            draw_wrapped(surface, _("Choose a photo"), pygame.Rect(self.px(110), 0, w - self.px(220), 10),
                         self.px(52), self.s, 36)  # fmt: skip
        self.ui.draw(surface)


# --- sketching the photo ----------------------------------------------------------------------
class MimicScene(BuildAFaceScene):
    """Build-a-Face over the photo, with a meter of how close the avatar is to it."""

    name = "mimic"
    attempt_mode = None  # mimic records its own attempts (camera_common.AttemptLog)

    def __init__(self, app, photo: Photo, character_id: str | None = None) -> None:
        self.photo = photo
        self.meter: Meter | None = None
        self.features = None
        self.score = None
        self.attempt: AttemptLog | None = None
        self.celebrate = 0.0
        self._scored_for = None
        self._logged_for = None
        self._closed = False
        super().__init__(app, character_id)
        self.threshold = match_threshold(app)
        self.features = self._avatar_features()
        self.set_photo(photo)

    def _avatar_features(self):
        from analysis.avatar import AvatarFeatures

        try:
            return AvatarFeatures(self.character, self._presets())
        except (ValueError, KeyError, IndexError) as exc:
            log.warning("%s cannot be measured (%s)", self.character.id, exc)
            return None

    def _presets(self) -> dict:
        try:
            return {n: self.app.provider.preset(n) for n in self.app.provider.presets()}
        except Exception as exc:
            log.info("no presets: %s", exc)
            return {}

    def _preset_names(self) -> list[str]:
        return []  # no preset buttons: the child sketches the photo's expression

    def build(self) -> None:
        super().build()
        self.panel = SketchPanel(self.sketch_rect, self._background)
        m = self.px(12)
        b = self.px(72)
        bar = self.px(84)
        y = (bar - b) // 2 + self.px(4)
        x = self.char_button.rect.right + m
        self.photo_button = self.button(
            pygame.Rect(x, y, b, b), "photo", self.new_photo, name="new_photo",
            fill=theme.PEACH_SOFT,
        )  # fmt: skip
        left = self.photo_button.rect.right + 2 * m
        right = self.undo_button.rect.left - 2 * m
        rect = pygame.Rect(left + self.px(8), y + self.px(6), right - left - self.px(16),
                           b - self.px(12))  # fmt: skip
        if self.meter is None:
            self.meter = Meter(rect, horizontal=True)
        else:
            self.meter.rect = rect
        self._scored_for = None  # measure again for the new meter

    def _background(self, size):
        return photo_background(self.photo, self.editor.rig, size)

    # --- photo and attempts ---------------------------------------------------------------
    def set_photo(self, photo: Photo) -> None:
        self._end_attempt()
        self.photo = photo
        if hasattr(self, "sketch_rect"):
            self.panel = SketchPanel(self.sketch_rect, self._background)
        self._scored_for = None
        self._logged_for = None
        self.celebrate = 0.0
        emotion = closest_emotion(photo, self.features, self._presets())
        self.attempt = AttemptLog(
            self.app, "mimic", f"photo:{photo.source}", PRESET_EMOTION.get(emotion or "")
        ).begin(self.app.time)
        self._score_now()
        if self.meter is not None:
            self.meter.snap()

    def new_photo(self) -> None:
        self.stop()
        self.app.push(
            PhotoCaptureScene(self.app, on_photo=self.set_photo, threaded=camera_threaded(self.app))
        )

    def _end_attempt(self) -> None:
        if self.attempt is not None and not self.attempt.ended:
            self.attempt.end(self.app.time, "done" if self.attempt.time_to_success else "abandoned")

    def leave(self) -> None:
        if self not in self.app.scenes and not self._closed:
            self._closed = True
            self._end_attempt()

    # --- the meter ------------------------------------------------------------------------
    def measure(self, joints):
        """The Score of the avatar posed with ``joints`` against the photo (None without a
        face in the photo or a measurable character)."""
        from analysis.scoring import compare

        if self.features is None or not self.photo.has_face:
            return None
        avatar = self.features.relative_joints(joints)
        return compare(avatar, self.photo.relative, self.photo.mirrored)

    def _score_now(self) -> None:
        key = self.anim_pose if self.anim_pose is not None else self.editor.shown_pose
        if key is self._scored_for:
            return
        self._scored_for = key
        self.score = self.measure(self.display_joints())
        if self.meter is not None:
            if self.score is None:
                msg = (
                    _("No face in this photo")
                    if not self.photo.has_face
                    else _("This character can't be measured")
                )
                self.meter.wait(msg)
            else:
                self.meter.set_scores(self.score.areas, self.score.overall)
        committed = self.editor.pose
        if self.attempt is None or self.score is None or committed is self._logged_for:
            return
        if key is not committed:  # a stroke in progress: shown, not logged
            return
        self._logged_for = committed
        self.attempt.score(self.app.time, self.score, force=True)
        if self.score.overall >= self.threshold and self.attempt.time_to_success is None:
            self.attempt.success(self.app.time)
            self.celebrate = 2.5
            self.app.sounds.play("save")

    def update(self, dt: float) -> None:
        super().update(dt)
        self._score_now()
        if self.meter is not None:
            self.meter.update(dt)
        self.celebrate = max(0.0, self.celebrate - dt)

    def draw(self, surface) -> None:
        super().draw(surface)
        if self.meter is not None:
            self.meter.draw(surface)
        if self.celebrate > 0 and self.meter is not None:
            a = min(1.0, self.celebrate / 0.6)
            img = icon("star", self.px(56), (246, 196, 92)).copy()
            img.set_alpha(int(255 * a))
            rise = self.px(30) * (2.5 - self.celebrate)
            r = self.sketch_rect
            for dx in (-0.25, 0.0, 0.25):
                surface.blit(img, img.get_rect(center=(r.centerx + dx * r.w, r.top + self.px(60)
                                                       - rise * (1 + abs(dx)))))  # fmt: skip
            draw_wrapped(surface, _("What a match!"), r, r.top + self.px(110), self.s, 40)
