"""A character provider for game tests: the renderer's synthetic face (and a recoloured twin,
for character switching), plus a few presets built from the rig's neutral curves."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from engine.pose import Pose
from engine.render.synthetic import synthetic_face
from engine.solve import neutral_curve


@functools.lru_cache(maxsize=2)
def base_face(subdivisions: int = 4):
    return synthetic_face(subdivisions)


def twin(ch):
    palette = dict(ch.palette)
    palette["skin"] = (0.80, 0.66, 0.52)
    palette["brow"] = (0.12, 0.10, 0.10)
    return dataclasses.replace(ch, id="twin", name="Twin", palette=palette)


def make_presets(rig) -> dict[str, Pose]:
    def shifted(region, dy_ends=0.0, dy_mid=0.0):
        c = neutral_curve(rig, region)
        p = c.points.copy()
        n = len(p)
        w = np.abs(np.linspace(-1, 1, n))
        p[:, 1] += dy_ends * w + dy_mid * (1 - w)
        return c.with_points(p)

    return {
        "neutral": Pose(),
        "joy": Pose(
            {
                "mouth_upper": shifted("mouth_upper", -0.35, 0.0),
                "mouth_lower": shifted("mouth_lower", -0.2, 0.15),
            }
        ),
        "sadness": Pose(
            {
                "mouth_upper": shifted("mouth_upper", 0.3, 0.0),
                "brow_R": shifted("brow_R", 0.2, -0.1),
                "brow_L": shifted("brow_L", 0.2, -0.1),
            }
        ),
        "surprise": Pose(
            {
                "mouth_lower": shifted("mouth_lower", 0.3, 0.6),
                "brow_R": shifted("brow_R", -0.35, -0.35),
                "brow_L": shifted("brow_L", -0.35, -0.35),
            }
        ),
    }


class SyntheticProvider:
    def __init__(self, subdivisions: int = 4) -> None:
        self.face = base_face(subdivisions)
        self.chars = {"testface": self.face, "twin": twin(self.face)}
        self._presets = make_presets(self.face.rig)
        self.loads = 0

    def list(self):
        return list(self.chars)

    def load(self, cid):
        self.loads += 1
        return self.chars[cid]

    def presets(self):
        return list(self._presets)

    def preset(self, name):
        return self._presets[name]

    def sketch_background(self, size):
        raise FileNotFoundError("no sketch drawing in tests")
