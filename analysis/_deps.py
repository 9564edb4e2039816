"""Optional heavy dependencies, imported in one place (DESIGN §7).

Each ``require_*`` imports its module on first use and fails with a message that says what to
install, so ``import analysis`` stays cheap and works without them."""

from __future__ import annotations

import importlib
import importlib.util
import os
from functools import cache
from pathlib import Path


class MissingDependency(RuntimeError):
    """An optional package is not installed; the message says which one to install."""


def _import(module: str, package: str, why: str):
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependency(
            f"{why} needs the Python package '{package}': pip install {package} ({exc})"
        ) from exc


def require_dlib():
    return _import("dlib", "dlib-bin", "the default face detector and 68-point landmarks")


def require_onnxruntime():
    return _import("onnxruntime", "onnxruntime", "user-supplied ONNX models")


def require_onnx():
    return _import("onnx", "onnx", "checking ONNX model files")


@cache
def dlib_model_path(name: str = "shape_predictor_68_face_landmarks.dat") -> Path:
    """Path of a model file shipped by the ``face-recognition-models`` package.

    Found with importlib.util.find_spec (not pkg_resources). ``BUILDAFACE_DLIB_MODEL`` overrides
    the 68-point model's path."""
    override = os.environ.get("BUILDAFACE_DLIB_MODEL")
    if override and name == "shape_predictor_68_face_landmarks.dat":
        path = Path(override)
        if not path.is_file():
            raise MissingDependency(f"BUILDAFACE_DLIB_MODEL points to {path}, which is not a file")
        return path
    spec = importlib.util.find_spec("face_recognition_models")
    if spec is None or not spec.origin:
        raise MissingDependency(
            "the 68-point landmark model comes with the package 'face-recognition-models': "
            "pip install face-recognition-models"
        )
    path = Path(spec.origin).parent / "models" / name
    if not path.is_file():
        raise MissingDependency(f"face-recognition-models is installed but {path} is missing")
    return path
