"""A small synthetic rigged test mesh, built here so engine tests stand alone (no content/).

The reference surface is an icosphere of radius 1 centred at the origin, facing +z; joints sit
exactly on its triangles (snapped with closest_point)."""

import numpy as np
import pytest
import trimesh

from engine.canvas import Rect
from engine.rig import Joint, Region, Rig
from engine.skinning import SkinWeights
from engine.surface import closest_points

# region: (joints as (x, y) on the front of the sphere, canvas rect, default d)
LAYOUT = {
    "brow": ([(-0.3, 0.45), (0.0, 0.5), (0.3, 0.45)], Rect(0.2, 0.05, 0.8, 0.3), 0.08),
    "cheek": ([(-0.45, 0.0), (0.45, 0.0)], Rect(0.05, 0.35, 0.95, 0.55), 0.06),
    "mouth": (
        [(-0.3, -0.35), (-0.15, -0.3), (0.0, -0.28), (0.15, -0.3), (0.3, -0.35)],
        Rect(0.2, 0.6, 0.8, 0.8),
        0.06,
    ),
    "jaw": ([(0.0, -0.65)], Rect(0.35, 0.82, 0.65, 0.98), 0.08),
}


def make_rig(scale: float = 1.0, subdivisions: int = 4, layout=LAYOUT) -> Rig:
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=scale)
    joints = []
    regions = []
    for name, (xy, canvas, d) in layout.items():
        names = []
        for i, (x, y) in enumerate(xy):
            p = np.array([x, y, np.sqrt(max(0.0, 1 - x * x - y * y))]) * scale
            on = closest_points(mesh, p[None])[0][0]
            jn = f"{name}_{i}"
            joints.append(Joint(jn, name, tuple(float(v) for v in on)))
            names.append(jn)
        regions.append(Region(name, tuple(names), canvas, d * scale))
    neutral = np.array([j.neutral for j in joints])
    dist = np.linalg.norm(mesh.vertices[:, None, :] - neutral[None], axis=2)
    dense = np.exp(-((dist / (0.2 * scale)) ** 2))
    dense[dense < 1e-3] = 0
    return Rig("test/1", tuple(joints), tuple(regions), mesh, SkinWeights.from_dense(dense))


@pytest.fixture(scope="session")
def rig() -> Rig:
    return make_rig().warm()


@pytest.fixture(scope="session")
def big_rig() -> Rig:
    """The same layout on a head three times the size (for retargeting)."""
    return make_rig(scale=3.0, subdivisions=3).warm()
