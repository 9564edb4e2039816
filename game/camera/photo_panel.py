"""The photo on the sketch panel (the reference image of thesis §3.6.2): placed so its brows
and mouth sit on the brow and mouth canvases, softened so canvases and curves stay clear."""

from __future__ import annotations

import numpy as np

from game.camera.photo import Photo
from game.widgets import theme

BACKGROUND_FADE = 0.28  # the photo is blended this much towards the panel colour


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
