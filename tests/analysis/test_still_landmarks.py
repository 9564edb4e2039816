"""Still photos: landmarks averaged with those of the mirror image (analysis.faces.still_landmarks)."""

import cv2
import numpy as np

from analysis.faces import still_landmarks
from analysis.layouts import IBUG68_MIRROR, semantic_points
from engine.character import SEMANTIC_POINTS

M = list(IBUG68_MIRROR)


def mirrored(points: np.ndarray, width: int) -> np.ndarray:
    """The landmarks of the mirror image of a ``width``-pixel photo (swapped sides)."""
    out = points[M].copy()
    out[:, 0] = width - 1 - out[:, 0]
    return out


def test_the_ibug68_mirror_swaps_the_semantic_sides(dlib_parts, astronaut_bgr):
    _det, landmarker = dlib_parts
    grey = cv2.cvtColor(astronaut_bgr, cv2.COLOR_BGR2GRAY)
    points = landmarker.landmarks(astronaut_bgr, grey, np.array([179.0, 83, 266, 170]))
    assert sorted(M) == list(range(68)) and all(M[M[i]] == i for i in range(68))
    w = grey.shape[1]
    a = semantic_points(points, "ibug68")
    b = semantic_points(mirrored(points, w), "ibug68")
    for i, name in enumerate(SEMANTIC_POINTS):
        other = (
            name[:-1] + ("L" if name.endswith("R") else "R") if name[-2:] in ("_R", "_L") else name
        )
        j = SEMANTIC_POINTS.index(other)
        assert b[j, 0] == w - 1 - a[i, 0] and b[j, 1] == a[i, 1], name


class Quirky:
    """A landmarker with a left-right quirk: a symmetric template placed in the box, every
    point 3 px to the image's right and 1 px down."""

    layout = "ibug68"
    mirror_average = True

    def __init__(self, template: np.ndarray) -> None:
        self.template = template  # (68, 2) in box units, mirror-symmetric about x = 0.5

    def landmarks(self, frame, grey, box):
        x0, y0, x1, y1 = box
        return self.template * [x1 - x0, y1 - y0] + [x0 + 3.0, y0 + 1.0]


def test_a_shape_models_left_right_quirk_cancels(dlib_parts, astronaut_bgr):
    _det, landmarker = dlib_parts
    grey = cv2.cvtColor(astronaut_bgr, cv2.COLOR_BGR2GRAY)
    box = np.array([179.0, 83, 266, 170])
    real = (landmarker.landmarks(astronaut_bgr, grey, box) - box[:2]) / (box[2:] - box[:2])
    template = np.empty_like(real)  # a face's shape, symmetric about x = 0.5 in box units
    template[:, 0] = 0.5 * (real[:, 0] + (1 - real[M, 0]))
    template[:, 1] = 0.5 * (real[:, 1] + real[M, 1])
    quirky = Quirky(template)
    last = grey.shape[1] - 1
    # the box is centred on the image's mirror axis: its mirror is itself
    box = np.array([last / 2 - 50, 100.0, last / 2 + 50, 200.0])
    plain = quirky.landmarks(astronaut_bgr, grey, box)
    both = still_landmarks(quirky, astronaut_bgr, grey, box)
    truth = template * 100 + [box[0], box[1]]
    assert np.allclose(plain - truth, [3.0, 1.0])
    # the sideways quirk cancels, the vertical one (the same in both images) stays
    assert np.allclose(both - truth, [0.0, 1.0])


def test_a_photo_and_its_mirror_image_get_mirrored_landmarks(dlib_parts, astronaut_bgr):
    """With the real dlib model the still path is exactly mirror-symmetric, as the fitted
    model is (each photo also fitted mirrored): a face and its mirror image read alike."""
    _det, landmarker = dlib_parts
    grey = cv2.cvtColor(astronaut_bgr, cv2.COLOR_BGR2GRAY)
    last = grey.shape[1] - 1
    box = np.array([179.0, 83, 266, 170])
    a = still_landmarks(landmarker, astronaut_bgr, grey, box)
    flip_bgr = np.ascontiguousarray(astronaut_bgr[:, ::-1])
    flip_grey = np.ascontiguousarray(grey[:, ::-1])
    b = still_landmarks(
        landmarker, flip_bgr, flip_grey, np.array([last - 266, 83, last - 179, 170.0])
    )
    assert np.abs(b - mirrored(a, grey.shape[1])).max() < 1e-9
    single = landmarker.landmarks(astronaut_bgr, grey, box)
    moved = np.linalg.norm(a - single, axis=1)
    assert 0 < moved.max() < 4.0  # a correction of a pixel or two, not another face


def test_a_landmarker_without_the_flag_or_a_mirror_is_asked_once(astronaut_bgr):
    calls = []

    class Plain:
        layout = "ibug68"

        def landmarks(self, frame, grey, box):
            calls.append(box)
            return np.zeros((68, 2))

    grey = cv2.cvtColor(astronaut_bgr, cv2.COLOR_BGR2GRAY)
    still_landmarks(Plain(), astronaut_bgr, grey, np.array([1.0, 2, 3, 4]))
    assert len(calls) == 1
