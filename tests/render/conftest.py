"""Fixtures for the renderer tests: one EGL offscreen context per session, the synthetic test
face (engine.render.synthetic) and, when content/ ships them, the real characters."""

from __future__ import annotations

import numpy as np
import pytest

from engine.pose import Pose
from engine.solve import neutral_curve, solve

SIZE = (256, 256)


@pytest.fixture(scope="session")
def ctx():
    from engine.render import create_offscreen_context

    context = create_offscreen_context()
    yield context
    context.release()


@pytest.fixture(scope="session")
def face():
    from engine.render.synthetic import synthetic_face

    return synthetic_face()


@pytest.fixture(scope="session")
def renderer(ctx, face):
    from engine.render import Renderer

    r = Renderer(ctx, face, size=SIZE, samples=4)
    yield r
    r.release()


def shifted_pose(rig, region: str, dy: float) -> Pose:
    """A canvas pose moving every edit point of ``region`` by ``dy`` (canvas-normalized, y
    down: positive pulls down)."""
    curve = neutral_curve(rig, region)
    points = curve.points + np.array([0.0, dy])
    return Pose().with_curve(region, curve.with_points(points))


def posed_joints(rig, region: str, dy: float) -> np.ndarray:
    return solve(rig, shifted_pose(rig, region, dy))


def changed(a: np.ndarray, b: np.ndarray, threshold: int = 24) -> np.ndarray:
    """(h, w) mask of pixels whose RGBA differs by more than ``threshold`` in any channel."""
    return (np.abs(a.astype(np.int16) - b.astype(np.int16)) > threshold).any(axis=2)
