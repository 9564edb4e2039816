"""The moderngl renderer (DESIGN §1): a posed character → pixels, offscreen (EGL) or in a
window. The one place below game/ that imports moderngl.

    ctx = create_offscreen_context()                 # or moderngl.create_context() in a window
    r = Renderer(ctx, character, size=(640, 480), samples=4)
    img = r.render(joints, camera, highlight="brow_L")   # (h, w, 4) uint8 RGBA, top row first
"""

from engine.render.context import (
    DEBIAN_PACKAGES,
    GLUnavailable,
    create_offscreen_context,
    is_software,
)
from engine.render.renderer import VIEWS, Pick, Renderer, portrait_camera

__all__ = [
    "DEBIAN_PACKAGES",
    "GLUnavailable",
    "Pick",
    "Renderer",
    "VIEWS",
    "create_offscreen_context",
    "is_software",
    "portrait_camera",
]
