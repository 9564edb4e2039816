"""User-supplied ONNX models (onnxruntime), each described by a sidecar ``MODEL.onnx.json``.

Three roles: ``landmarks`` (replaces dlib's 68-point model: coordinate or heatmap outputs, a
built-in layout or the sidecar's own index map), ``classifier`` (emotion probabilities, mapped
onto the presets' emotions and blended into the score) and ``detector`` (replaces dlib's HOG
face detector; SSD/RetinaFace-style anchor decode). The format is documented in docs/analysis.md.
Loading checks the sidecar against the model's real input and output shapes; a mismatch, a
missing field or a corrupt file raises ``ModelError`` (a ValueError) with a message that says
what was expected, and the caller keeps the default dlib path. Without a sidecar the shapes
are guessed, with a warning, and an ambiguous model is refused."""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

from analysis._deps import require_onnxruntime
from analysis.heatmaps import decode
from analysis.layouts import check_layout, get_layout, layout_for_count
from analysis.sidecar import (  # noqa: F401 - re-exported: the sidecar names live here too
    CLASS_KINDS,
    COLOURS,
    EMOTION_SYNONYMS,
    FER2013_LABELS,
    FERPLUS_LABELS,
    LANDMARK_KINDS,
    LAYOUT_NAMES,
    POINT_SPACES,
    RESIZES,
    ROLES,
    SCHEMA,
    InputSpec,
    ModelError,
    ModelSpec,
    OutputSpec,
    default_emotions,
    load_sidecar,
    parse_sidecar,
    sidecar_path,
)

log = logging.getLogger(__name__)


# --- shapes ---------------------------------------------------------------------------------
def _dims(shape) -> list[int | None]:
    return [d if isinstance(d, int) and d > 0 else None for d in shape]


def _fmt(shape) -> str:
    return "[" + ", ".join("?" if d is None else str(d) for d in _dims(shape)) + "]"


def _pick(items, name: str | None, what: str, model: Path):
    if name is None:
        if len(items) != 1:
            names = ", ".join(i.name for i in items)
            raise ModelError(
                f"{model}: the model has {len(items)} {what}s ({names}); the sidecar must name "
                f"one in '{what}.name'"
            )
        return items[0]
    for item in items:
        if item.name == name:
            return item
    names = ", ".join(i.name for i in items)
    raise ModelError(f"{model}: the sidecar names {what} '{name}' but the model has: {names}")


def _check_input(spec: InputSpec, node, model: Path) -> None:
    dims = _dims(node.shape)
    w, h = spec.size
    want = [None, spec.channels, h, w] if spec.layout == "NCHW" else [None, h, w, spec.channels]
    ok = len(dims) == 4 and all(
        d is None or e is None or d == e for d, e in zip(dims, want, strict=False)
    )
    if not ok:
        shown = "N×" + ("×".join(str(v) for v in want[1:]))
        raise ModelError(
            f"{model}: the sidecar describes input '{node.name}' as {spec.layout} {shown} "
            f"({spec.colour}, {w}×{h}), but the model's input has shape {_fmt(node.shape)}"
        )


def _output_size(node) -> int | None:
    dims = _dims(node.shape)
    rest = dims[1:] if len(dims) > 1 else dims
    if any(d is None for d in rest):
        return None
    return int(np.prod(rest)) if rest else 1


def _check_output(spec: ModelSpec, node, model: Path) -> None:
    size = _output_size(node)
    if spec.role == "landmarks" and spec.output.kind == "heatmaps":
        heat = spec.output.heatmap
        dims = _dims(node.shape)[1:]
        want = heat.expected_shape()
        ok = len(dims) == 3 and all(
            d is None or (d >= e if k == ch else d == e)
            for k, (d, e) in enumerate(zip(dims, want, strict=True))
            for ch in [0 if heat.axis_order == "CHW" else 2]
        )
        if not ok:
            raise ModelError(
                f"{model}: the sidecar describes {heat.points} heatmaps on a {heat.grid[0]}×"
                f"{heat.grid[1]} grid ({heat.axis_order}, at least {heat.channels_needed} "
                f"channels with the offsets), but output '{node.name}' has shape {_fmt(node.shape)}"
            )
    elif spec.role == "landmarks":
        n = get_layout(spec.output.layout).count
        if size is not None and size not in (2 * n, 3 * n):
            raise ModelError(
                f"{model}: layout {spec.output.layout} has {n} points, so output "
                f"'{node.name}' should hold {2 * n} (x, y) or {3 * n} (x, y, z) values, but "
                f"its shape is {_fmt(node.shape)} ({size} values)"
            )
    elif spec.role == "classifier":
        if size is not None and size != len(spec.labels):
            raise ModelError(
                f"{model}: the sidecar lists {len(spec.labels)} labels but output "
                f"'{node.name}' has shape {_fmt(node.shape)} ({size} values)"
            )


def _final_softmax(model: Path, output_name: str) -> bool | None:
    """True when the graph's node producing ``output_name`` is a Softmax (possibly behind an
    Identity/Reshape/Flatten), False when it is something else, None when onnx is missing."""
    try:
        import onnx
    except ImportError:
        return None
    try:
        graph = onnx.load(str(model), load_external_data=False).graph
    except Exception:  # noqa: BLE001 - a file onnxruntime opened but onnx cannot read
        return None
    producers = {o: n for n in graph.node for o in n.output}
    name = output_name
    for _ in range(4):
        node = producers.get(name)
        if node is None:
            return False
        if node.op_type in ("Softmax", "LogSoftmax"):
            return node.op_type == "Softmax"
        if node.op_type not in ("Identity", "Reshape", "Flatten", "Squeeze", "Cast"):
            return False
        name = node.input[0]
    return False


def _sums_to_one(session, input_node, output_node, ispec: InputSpec) -> bool:
    """Run the model on three test images (grey, noise, a gradient): do all outputs lie in
    [0, 1] and sum to 1 (a softmax already applied)?"""
    w, h = ispec.size
    rng = np.random.default_rng(0)
    shape = (1, ispec.channels, h, w) if ispec.layout == "NCHW" else (1, h, w, ispec.channels)
    tests = [np.full(shape, 0.5), rng.uniform(-1, 1, shape),
             np.broadcast_to(np.linspace(-1, 1, w), shape)]  # fmt: skip
    for x in tests:
        out = np.asarray(
            session.run([output_node.name], {input_node.name: x.astype(np.float32)})[0],
            dtype=np.float64,
        ).reshape(-1)
        if out.min() < -1e-6 or out.max() > 1 + 1e-6 or abs(out.sum() - 1.0) > 1e-3:
            return False
    return True


def classifier_output_kind(session, model: Path, input_node, output_node, ispec) -> tuple[str, str]:
    """("probabilities" or "logits", why): a final Softmax node, or outputs that sum to 1 on
    test inputs, mean probabilities (a second softmax would flatten them)."""
    graph = _final_softmax(model, output_node.name)
    if graph:
        return "probabilities", "its graph ends in a Softmax"
    if _sums_to_one(session, input_node, output_node, ispec):
        return "probabilities", "its outputs already sum to 1"
    why = "its graph does not end in a Softmax and " if graph is False else ""
    return "logits", why + "its outputs do not sum to 1, so softmax is applied"


def guess_spec(session, model: Path) -> ModelSpec:
    """Guess a ModelSpec from shapes alone (no sidecar). Refuses ambiguous models; ``note``
    says what was guessed."""
    inputs, outputs = session.get_inputs(), session.get_outputs()
    if len(inputs) != 1 or len(outputs) != 1:
        raise ModelError(
            f"{model}: no sidecar {sidecar_path(model).name} and the model has "
            f"{len(inputs)} inputs and {len(outputs)} outputs; write a sidecar (docs/analysis.md)"
        )
    dims = _dims(inputs[0].shape)
    layout = None
    if len(dims) == 4 and dims[1] in (1, 3) and dims[2] and dims[3]:
        layout, channels, h, w = "NCHW", dims[1], dims[2], dims[3]
    elif len(dims) == 4 and dims[3] in (1, 3) and dims[1] and dims[2]:
        layout, channels, h, w = "NHWC", dims[3], dims[1], dims[2]
    if layout is None:
        raise ModelError(
            f"{model}: no sidecar and the input shape {_fmt(inputs[0].shape)} is not an "
            "image batch with a fixed size; write a sidecar (docs/analysis.md)"
        )
    colour = "grey" if channels == 1 else "rgb"
    ispec = InputSpec(None, layout, colour, (w, h), 1.0 / 255.0, (0.0,) * channels,
                      (1.0,) * channels, 1.0)  # fmt: skip
    size = _output_size(outputs[0])
    side = sidecar_path(model).name
    for per_point in (2, 3):
        lay = layout_for_count(size // per_point) if size and size % per_point == 0 else None
        if lay is not None:
            note = (
                f"{model}: no sidecar; guessed a {lay} landmark model with points in [0, 1] of a "
                f"{w}x{h} {colour} crop (pixels scaled by 1/255). Write {side} to be sure."
            )
            log.info("%s", note)
            return ModelSpec("landmarks", ispec, OutputSpec(None, "points", "crop_unit", lay),
                             guessed=True, note=note)  # fmt: skip
    labels = {8: FERPLUS_LABELS, 7: FER2013_LABELS}.get(size or 0)
    if labels is not None:
        kind, why = classifier_output_kind(session, model, inputs[0], outputs[0], ispec)
        note = (
            f"{model}: no sidecar; guessed a {size}-class emotion classifier with the "
            f"{'FER+' if size == 8 else 'FER2013'} labels ({', '.join(labels)}) on a {w}x{h} "
            f"{colour} crop (pixels scaled by 1/255), read as {kind}: {why}. Write {side} to be sure."
        )
        log.info("%s", note)
        return ModelSpec("classifier", ispec, OutputSpec(None, kind), labels, guessed=True,
                         emotions=default_emotions(labels), note=note)  # fmt: skip
    raise ModelError(
        f"{model}: no sidecar and an output of shape {_fmt(outputs[0].shape)} matches no known "
        "landmark layout or emotion classifier; write a sidecar (docs/analysis.md)"
    )


# --- running ----------------------------------------------------------------------------------
def crop_transform(
    box: np.ndarray, crop: float, size: tuple[int, int], offset=(0.0, 0.0)
) -> tuple[np.ndarray, float, np.ndarray]:
    """Square crop around ``box`` (4,) scaled by ``crop`` (its centre moved by ``offset`` crop
    sides): returns the 2x3 affine from frame to input pixels, the crop side in frame pixels and
    its top-left corner (2,)."""
    side = crop * max(box[2] - box[0], box[3] - box[1])
    cx = 0.5 * (box[0] + box[2]) + offset[0] * side
    cy = 0.5 * (box[1] + box[3]) + offset[1] * side
    origin = np.array([cx - side / 2, cy - side / 2])
    sx, sy = size[0] / side, size[1] / side
    m = np.array([[sx, 0, -origin[0] * sx], [0, sy, -origin[1] * sy]], dtype=np.float64)
    return m, side, origin


class OnnxModel:
    """An ONNX model and its spec; the role classes below add the output side."""

    def __init__(self, path: str | Path, spec: ModelSpec | None = None):
        self.path = Path(path)
        if not self.path.is_file():
            raise ModelError(f"{self.path}: no such model file")
        ort = require_onnxruntime()
        if spec is None:
            side = sidecar_path(self.path)
            spec = load_sidecar(side) if side.exists() else None
        try:
            options = ort.SessionOptions()
            options.intra_op_num_threads = 1
            options.log_severity_level = 3
            self.session = ort.InferenceSession(
                str(self.path), sess_options=options, providers=["CPUExecutionProvider"]
            )
        except Exception as exc:  # onnxruntime raises its own types for a bad file
            raise ModelError(
                f"{self.path}: not a readable ONNX model ({type(exc).__name__}: "
                f"{str(exc).splitlines()[0] if str(exc) else 'unreadable'})"
            ) from exc
        if spec is None:
            spec = guess_spec(self.session, self.path)
        self.spec = spec
        self._input = _pick(self.session.get_inputs(), spec.input.name, "input", self.path)
        _check_input(spec.input, self._input, self.path)
        if spec.role != "detector":
            self._output = _pick(self.session.get_outputs(), spec.output.name, "output", self.path)
            _check_output(spec, self._output, self.path)

    @property
    def role(self) -> str:
        return self.spec.role

    def normalize(self, img: np.ndarray) -> np.ndarray:
        """A BGR (or grey) uint8 image of the input size -> the model's input tensor (1, ...)."""
        s = self.spec.input
        if img.ndim == 2:
            img = img[..., None] if s.colour == "grey" else cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
        if s.colour == "grey" and img.shape[2] == 3:
            img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)[..., None]
        elif s.colour == "rgb":
            img = img[..., ::-1]
        x = (img.astype(np.float32) * s.scale - np.array(s.mean, np.float32)) / np.array(
            s.std, np.float32
        )
        x = x.transpose(2, 0, 1) if s.layout == "NCHW" else x
        return np.ascontiguousarray(x[None], dtype=np.float32)

    def preprocess(
        self, frame: np.ndarray, box: np.ndarray
    ) -> tuple[np.ndarray, float, np.ndarray]:
        """Frame BGR (H, W, 3) uint8 and box (4,) -> input tensor, crop side, crop origin."""
        s = self.spec.input
        m, side, origin = crop_transform(np.asarray(box, dtype=np.float64), s.crop, s.size,
                                         s.offset)  # fmt: skip
        img = cv2.warpAffine(frame, m, s.size, flags=cv2.INTER_LINEAR,
                             borderMode=cv2.BORDER_CONSTANT)  # fmt: skip
        return self.normalize(img), side, origin

    def run(self, tensor: np.ndarray) -> np.ndarray:
        return np.asarray(self.session.run([self._output.name], {self._input.name: tensor})[0])


class OnnxLandmarker(OnnxModel):
    """A landmark model: ``landmarks(frame, grey, box) -> (N, 2)`` frame pixels (a Landmarker).
    Heatmap models also leave one confidence per point in ``last_confidence`` (N,)."""

    def __init__(self, path: str | Path, spec: ModelSpec | None = None):
        super().__init__(path, spec)
        if self.spec.role != "landmarks":
            raise ModelError(f"{self.path}: this is a {self.spec.role} model, not a landmark model")
        self.layout = self.spec.output.layout
        check_layout(self.layout)
        self.count = get_layout(self.layout).count
        self.min_confidence = self.spec.output.min_confidence
        self.last_confidence: np.ndarray | None = None
        lay = get_layout(self.layout)
        if not lay.complete:
            note = (f"{self.path}: layout {self.layout} gives {int(lay.covered.sum())} of the "
                    f"{len(lay.covered)} semantic points: its landmarks are shown but faces are "
                    "not scored (the features need all of them)")  # fmt: skip
            log.info("%s", note)
            self.spec = replace(self.spec, note=" ".join(filter(None, (self.spec.note, note))))

    def to_frame(self, raw: np.ndarray, side: float, origin: np.ndarray) -> np.ndarray:
        if self.spec.output.kind == "heatmaps":
            pts, conf = decode(raw, self.spec.output.heatmap)
            self.last_confidence = conf
            return origin + pts / np.array(self.spec.input.size, dtype=np.float64) * side
        flat = np.asarray(raw, dtype=np.float64).reshape(-1)
        per = flat.size // self.count
        if per not in (2, 3) or flat.size != per * self.count:
            raise ModelError(
                f"{self.path}: expected {2 * self.count} or {3 * self.count} output values for "
                f"{self.layout}, got {flat.size}"
            )
        pts = flat.reshape(self.count, per)[:, :2]
        space = self.spec.output.space
        w, h = self.spec.input.size
        if space == "crop_pixels":
            unit = pts / np.array([w, h])
        elif space == "crop_signed":
            unit = (pts + 1.0) / 2.0
        else:
            unit = pts
        return origin + unit * side

    def landmarks(self, frame: np.ndarray, grey: np.ndarray, box: np.ndarray) -> np.ndarray:
        tensor, side, origin = self.preprocess(frame, box)
        return self.to_frame(self.run(tensor), side, origin)


class OnnxClassifier(OnnxModel):
    """A classifier: ``classify(frame, box) -> {label: probability}`` (sums to 1);
    ``emotion_probabilities`` maps them onto the presets' emotions (EMOTIONS)."""

    def __init__(self, path: str | Path, spec: ModelSpec | None = None):
        super().__init__(path, spec)
        if self.spec.role != "classifier":
            raise ModelError(f"{self.path}: this is a {self.spec.role} model, not a classifier")
        self.labels = self.spec.labels
        self.emotions = self.spec.emotion_map
        if not self.spec.guessed and self.spec.output.kind == "logits":
            kind, _ = classifier_output_kind(self.session, self.path, self._input,
                                             self._output, self.spec.input)  # fmt: skip
            if kind == "probabilities":
                note = (f"{self.path}: the sidecar says 'logits' but the model's outputs already "
                        "sum to 1 (a softmax applied): a second softmax flattens them; "
                        "say \"kind\": \"probabilities\"")  # fmt: skip
                log.info("%s", note)
                self.spec = replace(self.spec, note=note)

    def probabilities(self, raw: np.ndarray) -> np.ndarray:
        z = np.asarray(raw, dtype=np.float64).reshape(-1)
        if z.size != len(self.labels):
            raise ModelError(f"{self.path}: expected {len(self.labels)} outputs, got {z.size}")
        if self.spec.output.kind == "logits":
            z = np.exp(z - z.max())
        else:
            z = np.clip(z, 0.0, None)
        total = z.sum()
        return z / total if total > 0 else np.full(z.size, 1.0 / z.size)

    def classify(self, frame: np.ndarray, box: np.ndarray) -> dict[str, float]:
        tensor, _, _ = self.preprocess(frame, box)
        probs = self.probabilities(self.run(tensor))
        return {label: float(p) for label, p in zip(self.labels, probs, strict=True)}

    def emotion_probabilities(self, probs: dict[str, float]) -> dict[str, float]:
        """Label probabilities -> preset emotion -> probability (labels mapped to the same
        emotion add up; unmapped labels such as contempt are left out)."""
        out: dict[str, float] = {}
        for label, p in probs.items():
            emotion = self.emotions.get(label)
            if emotion is not None:
                out[emotion] = out.get(emotion, 0.0) + p
        return out


# --- loading for the game and the CLI ---------------------------------------------------------
@dataclass(frozen=True)
class ModelReport:
    """What became of one model: ``status`` "loaded", "guessed" (no sidecar: shapes guessed),
    "refused" or "ignored" (a second model of a role); ``message`` says why or what."""

    path: str
    role: str | None
    status: str
    message: str = ""

    def as_dict(self) -> dict:
        return {"path": self.path, "role": self.role, "status": self.status,
                "message": self.message}  # fmt: skip


@dataclass(frozen=True)
class UserModels:
    landmarker: OnnxLandmarker | None = None
    classifier: OnnxClassifier | None = None
    detector: OnnxModel | None = None  # an analysis.onnx_detector.OnnxDetector
    reports: tuple[ModelReport, ...] = ()

    @property
    def refused(self) -> tuple[ModelReport, ...]:
        return tuple(r for r in self.reports if r.status == "refused")


def load_model(path: str | Path) -> OnnxModel:
    """The model at ``path`` with its sidecar (or guessed shapes), as its role's class
    (OnnxLandmarker, OnnxClassifier or analysis.onnx_detector.OnnxDetector)."""
    from analysis.onnx_detector import OnnxDetector

    probe = OnnxModel(path)
    cls = {"landmarks": OnnxLandmarker, "classifier": OnnxClassifier, "detector": OnnxDetector}
    return cls[probe.spec.role](path, probe.spec)


def load_user_models(paths=(), detector=None) -> UserModels:
    """Load user models for the game or the CLI without ever failing: a refused model leaves its
    slot None, so the built-in dlib path keeps working, and its report says why. ``detector``:
    a model path given as the detector (``--detector``); it must have the detector role."""
    slots: dict[str, OnnxModel] = {}
    reports: list[ModelReport] = []
    todo = [(Path(p), None) for p in paths or ()]
    if detector is not None:
        todo.append((Path(detector), "detector"))
    for path, want in todo:
        try:
            model = load_model(path)
            if want is not None and model.role != want:
                raise ModelError(f"{path}: this is a {model.role} model, not a {want}")
        except (ValueError, RuntimeError) as exc:  # ModelError, FileFormatError, no onnxruntime
            fallback = "dlib's HOG detector" if want == "detector" else "the built-in face model"
            reports.append(ModelReport(str(path), want, "refused", f"{exc} - using {fallback}"))
            log.info("model refused: %s", exc)
            continue
        if model.role in slots:
            reports.append(ModelReport(str(path), model.role, "ignored",
                                       f"{path}: a second {model.role} model was ignored"))  # fmt: skip
            continue
        slots[model.role] = model
        status = "guessed" if model.spec.guessed else "loaded"
        reports.append(ModelReport(str(path), model.role, status, model.spec.note))
    return UserModels(slots.get("landmarks"), slots.get("classifier"), slots.get("detector"),
                      tuple(reports))  # fmt: skip


def load_models(paths) -> tuple[OnnxLandmarker | None, OnnxClassifier | None, list[str]]:
    """(landmarker or None, classifier or None, messages): ``load_user_models`` for code that
    wants no detector; messages are the refusals and ignored models."""
    models = load_user_models(paths)
    messages = [r.message for r in models.reports if r.status in ("refused", "ignored")]
    return models.landmarker, models.classifier, messages
