"""A photo in memory and its analysis: taken with the camera, a file, or the sample photo.

Photos stay in memory; one is written only when a therapist's session allows it (the
scene asks ``SessionRunner.may_save_photos``, then :func:`photo_png`)."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from game.camera.source import shared_tracker

log = logging.getLogger(__name__)

SAMPLE = "sample:astronaut"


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


def photo_png(image: np.ndarray) -> bytes:
    import cv2

    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise ValueError("the photo could not be encoded")
    return buf.tobytes()
