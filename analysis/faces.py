"""Face detection and landmarks: dlib's frontal HOG detector + the 68-point shape model,
detect-then-track (DESIGN §5).

``FaceTracker.update(frame)`` runs the full-frame detector only when no face is tracked or
every ``redetect_every`` frames; otherwise it moves the last landmarks by their median optical flow
(pyramidal Lucas-Kanade, a fraction of a millisecond), crops around them and runs only the
landmark model there (under a millisecond with dlib). Every ``verify_every`` tracked frames the
detector confirms the face in a small window around the track (a few ms), so a face that left
is dropped instead of being "tracked" on the background. With several faces in view the
largest is taken, ties going to the most central (``pick_face``).

Any landmark model with the ``Landmarker`` shape can replace dlib's (analysis.onnx_models).

Still photos (``find_face``, ``FaceTracker.find``) get a search the live path cannot afford: the
frame as it is, then padded (tight web crops cut off the chin and the brows, which dlib's HOG
window needs) and scaled up so small photos (~100 px) reach the detector's window, then the
same at twice the size (``StillSearch``; fitted on the labelled photos, docs/analysis.md); and
dlib's points of a still are averaged with those of its mirror image (``still_landmarks``)."""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from typing import Protocol

import cv2
import numpy as np

from analysis._deps import dlib_model_path, require_dlib
from analysis.layouts import MIRRORS, semantic_points

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class Face:
    """One face in one frame (image pixels, y down).

    ``box`` (4,) x0, y0, x1, y1 the detector-style face box; ``landmarks`` (N, 2) in ``layout``;
    ``points`` (S, 2) semantic points (SEMANTIC_POINTS order); ``detected``: this frame ran the
    full detector (False: tracked)."""

    box: np.ndarray
    landmarks: np.ndarray
    layout: str
    points: np.ndarray
    detected: bool = False
    confidence: float = 1.0  # the detector's score when it was last detected (dlib: ~0..3)
    point_confidence: np.ndarray | None = None  # (N,) per landmark, from heatmap models

    @property
    def width(self) -> float:
        return float(self.box[2] - self.box[0])


class Detector(Protocol):
    def detect(self, grey: np.ndarray) -> np.ndarray:
        """Face boxes (K, 4) x0, y0, x1, y1 in the pixels of ``grey`` (H, W) uint8 (the BGR
        frame (H, W, 3) instead when the detector has ``wants_colour = True``)."""
        ...


class Landmarker(Protocol):
    layout: str

    def landmarks(self, frame: np.ndarray, grey: np.ndarray, box: np.ndarray) -> np.ndarray:
        """Landmarks (N, 2) in frame pixels for the face in ``box`` (4,); frame BGR (H, W, 3),
        grey (H, W), both uint8."""
        ...


_PREDICTORS: dict[str, object] = {}
_PREDICTORS_LOCK = threading.Lock()
_DETECTOR_LOCK = threading.Lock()


def _load_predictor(path: str):
    """dlib's shape predictor at ``path`` (or its frontal face detector for the path
    "frontal_face_detector"), loaded once per process (~0.4-1 s each; read-only after)."""
    with _PREDICTORS_LOCK:
        if path not in _PREDICTORS:
            dlib = require_dlib()
            try:
                if path == "frontal_face_detector":
                    _PREDICTORS[path] = dlib.get_frontal_face_detector()
                else:
                    _PREDICTORS[path] = dlib.shape_predictor(path)
            except RuntimeError as exc:
                raise ValueError(f"{path}: not a dlib shape predictor model ({exc})") from exc
        return _PREDICTORS[path]


class DlibDetector:
    """dlib's frontal HOG face detector. ``max_width``: larger frames are shrunk first (speed);
    ``upsample``: dlib's pyramid upsampling (finds faces below ~80 px at a cost)."""

    def __init__(self, upsample: int = 0, max_width: int = 640):
        self._detector = _load_predictor("frontal_face_detector")
        self.upsample = upsample
        self.max_width = max_width
        self.last_scores = np.zeros(0)  # the detector's confidence per box of the last detect()

    def detect(self, grey: np.ndarray) -> np.ndarray:
        scale = 1.0
        if self.max_width and grey.shape[1] > self.max_width:
            scale = self.max_width / grey.shape[1]
            grey = cv2.resize(grey, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        with _DETECTOR_LOCK:  # dlib's object detector is not safe to share across threads
            rects, scores, _ = self._detector.run(np.ascontiguousarray(grey), self.upsample, 0.0)
        boxes = np.array(
            [[r.left(), r.top(), r.right(), r.bottom()] for r in rects], dtype=np.float64
        ).reshape(-1, 4)
        self.last_scores = np.asarray(scores, dtype=np.float64).reshape(-1)
        return boxes / scale

    def detect_fine(self, grey: np.ndarray) -> np.ndarray:
        """A slower, more thorough detection for still photos: no shrinking, one more level
        of pyramid upsampling (~4x the cost of ``detect``)."""
        with _DETECTOR_LOCK:
            rects, scores, _ = self._detector.run(
                np.ascontiguousarray(grey), self.upsample + 1, 0.0
            )
        self.last_scores = np.asarray(scores, dtype=np.float64).reshape(-1)
        return np.array(
            [[r.left(), r.top(), r.right(), r.bottom()] for r in rects], dtype=np.float64
        ).reshape(-1, 4)


class DlibLandmarker:
    """dlib's 68-point shape predictor (ibug68 layout) from face-recognition-models.

    Its training data (iBUG 300-W) restricts commercial use; see the README."""

    layout = "ibug68"
    mirror_average = True  # still photos: averaged with the mirror image's (``still_landmarks``)

    def __init__(self, model_path: str | None = None):
        dlib = require_dlib()
        path = model_path or str(dlib_model_path())
        self._predictor = _load_predictor(path)
        self._rect = dlib.rectangle

    def landmarks(self, frame: np.ndarray, grey: np.ndarray, box: np.ndarray) -> np.ndarray:
        x0, y0, x1, y1 = (int(round(v)) for v in box)
        shape = self._predictor(grey, self._rect(x0, y0, x1, y1))
        return np.array([(p.x, p.y) for p in shape.parts()], dtype=np.float64)


def still_landmarks(landmarker: Landmarker, frame: np.ndarray, grey: np.ndarray,
                    box: np.ndarray) -> np.ndarray:  # fmt: skip
    """A still photo's landmarks (N, 2): for a landmarker with ``mirror_average`` (dlib's),
    the mean of the landmarks found in the photo and of those found in its mirror image,
    mirrored back (the layout's ``MIRRORS``). A shape model's error on one photo is partly its
    own quirk, and the mirror image gets another: the mean moves the points by 0.1-0.2 of
    their spread across people and by under 0.03 of it on average (docs/analysis.md: measured
    on the labelled photos, and what it did to the scoring's validity). The live path, where
    every millisecond counts, does not: the One Euro filter smooths its landmarks over frames."""
    points = landmarker.landmarks(frame, grey, box)
    mirror = MIRRORS.get(landmarker.layout)
    if not getattr(landmarker, "mirror_average", False) or mirror is None:
        return points
    last = grey.shape[1] - 1
    x0, y0, x1, y1 = (float(v) for v in box[:4])
    flipped = landmarker.landmarks(
        np.ascontiguousarray(frame[:, ::-1]),
        np.ascontiguousarray(grey[:, ::-1]),
        np.array([last - x1, y0, last - x0, y1]),
    )
    flipped = flipped[list(mirror)]
    flipped[:, 0] = last - flipped[:, 0]
    return 0.5 * (points + flipped)


@dataclass(frozen=True)
class StillSearch:
    """How a still photo is searched for a face, pass after pass until one finds it.

    ``pad``: each side is padded by this fraction of the photo's larger side (a tight crop gives
    the detector the margin around the face it was trained with); ``border``: "replicate" (the
    edge pixels repeated) or "constant" (the photo's median grey); ``min_side``: a padded photo
    smaller than this is scaled up to it (its larger side, pixels); ``second_scale``: the last
    pass runs the detector again at this many times that size (dlib's HOG window is 80 px).
    Each pass works with any ``Detector``; landmarks are taken in the pass's image and mapped
    back to the photo's pixels (they may lie outside a tight crop: a cut-off chin is guessed)."""

    pad: float = 0.3
    border: str = "replicate"
    min_side: int = 400
    second_scale: float = 2.0

    def prepared(self, image: np.ndarray, scale_more: float = 1.0) -> tuple[np.ndarray, float, int]:
        """(image, scale, pad): the padded, scaled image (grey or BGR, like ``image``); photo
        pixel p sits at (p + pad) * scale in it."""
        h, w = image.shape[:2]
        pad = int(round(self.pad * max(h, w)))
        if self.border == "constant":
            value = np.median(image.reshape(h * w, -1), axis=0).tolist()
            img = cv2.copyMakeBorder(image, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=value)
        else:
            img = cv2.copyMakeBorder(image, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
        scale = max(1.0, self.min_side / max(img.shape[:2])) * scale_more
        if scale != 1.0:
            img = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_CUBIC)
        return img, scale, pad


STILL_PASSES = ("plain", "padded", "padded_x2")  # the names ``find_face`` reports


def find_face(
    frame: np.ndarray,
    detector: Detector,
    landmarker: Landmarker,
    search: StillSearch | None = None,
) -> tuple[Face | None, str | None]:
    """The face of a still photo (BGR (H, W, 3) or grey (H, W) uint8) and the name of the pass
    that found it (STILL_PASSES), or (None, None). Several faces: ``pick_face``'s choice."""
    from analysis.frames import as_bgr

    search = search or StillSearch()
    frame = as_bgr(frame)
    fine = getattr(detector, "detect_fine", None)
    for name in STILL_PASSES:
        if name == "plain":
            img_frame, scale, pad = frame, 1.0, 0
        else:
            more = search.second_scale if name == "padded_x2" and fine is None else 1.0
            img_frame, scale, pad = search.prepared(frame, more)
        img = cv2.cvtColor(img_frame, cv2.COLOR_BGR2GRAY)
        given = img_frame if getattr(detector, "wants_colour", False) else img
        if name == "padded_x2" and fine is not None:
            boxes = fine(given)
        else:
            boxes = detector.detect(given)
        if len(boxes) == 0:
            continue
        scores = getattr(detector, "last_scores", None)
        best = pick_face(boxes, img.shape[1], img.shape[0], scores)
        box = boxes[best]
        confidence = (
            float(scores[best]) if scores is not None and len(scores) == len(boxes) else 1.0
        )
        landmarks = still_landmarks(landmarker, img_frame, img, box) / scale - pad
        box = box / scale - pad
        points = semantic_points(landmarks, landmarker.layout)
        conf = getattr(landmarker, "last_confidence", None)
        face = Face(box, landmarks, landmarker.layout, points, True, confidence, conf)
        return face, name
    return None, None


CONFIDENT = 0.5  # detector scores at or above this count fully when picking a face


def pick_face(boxes: np.ndarray, width: int, height: int, scores: np.ndarray | None = None) -> int:
    """Index of the face to follow among boxes (K, 4): the largest, weighed down by distance
    from the frame centre (a face at a corner needs to be ~1.5x larger to win) and, given the
    detector's scores (K,), by low confidence (a weak hit on a shirt pattern loses to a face)."""
    b = np.asarray(boxes, dtype=np.float64)
    area = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    centre = 0.5 * (b[:, :2] + b[:, 2:])
    off = np.hypot(centre[:, 0] - width / 2, centre[:, 1] - height / 2)
    off /= 0.5 * np.hypot(width, height)
    weight = area * (1.0 - 0.35 * off)
    if scores is not None and len(scores) == len(b):
        weight = weight * np.clip(np.asarray(scores, dtype=np.float64) / CONFIDENT, 0.02, 1.0)
    return int(np.argmax(weight))


def iou(a: np.ndarray, b: np.ndarray) -> float:
    x0, y0 = max(a[0], b[0]), max(a[1], b[1])
    x1, y1 = min(a[2], b[2]), min(a[3], b[3])
    inter = max(x1 - x0, 0.0) * max(y1 - y0, 0.0)
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return float(inter / union) if union > 0 else 0.0


def _bbox(points: np.ndarray) -> np.ndarray:
    return np.concatenate([points.min(axis=0), points.max(axis=0)])


class FaceTracker:
    """Detect-then-track a single face (see the module docstring).

    ``redetect_every``: a full-frame detection every N frames even while tracking (catches a
    larger or more central face); ``verify_every``: confirm the tracked face with the detector
    in a window around it every N frames; ``max_misses``: failed confirmations in a row before
    the track is dropped."""

    def __init__(
        self,
        detector: Detector | None = None,
        landmarker: Landmarker | None = None,
        redetect_every: int = 30,
        verify_every: int = 4,
        max_misses: int = 1,
        verify_face_px: int = 88,
    ):
        self.detector = detector or DlibDetector()
        self.landmarker = landmarker or DlibLandmarker()
        self.redetect_every = max(int(redetect_every), 1)
        self.verify_every = max(int(verify_every), 1)
        self.max_misses = max(int(max_misses), 1)
        self.verify_face_px = verify_face_px
        self.reset()
        # statistics (benchmarks, tests)
        self.full_detections = 0
        self.verifications = 0

    def reset(self) -> None:
        self._landmarks: np.ndarray | None = None
        self._prev_grey: np.ndarray | None = None
        self._box_from_lm = np.array([0.0, 0.0, 0.0, 0.0])  # box - landmark bbox, / lm size
        self._since_detect = 0
        self._misses = 0

    @property
    def tracking(self) -> bool:
        return self._landmarks is not None

    # --- steps ----------------------------------------------------------------------------
    def _full_detect(self, grey: np.ndarray) -> np.ndarray | None:
        self.full_detections += 1
        boxes = self.detector.detect(self._detector_image(grey))
        if len(boxes) == 0:
            return None
        scores = getattr(self.detector, "last_scores", None)
        return boxes[pick_face(boxes, grey.shape[1], grey.shape[0], scores)]

    def _verify(self, grey: np.ndarray, box: np.ndarray) -> np.ndarray | None:
        """The detector's box near ``box``, looked for in a window twice the face's size, scaled
        so the face is ~verify_face_px wide (dlib finds faces from ~80 px); None when the face
        is not there."""
        self.verifications += 1
        h, w = grey.shape
        size = box[2] - box[0]
        cx, cy = 0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])
        half = 1.0 * size
        x0, y0 = int(max(cx - half, 0)), int(max(cy - half, 0))
        x1, y1 = int(min(cx + half, w)), int(min(cy + half, h))
        if x1 - x0 < 16 or y1 - y0 < 16:
            return None
        roi = self._detector_image(grey)[y0:y1, x0:x1]
        scale = float(np.clip(self.verify_face_px / max(size, 1.0), 0.25, 2.5))
        roi = cv2.resize(roi, None, fx=scale, fy=scale, interpolation=cv2.INTER_LINEAR)
        verifier = getattr(self.detector, "verifier", None) or self.detector
        if verifier is not self.detector and roi.ndim == 3:
            roi = cv2.cvtColor(roi, cv2.COLOR_BGR2GRAY)
        boxes = verifier.detect(roi)
        if len(boxes) == 0:
            return None
        boxes = boxes / scale + np.array([x0, y0, x0, y0])
        overlaps = [iou(b, box) for b in boxes]
        best = int(np.argmax(overlaps))
        return boxes[best] if overlaps[best] > 0.3 else None

    def _detector_image(self, grey: np.ndarray) -> np.ndarray:
        """What the detector is given: the colour frame for a detector that wants it."""
        colour = getattr(self, "_colour", None)
        if getattr(self.detector, "wants_colour", False) and colour is not None:
            return colour if colour.shape[:2] == grey.shape[:2] else grey
        return grey

    def _landmarks_in(self, frame, grey, box) -> np.ndarray:
        return self.landmarker.landmarks(frame, grey, box)

    def _remember(self, box: np.ndarray, landmarks: np.ndarray) -> None:
        lb = _bbox(landmarks)
        size = np.maximum(lb[2:] - lb[:2], 1.0)
        self._box_from_lm = (box - lb) / np.concatenate([size, size])
        self._landmarks = landmarks

    def _flow(self, grey: np.ndarray) -> np.ndarray:
        """Median motion (2,) of the last landmarks from the previous frame to this one
        (Lucas-Kanade on a window around the face only, not the whole frame)."""
        prev = self._prev_grey
        if prev is None or prev.shape != grey.shape:
            return np.zeros(2)
        lb = _bbox(self._landmarks)
        face = max(lb[2] - lb[0], lb[3] - lb[1], 8.0)
        h, w = grey.shape
        x0, y0 = int(max(lb[0] - 0.6 * face, 0)), int(max(lb[1] - 0.6 * face, 0))
        x1, y1 = int(min(lb[2] + 0.6 * face, w)), int(min(lb[3] + 0.6 * face, h))
        if x1 - x0 < 16 or y1 - y0 < 16:
            return np.zeros(2)
        pts = (self._landmarks - (x0, y0)).astype(np.float32).reshape(-1, 1, 2)
        size = max(int(round(face / 6)), 9)
        size += 1 - size % 2
        moved, status, _err = cv2.calcOpticalFlowPyrLK(
            prev[y0:y1, x0:x1], grey[y0:y1, x0:x1], pts, None, winSize=(size, size), maxLevel=2,
            criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 10, 0.03),
        )  # fmt: skip
        if moved is None or status is None:
            return np.zeros(2)
        good = status.reshape(-1).astype(bool)
        if good.sum() < max(6, len(pts) // 4):
            return np.zeros(2)
        d = (moved - pts).reshape(-1, 2)[good]
        return np.median(d, axis=0).astype(np.float64)

    def _predicted_box(self, shift: np.ndarray | None = None) -> np.ndarray:
        lb = _bbox(self._landmarks)
        size = np.maximum(lb[2:] - lb[:2], 1.0)
        box = lb + self._box_from_lm * np.concatenate([size, size])
        return box if shift is None else box + np.concatenate([shift, shift])

    @staticmethod
    def _plausible(landmarks: np.ndarray, box: np.ndarray, shape) -> bool:
        if not np.all(np.isfinite(landmarks)):
            return False
        size = box[2] - box[0]
        if size < 12:
            return False
        lb = _bbox(landmarks)
        lw, lh = lb[2] - lb[0], lb[3] - lb[1]
        # a collapsed or exploded shape is not a face
        if not (0.3 * size < lw < 1.8 * size and 0.3 * size < lh < 1.9 * size):
            return False
        h, w = shape[:2]
        centre = 0.5 * (lb[:2] + lb[2:])
        return -0.25 * w < centre[0] < 1.25 * w and -0.25 * h < centre[1] < 1.25 * h

    # --- the public step ------------------------------------------------------------------
    def update(self, frame: np.ndarray, grey: np.ndarray | None = None) -> Face | None:
        """The tracked face in ``frame`` (BGR (H, W, 3) uint8), or None."""
        if grey is None:
            grey = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY) if frame.ndim == 3 else frame
        self._colour = frame if frame.ndim == 3 else None
        detected = False
        full_done = False
        box = None
        if self.tracking:
            self._since_detect += 1
            box = self._predicted_box(self._flow(grey))
            found, checked = None, False
            if self._since_detect >= self.redetect_every:
                self._since_detect = 0
                found, checked, full_done = self._full_detect(grey), True, True
                detected = found is not None
            elif self._since_detect % self.verify_every == 0:
                found, checked = self._verify(grey, box), True
            if found is not None:
                box, self._misses = found, 0
            elif checked:
                self._misses += 1
                if self._misses >= self.max_misses:
                    self._drop("the detector no longer finds the face there")
                    box = None
        if box is None:
            if full_done:
                self._prev_grey = None
                return None
            box = self._full_detect(grey)
            self._since_detect = 0
            if box is None:
                self._prev_grey = None
                return None
            detected = True
        landmarks = self._landmarks_in(frame, grey, box)
        if not self._plausible(landmarks, box, grey.shape):
            self._drop("implausible landmarks")
            return None
        if detected:
            self._misses = 0
        self._remember(box, landmarks)
        self._prev_grey = grey
        points = semantic_points(landmarks, self.landmarker.layout)
        conf = getattr(self.landmarker, "last_confidence", None)
        return Face(box, landmarks, self.landmarker.layout, points, detected, point_confidence=conf)

    def _drop(self, why: str) -> None:
        if self.tracking:
            log.debug("face track dropped: %s", why)
        self._landmarks = None
        self._prev_grey = None
        self._misses = 0

    def find(self, frame: np.ndarray, search: StillSearch | None = None) -> Face | None:
        """The face of a still photo with the still-photo search (``find_face``); no tracking
        state is touched."""
        face, _ = find_face(frame, self.detector, self.landmarker, search)
        return face

    def detect_all(self, frame: np.ndarray) -> list[Face]:
        """Every face in a still image (no tracking state touched), most confident first."""
        from analysis.frames import as_bgr

        frame = as_bgr(frame)
        grey = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        boxes = self.detector.detect(
            frame if getattr(self.detector, "wants_colour", False) else grey
        )
        scores = getattr(self.detector, "last_scores", None)
        if scores is None or len(scores) != len(boxes):
            scores = np.ones(len(boxes))
        faces = []
        for box, score in sorted(zip(boxes, scores, strict=True), key=lambda bs: -bs[1]):
            lm = still_landmarks(self.landmarker, frame, grey, box)
            layout = self.landmarker.layout
            conf = getattr(self.landmarker, "last_confidence", None)
            faces.append(Face(box, lm, layout, semantic_points(lm, layout), True, float(score),
                              conf))  # fmt: skip
        return faces
