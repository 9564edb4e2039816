"""The sidecar ``MODEL.onnx.json`` of a user ONNX model: its fields, parsed and checked into a
frozen ``ModelSpec`` (docs/analysis.md, "user models"). No model is run here; see
analysis.onnx_models."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from analysis import detectors as det
from analysis.blend import EMOTIONS
from analysis.heatmaps import AXIS_ORDERS, GRID_MAPPINGS, OFFSET_TRANSFORMS, HeatmapDecode
from analysis.layouts import check_layout, custom_layout, get_layout, register_layout
from engine.files import FileFormatError, require

SCHEMA = "buildaface.onnx-model/1"
ROLES = ("landmarks", "classifier", "detector")
LAYOUT_NAMES = ("NCHW", "NHWC")
COLOURS = ("rgb", "bgr", "grey")
POINT_SPACES = ("crop_unit", "crop_pixels", "crop_signed")
LANDMARK_KINDS = ("points", "heatmaps")
CLASS_KINDS = ("logits", "probabilities")
RESIZES = ("crop", "letterbox")
# label -> emotion for the usual label names; a sidecar's "emotions" object overrides it
EMOTION_SYNONYMS = {
    "neutral": "neutral", "calm": "neutral",
    "happiness": "joy", "happy": "joy", "joy": "joy",
    "sadness": "sadness", "sad": "sadness",
    "anger": "anger", "angry": "anger",
    "fear": "fear", "afraid": "fear", "fearful": "fear", "scared": "fear",
    "disgust": "disgust", "disgusted": "disgust",
    "surprise": "surprise", "surprised": "surprise",
}  # fmt: skip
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
    offset: tuple[float, float] = (0.0, 0.0)  # crop centre shift, in crop sides (x, y)
    resize: str = "crop"  # crop (around a face box) | letterbox (the whole frame: detectors)

    @property
    def channels(self) -> int:
        return 1 if self.colour == "grey" else 3


@dataclass(frozen=True)
class OutputSpec:
    name: str | None
    kind: str  # points | heatmaps | logits | probabilities | anchors
    space: str | None = None  # points only
    layout: str | None = None  # landmarks only (a built-in or a registered custom layout)
    heatmap: HeatmapDecode | None = None  # heatmaps only
    min_confidence: float | None = None  # heatmaps: a point below this -> no score


@dataclass(frozen=True)
class ModelSpec:
    role: str
    input: InputSpec
    output: OutputSpec
    labels: tuple[str, ...] = ()
    name: str = ""
    guessed: bool = False
    emotions: tuple[tuple[str, str], ...] = ()  # classifier: (label, preset emotion) pairs
    blend: float | None = None  # classifier: the weight of its probability in the score
    detector: det.DetectorSpec | None = None
    note: str = ""  # what was guessed or found while loading (reported once)

    @property
    def emotion_map(self) -> dict[str, str]:
        return dict(self.emotions)

    def to_dict(self) -> dict:
        out = {"name": self.output.name, "kind": self.output.kind}
        if self.role == "landmarks":
            out.update(layout=self.output.layout)
            if self.output.space is not None:
                out.update(space=self.output.space)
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
            data["emotions"] = self.emotion_map
            if self.blend is not None:
                data["blend"] = self.blend
        return data


def sidecar_path(model_path: str | Path) -> Path:
    p = Path(model_path)
    return p.with_name(p.name + ".json")


def _choice(data, key, choices, path, prefix, default=None):
    if key not in data and default is not None:
        return default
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


def _fraction(data, key, path, prefix, default=None):
    value = data.get(key, default)
    if value is None:
        return None
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not 0 <= value <= 1:
        raise FileFormatError(path, prefix + key, "a number between 0 and 1")
    return float(value)


MAX_INPUT_SIDE = 4096  # a model's input image side (40000² would allocate 18 GB)


def _input_spec(inp: dict, path, detector: bool) -> InputSpec:
    colour = _choice(inp, "colour", COLOURS, path, "input.")
    channels = 1 if colour == "grey" else 3
    size = require(inp, "size", list, path, "input.")
    if len(size) != 2 or not all(
        isinstance(v, int) and not isinstance(v, bool) and 0 < v <= MAX_INPUT_SIDE for v in size
    ):
        raise FileFormatError(
            path, "input.size", f"[width, height] as two integers from 1 to {MAX_INPUT_SIDE}"
        )
    std = _numbers(inp, "std", channels, path, "input.", default=(1.0,) * channels)
    if any(s == 0 for s in std):
        raise FileFormatError(path, "input.std", "non-zero numbers")
    crop = inp.get("crop", 1.0)
    if not isinstance(crop, (int, float)) or isinstance(crop, bool) or not 0.5 <= crop <= 4:
        raise FileFormatError(path, "input.crop", "a number between 0.5 and 4 (face box scale)")
    offset = _numbers(inp, "offset", 2, path, "input.", default=(0.0, 0.0))
    if max(abs(v) for v in offset) > 0.5:
        raise FileFormatError(path, "input.offset", "[x, y] within ±0.5 of the crop's side")
    name = inp.get("name")
    if name is not None and not isinstance(name, str):
        raise FileFormatError(path, "input.name", "a string (the model's input name)")
    resize = "letterbox" if detector else "crop"
    if "resize" in inp:
        resize = _choice(inp, "resize", ("letterbox",) if detector else ("crop",), path, "input.")
    return InputSpec(
        name=name,
        layout=_choice(inp, "layout", LAYOUT_NAMES, path, "input."),
        colour=colour,
        size=(int(size[0]), int(size[1])),
        scale=float(_numbers(inp, "scale", 1, path, "input.")[0]),
        mean=_numbers(inp, "mean", channels, path, "input.", default=(0.0,) * channels),
        std=std,
        crop=float(crop),
        offset=(float(offset[0]), float(offset[1])),
        resize=resize,
    )


def _layout(out: dict, path) -> str:
    """output.layout: a known layout's name, or an object describing the model's own layout
    ({"name", "points", "ibug68": [...] and/or "semantic": {...}}), registered under its name."""
    if "layout" not in out:
        require(out, "layout", (str, dict), path, "output.")
    value = out.get("layout")
    if isinstance(value, str):
        try:
            check_layout(value)
        except ValueError as exc:
            raise FileFormatError(path, "output.layout", str(exc).replace("unknown", "a known", 1)
                                  ) from exc  # fmt: skip
        return value
    if not isinstance(value, dict):
        raise FileFormatError(path, "output.layout",
                              'a layout name or {"name", "points", "ibug68" or "semantic"}')  # fmt: skip
    name = value.get("name")
    if not isinstance(name, str) or not name:
        raise FileFormatError(path, "output.layout.name", "a name for this layout")
    try:
        layout = custom_layout(name, value.get("points"), value.get("ibug68"),
                               value.get("semantic"))  # fmt: skip
        register_layout(layout)
    except ValueError as exc:
        raise FileFormatError(path, "output.layout", str(exc)) from exc
    return name


def _heatmap(out: dict, count: int, size: tuple[int, int], path) -> HeatmapDecode:
    p = "output."
    grid = require(out, "grid", list, path, p)
    if len(grid) != 2 or not all(isinstance(v, int) and v > 0 for v in grid):
        raise FileFormatError(path, p + "grid", "[width, height] of the heatmaps")
    ch = out.get("channels", {"heatmaps": 0})
    if not isinstance(ch, dict):
        raise FileFormatError(path, p + "channels",
                              '{"heatmaps": first channel, "offset_x": ..., "offset_y": ...}')  # fmt: skip
    starts = {}
    for key in ("heatmaps", "offset_x", "offset_y"):
        v = ch.get(key, 0 if key == "heatmaps" else None)
        if v is not None and (not isinstance(v, int) or isinstance(v, bool) or v < 0):
            raise FileFormatError(path, f"{p}channels.{key}", "the index of a first channel")
        starts[key] = v
    if (starts["offset_x"] is None) != (starts["offset_y"] is None):
        raise FileFormatError(path, p + "channels", "both offset_x and offset_y, or neither")
    scale = out.get("offset_scale", 1.0)
    if not isinstance(scale, (int, float)) or isinstance(scale, bool):
        raise FileFormatError(path, p + "offset_scale", "a number")
    res = _numbers(out, "resolution", 2, path, p, default=(float(size[0]), float(size[1])))
    return HeatmapDecode(
        points=count,
        grid=(grid[0], grid[1]),
        axis_order=_choice(out, "axis_order", AXIS_ORDERS, path, p, default="CHW"),
        heatmaps=starts["heatmaps"],
        offset_x=starts["offset_x"],
        offset_y=starts["offset_y"],
        offset_transform=_choice(
            out, "offset_transform", OFFSET_TRANSFORMS, path, p, default="identity"
        ),  # fmt: skip
        offset_scale=float(scale),
        grid_mapping=_choice(out, "grid_mapping", GRID_MAPPINGS, path, p, default="span"),
        resolution=(res[0], res[1]),
    )


def default_emotions(labels) -> tuple[tuple[str, str], ...]:
    """(label, emotion) for the labels whose name is a known synonym (contempt: none)."""
    return tuple(
        (lab, EMOTION_SYNONYMS[lab.lower()]) for lab in labels if lab.lower() in EMOTION_SYNONYMS
    )


def _emotions(data: dict, labels, path) -> tuple[tuple[str, str], ...]:
    if "emotions" not in data:
        return default_emotions(labels)
    value = data["emotions"]
    if not isinstance(value, dict):
        raise FileFormatError(path, "emotions", 'an object {"label": "emotion", ...}')
    pairs = []
    for label, emotion in value.items():
        if label not in labels:
            raise FileFormatError(
                path, f"emotions.{label}", f"one of the labels ({', '.join(labels)})"
            )
        if emotion is None:
            continue
        if emotion not in EMOTIONS:
            raise FileFormatError(path, f"emotions.{label}",
                                  f"one of {', '.join(EMOTIONS)} or null, found {emotion!r}")  # fmt: skip
        pairs.append((label, emotion))
    return tuple(pairs)


def parse_sidecar(data: dict, path: str | Path | None = None) -> ModelSpec:
    """A ModelSpec from a sidecar's JSON object; FileFormatError names a bad or missing field."""
    found = data.get("schema")
    if found != SCHEMA:
        raise FileFormatError(path, "schema", f'"{SCHEMA}", found {found!r}')
    role = _choice(data, "role", ROLES, path, "")
    input_spec = _input_spec(require(data, "input", dict, path), path, role == "detector")
    out = require(data, "output", dict, path)
    out_name = out.get("name")
    if out_name is not None and not isinstance(out_name, str):
        raise FileFormatError(path, "output.name", "a string (the model's output name)")
    labels: tuple[str, ...] = ()
    emotions: tuple[tuple[str, str], ...] = ()
    blend = None
    detector = None
    if role == "landmarks":
        kind = _choice(out, "kind", LANDMARK_KINDS, path, "output.")
        layout = _layout(out, path)
        if kind == "points":
            space = _choice(out, "space", POINT_SPACES, path, "output.")
            output_spec = OutputSpec(out_name, kind, space, layout)
        else:
            heat = _heatmap(out, get_layout(layout).count, input_spec.size, path)
            conf = _fraction(out, "min_confidence", path, "output.")
            output_spec = OutputSpec(out_name, kind, "crop_pixels", layout, heat, conf)
    elif role == "classifier":
        kind = _choice(out, "kind", CLASS_KINDS, path, "output.")
        raw = require(data, "labels", list, path)
        if len(raw) < 2 or not all(isinstance(s, str) and s for s in raw):
            raise FileFormatError(path, "labels", "a list of at least two class names")
        labels = tuple(raw)
        emotions = _emotions(data, labels, path)
        blend = _fraction(data, "blend", path, "")
        output_spec = OutputSpec(out_name, kind)
    else:
        detector = det.parse_detector(data, path)
        output_spec = OutputSpec(out_name, "anchors")
    name = data.get("name", "")
    return ModelSpec(role, input_spec, output_spec, labels,
                     name if isinstance(name, str) else "", emotions=emotions, blend=blend,
                     detector=detector)  # fmt: skip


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
