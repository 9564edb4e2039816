"""Fixtures for the analysis tests: a real photo (scikit-image's astronaut), the dlib tracker
(loaded once), recorded frame sequences made from the photo, and synthetic semantic points."""

from __future__ import annotations

import numpy as np
import pytest

from engine.character import SEMANTIC_POINTS

# A synthetic face in model space (y up, the subject's right at -x), inter-ocular distance 1.
BASE = {
    "brow_inner_R": (-0.23, 0.30),
    "brow_mid_R": (-0.50, 0.36),
    "brow_outer_R": (-0.78, 0.28),
    "eye_top_R": (-0.50, 0.05),
    "eye_bottom_R": (-0.50, -0.05),
    "eye_inner_R": (-0.30, 0.0),
    "eye_outer_R": (-0.70, 0.0),
    "nose_tip": (0.0, -0.50),
    "nose_base": (0.0, -0.68),
    "mouth_corner_R": (-0.42, -1.00),
    "lip_top": (0.0, -0.90),
    "lip_bottom": (0.0, -1.12),
    "lip_inner_top": (0.0, -1.00),
    "lip_inner_bottom": (0.0, -1.00),
    "chin": (0.0, -1.60),
}
for _name, (_x, _y) in list(BASE.items()):
    if _name.endswith("_R"):
        BASE[_name[:-1] + "L"] = (-_x, _y)


def synthetic_face(
    brow_R: float = 0.0,
    brow_L: float = 0.0,
    eyes: float = 0.0,
    mouth_open: float = 0.0,
    smile_R: float = 0.0,
    smile_L: float = 0.0,
) -> np.ndarray:
    """Semantic points (S, 2), y up, with simple expression offsets (inter-ocular units)."""
    p = {k: np.array(v, dtype=float) for k, v in BASE.items()}
    for side, amount in (("R", brow_R), ("L", brow_L)):
        for part in ("inner", "mid", "outer"):
            p[f"brow_{part}_{side}"][1] += amount
        p[f"mouth_corner_{side}"][1] += (smile_R, smile_L)[side == "L"]
    for side in "RL":
        p[f"eye_top_{side}"][1] += eyes / 2
        p[f"eye_bottom_{side}"][1] -= eyes / 2
    p["lip_inner_bottom"][1] -= mouth_open
    p["lip_bottom"][1] -= mouth_open
    p["chin"][1] -= 0.6 * mouth_open
    return np.array([p[n] for n in SEMANTIC_POINTS])


def to_image(points_yup: np.ndarray, scale=120.0, angle_deg=0.0, offset=(320.0, 240.0)):
    """Model-space points -> image pixels (y down), scaled, rotated on screen, shifted."""
    a = np.radians(angle_deg)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    q = (points_yup @ rot.T) * scale
    return np.stack([q[:, 0] + offset[0], -q[:, 1] + offset[1]], axis=1)


@pytest.fixture(scope="session")
def astronaut_bgr() -> np.ndarray:
    skimage_data = pytest.importorskip("skimage.data")
    return np.ascontiguousarray(skimage_data.astronaut()[:, :, ::-1])


@pytest.fixture(scope="session")
def dlib_parts():
    """(detector, landmarker) loaded once per session (the 68-point model takes ~1 s)."""
    from analysis.faces import DlibDetector, DlibLandmarker

    return DlibDetector(), DlibLandmarker()


@pytest.fixture
def tracker(dlib_parts):
    from analysis.faces import FaceTracker

    detector, landmarker = dlib_parts
    return FaceTracker(detector, landmarker)


# the astronaut's face box found by dlib in the 512x512 photo: (179, 83)-(266, 170)
FACE_CROP = (40, 0, 296, 256)  # x0, y0, x1, y1 of a 256x256 crop holding the face


def paste(canvas: np.ndarray, image: np.ndarray, x: int, y: int) -> np.ndarray:
    out = canvas.copy()
    h, w = image.shape[:2]
    out[y : y + h, x : x + w] = image
    return out


def moving_sequence(astronaut: np.ndarray, steps: int = 12, dx: int = 6, dy: int = 3):
    """640x480 frames with the astronaut's face crop moving right/down; (frames, offsets)."""
    x0, y0, x1, y1 = FACE_CROP
    crop = astronaut[y0:y1, 150:406]
    rng = np.random.default_rng(0)
    bg = rng.integers(90, 140, size=(480, 640, 3), dtype=np.uint8)
    frames, offsets = [], []
    for i in range(steps):
        ox, oy = 120 + dx * i, 80 + dy * i
        frames.append(paste(bg, crop, ox, oy))
        offsets.append((ox - 150, oy - y0))
    return frames, offsets, bg
