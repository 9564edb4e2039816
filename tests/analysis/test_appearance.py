"""The appearance vector (analysis.appearance): known answers of the gradient histograms, the
alignment by the eyes, exact left-right symmetry, and NaN without an image."""

from __future__ import annotations

import cv2
import numpy as np

from analysis.appearance import (
    APPEARANCE,
    APPEARANCE_MIRROR,
    BINS,
    EYE_L,
    EYE_R,
    EYES_ROWS,
    EYES_SCALE,
    EYES_SIZE,
    EYES_WINDOW,
    FACE_SIZE,
    SIZE,
    TEXTURE_SIZE,
    WINDOW,
    aligned_face,
    appearance,
    hog,
)
from analysis.fitted import _APPEARANCE_SLICE, descriptor, mirror_descriptor
from analysis.layouts import SEMANTIC_INDEX
from tests.analysis.conftest import synthetic_face, to_image


def _bins(vec: np.ndarray) -> np.ndarray:
    """Orientation energy summed over every block and cell (BINS,)."""
    return vec.reshape(-1, BINS).sum(axis=0)


def test_a_vertical_edge_has_only_horizontal_gradients_split_between_bins_0_and_8():
    img = np.zeros((WINDOW[1], WINDOW[0]), np.uint8)
    img[:, 20:] = 200  # a vertical edge: the gradient points along +x (angle 0)
    e = _bins(hog(img))
    assert e[0] > 0 and abs(e[0] - e[8]) < 1e-9 * e[0]  # angle 0 sits between bins 8 and 0
    assert np.all(e[1:8] == 0)


def test_a_horizontal_edge_has_only_vertical_gradients_in_bin_4():
    img = np.zeros((WINDOW[1], WINDOW[0]), np.uint8)
    img[30:, :] = 200  # angle pi/2: the centre of bin 4
    e = _bins(hog(img))
    assert e[4] > 0 and np.all(np.delete(e, 4) < 1e-5 * e[4])  # float32 rounding only


def test_a_flat_image_has_no_gradients_and_the_vector_size_matches_its_names():
    v = hog(np.full((WINDOW[1], WINDOW[0]), 90, np.uint8))
    assert v.shape == (FACE_SIZE,) == (1080,)
    assert np.all(v == 0)
    band = hog(np.full((EYES_WINDOW[1], EYES_WINDOW[0]), 90, np.uint8))
    assert band.shape == (EYES_SIZE,) == (7 * 11 * 4 * BINS,)
    img, pts = _face_and_image()
    size = FACE_SIZE + EYES_SIZE + TEXTURE_SIZE
    assert appearance(img, pts).shape == (SIZE,) == (len(APPEARANCE),) == (size,)
    assert APPEARANCE[FACE_SIZE].startswith("hog.eyes.") and len(set(APPEARANCE)) == SIZE


def test_a_thin_forehead_line_in_the_eye_band_stays_in_its_own_two_cell_rows():
    # a 1-pixel dark line (a forehead line) at band row 16: its gradients are at rows 15 and 17,
    # cell rows 1 and 2 of the band (8 px: 0.22 of the eye distance, half the face window's)
    img = np.full((EYES_WINDOW[1], EYES_WINDOW[0]), 200, np.uint8)
    img[16, :] = 40
    v = hog(img).reshape(7, 11, 2, 2, BINS)
    assert np.allclose(np.delete(v, 4, axis=-1), 0, atol=1e-5)  # every gradient vertical (bin 4)
    rows = v[..., 4].sum(axis=(1, 3))  # (block rows, cell row in the block)
    assert rows[0, 1] > 0 and rows[1, 0] > 0 and rows[1, 1] > 0 and rows[2, 0] > 0
    assert rows[0, 0] == 0 and rows[2, 1] == 0 and rows[3:].sum() == 0  # nothing else


def test_blocks_are_l2_hys_normalised():
    rng = np.random.default_rng(5)
    v = hog((rng.random((WINDOW[1], WINDOW[0])) * 255).astype(np.uint8)).reshape(-1, 4 * BINS)
    assert np.allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-4)


def _face_and_image(size=(480, 640), seed=3):
    rng = np.random.default_rng(seed)
    img = cv2.GaussianBlur((rng.random(size) * 255).astype(np.uint8), (0, 0), 2.0)
    pts = to_image(synthetic_face(brow_R=0.12, smile_L=0.1, mouth_open=0.2))
    return img, pts


def test_the_eyes_land_on_their_window_pixels():
    img, pts = _face_and_image()
    from analysis.appearance import _eye_centres

    er, el = _eye_centres(pts)
    marked = img.copy()
    for c in (er, el):
        cv2.circle(marked, (int(round(c[0])), int(round(c[1]))), 14, 255, -1)
    window = aligned_face(marked, pts)
    assert window.shape == (WINDOW[1], WINDOW[0])
    for x, y in (EYE_R, EYE_L):
        assert window[int(round(y)), int(round(x))] > 220  # the white dot is there
    assert window[45, 24] < 200  # and not everywhere (the mouth is below the eyes)
    # the eye band: the same alignment at twice the resolution, cut below the eyes
    band = aligned_face(marked, pts, EYES_SCALE)
    assert band.shape == (2 * WINDOW[1], 2 * WINDOW[0])
    for x, y in (EYE_R, EYE_L):
        assert band[int(round(2 * y + 0.5)), int(round(2 * x + 0.5))] > 220
    assert EYES_ROWS > 2 * EYE_R[1] + 0.5 + 12  # the whole lower lid is in the band


def test_the_mirror_image_of_a_face_gives_the_permuted_vector_exactly():
    img, pts = _face_and_image()
    names = list(SEMANTIC_INDEX)
    swap = [names.index(n[:-1] + ("L" if n.endswith("R") else "R")) if n[-2:] in ("_R", "_L")
            else i for i, n in enumerate(names)]  # fmt: skip
    flipped = pts.copy()
    flipped[:, 0] = img.shape[1] - 1 - flipped[:, 0]  # pixel centres mirror about (W - 1) / 2
    flipped = flipped[swap]
    a = appearance(np.ascontiguousarray(img[:, ::-1]), flipped)
    b = appearance(img, pts)
    assert np.allclose(a, b[APPEARANCE_MIRROR], atol=1e-6)
    assert not np.allclose(a, b, atol=1e-3)  # the face is not symmetric: the test means something
    # and the whole descriptor: landmarks, appearance and raw features alike
    d_flip = descriptor(flipped, image=np.ascontiguousarray(img[:, ::-1]))
    assert np.allclose(d_flip, mirror_descriptor(descriptor(pts, image=img)), atol=1e-6)
    assert np.all(np.isfinite(d_flip[_APPEARANCE_SLICE]))


def test_without_an_image_the_appearance_is_unknown():
    _, pts = _face_and_image()
    assert np.all(np.isnan(appearance(None, pts)))
    assert np.all(np.isnan(descriptor(pts)[_APPEARANCE_SLICE]))
    bad = pts.copy()
    bad[:] = 100.0  # both eyes on one pixel
    assert np.all(np.isnan(appearance(np.zeros((200, 200), np.uint8), bad)))
