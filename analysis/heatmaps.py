"""Decoding heatmap landmark outputs (a sidecar's ``output.kind: "heatmaps"``, docs/analysis.md).

A heatmap model outputs, per point, a confidence map over a coarse grid and optionally two offset
maps that refine the argmax cell. ``HeatmapDecode`` holds what the sidecar says about the decode;
``decode`` turns one output tensor into points in the pixels of the model's input crop and one
confidence per point. Pure numpy, no model here."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

AXIS_ORDERS = ("CHW", "HWC")  # channels first (NCHW outputs) or last (NHWC)
OFFSET_TRANSFORMS = ("identity", "logit", "tanh")
GRID_MAPPINGS = ("span", "cells")


@dataclass(frozen=True)
class HeatmapDecode:
    """How to read a heatmap output.

    - ``points``: the number of points (one heatmap each);
    - ``grid``: (width, height) of the maps; ``axis_order``: "CHW" or "HWC" after the batch;
    - ``heatmaps``, ``offset_x``, ``offset_y``: the first channel of each block of ``points``
      channels (``offset_x``/``offset_y`` None: no offsets, the cell alone);
    - ``offset_transform``: "identity", "logit" (ln(p / (1 - p)), p clipped into (0, 1)) or
      "tanh", then times ``offset_scale``;
    - ``grid_mapping``: "span": u = column / (width - 1) + offset (cell 0 at the crop's first
      pixel, the last cell at its last); "cells": u = (column + 0.5 + offset) / width (offsets in
      cells, cell centres);
    - ``resolution``: (x, y) the crop pixels u = 1 stands for (points = u x resolution, in the
      pixels of the input crop)."""

    points: int
    grid: tuple[int, int]
    axis_order: str = "CHW"
    heatmaps: int = 0
    offset_x: int | None = None
    offset_y: int | None = None
    offset_transform: str = "identity"
    offset_scale: float = 1.0
    grid_mapping: str = "span"
    resolution: tuple[float, float] = (1.0, 1.0)

    @property
    def channels_needed(self) -> int:
        starts = [s for s in (self.heatmaps, self.offset_x, self.offset_y) if s is not None]
        return max(starts) + self.points

    def expected_shape(self) -> tuple[int, int, int]:
        """The output's shape after the batch dimension, at least ``channels_needed`` channels
        (the order given by ``axis_order``)."""
        w, h = self.grid
        c = self.channels_needed
        return (c, h, w) if self.axis_order == "CHW" else (h, w, c)


def _transform(v: np.ndarray, how: str) -> np.ndarray:
    if how == "logit":
        p = np.clip(v, 1e-7, 1.0 - 1e-7)
        return np.log(p / (1.0 - p))
    if how == "tanh":
        return np.tanh(v)
    return v


def decode(output: np.ndarray, spec: HeatmapDecode) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 2) in crop pixels and confidences (N,) from one output (1, ...) or (...)."""
    a = np.asarray(output, dtype=np.float64)
    if a.ndim == 4:
        a = a[0]
    if a.ndim != 3:
        raise ValueError(f"a heatmap output must be 3-D after the batch, got shape {a.shape}")
    if spec.axis_order == "HWC":
        a = a.transpose(2, 0, 1)
    c, h, w = a.shape
    if (w, h) != tuple(spec.grid) or c < spec.channels_needed:
        want = spec.expected_shape()
        raise ValueError(f"heatmap output has shape {output.shape}, expected (1, {want}) or more")
    n = spec.points
    maps = a[spec.heatmaps : spec.heatmaps + n].reshape(n, h * w)
    cell = maps.argmax(axis=1)
    conf = maps[np.arange(n), cell]
    rows, cols = np.divmod(cell, w)
    off = np.zeros((n, 2))
    for axis, start in ((0, spec.offset_x), (1, spec.offset_y)):
        if start is not None:
            raw = a[start : start + n].reshape(n, h * w)[np.arange(n), cell]
            off[:, axis] = _transform(raw, spec.offset_transform) * spec.offset_scale
    if spec.grid_mapping == "span":
        u = np.stack([cols / max(w - 1, 1), rows / max(h - 1, 1)], axis=1) + off
    else:
        u = (np.stack([cols, rows], axis=1) + 0.5 + off) / np.array([w, h])
    return u * np.asarray(spec.resolution, dtype=np.float64), conf
