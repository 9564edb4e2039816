"""Glue between the game and the renderer: one :class:`AvatarView` per avatar panel.

The avatar is rendered **offscreen** (moderngl EGL context shared by the whole App) and the
RGBA image is blitted into the pygame window, so pygame draws the 2D UI normally around and
over it (docs/game.md explains the choice and the measurements). A frame is re-rendered only
when the joints, the camera, the highlighted region or the size change.

When no OpenGL context can be made (or the renderer is missing), a simple numpy point-splat
preview keeps the game playable; the App logs why once.
"""

from __future__ import annotations

import dataclasses
import functools
import logging

import numpy as np
import pygame

from engine import camera as cam
from engine.pose import Pose
from engine.solve import neutral_curve

log = logging.getLogger(__name__)

FRONT_YAW, FRONT_PITCH = 0.0, 0.0
# Orbiting is gentle and bounded: a drag across the whole panel's width turns the head by
# ORBIT_PANEL_DEG (120 px on a 700 px panel: about 12°, not 60°), the angle approaches the
# limits softly (tanh) and never passes them, and on release the head springs back to the
# front (SPRING_S: the time constant). At these limits the far eye stays inside the head's
# outline (tests/render/test_characters.py checks every shipped character at the corners).
YAW_LIMIT = 30.0
PITCH_LIMIT = 18.0
LIMITS = np.array([YAW_LIMIT, PITCH_LIMIT])
ORBIT_PANEL_DEG = 70.0
SPRING_S = 0.1
ZOOM = 0.8


def rgba_to_surface(img: np.ndarray) -> pygame.Surface:
    """(h, w, 4) uint8 RGBA → a per-pixel-alpha pygame Surface.

    Its pixels are stored as BGRA, the byte order of a 32-bit window on a little-endian
    machine, so blitting it onto the window is SDL's fast path (a 468 px avatar: 0.08 ms
    against 2.1 ms from RGBA, measured); the Surface shares the converted array (no copy)."""
    import cv2

    img = np.ascontiguousarray(img)
    h, w = img.shape[:2]
    return pygame.image.frombuffer(cv2.cvtColor(img, cv2.COLOR_RGBA2BGRA), (w, h), "BGRA")


class SoftwarePreview:
    """A dependency-free stand-in for the renderer: skinned vertices splatted with a z-buffer
    and Lambert shading. Same methods as the renderer that the game uses."""

    def __init__(self, character, size=(512, 512)) -> None:
        self.size = size
        self.set_character(character)

    def set_character(self, character) -> None:
        self.character = character
        self.colors = np.asarray(character.vertex_colors, np.float64)
        self.normals = np.asarray(character.mesh.vertex_normals, np.float64)

    def render(self, joints, camera, highlight=None, background=(0, 0, 0, 0)):
        w, h = camera.width, camera.height
        verts = self.character.posed_vertices(np.asarray(joints))
        p = camera.project(verts)
        eye = camera.eye
        view_dir = eye - verts
        view_dir /= np.linalg.norm(view_dir, axis=1, keepdims=True) + 1e-12
        facing = np.einsum("vc,vc->v", self.normals, view_dir)
        light = np.clip(0.55 + 0.45 * facing, 0.0, 1.0)
        col = self.colors * light[:, None]
        if highlight is not None and self.character.rig.skin is not None:
            rig = self.character.rig
            rows = rig.region_joints[highlight]
            wsum = np.asarray(rig.skin.matrix[:, rows].sum(axis=1)).ravel()
            glow = np.clip(wsum, 0, 1)[:, None]
            col = col * (1 - 0.45 * glow) + np.array([1.0, 0.82, 0.43]) * 0.45 * glow
        keep = (facing > -0.05) & (p[:, 0] >= 0) & (p[:, 0] < w) & (p[:, 1] >= 0) & (p[:, 1] < h)
        order = np.argsort(-p[keep, 2])  # far first, near overwrite
        xs = p[keep, 0][order].astype(int)
        ys = p[keep, 1][order].astype(int)
        cs = (np.clip(col[keep][order], 0, 1) * 255).astype(np.uint8)
        img = np.zeros((h, w, 4), np.uint8)
        img[:] = background
        radius = max(1, int(round(w / 220)))
        for dx in range(-radius, radius + 1):
            for dy in range(-radius, radius + 1):
                xx, yy = np.clip(xs + dx, 0, w - 1), np.clip(ys + dy, 0, h - 1)
                img[yy, xx, :3] = cs
                img[yy, xx, 3] = 255
        return img

    def pick(self, camera, px, py):
        return None

    def thumbnail(self, joints, size):
        bounds = self.character.mesh.bounds
        c = cam.three_quarter(bounds, size[0], size[1])
        return self.render(joints, c)


class AvatarView:
    """The avatar panel's camera (yaw/pitch orbit around the head) and its cached image."""

    def __init__(self, app, character, size=(512, 512)) -> None:
        self.app = app
        self.size = (max(16, int(size[0])), max(16, int(size[1])))
        self.yaw, self.pitch = FRONT_YAW, FRONT_PITCH
        self._drag = np.zeros(2)  # the drag so far, in degrees before the soft limit
        self._springing = False
        self.character = character
        self.backend = "software"
        self._renderer = None
        self._make_renderer()
        self._key = None
        self._surface: pygame.Surface | None = None
        self._shift_cache = None
        self.renders = 0

    def _make_renderer(self) -> None:
        ctx = self.app.gl_context() if self.app is not None else None
        if ctx is not None:
            try:
                from engine.render import Renderer

                self._renderer = Renderer(ctx, self.character, size=self.size)
                self.backend = "gl"
                return
            except Exception as exc:  # the renderer failing must never stop the game
                log.warning("renderer failed, using the simple preview: %s", exc)
        self._renderer = SoftwarePreview(self.character, self.size)
        self.backend = "software"

    # --- camera ---------------------------------------------------------------------------
    @property
    def camera(self):
        bounds = self.character.mesh.bounds
        target, distance = cam.framing(bounds)
        w, h = self.size
        # framing() fits the bounding sphere in the height; a head fills a panel better closer,
        # and a narrow panel needs the width to fit too.
        fit = max(1.0, h / w)
        return cam.orbit(target, distance * ZOOM * fit, self.yaw, self.pitch, w, h)

    def orbit(self, dx_px: float, dy_px: float) -> None:
        """Turn the head by a drag of (dx, dy) pixels (gently, within the limits)."""
        per_px = ORBIT_PANEL_DEG / max(self.size[0], 1)
        self._drag += (-dx_px * per_px, dy_px * per_px)
        # past the limits the drag only piles up a little (the head is already there)
        self._drag = np.clip(self._drag, -1.5 * LIMITS, 1.5 * LIMITS)
        self._springing = False
        self._apply_drag()

    def release(self) -> None:
        """The finger is off: spring back to the front (over a few frames, in update())."""
        self._springing = bool(np.any(self._drag))

    def update(self, dt: float) -> bool:
        """Advance the spring; True while the head is still turning back."""
        if not self._springing:
            return False
        self._drag *= float(np.exp(-max(dt, 0.0) / SPRING_S))
        if np.abs(self._drag).max() < 0.3:
            self._drag[:] = 0.0
            self._springing = False
        self._apply_drag()
        return self._springing

    def _apply_drag(self) -> None:
        self.yaw = FRONT_YAW + float(YAW_LIMIT * np.tanh(self._drag[0] / YAW_LIMIT))
        self.pitch = FRONT_PITCH + float(PITCH_LIMIT * np.tanh(self._drag[1] / PITCH_LIMIT))

    def face_front(self) -> None:
        self._drag[:] = 0.0
        self._springing = False
        self._apply_drag()

    @property
    def is_front(self) -> bool:
        return abs(self.yaw) < 0.5 and abs(self.pitch) < 0.5

    # --- character and size ----------------------------------------------------------------
    def set_character(self, character) -> None:
        self.character = character
        if hasattr(self._renderer, "set_character"):
            self._renderer.set_character(character)
        else:
            self._make_renderer()
        self._key = None

    def resize(self, size) -> None:
        size = (max(16, int(size[0])), max(16, int(size[1])))
        if size == self.size:
            return
        self.size = size
        if self.backend == "gl":
            if hasattr(self._renderer, "resize"):
                self._renderer.resize(*size)
            else:
                self._make_renderer()
        self._key = None

    def shift_bound_px(self, a: np.ndarray, b: np.ndarray) -> float:
        """An upper bound of how far any vertex of the avatar moves on screen, in pixels of
        this view's render, between joint positions ``a`` and ``b`` (J, 3), for the current
        camera (docs/become.md, Speed). A skinned vertex moves by its weights' combination of
        the joints' moves, so at most (the largest weight sum) × (the largest joint move) =
        m; a move m at depth z shifts its projection by at most f·m·(1 + t)/(z − m) pixels,
        with f the focal length in pixels, t the tangent of the view's half diagonal and z
        the depth of the head's bounding sphere's nearest point."""
        step = float(np.linalg.norm(np.asarray(a, np.float64) - b, axis=1).max(initial=0.0))
        if step == 0.0:
            return 0.0
        camera = self.camera
        w, h = camera.width, camera.height
        fx, fy = camera.proj[0, 0], camera.proj[1, 1]
        bounds = np.asarray(self.character.mesh.bounds, np.float64)
        centre = bounds.mean(axis=0)
        radius = np.linalg.norm(bounds[1] - bounds[0]) / 2
        move = _max_weight_sum(self.character) * step
        near = np.linalg.norm(camera.eye - centre) - radius - move
        if near <= 0:
            return float("inf")
        focal = max(fx * w / 2, fy * h / 2)
        tangent = float(np.hypot(1 / fx, 1 / fy))
        return float(focal * move * (1 + tangent) / near)

    def shift_px(self, a: np.ndarray, b: np.ndarray) -> float:
        """How far any vertex of the avatar moves on screen, in pixels of this view's render,
        between joint positions ``a`` and ``b`` (J, 3): both poses skinned and projected with
        the current camera (``b``'s projection is kept for the next call, ~0.5 ms a call)."""
        camera = self.camera
        key = (np.asarray(b, np.float64).tobytes(), camera.view.tobytes(), camera.proj.tobytes(),
               camera.width, camera.height, id(self.character))  # fmt: skip
        if self._shift_cache is None or self._shift_cache[0] != key:
            self._shift_cache = (key, self._projected(b, camera))
        moved = self._projected(a, camera) - self._shift_cache[1]
        return float(np.sqrt(np.einsum("vc,vc->v", moved, moved).max(initial=0.0)))

    def _projected(self, joints, camera) -> np.ndarray:
        return camera.project(self.character.posed_vertices(np.asarray(joints, np.float64)))[:, :2]

    # --- pixels -----------------------------------------------------------------------------
    def _gl_safe(self, method: str, *args, **kwargs):
        """``self._renderer.method(...)``; when a GL call fails (a lost context) the App makes
        a new context and this view a new renderer (or the simple preview), then it retries."""
        try:
            return getattr(self._renderer, method)(*args, **kwargs)
        except Exception as exc:  # moderngl.Error, or anything a dying driver raises
            if self.backend != "gl" or self.app is None:
                raise
            self.app.gl_lost(exc, getattr(self._renderer, "ctx", None))
            self._make_renderer()
            self._key = None
            return getattr(self._renderer, method)(*args, **kwargs)

    def surface(self, joints: np.ndarray, highlight: str | None = None) -> pygame.Surface:
        """The avatar image for ``joints`` (J, 3) (cached while nothing changes)."""
        joints = np.asarray(joints, np.float64)
        key = (
            joints.tobytes(),
            round(self.yaw, 3),
            round(self.pitch, 3),
            highlight,
            self.size,
            id(self.character),
        )
        if key != self._key or self._surface is None:
            img = self._gl_safe(
                "render", joints, self.camera, highlight=highlight, background=(0, 0, 0, 0)
            )
            self._surface = rgba_to_surface(img)
            self._key = key
            self.renders += 1
        return self._surface

    def image(self, joints, highlight=None) -> np.ndarray:
        """(h, w, 4) uint8 RGBA of the current view (tests compare pixels with this)."""
        return self._gl_safe(
            "render",
            np.asarray(joints, np.float64),
            self.camera,
            highlight=highlight,
            background=(0, 0, 0, 0),
        )

    def pick_region(self, px: float, py: float) -> str | None:
        """The region under panel pixel (px, py), or None."""
        try:
            hit = self._renderer.pick(self.camera, px, py)
        except Exception as exc:
            log.debug("pick failed: %s", exc)
            return None
        return getattr(hit, "region", None) if hit is not None else None

    def thumbnail(self, joints, size=(160, 160), crop: bool = True) -> pygame.Surface:
        """A front render of ``joints`` filling ``size``: rendered at 2× and cropped to the
        head with a small margin (``crop``), so small thumbnails stay crisp and big."""
        w, h = int(size[0]), int(size[1])
        if not crop:
            return rgba_to_surface(
                self._gl_safe("thumbnail", np.asarray(joints, np.float64), (w, h))
            )
        img = self._gl_safe("thumbnail", np.asarray(joints, np.float64), (2 * w, 2 * h))
        return rgba_to_surface(crop_to_content(img, w / h))


def _max_weight_sum(character) -> float:
    """The largest sum of one vertex's skin weights (at most 1 for a standard rig)."""
    cached = _WEIGHT_SUMS.get(id(character))
    if cached is None or cached[0] is not character:
        skin = character.rig.skin
        total = 1.0
        if skin is not None:
            total = float(np.abs(np.asarray(skin.weights, np.float64)).sum(axis=1).max())
        cached = _WEIGHT_SUMS[id(character)] = (character, max(total, 1e-12))
    return cached[1]


_WEIGHT_SUMS: dict[int, tuple] = {}


def crop_to_content(img: np.ndarray, aspect: float = 1.0, margin: float = 0.06) -> np.ndarray:
    """The part of an RGBA image (h, w, 4) holding non-transparent pixels, grown to ``aspect``
    (w/h) with a ``margin`` (fraction of the size); the whole image when it is empty."""
    alpha = img[..., 3] > 8
    if not alpha.any():
        return img
    ys, xs = np.nonzero(alpha)
    y0, y1, x0, x1 = ys.min(), ys.max() + 1, xs.min(), xs.max() + 1
    ch, cw = (y1 - y0) * (1 + 2 * margin), (x1 - x0) * (1 + 2 * margin)
    if cw / ch < aspect:
        cw = ch * aspect
    else:
        ch = cw / aspect
    cy, cx = (y0 + y1) / 2, (x0 + x1) / 2
    h, w = img.shape[:2]
    cw, ch = min(cw, w), min(ch, h)
    xa = int(round(min(max(cx - cw / 2, 0), w - cw)))
    ya = int(round(min(max(cy - ch / 2, 0), h - ch)))
    return np.ascontiguousarray(img[ya : ya + int(round(ch)), xa : xa + int(round(cw))])


# --- a demo provider: the renderer's synthetic face, for tests and screenshots without content ---


@functools.lru_cache(maxsize=2)
def _base_face(subdivisions: int = 4):
    from engine.render.synthetic import synthetic_face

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


class DemoProvider:
    """Characters from engine.render.synthetic (the face and a recoloured twin) with a few
    presets made from neutral curves: what tests and the screenshot tour use when no
    characters are shipped."""

    def __init__(self, subdivisions: int = 4) -> None:
        self.face = _base_face(subdivisions)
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
