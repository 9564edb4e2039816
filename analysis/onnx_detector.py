"""A user's ONNX face detector (a sidecar's ``role: "detector"``, docs/analysis.md): the model
run on the letterboxed colour frame, decoded by analysis.detectors (anchors, variances,
threshold, NMS, box convention)."""

from __future__ import annotations

import logging
from pathlib import Path

import cv2
import numpy as np

from analysis import detectors as det
from analysis.onnx_models import ModelError, ModelSpec, OnnxModel, _dims, _pick

log = logging.getLogger(__name__)


class OnnxDetector(OnnxModel):
    """A face detector: ``detect(image) -> (K, 4)`` boxes in image pixels, already moved onto the
    dlib-style box convention (the sidecar's ``box``), best first; ``last_scores`` (K,) and
    ``last_points`` (K, P, 2) (the model's own facial points, unconverted). Takes the colour
    frame (``wants_colour``); a grey image is expanded. If running fails, it logs once and hands
    every later call to ``fallback`` (dlib's HOG detector). The tracker confirms tracked faces
    with ``verifier`` (HOG on a small window) and runs this model for full detections."""

    wants_colour = True

    def __init__(self, path: str | Path, spec: ModelSpec | None = None, fallback=None):
        super().__init__(path, spec)
        if self.spec.role != "detector":
            raise ModelError(f"{self.path}: this is a {self.spec.role} model, not a detector")
        d = self.spec.detector
        outputs = self.session.get_outputs()
        self._outs = {}
        for key in ("boxes", "scores", "points"):
            name = getattr(d, key)
            if name is not None:
                self._outs[key] = _pick(outputs, name, f"output.{key}", self.path).name
        by_last = {}
        for o in outputs:
            dims = _dims(o.shape)
            if len(dims) == 3 and dims[-1] is not None:
                by_last.setdefault(dims[-1], []).append(o.name)
        for key, last in (("boxes", 4), ("scores", 2), ("points", 10)):
            if key not in self._outs and len(by_last.get(last, [])) == 1:
                self._outs[key] = by_last[last][0]
        for key in ("boxes", "scores"):
            if key not in self._outs:
                names = ", ".join(o.name for o in outputs)
                raise ModelError(f"{self.path}: cannot tell which output holds the {key} "
                                 f"(outputs: {names}); name it in 'output.{key}'")  # fmt: skip
        w, h = self.spec.input.size
        self.priors = det.priors(w, h, d.steps, d.min_sizes)
        count = _dims(self.session.get_outputs()[[o.name for o in outputs].index(
            self._outs["boxes"])].shape)[1]  # fmt: skip
        if count is not None and count != len(self.priors):
            raise ModelError(
                f"{self.path}: the anchors (steps {list(d.steps)}, min_sizes "
                f"{[list(s) for s in d.min_sizes]}) give {len(self.priors)} prior boxes for a "
                f"{w}×{h} input, but output '{self._outs['boxes']}' has {count}"
            )
        self.fallback = fallback
        self._verifier = None
        self.failed: str | None = None
        self.last_scores = np.zeros(0)
        self.last_points = np.zeros((0, 0, 2))

    @property
    def verifier(self):
        """What the tracker confirms a tracked face with every few frames: dlib's HOG detector
        on a small window scaled so the face is ~88 px (~3 ms), not this model (a fixed-size
        input costs the same on a small window as on the whole frame)."""
        if self._verifier is None:
            from analysis.faces import DlibDetector

            self._verifier = DlibDetector()
        return self._verifier

    def _letterbox(self, image: np.ndarray) -> tuple[np.ndarray, float]:
        if image.ndim == 2:
            image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        h, w = image.shape[:2]
        size = self.spec.input.size
        scale = det.letterbox(w, h, size)
        small = cv2.resize(image, (max(int(round(w * scale)), 1), max(int(round(h * scale)), 1)),
                           interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)  # fmt: skip
        # pad with the mean colour so the padding normalizes to 0
        mean = np.asarray(self.spec.input.mean) / max(self.spec.input.scale, 1e-12)
        fill = mean[::-1] if self.spec.input.colour == "rgb" else mean
        canvas = np.empty((size[1], size[0], 3), np.uint8)
        canvas[:] = np.clip(np.round(fill if fill.size == 3 else fill[0]), 0, 255).astype(np.uint8)
        canvas[: small.shape[0], : small.shape[1]] = small[:, :, :3]
        return canvas, scale

    def detect(self, image: np.ndarray) -> np.ndarray:
        if self.failed is not None and self.fallback is not None:
            boxes = self.fallback.detect(
                cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image
            )
            self.last_scores = getattr(self.fallback, "last_scores", np.ones(len(boxes)))
            self.last_points = np.zeros((len(boxes), 0, 2))
            return boxes
        try:
            return self._detect(image)
        except Exception as exc:  # onnxruntime's own error types
            self.failed = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
            log.warning("%s: the detector failed (%s); using dlib's HOG detector from now on",
                        self.path, self.failed)  # fmt: skip
            if self.fallback is None:
                from analysis.faces import DlibDetector

                self.fallback = DlibDetector()
            return self.detect(image)

    def _detect(self, image: np.ndarray) -> np.ndarray:
        d = self.spec.detector
        canvas, scale = self._letterbox(image)
        names = [self._outs["boxes"], self._outs["scores"]]
        if "points" in self._outs:
            names.append(self._outs["points"])
        res = self.session.run(names, {self._input.name: self.normalize(canvas)})
        loc = np.asarray(res[0], dtype=np.float64).reshape(-1, 4)
        scores = det.face_scores(np.asarray(res[1]).reshape(len(loc), -1), d.score_kind,
                                 d.face_class)  # fmt: skip
        keep = np.flatnonzero(scores >= d.threshold)
        size = np.array(self.spec.input.size, dtype=np.float64)
        boxes = det.decode_boxes(loc[keep], self.priors[keep], d.variances) * np.tile(size, 2)
        order = det.nms(boxes, scores[keep], d.nms_iou, d.max_faces)
        boxes = boxes[order] / scale
        self.last_scores = scores[keep][order]
        if len(res) > 2:
            pre = np.asarray(res[2], dtype=np.float64).reshape(len(loc), -1)[keep][order]
            self.last_points = (
                det.decode_points(pre, self.priors[keep][order], d.variances) * size / scale
            )
        else:
            self.last_points = np.zeros((len(boxes), 0, 2))
        return d.box.apply(boxes)
