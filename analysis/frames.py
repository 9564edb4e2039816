"""Frame sources (DESIGN §5): webcam, video file, folder of images, one still, frames in memory.

Every source has ``read() -> frame | None``, ``close()``, a ``state`` and is a context manager.
Frames are BGR uint8 arrays (H, W, 3), OpenCV's convention, never mirrored (mirroring is how a
preview is *shown*; see analysis.scoring for how sides are paired).

``read()`` returns None when there is no new frame: the webcam has not delivered one since the
last read, a file source has ended, or the camera is missing. ``state`` says which, so the game
can show "no camera" kindly instead of crashing."""

from __future__ import annotations

import enum
import logging
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Protocol, runtime_checkable

import cv2
import numpy as np

log = logging.getLogger(__name__)

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".webp", ".tif", ".tiff")
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v", ".mpg", ".mpeg")


class SourceState(enum.Enum):
    STARTING = "starting"  # webcam opening
    OK = "ok"  # delivering frames
    NO_CAMERA = "no camera"  # no device at that index (retrying now and then)
    BUSY = "camera busy"  # the device opens but gives no frames (another program uses it)
    LOST = "camera lost"  # it delivered frames, then stopped (unplugged); reconnecting
    ENDED = "ended"  # a file, folder or still has no more frames
    CLOSED = "closed"
    TROUBLE = "camera trouble"  # the game's analysis thread stopped on an unexpected error

    @property
    def message(self) -> str:
        return _MESSAGES[self]


_MESSAGES = {
    SourceState.STARTING: "Starting the camera...",
    SourceState.OK: "",
    SourceState.NO_CAMERA: "No camera found. You can still play with a photo.",
    SourceState.BUSY: "The camera is being used by another program.",
    SourceState.LOST: "The camera was disconnected. Plug it back in and we will carry on.",
    SourceState.ENDED: "No more pictures.",
    SourceState.CLOSED: "",
    SourceState.TROUBLE: "Something went wrong with the camera. Go back and try again.",
}


@runtime_checkable
class FrameSource(Protocol):
    state: SourceState

    def read(self) -> np.ndarray | None: ...

    def close(self) -> None: ...


class _Base:
    state: SourceState = SourceState.OK

    def read(self) -> np.ndarray | None:  # pragma: no cover - overridden
        raise NotImplementedError

    def close(self) -> None:
        self.state = SourceState.CLOSED

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __iter__(self):
        """Iterate frames until the source ends (file sources)."""
        while True:
            frame = self.read()
            if frame is None:
                if self.state in (SourceState.ENDED, SourceState.CLOSED):
                    return
                continue
            yield frame


def as_bgr(image: np.ndarray) -> np.ndarray:
    """Grey (H, W), BGR (H, W, 3) or BGRA (H, W, 4) uint8 -> BGR (H, W, 3) uint8."""
    a = np.asarray(image)
    if a.dtype != np.uint8:
        a = np.clip(a * (255.0 if a.dtype.kind == "f" and a.max() <= 1.0 else 1.0), 0, 255)
        a = a.astype(np.uint8)
    if a.ndim == 2:
        return cv2.cvtColor(a, cv2.COLOR_GRAY2BGR)
    if a.ndim == 3 and a.shape[2] == 4:
        return cv2.cvtColor(a, cv2.COLOR_BGRA2BGR)
    if a.ndim == 3 and a.shape[2] == 3:
        return a
    raise ValueError(f"expected an image (H, W), (H, W, 3) or (H, W, 4), got shape {a.shape}")


MAX_IMAGE_PIXELS = 64_000_000  # a photo of 8000 x 8000: far more than a face needs


def _check_image_size(path: Path) -> None:
    """Refuse an image whose header declares more than MAX_IMAGE_PIXELS (read from the header
    only, before anything is decoded; a 50000 x 50000 PNG would need gigabytes)."""
    from PIL import Image

    bomb_limit, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None  # the size, our limit
    try:
        with Image.open(path) as im:
            w, h = im.size
    except (OSError, ValueError, SyntaxError):
        return  # not a format Pillow knows: OpenCV decides
    finally:
        Image.MAX_IMAGE_PIXELS = bomb_limit
    if w * h > MAX_IMAGE_PIXELS:
        raise ValueError(
            f"{path}: the image is {w}x{h} pixels; at most {MAX_IMAGE_PIXELS // 1_000_000} "
            "megapixels (make it smaller)"
        )


def load_image(path: str | Path) -> np.ndarray:
    """Read an image file as BGR uint8 (H, W, 3), with a friendly error."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file")
    if path.is_dir():
        raise ValueError(f"{path}: a folder, not an image file")
    if not path.is_file():
        raise ValueError(f"{path}: not a regular file (a pipe or a device?)")
    _check_image_size(path)
    data = np.fromfile(str(path), dtype=np.uint8)
    try:
        image = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    except cv2.error as exc:
        first = str(exc).strip().splitlines()[-1][:120]
        raise ValueError(f"{path}: the image cannot be read ({first})") from None
    if image is None:
        raise ValueError(f"{path}: not an image file this program can read")
    return image


class ArraySource(_Base):
    """Frames held in memory (recorded sequences for tests and benchmarks)."""

    def __init__(self, frames: Iterable[np.ndarray], loop: bool = False, rgb: bool = False):
        self._frames = [as_bgr(f[..., ::-1] if rgb and np.ndim(f) == 3 else f) for f in frames]
        self.loop = loop
        self._i = 0
        self.state = SourceState.OK if self._frames else SourceState.ENDED

    def __len__(self) -> int:
        return len(self._frames)

    def read(self) -> np.ndarray | None:
        if self.state is SourceState.CLOSED:
            return None
        if self._i >= len(self._frames):
            if not self.loop or not self._frames:
                self.state = SourceState.ENDED
                return None
            self._i = 0
        frame = self._frames[self._i]
        self._i += 1
        return frame


class StillSource(ArraySource):
    """One still image. ``repeat=True`` keeps returning it (a photo standing in for a camera)."""

    def __init__(self, image: np.ndarray | str | Path, repeat: bool = False):
        frame = load_image(image) if isinstance(image, (str, Path)) else as_bgr(image)
        super().__init__([frame], loop=repeat)


class FolderSource(ArraySource):
    """The images of a folder in name order (loaded lazily, one per read)."""

    def __init__(self, folder: str | Path, loop: bool = False):
        folder = Path(folder)
        if not folder.is_dir():
            raise FileNotFoundError(f"{folder}: no such folder")
        self.paths = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not self.paths:
            raise ValueError(f"{folder}: no images ({', '.join(IMAGE_SUFFIXES)}) in this folder")
        self._frames = []
        self.loop = loop
        self._i = 0
        self.state = SourceState.OK

    def __len__(self) -> int:
        return len(self.paths)

    def read(self) -> np.ndarray | None:
        if self.state is SourceState.CLOSED:
            return None
        while True:
            if self._i >= len(self.paths):
                if not self.loop:
                    self.state = SourceState.ENDED
                    return None
                self._i = 0
            path = self.paths[self._i]
            self._i += 1
            try:
                return load_image(path)
            except ValueError as exc:
                log.warning("skipping %s", exc)


class VideoSource(_Base):
    """A video file, frame by frame (decoded on read, on the caller's thread)."""

    def __init__(self, path: str | Path, loop: bool = False):
        self.path = Path(path)
        if not self.path.exists():
            raise FileNotFoundError(f"{self.path}: no such file")
        self.loop = loop
        self._cap = cv2.VideoCapture(str(self.path))
        if not self._cap.isOpened():
            raise ValueError(f"{self.path}: not a video file this program can read")
        self.fps = float(self._cap.get(cv2.CAP_PROP_FPS) or 0.0)
        self.state = SourceState.OK

    def read(self) -> np.ndarray | None:
        if self.state in (SourceState.CLOSED, SourceState.ENDED):
            return None
        ok, frame = self._cap.read()
        if not ok and self.loop:
            self._cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
            ok, frame = self._cap.read()
        if not ok:
            self.state = SourceState.ENDED
            return None
        return frame

    def close(self) -> None:
        self._cap.release()
        super().close()


CaptureFactory = Callable[[int], object]


_cv_log_lock = threading.Lock()


def open_camera(device: int):
    """``cv2.VideoCapture(device)`` with OpenCV's own logging silenced while it tries: with no
    camera OpenCV prints "can't open camera by index" to stderr on every retry (once a
    second); the source says it once in our log instead (its state change)."""
    with _cv_log_lock:
        prev = cv2.utils.logging.getLogLevel()
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
        try:
            return cv2.VideoCapture(device)
        finally:
            cv2.utils.logging.setLogLevel(prev)


class WebcamSource(_Base):
    """A camera read on its own thread; only the newest frame is kept.

    ``capture_factory(device)`` returns an object with ``isOpened()``, ``read() -> (ok, frame)``,
    ``set(prop, value)`` and ``release()`` (cv2.VideoCapture by default; tests inject a fake).
    A missing, busy or unplugged camera sets ``state`` and is retried every ``retry_s`` seconds;
    the source never raises from its thread. A device that opens but gives no frame within
    ``busy_s`` seconds is BUSY (cameras can take a moment to warm up); one that stops giving
    frames for ``lost_s`` seconds is LOST (unplugged)."""

    def __init__(
        self,
        device: int = 0,
        width: int | None = 640,
        height: int | None = 480,
        fps: float | None = None,
        capture_factory: CaptureFactory | None = None,
        retry_s: float = 1.0,
        busy_s: float = 3.0,
        lost_s: float = 1.0,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.device = device
        self.width, self.height, self.fps = width, height, fps
        self._factory = capture_factory or open_camera
        self.retry_s = retry_s
        self.busy_s = busy_s
        self.lost_s = lost_s
        self._clock = clock
        self._lock = threading.Lock()
        self._frame: np.ndarray | None = None
        self._frame_id = 0
        self._read_id = 0
        self._stop = threading.Event()
        self.state = SourceState.STARTING
        self.frames_captured = 0
        self.reconnects = 0
        self._thread = threading.Thread(target=self._run, name=f"webcam-{device}", daemon=True)
        self._thread.start()

    # --- the capture thread ---------------------------------------------------------------
    def _open(self):
        try:
            cap = self._factory(self.device)
        except Exception as exc:  # a driver error must become a state, not a dead thread
            log.info("camera %s failed to open: %s", self.device, exc)
            return None
        try:
            ok = bool(cap.isOpened())
        except Exception:
            ok = False
        if not ok:
            self._release(cap)
            return None
        for prop, value in (
            (cv2.CAP_PROP_FRAME_WIDTH, self.width),
            (cv2.CAP_PROP_FRAME_HEIGHT, self.height),
            (cv2.CAP_PROP_FPS, self.fps),
        ):
            if value:
                try:
                    cap.set(prop, float(value))
                except Exception as exc:
                    log.info("camera %s ignored a setting: %s", self.device, exc)
        return cap

    @staticmethod
    def _release(cap) -> None:
        try:
            cap.release()
        except Exception as exc:
            log.debug("camera release failed: %s", exc)

    def _run(self) -> None:
        cap = None
        had_frames = False
        since = self._clock()  # when the device was opened or last gave a frame
        while not self._stop.is_set():
            if cap is None:
                cap = self._open()
                if cap is None:
                    self._set_state(SourceState.LOST if had_frames else SourceState.NO_CAMERA)
                    self._stop.wait(self.retry_s)
                    continue
                since = self._clock()
            try:
                ok, frame = cap.read()
            except Exception as exc:
                log.info("camera %s read failed: %s", self.device, exc)
                ok, frame = False, None
            now = self._clock()
            if ok and frame is not None:
                if self.state in (SourceState.LOST, SourceState.BUSY, SourceState.NO_CAMERA):
                    self.reconnects += 1
                had_frames = True
                since = now
                with self._lock:
                    self._frame = frame
                    self._frame_id += 1
                    self.frames_captured += 1
                self._set_state(SourceState.OK)
                continue
            # no frame: a camera warming up gets busy_s, a running one lost_s
            if self.state is SourceState.OK and now - since >= self.lost_s:
                self._set_state(SourceState.LOST)
            elif self.state is not SourceState.OK and now - since >= self.busy_s:
                self._set_state(SourceState.LOST if had_frames else SourceState.BUSY)
            else:
                self._stop.wait(0.005)
                continue
            # give the device up and try again later (it may come back, or be freed)
            self._release(cap)
            cap = None
            self._stop.wait(self.retry_s)
        if cap is not None:
            self._release(cap)

    def _set_state(self, state: SourceState) -> None:
        if state is not self.state and self.state is not SourceState.CLOSED:
            log.info("camera %s: %s", self.device, state.value)  # once per change, not per retry
            self.state = state

    # --- the caller's side ----------------------------------------------------------------
    def read(self) -> np.ndarray | None:
        """The newest frame if it was not returned before, else None."""
        with self._lock:
            if self._frame is None or self._frame_id == self._read_id:
                return None
            self._read_id = self._frame_id
            return self._frame

    def wait_frame(self, timeout: float = 2.0) -> np.ndarray | None:
        """Block until a new frame arrives (or ``timeout`` seconds): tools and tests."""
        end = self._clock() + timeout
        while self._clock() < end:
            frame = self.read()
            if frame is not None:
                return frame
            time.sleep(0.002)
        return None

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.state = SourceState.CLOSED


def open_source(spec: str | int | Path, loop: bool = False, **webcam_options) -> _Base:
    """A FrameSource from a command-line style spec: an int (or digits) is a camera index, a
    folder is a folder of images, an image file is a still, anything else a video file."""
    if isinstance(spec, int) or (isinstance(spec, str) and spec.isdigit()):
        return WebcamSource(int(spec), **webcam_options)
    path = Path(spec)
    if path.is_dir():
        return FolderSource(path, loop=loop)
    if path.suffix.lower() in IMAGE_SUFFIXES:
        return StillSource(path, repeat=loop)
    return VideoSource(path, loop=loop)


def is_image_path(path: str | Path) -> bool:
    return Path(path).suffix.lower() in IMAGE_SUFFIXES


def frames_of(source: _Base, limit: int | None = None) -> Sequence[np.ndarray]:
    """Read a file source to its end (or ``limit`` frames) into a list."""
    out = []
    for frame in source:
        out.append(frame)
        if limit is not None and len(out) >= limit:
            break
    return out


def mirror_frame(frame: np.ndarray) -> np.ndarray:
    """The frame as a mirror shows it (left-right flipped), for a preview."""
    return cv2.flip(frame, 1)


def mirror_points(points: np.ndarray, width: int) -> np.ndarray:
    """Image points (N, 2) of a frame ``width`` pixels wide, placed on its mirrored preview.
    Pixel centres map onto pixel centres: x -> width - 1 - x."""
    p = np.array(points, dtype=np.float64)
    p[..., 0] = (width - 1) - p[..., 0]
    return p
