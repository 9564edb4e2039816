"""What the landmarks miss: a small gradient-orientation picture of the face (numpy + OpenCV).

dlib's 68 points on a small or blurred face often miss what a person sees at once: teeth in a
smile, the dark opening of a surprised mouth, raised brows with forehead lines. The appearance
vector adds that to the human descriptor (analysis.fitted): the grey face is warped so the eye
centres land on fixed pixels of a small window (48 x 56, the same frame as analysis.features:
roll and scale removed), its histogram equalized (lighting), and described by histograms of
gradient orientations (HOG: 8 x 8 px cells, 9 unsigned orientations, 2 x 2-cell blocks, L2-Hys).

It is written here rather than taken from ``cv2.HOGDescriptor`` because it must be exactly
left-right symmetric: the mirror image of a face must give a permutation of the same vector
(``APPEARANCE_MIRROR``), which the fitting uses to treat both sides alike. OpenCV's layout is
not symmetric (a flipped window correlates only ~0.95 with the permuted original)."""

from __future__ import annotations

import cv2
import numpy as np

from analysis.layouts import SEMANTIC_INDEX

WINDOW = (48, 56)  # width, height (pixels)
# where the subject's right and left eye centres go (the right eye is on the image's left),
# symmetric about the window's centre line (x = 23.5 in pixel-centre coordinates)
EYE_R = (14.5, 15.5)
EYE_L = (32.5, 15.5)
CELL = 8
BINS = 9
CLIP = 0.2  # L2-Hys clipping

_NCX, _NCY = WINDOW[0] // CELL, WINDOW[1] // CELL
_NBX, _NBY = _NCX - 1, _NCY - 1
SIZE = _NBY * _NBX * 2 * 2 * BINS
# entry names: block row, block column, cell row, cell column, orientation bin
APPEARANCE = tuple(
    f"hog.{by}.{bx}.{cy}.{cx}.{b}"
    for by in range(_NBY)
    for bx in range(_NBX)
    for cy in range(2)
    for cx in range(2)
    for b in range(BINS)
)


def _mirror_permutation() -> np.ndarray:
    idx = np.arange(SIZE).reshape(_NBY, _NBX, 2, 2, BINS)
    # columns reversed (blocks and the cells inside them), orientation b -> 8 - b
    flipped = idx[:, ::-1, :, ::-1, :][..., (BINS - 1) - np.arange(BINS)]
    return flipped.reshape(-1)


APPEARANCE_MIRROR = _mirror_permutation()


def _eye_centres(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(points, dtype=np.float64)

    def g(n):
        return p[SEMANTIC_INDEX[n]]

    return 0.5 * (g("eye_inner_R") + g("eye_outer_R")), 0.5 * (g("eye_inner_L") + g("eye_outer_L"))


def aligned_face(grey: np.ndarray, points: np.ndarray) -> np.ndarray | None:
    """The face of a grey image (H, W) uint8, warped so its eye centres (from semantic points
    (S, 2), image pixels) sit at EYE_R / EYE_L of a WINDOW-sized image; None when the eyes
    are degenerate. A big face is low-passed first (no aliasing)."""
    er, el = _eye_centres(points)
    if not (np.all(np.isfinite(er)) and np.all(np.isfinite(el))):
        return None
    src_d = el - er
    iod = float(np.hypot(*src_d))
    if iod < 2.0:
        return None
    dst_d = np.subtract(EYE_L, EYE_R)
    scale = float(np.hypot(*dst_d)) / iod
    grey = np.asarray(grey)
    if grey.ndim == 3:
        grey = cv2.cvtColor(grey, cv2.COLOR_BGR2GRAY)
    angle = np.arctan2(dst_d[1], dst_d[0]) - np.arctan2(src_d[1], src_d[0])
    c, s = scale * np.cos(angle), scale * np.sin(angle)
    m = np.array([[c, -s, 0.0], [s, c, 0.0]])
    m[:, 2] = np.asarray(EYE_R) - m[:, :2] @ er
    if scale < 0.5:
        # shrinking: low-pass first (a Gaussian keeps the result exactly left-right symmetric,
        # unlike resampling on a pixel grid), only where the window samples, plus the kernel
        sigma = 0.45 / scale
        inv = cv2.invertAffineTransform(m)
        w, h = WINDOW
        corners = np.array([[0, 0, 1], [w, 0, 1], [0, h, 1], [w, h, 1]], dtype=np.float64) @ inv.T
        margin = int(np.ceil(3.0 * sigma)) + 2
        x0, y0 = (max(int(np.floor(v)) - margin, 0) for v in corners.min(axis=0))
        x1 = min(int(np.ceil(corners[:, 0].max())) + margin, grey.shape[1])
        y1 = min(int(np.ceil(corners[:, 1].max())) + margin, grey.shape[0])
        if x1 - x0 < 2 or y1 - y0 < 2:
            return None
        grey = cv2.GaussianBlur(grey[y0:y1, x0:x1], (0, 0), sigma, borderType=cv2.BORDER_REPLICATE)
        m[:, 2] += m[:, :2] @ np.array([x0, y0], dtype=np.float64)
    return cv2.warpAffine(grey, m, WINDOW, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def hog(window: np.ndarray) -> np.ndarray:
    """Histograms of oriented gradients (SIZE,) of a WINDOW-sized grey image (see the module
    docstring): central differences, each pixel's magnitude split linearly between the two
    nearest of BINS orientations over [0, pi), summed per cell, L2-Hys per 2 x 2-cell block."""
    img = np.asarray(window, dtype=np.float32)
    padded = np.pad(img, 1, mode="edge")
    gx = padded[1:-1, 2:] - padded[1:-1, :-2]
    gy = padded[2:, 1:-1] - padded[:-2, 1:-1]
    mag = np.hypot(gx, gy)
    ang = np.mod(np.arctan2(gy, gx), np.pi)
    pos = ang / (np.pi / BINS) - 0.5
    lo = np.floor(pos)
    frac = pos - lo
    lo = lo.astype(np.intp) % BINS
    hi = (lo + 1) % BINS
    cells = np.zeros((_NCY, _NCX, BINS), dtype=np.float64)
    cy = (np.arange(_NCY * CELL) // CELL)[:, None].repeat(_NCX * CELL, axis=1)
    cx = (np.arange(_NCX * CELL) // CELL)[None, :].repeat(_NCY * CELL, axis=0)
    h, w = _NCY * CELL, _NCX * CELL
    np.add.at(cells, (cy, cx, lo[:h, :w]), (mag * (1.0 - frac))[:h, :w])
    np.add.at(cells, (cy, cx, hi[:h, :w]), (mag * frac)[:h, :w])
    blocks = np.stack(
        [np.stack([cells[by : by + 2, bx : bx + 2] for bx in range(_NBX)]) for by in range(_NBY)]
    )  # (NBY, NBX, 2, 2, BINS)
    flat = blocks.reshape(_NBY, _NBX, -1)
    flat = flat / np.sqrt((flat**2).sum(axis=-1, keepdims=True) + 1e-6)
    flat = np.minimum(flat, CLIP)
    flat = flat / np.sqrt((flat**2).sum(axis=-1, keepdims=True) + 1e-6)
    return flat.reshape(-1)


def appearance(grey: np.ndarray | None, points: np.ndarray) -> np.ndarray:
    """The appearance vector (SIZE,) of the face at semantic points (S, 2) (image pixels) in a
    grey (or BGR) image; all NaN when there is no image or the eyes are degenerate (the fitted
    placement then relies on the landmarks alone)."""
    if grey is None:
        return np.full(SIZE, np.nan)
    face = aligned_face(grey, points)
    if face is None:
        return np.full(SIZE, np.nan)
    return hog(cv2.equalizeHist(face))
