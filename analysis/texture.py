"""Local binary patterns: the fine texture of a small grey face window (numpy).

A pixel's code says which of its 8 neighbours (radius 1) are at least as bright as it is; the
"uniform" codes (at most two changes from darker to brighter around the circle: spots, edges,
corners, line ends) get a bin each, every other code one shared bin (58 + 1 bins). A histogram
of the codes per 8 x 8 cell of the face window describes what the histograms of gradient
orientations (analysis.appearance) average away on a ~100 px photo: the texture of teeth, of
forehead lines, of the lids and the corners of the mouth. Added to the appearance on
2026-12-22 (docs/analysis.md): on the training people's out-of-fold placements, the
criterion fixed beforehand, the surprise AUC 0.938 -> 0.943 and the balanced top-1 51.6 ->
51.8 %.

Like the gradient histograms it is exactly left-right symmetric: the mirror image of a window
gives a permutation of the same vector (``mirror_permutation``), which the fitting relies on."""

from __future__ import annotations

import numpy as np

CELL = 8
# neighbour k at (dy, dx), counter-clockwise from the right; bit k of a pixel's code
OFFSETS = ((0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1), (1, 0), (1, 1))


def _changes(code: int) -> int:
    bits = [(code >> k) & 1 for k in range(8)]
    return sum(bits[k] != bits[(k + 1) % 8] for k in range(8))


UNIFORM = tuple(c for c in range(256) if _changes(c) <= 2)  # 58 codes
BINS = len(UNIFORM) + 1  # the last bin: every other code
BIN_OF = np.full(256, BINS - 1, dtype=np.intp)
BIN_OF[list(UNIFORM)] = np.arange(len(UNIFORM))


def mirror_code(code: int) -> int:
    """The code of the same pixel in the mirror image: neighbour k becomes (4 - k) mod 8."""
    return sum(((code >> k) & 1) << ((4 - k) % 8) for k in range(8))


BIN_MIRROR = np.array([BIN_OF[mirror_code(c)] for c in UNIFORM] + [BINS - 1], dtype=np.intp)


def grid(width: int, height: int) -> tuple[int, int]:
    """(cell rows, cell columns) of a window: whole cells only."""
    return height // CELL, width // CELL


def codes(window: np.ndarray) -> np.ndarray:
    """The code (0..255) of every pixel of a grey image (H, W) but the border: (H-2, W-2)."""
    img = np.asarray(window, dtype=np.int16)
    h, w = img.shape
    centre = img[1:-1, 1:-1]
    out = np.zeros(centre.shape, dtype=np.intp)
    for k, (dy, dx) in enumerate(OFFSETS):
        out |= (img[1 + dy : h - 1 + dy, 1 + dx : w - 1 + dx] >= centre).astype(np.intp) << k
    return out


def lbp(window: np.ndarray) -> np.ndarray:
    """Uniform-pattern histograms of a grey image (H, W), one per 8 x 8 cell (the border
    pixels have no code: left out on both sides alike), each cell's histogram divided by its
    count and square-rooted (a Hellinger embedding: a linear model on it compares histograms
    fairly): (cell rows x cell columns x BINS,)."""
    h, w = np.shape(window)
    ncy, ncx = grid(w, h)
    rows = (np.arange(1, h - 1) // CELL)[:, None]
    cols = (np.arange(1, w - 1) // CELL)[None, :]
    inside = (rows < ncy) & (cols < ncx)
    index = ((rows * ncx + cols) * BINS + BIN_OF[codes(window)])[inside]
    cells = np.bincount(index, minlength=ncy * ncx * BINS).reshape(ncy * ncx, BINS)
    cells = cells / np.maximum(cells.sum(axis=1, keepdims=True), 1)
    return np.sqrt(cells).reshape(-1)


def names(prefix: str, width: int, height: int) -> tuple[str, ...]:
    ncy, ncx = grid(width, height)
    return tuple(
        f"{prefix}.{cy}.{cx}.{b}" for cy in range(ncy) for cx in range(ncx) for b in range(BINS)
    )


def mirror_permutation(width: int, height: int) -> np.ndarray:
    """p with lbp(mirror image)[i] == lbp(image)[p[i]]: the cell columns reversed, each bin
    to its mirrored pattern's."""
    ncy, ncx = grid(width, height)
    idx = np.arange(ncy * ncx * BINS).reshape(ncy, ncx, BINS)
    return idx[:, ::-1, :][..., BIN_MIRROR].reshape(-1)
