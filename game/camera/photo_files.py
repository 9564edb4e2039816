"""Photo files on this computer: the folders to look in, the newest photos, thumbnails."""

from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np

from game.camera.photo import SAMPLE, sample_photo

log = logging.getLogger(__name__)

ENV_PHOTOS = "BUILDAFACE_PHOTOS_DIR"
PHOTO_LIMIT = 48  # the newest this many photos are offered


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
