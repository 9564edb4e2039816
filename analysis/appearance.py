"""What the landmarks miss: gradient-orientation and texture pictures of the face (numpy + OpenCV).

dlib's 68 points on a small or blurred face often miss what a person sees at once: teeth in a
smile, the dark opening of a surprised mouth, raised brows with forehead lines, the white above
the iris of wide-open eyes. The appearance vector adds that to the human descriptor
(analysis.fitted). The grey face is warped so the eye centres land on fixed pixels of a small
window (roll and scale removed, the same frame as analysis.features), its histogram equalized
(lighting), and described by histograms of gradient orientations (HOG: 8 x 8 px cells, 9
unsigned orientations, 2 x 2-cell blocks, L2-Hys). Two such pictures, one after the other:

- **the face**: a 48 x 56 window, the eyes 18 px apart (``hog.*``);
- **the eye band**: the same alignment at twice the resolution, its top 64 rows (forehead,
  brows, lids, down to just under the eyes: ``hog.eyes.*``). Surprise and a calm face that is
  talking differ mostly there, in detail the face window's 8 px cells (0.44 of the distance
  between the eyes) blur; on the person-disjoint folds it raised the surprise AUC with a calm
  photo from 0.912 to 0.921 and that top-1 from 68.5 to 70.6 % (docs/analysis.md).

Then the face window's fine texture: local binary pattern histograms per 8 x 8 cell
(analysis.texture, ``lbp.*``), added on 2026-12-22 by a rule fixed before the run
(docs/analysis.md).

It is written here rather than taken from ``cv2.HOGDescriptor`` because it must be exactly
left-right symmetric: the mirror image of a face must give a permutation of the same vector
(``APPEARANCE_MIRROR``), which the fitting uses to treat both sides alike. OpenCV's layout is
not symmetric (a flipped window correlates only ~0.95 with the permuted original)."""

from __future__ import annotations

import cv2
import numpy as np

from analysis import texture
from analysis.layouts import SEMANTIC_INDEX

WINDOW = (48, 56)  # width, height (pixels)
# where the subject's right and left eye centres go (the right eye is on the image's left),
# symmetric about the window's centre line (x = 23.5 in pixel-centre coordinates)
EYE_R = (14.5, 15.5)
EYE_L = (32.5, 15.5)
CELL = 8
BINS = 9
CLIP = 0.2  # L2-Hys clipping
EYES_SCALE = 2.0  # the eye band: the face window at this resolution ...
EYES_ROWS = 64  # ... its top rows (the eyes at row 31.5)


def _grid(width: int, height: int) -> tuple[int, int, int, int]:
    """(cell rows, cell columns, block rows, block columns) of a window."""
    ncy, ncx = height // CELL, width // CELL
    return ncy, ncx, ncy - 1, ncx - 1


def _names(prefix: str, nby: int, nbx: int) -> tuple[str, ...]:
    # block row, block column, cell row, cell column, orientation bin
    return tuple(
        f"{prefix}.{by}.{bx}.{cy}.{cx}.{b}"
        for by in range(nby)
        for bx in range(nbx)
        for cy in range(2)
        for cx in range(2)
        for b in range(BINS)
    )


def _mirror_permutation(nby: int, nbx: int) -> np.ndarray:
    idx = np.arange(nby * nbx * 4 * BINS).reshape(nby, nbx, 2, 2, BINS)
    # columns reversed (blocks and the cells inside them), orientation b -> 8 - b
    flipped = idx[:, ::-1, :, ::-1, :][..., (BINS - 1) - np.arange(BINS)]
    return flipped.reshape(-1)


EYES_WINDOW = (int(WINDOW[0] * EYES_SCALE), EYES_ROWS)  # width, height of the eye band
_FACE_GRID = _grid(*WINDOW)
_EYES_GRID = _grid(*EYES_WINDOW)
FACE_SIZE = _FACE_GRID[2] * _FACE_GRID[3] * 4 * BINS
EYES_SIZE = _EYES_GRID[2] * _EYES_GRID[3] * 4 * BINS
TEXTURE_SIZE = len(texture.names("lbp", *WINDOW))
SIZE = FACE_SIZE + EYES_SIZE + TEXTURE_SIZE
APPEARANCE = (
    _names("hog", *_FACE_GRID[2:])
    + _names("hog.eyes", *_EYES_GRID[2:])
    + texture.names("lbp", *WINDOW)
)
LOOK = frozenset(APPEARANCE)  # the entries penalized as appearance, and NaN without an image
APPEARANCE_MIRROR = np.concatenate([
    _mirror_permutation(*_FACE_GRID[2:]),
    FACE_SIZE + _mirror_permutation(*_EYES_GRID[2:]),
    FACE_SIZE + EYES_SIZE + texture.mirror_permutation(*WINDOW),
])  # fmt: skip


def _eye_centres(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(points, dtype=np.float64)

    def g(n):
        return p[SEMANTIC_INDEX[n]]

    return 0.5 * (g("eye_inner_R") + g("eye_outer_R")), 0.5 * (g("eye_inner_L") + g("eye_outer_L"))


def aligned_face(grey: np.ndarray, points: np.ndarray, scale: float = 1.0) -> np.ndarray | None:
    """The face of a grey image (H, W) uint8, warped so its eye centres (from semantic points
    (S, 2), image pixels) sit at EYE_R / EYE_L of a WINDOW-sized image (``scale``: that window
    at this resolution, e.g. 2: 96 x 112 with the eyes 36 px apart); None when the eyes are
    degenerate. A big face is low-passed first (no aliasing)."""
    er, el = _eye_centres(points)
    if not (np.all(np.isfinite(er)) and np.all(np.isfinite(el))):
        return None
    src_d = el - er
    iod = float(np.hypot(*src_d))
    if iod < 2.0:
        return None
    # pixel centres scale about the window's corner: (c + 0.5) * scale - 0.5
    eye_r = (np.asarray(EYE_R) + 0.5) * scale - 0.5
    eye_l = (np.asarray(EYE_L) + 0.5) * scale - 0.5
    size = (int(round(WINDOW[0] * scale)), int(round(WINDOW[1] * scale)))
    dst_d = eye_l - eye_r
    factor = float(np.hypot(*dst_d)) / iod
    grey = np.asarray(grey)
    if grey.ndim == 3:
        grey = cv2.cvtColor(grey, cv2.COLOR_BGR2GRAY)
    angle = np.arctan2(dst_d[1], dst_d[0]) - np.arctan2(src_d[1], src_d[0])
    c, s = factor * np.cos(angle), factor * np.sin(angle)
    m = np.array([[c, -s, 0.0], [s, c, 0.0]])
    m[:, 2] = eye_r - m[:, :2] @ er
    if factor < 0.5:
        # shrinking: low-pass first (a Gaussian keeps the result exactly left-right symmetric,
        # unlike resampling on a pixel grid), only where the window samples, plus the kernel
        sigma = 0.45 / factor
        inv = cv2.invertAffineTransform(m)
        w, h = size
        corners = np.array([[0, 0, 1], [w, 0, 1], [0, h, 1], [w, h, 1]], dtype=np.float64) @ inv.T
        margin = int(np.ceil(3.0 * sigma)) + 2
        x0, y0 = (max(int(np.floor(v)) - margin, 0) for v in corners.min(axis=0))
        x1 = min(int(np.ceil(corners[:, 0].max())) + margin, grey.shape[1])
        y1 = min(int(np.ceil(corners[:, 1].max())) + margin, grey.shape[0])
        if x1 - x0 < 2 or y1 - y0 < 2:
            return None
        grey = cv2.GaussianBlur(grey[y0:y1, x0:x1], (0, 0), sigma, borderType=cv2.BORDER_REPLICATE)
        m[:, 2] += m[:, :2] @ np.array([x0, y0], dtype=np.float64)
    return cv2.warpAffine(grey, m, size, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def hog(window: np.ndarray) -> np.ndarray:
    """Histograms of oriented gradients of a grey image (H, W) (see the module docstring):
    central differences, each pixel's magnitude split linearly between the two nearest of BINS
    orientations over [0, pi), summed per 8 x 8 cell (whole cells only), L2-Hys per 2 x 2-cell
    block; (block rows x block columns x 4 x BINS,), FACE_SIZE for a WINDOW-sized image."""
    img = np.asarray(window, dtype=np.float32)
    ncy, ncx, nby, nbx = _grid(img.shape[1], img.shape[0])
    padded = np.pad(img, 1, mode="edge")
    h, w = ncy * CELL, ncx * CELL
    gx = (padded[1:-1, 2:] - padded[1:-1, :-2])[:h, :w]
    gy = (padded[2:, 1:-1] - padded[:-2, 1:-1])[:h, :w]
    mag = np.hypot(gx, gy)
    pos = np.mod(np.arctan2(gy, gx), np.pi) / (np.pi / BINS) - 0.5
    lo = np.floor(pos)
    frac = pos - lo
    lo = lo.astype(np.intp) % BINS
    hi = (lo + 1) % BINS
    cell = ((np.arange(h) // CELL)[:, None] * ncx + (np.arange(w) // CELL)[None, :]) * BINS
    n = ncy * ncx * BINS
    cells = np.bincount((cell + lo).ravel(), (mag * (1.0 - frac)).ravel(), n)
    cells += np.bincount((cell + hi).ravel(), (mag * frac).ravel(), n)
    cells = cells.reshape(ncy, ncx, BINS)
    blocks = np.stack(
        [np.stack([cells[by : by + 2, bx : bx + 2] for bx in range(nbx)]) for by in range(nby)]
    )  # (NBY, NBX, 2, 2, BINS)
    flat = blocks.reshape(nby, nbx, -1)
    flat = flat / np.sqrt((flat**2).sum(axis=-1, keepdims=True) + 1e-6)
    flat = np.minimum(flat, CLIP)
    flat = flat / np.sqrt((flat**2).sum(axis=-1, keepdims=True) + 1e-6)
    return flat.reshape(-1)


def appearance(grey: np.ndarray | None, points: np.ndarray) -> np.ndarray:
    """The appearance vector (SIZE,) of the face at semantic points (S, 2) (image pixels) in a
    grey (or BGR) image: the face window's HOG, then the eye band's, then the face window's
    local binary patterns; all NaN when there is no image or the eyes are degenerate (the
    fitted placement then relies on the landmarks alone)."""
    if grey is None:
        return np.full(SIZE, np.nan)
    face = aligned_face(grey, points)
    band = aligned_face(grey, points, EYES_SCALE)
    if face is None or band is None:
        return np.full(SIZE, np.nan)
    # the band is equalized whole, then cut: the same lighting rule as the face window
    face = cv2.equalizeHist(face)
    band = cv2.equalizeHist(band)[:EYES_ROWS]
    return np.concatenate([hog(face), hog(band), texture.lbp(face)])
