"""The Sketch Express core (thesis §3.5): strokes → curves → canvases → rig → poses → timeline.

Pure numpy/scipy/trimesh; nothing here imports pygame, and only engine/render/ imports moderngl.
"""

from engine.canvas import Rect
from engine.curve import Curve, edit_points
from engine.pose import Pose, RegionCurve, load_pose, save_pose
from engine.rig import Joint, LayoutMismatch, Region, Rig
from engine.solve import solve
from engine.stroke import Stroke

__all__ = [
    "Curve",
    "Joint",
    "LayoutMismatch",
    "Pose",
    "Rect",
    "Region",
    "RegionCurve",
    "Rig",
    "Stroke",
    "edit_points",
    "load_pose",
    "save_pose",
    "solve",
]
