"""Local binary patterns (analysis.texture): known codes, the uniform bins, the per-cell
histograms' normalization, and exact left-right symmetry (the fitting treats both sides of a
face alike through ``mirror_permutation``)."""

from __future__ import annotations

import numpy as np

from analysis.appearance import APPEARANCE, APPEARANCE_MIRROR, EYES_SIZE, FACE_SIZE, WINDOW
from analysis.texture import (
    BIN_MIRROR,
    BIN_OF,
    BINS,
    UNIFORM,
    codes,
    lbp,
    mirror_code,
    mirror_permutation,
)

# neighbours brighter than or as bright as the centre (5): above (bit 2), left (bit 4) and
# below-right (bit 7): 4 + 16 + 128
PATCH = np.array([[1, 9, 1], [9, 5, 1], [1, 1, 9]], np.uint8)


def test_a_pixel_s_code_has_a_bit_for_every_neighbour_at_least_as_bright():
    assert codes(PATCH).tolist() == [[148]]
    assert codes(np.fliplr(PATCH)).tolist() == [[37]]  # right (1), above (4), below-left (32)
    assert mirror_code(148) == 37 and mirror_code(37) == 148
    assert codes(np.full((3, 3), 7, np.uint8)).tolist() == [[255]]  # equal counts as brighter


def test_58_uniform_codes_get_a_bin_each_and_every_other_code_shares_the_last():
    assert len(UNIFORM) == 58 and BINS == 59
    assert BIN_OF[0] == 0 and BIN_OF[255] == 57  # a spot and a flat patch: uniform
    assert BIN_OF[0b00000111] < 58 and BIN_OF[0b00011110] < 58  # an edge, a corner
    assert BIN_OF[0b01010101] == BINS - 1 and BIN_OF[148] == BINS - 1  # 6 changes
    assert sorted(BIN_MIRROR) == list(range(BINS)) and BIN_MIRROR[-1] == BINS - 1


def test_each_cell_is_a_unit_vector_of_square_rooted_shares():
    flat = lbp(np.full((WINDOW[1], WINDOW[0]), 90, np.uint8)).reshape(-1, BINS)
    assert flat.shape == (7 * 6, BINS)
    assert np.all(flat[:, BIN_OF[255]] == 1.0) and flat.sum() == 7 * 6  # one code everywhere
    img = np.full((WINDOW[1], WINDOW[0]), 90, np.uint8)
    img[3, 3] = 20  # a dark spot in the first cell: every neighbour of it loses one bit
    cell = lbp(img).reshape(-1, BINS)[0]
    # the first cell holds 7 x 7 coded pixels (row and column 0 have no code): the spot and
    # the 40 flat ones 255, its 8 neighbours 255 less the bit towards the spot, 8 other codes
    assert np.isclose(cell[BIN_OF[255]], np.sqrt(41 / 49))
    each = [BIN_OF[255 & ~(1 << ((k + 4) % 8))] for k in range(8)]  # the spot seen from k
    assert len(set(each)) == 8 and np.allclose(cell[each], np.sqrt(1 / 49))
    assert np.isclose((cell**2).sum(), 1.0) and np.count_nonzero(cell) == 9
    rng = np.random.default_rng(2)
    v = lbp((rng.random((WINDOW[1], WINDOW[0])) * 255).astype(np.uint8)).reshape(-1, BINS)
    assert np.allclose(np.linalg.norm(v, axis=1), 1.0)


def test_the_mirror_image_gives_the_same_vector_permuted():
    rng = np.random.default_rng(7)
    img = (rng.random((WINDOW[1], WINDOW[0])) * 255).astype(np.uint8)
    v, flipped = lbp(img), lbp(np.ascontiguousarray(np.fliplr(img)))
    perm = mirror_permutation(*WINDOW)
    assert np.array_equal(flipped, v[perm])
    assert not np.array_equal(flipped, v)  # a random image is not symmetric: the test can fail
    assert sorted(perm) == list(range(len(v)))


def test_the_texture_is_the_appearance_s_last_part_with_its_mirror():
    start = FACE_SIZE + EYES_SIZE
    assert APPEARANCE[start] == "lbp.0.0.0" and len(APPEARANCE) - start == 7 * 6 * BINS
    assert np.array_equal(APPEARANCE_MIRROR[start:] - start, mirror_permutation(*WINDOW))
