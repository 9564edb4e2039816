"""User-supplied ONNX models (onnxruntime), each described by a sidecar ``MODEL.onnx.json``.

Two roles: ``landmarks`` (replaces dlib's 68-point model; any layout in analysis.layouts) and
``classifier`` (adds emotion probabilities). The format is documented in docs/analysis.md.
Loading checks the sidecar against the model's real input and output shapes; a mismatch, a
missing field or a corrupt file raises ``ModelError`` (a ValueError) with a message that says
what was expected, and the caller keeps the default dlib path. Without a sidecar the shapes
are guessed, with a warning, and an ambiguous model is refused."""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from analysis._deps import require_onnxruntime
from analysis.layouts import LAYOUTS, check_layout, layout_for_count
from engine.files import FileFormatError, require

log = logging.getLogger(__name__)

SCHEMA = "buildaface.onnx-model/1"
ROLES = ("landmarks", "classifier")
LAYOUT_NAMES = ("NCHW", "NHWC")
COLOURS = ("rgb", "bgr", "grey")
POINT_SPACES = ("crop_unit", "crop_pixels", "crop_signed")
CLASS_KINDS = ("logits", "probabilities")
FERPLUS_LABELS = (
    "neutral",
    "happiness",
    "surprise",
    "sadness",
    "anger",
    "disgust",
    "fear",
    "contempt",
)
FER2013_LABELS = ("anger", "disgust", "fear", "happiness", "sadness", "surprise", "neutral")


class ModelError(ValueError):
    """A model that cannot be used; the message names the file and what was expected."""


@dataclass(frozen=True)
class InputSpec:
    name: str | None
    layout: str  # NCHW | NHWC
    colour: str  # rgb | bgr | grey
    size: tuple[int, int]  # width, height
    scale: float
    mean: tuple[float, ...]
    std: tuple[float, ...]
    crop: float  # crop side = crop x the face box's larger side, centred on the box

    @property
    def channels(self) -> int:
        return 1 if self.colour == "grey" else 3


@dataclass(frozen=True)
class OutputSpec:
    name: str | None
    kind: str  # points | logits | probabilities
    space: str | None = None  # points only
    layout: str | None = None  # points only


@dataclass(frozen=True)
class ModelSpec:
    role: str
    input: InputSpec
    output: OutputSpec
    labels: tuple[str, ...] = ()
    name: str = ""
    guessed: bool = False

    def to_dict(self) -> dict:
        out = {"name": self.output.name, "kind": self.output.kind}
        if self.role == "landmarks":
            out.update(space=self.output.space, layout=self.output.layout)
        data = {
            "schema": SCHEMA,
            "role": self.role,
            "name": self.name,
            "input": {
                "name": self.input.name,
                "layout": self.input.layout,
                "colour": self.input.colour,
                "size": list(self.input.size),
                "scale": self.input.scale,
                "mean": list(self.input.mean),
                "std": list(self.input.std),
                "crop": self.input.crop,
            },
            "output": out,
        }
        if self.role == "classifier":
            data["labels"] = list(self.labels)
        return data


def sidecar_path(model_path: str | Path) -> Path:
    p = Path(model_path)
    return p.with_name(p.name + ".json")


def _choice(data, key, choices, path, prefix):
    value = require(data, key, str, path, prefix)
    if value not in choices:
        raise FileFormatError(path, prefix + key, f"one of {', '.join(choices)}, found {value!r}")
    return value


def _numbers(data, key, count, path, prefix, default=None):
    if key not in data and default is not None:
        return default
    value = data.get(key)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [value] * count
    if (
        not isinstance(value, list)
        or len(value) not in (1, count)
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    ):
        raise FileFormatError(path, prefix + key, f"a number or a list of {count} numbers")
    return tuple(float(v) for v in (value * count if len(value) == 1 else value))


def parse_sidecar(data: dict, path: str | Path | None = None) -> ModelSpec:
    """A ModelSpec from a sidecar's JSON object; FileFormatError names a bad or missing field."""
    found = data.get("schema")
    if found != SCHEMA:
        raise FileFormatError(path, "schema", f'"{SCHEMA}", found {found!r}')
    role = _choice(data, "role", ROLES, path, "")
    inp = require(data, "input", dict, path)
    colour = _choice(inp, "colour", COLOURS, path, "input.")
    channels = 1 if colour == "grey" else 3
    size = require(inp, "size", list, path, "input.")
    if len(size) != 2 or not all(isinstance(v, int) and v > 0 for v in size):
        raise FileFormatError(path, "input.size", "[width, height] as two positive integers")
    std = _numbers(inp, "std", channels, path, "input.", default=(1.0,) * channels)
    if any(s == 0 for s in std):
        raise FileFormatError(path, "input.std", "non-zero numbers")
    crop = inp.get("crop", 1.0)
    if not isinstance(crop, (int, float)) or isinstance(crop, bool) or not 0.5 <= crop <= 4:
        raise FileFormatError(path, "input.crop", "a number between 0.5 and 4 (face box scale)")
    name = inp.get("name")
    if name is not None and not isinstance(name, str):
        raise FileFormatError(path, "input.name", "a string (the model's input name)")
    input_spec = InputSpec(
        name=name,
        layout=_choice(inp, "layout", LAYOUT_NAMES, path, "input."),
        colour=colour,
        size=(int(size[0]), int(size[1])),
        scale=float(_numbers(inp, "scale", 1, path, "input.")[0]),
        mean=_numbers(inp, "mean", channels, path, "input.", default=(0.0,) * channels),
        std=std,
        crop=float(crop),
    )
    out = require(data, "output", dict, path)
    out_name = out.get("name")
    if out_name is not None and not isinstance(out_name, str):
        raise FileFormatError(path, "output.name", "a string (the model's output name)")
    labels: tuple[str, ...] = ()
    if role == "landmarks":
        kind = _choice(out, "kind", ("points",), path, "output.")
        space = _choice(out, "space", POINT_SPACES, path, "output.")
        layout = _choice(out, "layout", tuple(LAYOUTS), path, "output.")
        output_spec = OutputSpec(out_name, kind, space, layout)
    else:
        kind = _choice(out, "kind", CLASS_KINDS, path, "output.")
        raw = require(data, "labels", list, path)
        if len(raw) < 2 or not all(isinstance(s, str) and s for s in raw):
            raise FileFormatError(path, "labels", "a list of at least two class names")
        labels = tuple(raw)
        output_spec = OutputSpec(out_name, kind)
    name = data.get("name", "")
    return ModelSpec(role, input_spec, output_spec, labels, name if isinstance(name, str) else "")


def load_sidecar(path: str | Path) -> ModelSpec:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        data = json.loads(text)
    except (OSError, UnicodeDecodeError) as exc:
        raise FileFormatError(path, "", f"a readable UTF-8 text file ({exc})") from exc
    except json.JSONDecodeError as exc:
        raise FileFormatError(
            path, "", f"valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from exc
    if not isinstance(data, dict):
        raise FileFormatError(path, "", f'a JSON object with "schema": "{SCHEMA}"')
    return parse_sidecar(data, path)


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
    if spec.role == "landmarks":
        n = LAYOUTS[spec.output.layout][0]
        if size is not None and size not in (2 * n, 3 * n):
            raise ModelError(
                f"{model}: layout {spec.output.layout} has {n} points, so output "
                f"'{node.name}' should hold {2 * n} (x, y) or {3 * n} (x, y, z) values, but "
                f"its shape is {_fmt(node.shape)} ({size} values)"
            )
    else:
        if size is not None and size != len(spec.labels):
            raise ModelError(
                f"{model}: the sidecar lists {len(spec.labels)} labels but output "
                f"'{node.name}' has shape {_fmt(node.shape)} ({size} values)"
            )


def guess_spec(session, model: Path) -> ModelSpec:
    """Guess a ModelSpec from shapes alone (no sidecar). Refuses ambiguous models."""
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
    for per_point in (2, 3):
        lay = layout_for_count(size // per_point) if size and size % per_point == 0 else None
        if lay is not None:
            log.warning(
                "%s: no sidecar; guessed a %s landmark model with points in [0, 1] of a %dx%d "
                "%s crop. Write %s to be sure.",
                model, lay, w, h, colour, sidecar_path(model).name,
            )  # fmt: skip
            return ModelSpec("landmarks", ispec, OutputSpec(None, "points", "crop_unit", lay),
                             guessed=True)  # fmt: skip
    labels = {8: FERPLUS_LABELS, 7: FER2013_LABELS}.get(size or 0)
    if labels is not None:
        log.warning(
            "%s: no sidecar; guessed a %d-class emotion classifier with the %s labels. "
            "Write %s to be sure.",
            model, size, "FER+" if size == 8 else "FER2013", sidecar_path(model).name,
        )  # fmt: skip
        return ModelSpec("classifier", ispec, OutputSpec(None, "logits"), labels, guessed=True)
    raise ModelError(
        f"{model}: no sidecar and an output of shape {_fmt(outputs[0].shape)} matches no known "
        "landmark layout or emotion classifier; write a sidecar (docs/analysis.md)"
    )


# --- running ----------------------------------------------------------------------------------
def crop_transform(
    box: np.ndarray, crop: float, size: tuple[int, int]
) -> tuple[np.ndarray, float, np.ndarray]:
    """Square crop around ``box`` (4,) scaled by ``crop``: returns the 2x3 affine from frame to
    input pixels, the crop side in frame pixels and its top-left corner (2,)."""
    cx, cy = 0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])
    side = crop * max(box[2] - box[0], box[3] - box[1])
    origin = np.array([cx - side / 2, cy - side / 2])
    sx, sy = size[0] / side, size[1] / side
    m = np.array([[sx, 0, -origin[0] * sx], [0, sy, -origin[1] * sy]], dtype=np.float64)
    return m, side, origin


class OnnxModel:
    """An ONNX model and its spec; ``OnnxLandmarker`` and ``OnnxClassifier`` add the output side."""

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
        self._output = _pick(self.session.get_outputs(), spec.output.name, "output", self.path)
        _check_input(spec.input, self._input, self.path)
        _check_output(spec, self._output, self.path)

    @property
    def role(self) -> str:
        return self.spec.role

    def preprocess(
        self, frame: np.ndarray, box: np.ndarray
    ) -> tuple[np.ndarray, float, np.ndarray]:
        """Frame BGR (H, W, 3) uint8 and box (4,) -> input tensor, crop side, crop origin."""
        s = self.spec.input
        m, side, origin = crop_transform(np.asarray(box, dtype=np.float64), s.crop, s.size)
        img = cv2.warpAffine(frame, m, s.size, flags=cv2.INTER_LINEAR,
                             borderMode=cv2.BORDER_CONSTANT)  # fmt: skip
        if s.colour == "grey":
            img = (
                cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)[..., None]
                if img.ndim == 3
                else img[..., None]
            )
        elif s.colour == "rgb":
            img = img[..., ::-1]
        x = (img.astype(np.float32) * s.scale - np.array(s.mean, np.float32)) / np.array(
            s.std, np.float32
        )
        x = x.transpose(2, 0, 1) if s.layout == "NCHW" else x
        return np.ascontiguousarray(x[None], dtype=np.float32), side, origin

    def run(self, tensor: np.ndarray) -> np.ndarray:
        return np.asarray(self.session.run([self._output.name], {self._input.name: tensor})[0])


class OnnxLandmarker(OnnxModel):
    """A landmark model: ``landmarks(frame, grey, box) -> (N, 2)`` frame pixels (a Landmarker)."""

    def __init__(self, path: str | Path, spec: ModelSpec | None = None):
        super().__init__(path, spec)
        if self.spec.role != "landmarks":
            raise ModelError(f"{self.path}: this is a {self.spec.role} model, not a landmark model")
        self.layout = self.spec.output.layout
        check_layout(self.layout)
        self.count = LAYOUTS[self.layout][0]

    def to_frame(self, raw: np.ndarray, side: float, origin: np.ndarray) -> np.ndarray:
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
    """A classifier: ``classify(frame, box) -> {label: probability}`` (sums to 1)."""

    def __init__(self, path: str | Path, spec: ModelSpec | None = None):
        super().__init__(path, spec)
        if self.spec.role != "classifier":
            raise ModelError(f"{self.path}: this is a {self.spec.role} model, not a classifier")
        self.labels = self.spec.labels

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


def load_model(path: str | Path) -> OnnxLandmarker | OnnxClassifier:
    """The model at ``path`` with its sidecar (or guessed shapes), as its role's class."""
    probe = OnnxModel(path)
    cls = OnnxLandmarker if probe.spec.role == "landmarks" else OnnxClassifier
    return cls(path, probe.spec)


def load_models(paths) -> tuple[OnnxLandmarker | None, OnnxClassifier | None, list[str]]:
    """Load user models for the game or the CLI without ever failing: returns (landmarker or
    None, classifier or None, messages). A refused model leaves its slot None, so the default
    dlib path keeps working; each message says why a model was refused."""
    landmarker: OnnxLandmarker | None = None
    classifier: OnnxClassifier | None = None
    messages: list[str] = []
    for path in paths or ():
        try:
            model = load_model(path)
        except (
            ValueError,
            RuntimeError,
        ) as exc:  # ModelError, FileFormatError, missing onnxruntime
            messages.append(f"{exc} - using the built-in face model instead")
            log.warning("model refused: %s", exc)
            continue
        if isinstance(model, OnnxLandmarker):
            if landmarker is not None:
                messages.append(f"{path}: a second landmark model was ignored")
                continue
            landmarker = model
        else:
            if classifier is not None:
                messages.append(f"{path}: a second classifier was ignored")
                continue
            classifier = model
    return landmarker, classifier, messages
