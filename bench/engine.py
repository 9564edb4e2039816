"""Engine benchmarks: solving a full pose and translation skinning.

- ``engine.solve_ms``: median time to solve a pose with every region stroked (Z stage included)
  on a shipped character's standard rig (~30 joints); a synthetic rig when content/ is missing.
- ``engine.skin_ms_100k``: translation skinning of 100k vertices with 4 influences each.
"""

from __future__ import annotations

import numpy as np

from bench import median_ms
from engine.pose import Pose
from engine.sketch import curve_from_canvas_points
from engine.skinning import SkinWeights, skin
from engine.solve import solve


def _rig():
    try:
        from content import load_character

        return load_character("boy").rig, "boy"
    except Exception:  # content not built yet: a sphere rig of the same size
        import trimesh

        from engine.canvas import Rect
        from engine.rig import Joint, Region, Rig

        mesh = trimesh.creation.icosphere(subdivisions=5)
        counts = [3, 3, 3, 3, 3, 2, 2, 5, 3, 1]
        joints, regions = [], []
        for r, count in enumerate(counts):
            names = []
            for i in range(count):
                x, y = -0.4 + 0.8 * i / max(count - 1, 1), 0.6 - 0.12 * r
                joints.append(
                    Joint(f"r{r}_{i}", f"r{r}", (x, y, float(np.sqrt(1 - x * x - y * y))))
                )
                names.append(f"r{r}_{i}")
            regions.append(Region(f"r{r}", tuple(names), Rect(0.1, 0.1, 0.9, 0.9), 0.1))
        return Rig("bench/1", tuple(joints), tuple(regions), mesh), "sphere"


def run() -> dict[str, float | str]:
    rig, source = _rig()
    rig.warm()
    rng = np.random.default_rng(7)
    pose = Pose()
    for region in rig.regions:
        pts = np.column_stack([np.linspace(0, 1, 25), 0.5 + 0.2 * rng.standard_normal(25)])
        pose = pose.with_curve(region.name, curve_from_canvas_points(len(region.joints), pts))
    solve_ms = median_ms(lambda: solve(rig, pose), repeat=200, warmup=10)

    v, j = 100_000, 31
    idx = rng.integers(0, j, size=(v, 4))
    w = rng.random((v, 4))
    w /= w.sum(axis=1, keepdims=True)
    weights = SkinWeights(idx, w, j)
    verts = rng.standard_normal((v, 3))
    offsets = rng.standard_normal((j, 3)) * 0.01
    skin_ms = median_ms(lambda: skin(verts, weights, offsets), repeat=50)
    return {
        "engine.solve_ms": solve_ms,
        "engine.solve_joints": len(rig.joints),
        "engine.solve_rig": source,
        "engine.skin_ms_100k": skin_ms,
    }
