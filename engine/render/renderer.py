"""The toon renderer: a character's skinned mesh → pixels, offscreen (EGL) or in a window.

One class for both: the moderngl context is made outside and passed in (DESIGN §7). The
character's mesh, part ids, normals and skin weights are uploaded once (``set_character``);
a frame only sends the joint offsets (GPU skinning) or the skinned positions (CPU skinning).

Passes per frame: toon (3 bands, tinted shadows, soft rim, glossy eyes with a catch-light, an
unlit dark mouth interior, the region highlight) then outline (inverted hull, constant pixel
width), into a multisampled framebuffer that is resolved and read back."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from engine.camera import Camera, front
from engine.character import PART_ID, PARTS, Character
from engine.render import shaders
from engine.render.context import GLUnavailable, import_moderngl, is_software
from engine.skinning import MAX_INFLUENCES

log = logging.getLogger(__name__)

# Shading modes, per part (see toon.frag.glsl).
TOON, GLOSSY, UNLIT_DARK, EMISSIVE, SATIN = 0, 1, 2, 3, 4
PART_MODE = {
    "lips": SATIN,
    "eye_white": GLOSSY,
    "iris": GLOSSY,
    "pupil": GLOSSY,
    "highlight": EMISSIVE,
    "mouth_interior": UNLIT_DARK,
    "tongue": SATIN,
    "hair": SATIN,
}
# Parts that get an ink outline (the silhouette of the head, hair, ears, nose, eyes).
OUTLINED = frozenset(
    {"skin", "lips", "hair", "brow", "nose", "ear_inner", "cheek_blush", "eye_white"}
)
# Colours for parts a palette leaves out (friendly defaults, never magenta).
DEFAULT_COLORS = {
    "skin": (0.98, 0.80, 0.66),
    "lips": (0.90, 0.45, 0.45),
    "eye_white": (0.98, 0.98, 0.97),
    "iris": (0.30, 0.55, 0.85),
    "pupil": (0.05, 0.05, 0.08),
    "highlight": (1.0, 1.0, 1.0),
    "brow": (0.35, 0.22, 0.14),
    "hair": (0.45, 0.28, 0.16),
    "mouth_interior": (0.22, 0.06, 0.08),
    "teeth": (0.97, 0.96, 0.92),
    "tongue": (0.88, 0.42, 0.45),
    "nose": (0.98, 0.76, 0.62),
    "ear_inner": (0.95, 0.65, 0.62),
    "whisker": (0.20, 0.15, 0.12),
    "lash": (0.10, 0.07, 0.07),
    "cheek_blush": (0.98, 0.62, 0.60),
}
GLOW_COLOR = (1.0, 0.86, 0.36)
INK = (0.16, 0.10, 0.10)
SHADOW_TINT = (0.74, 0.66, 0.80)  # shadows lean cool and violet, as in cartoons
KEY_LIGHT = (-0.45, 0.55, 0.70)  # view space: from the upper left, in front
FILL_LIGHT = (0.7, -0.1, 0.6)
SKINNING_MODES = ("auto", "gpu", "cpu")


@dataclass(frozen=True, eq=False)
class Pick:
    """What is under a screen point: the render mesh's ``triangle`` index, the surface
    ``point`` (3,) on the posed mesh, the nearest ``joint`` (index into the rig) and its
    ``region``, and the ``part`` name of the triangle."""

    triangle: int
    point: np.ndarray
    joint: int
    region: str
    part: str = "skin"


def _normalize(v) -> tuple[float, float, float]:
    a = np.asarray(v, np.float64)
    a = a / np.linalg.norm(a)
    return tuple(float(x) for x in a)


def _rgba(color) -> tuple[float, float, float, float]:
    c = [float(x) for x in color]
    if len(c) == 3:
        c.append(1.0)
    if len(c) != 4:
        raise ValueError(f"a background needs 3 or 4 components, got {color!r}")
    if max(c) > 1.0:  # 0..255 given
        c = [x / 255.0 for x in c]
    return tuple(min(max(x, 0.0), 1.0) for x in c)


def _unpremultiply(img: np.ndarray) -> None:
    """In place: MSAA edges over a transparent clear are premultiplied; make them straight."""
    a = img[..., 3]
    edge = (a > 0) & (a < 255)
    if edge.any():
        rgb = img[edge, :3].astype(np.uint32) * 255 // a[edge, None]
        img[edge, :3] = np.minimum(rgb, 255).astype(np.uint8)


class _Target:
    """An offscreen render target: multisampled colour + depth, resolved into a plain one."""

    def __init__(self, ctx, width: int, height: int, samples: int):
        self.size = (int(width), int(height))
        self.samples = samples
        w, h = self.size
        self.resolve = ctx.framebuffer(color_attachments=[ctx.renderbuffer((w, h), 4)])
        if samples > 1:
            self.draw = ctx.framebuffer(
                color_attachments=[ctx.renderbuffer((w, h), 4, samples=samples)],
                depth_attachment=ctx.depth_renderbuffer((w, h), samples=samples),
            )
        else:
            self._depth = ctx.depth_renderbuffer((w, h))
            self.draw = ctx.framebuffer(
                color_attachments=self.resolve.color_attachments, depth_attachment=self._depth
            )

    def read(self, ctx) -> np.ndarray:
        if self.draw is not self.resolve and self.samples > 1:
            ctx.copy_framebuffer(self.resolve, self.draw)
        w, h = self.size
        out = np.empty((h, w, 4), np.uint8)
        self.resolve.read_into(out, components=4, alignment=1)
        return out

    def release(self) -> None:
        for fbo in {id(self.draw): self.draw, id(self.resolve): self.resolve}.values():
            for att in fbo.color_attachments:
                att.release()
            if fbo.depth_attachment is not None:
                fbo.depth_attachment.release()
            fbo.release()


class Renderer:
    """Renders one character at a time, posed by joint positions, with a Camera.

    ``skinning``: ``"gpu"`` (vertex shader, joint offsets as a uniform array), ``"cpu"``
    (sparse-matrix skinning in numpy, positions written to the vertex buffer) or ``"auto"``:
    CPU on software rasterizers (llvmpipe, where vertex shading is CPU work done per pass,
    measured faster, see docs/rendering.md), GPU on real GPUs."""

    def __init__(
        self,
        ctx,
        character: Character,
        size: tuple[int, int] = (512, 512),
        samples: int = 4,
        skinning: str = "auto",
        outline_px: float | None = None,
    ):
        if skinning not in SKINNING_MODES:
            raise ValueError(f"skinning must be one of {SKINNING_MODES}, got {skinning!r}")
        self.moderngl = import_moderngl()
        self.ctx = ctx
        if skinning == "auto":
            skinning = "cpu" if is_software(ctx) else "gpu"
        self.skinning = skinning
        max_samples = int(getattr(ctx, "max_samples", 0) or 0)
        self.samples = max(0, min(int(samples), max_samples)) if samples > 1 else 0
        self.outline_px = outline_px
        self._programs: dict = {}
        self._targets: dict = {}
        self._pick_target = None
        self._buffers: list = []
        self._vaos: dict = {}
        self.character: Character | None = None
        self._size = (0, 0)
        self.resize(*size)
        self.set_character(character)

    # --- setup --------------------------------------------------------------------------
    @property
    def size(self) -> tuple[int, int]:
        return self._size

    def resize(self, width: int, height: int) -> None:
        width, height = int(width), int(height)
        if width < 1 or height < 1:
            raise ValueError(f"render size must be positive, got {width}x{height}")
        if (width, height) == self._size:
            return
        for key in [k for k in self._targets if k == "main"]:
            self._targets.pop(key).release()
        if self._pick_target is not None:
            for att in self._pick_target.color_attachments:
                att.release()
            self._pick_target.depth_attachment.release()
            self._pick_target.release()
            self._pick_target = None
        self._size = (width, height)

    def _target(self, key, size) -> _Target:
        t = self._targets.get(key)
        if t is None or t.size != tuple(size):
            if t is not None:
                t.release()
            t = self._targets[key] = _Target(self.ctx, *size, self.samples)
        return t

    def _program(self, name: str, gpu: bool):
        key = (name, gpu, self._max_joints)
        prog = self._programs.get(key)
        if prog is None:
            defines = dict(MAX_JOINTS=self._max_joints, NUM_PARTS=len(PARTS), GPU_SKINNING=gpu)
            try:
                if name == "feedback":
                    prog = self.ctx.program(
                        vertex_shader=shaders.source("skin_feedback.vert", **defines),
                        varyings=["out_pos"],
                    )
                else:
                    prog = self.ctx.program(
                        vertex_shader=shaders.source(f"{name}.vert", **defines),
                        fragment_shader=shaders.source(f"{name}.frag", **defines),
                    )
            except self.moderngl.Error as exc:
                raise GLUnavailable(f"the {name} shaders do not compile here: {exc}") from exc
            self._programs[key] = prog
        return prog

    def _release_mesh(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        for buf in self._buffers:
            buf.release()
        self._buffers.clear()

    def set_character(self, character: Character) -> None:
        """Upload a character's mesh, parts, normals and skin weights (once per character)."""
        mesh = character.mesh
        vertices = np.asarray(mesh.vertices, np.float64)
        faces = np.asarray(mesh.faces, np.int64)
        parts = np.asarray(character.parts, np.int32)
        if parts.shape != (len(vertices),):
            raise ValueError(
                f"parts must be one id per vertex ({len(vertices)}), got {parts.shape}"
            )
        rig = character.rig
        weights = rig.skin
        count = len(rig.joints)
        if weights is None:
            idx = np.zeros((len(vertices), MAX_INFLUENCES), np.int32)
            wts = np.zeros((len(vertices), MAX_INFLUENCES), np.float32)
            matrix = None
        else:
            if len(weights.indices) != len(vertices):
                raise ValueError(
                    f"skin weights cover {len(weights.indices)} vertices, the mesh has "
                    f"{len(vertices)}"
                )
            idx, wts, matrix = weights.indices, weights.weights, weights.matrix
        self._max_joints = max(32, 1 << int(np.ceil(np.log2(max(count, 1)))))
        self._release_mesh()
        self.character = character

        # Vertices that any joint moves come first, so a CPU-skinned frame rewrites only the
        # front of the position buffer. Triangle order (the picking index) is unchanged.
        moving = np.zeros(len(vertices), bool)
        if matrix is not None:
            moving[np.unique(matrix.nonzero()[0])] = True
        perm = np.argsort(~moving, kind="stable")
        inverse = np.empty_like(perm)
        inverse[perm] = np.arange(len(perm))
        self._perm, self._moving_count = perm, int(moving.sum())
        self._skin_rows = matrix[perm[: self._moving_count]] if matrix is not None else None
        self._base = vertices[perm]
        self._base32 = self._base.astype(np.float32)
        faces_new = inverse[faces].astype(np.uint32)
        self._faces = faces  # original indices, for picking
        self._face_parts = parts[faces[:, 2]]  # GL's provoking vertex is the last one
        normals = np.asarray(mesh.vertex_normals, np.float32)[perm]
        self._neutral = np.asarray(rig.neutral, np.float64)

        static = np.zeros(
            len(vertices),
            dtype=[("n", "f4", 3), ("part", "i4"), ("j", "i4", 4), ("w", "f4", 4)],
        )
        static["n"], static["part"] = normals, parts[perm]
        static["j"], static["w"] = idx[perm], wts[perm]
        ctx = self.ctx
        self._vbo_pos = ctx.buffer(self._base32.tobytes(), dynamic=True)
        self._vbo_base = self._vbo_pos  # neutral positions (the CPU path gets its own copy)
        self._vbo_static = ctx.buffer(static.tobytes())
        self._ibo = ctx.buffer(faces_new.tobytes())
        outlined = np.array([PARTS[p] in OUTLINED for p in range(len(PARTS))])
        keep = outlined[parts[faces]].all(axis=1)
        self._ibo_outline = ctx.buffer(faces_new[keep].tobytes()) if keep.any() else None
        self._buffers = [self._vbo_pos, self._vbo_static, self._ibo]
        if self._ibo_outline is not None:
            self._buffers.append(self._ibo_outline)
        self._posed_key = None  # offsets currently in the position buffer (CPU path)
        self._joints = self._neutral.copy()
        self._offsets = np.zeros((self._max_joints, 3), np.float32)

        palette = np.zeros((len(PARTS), 3), np.float32)
        for i, name in enumerate(PARTS):
            palette[i] = character.palette.get(name, DEFAULT_COLORS[name])
        self._palette = palette
        self._modes = np.array([PART_MODE.get(p, TOON) for p in PARTS], np.int32)
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        self._bounds = np.array([lo, hi])
        self._region_masks: dict[str, np.ndarray] = {}
        self._scene_bytes = None
        log.debug(
            "uploaded %s: %d vertices (%d skinned), %d triangles",
            character.id,
            len(vertices),
            self._moving_count,
            len(faces),
        )

    def release(self) -> None:
        """Free this renderer's GPU objects (the context stays the caller's)."""
        self._release_mesh()
        for t in self._targets.values():
            t.release()
        self._targets.clear()
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()

    # --- per-frame state ------------------------------------------------------------------
    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) bounding box of the neutral render mesh."""
        return self._bounds

    def front_camera(self, size: tuple[int, int] | None = None) -> Camera:
        w, h = size or self._size
        return front(self._bounds, w, h)

    def _vao(self, name: str, gpu: bool, outline: bool = False):
        key = (name, gpu, outline)
        vao = self._vaos.get(key)
        if vao is None:
            prog = self._program(name, gpu)
            if name == "feedback":
                content = [
                    (self._base_buffer(), "3f", "in_pos"),
                    (self._vbo_static, "12x 4x 4i 4f", "in_joints", "in_weights"),
                ]
                ibo = None
            else:
                content = [
                    (self._vbo_pos, "3f", "in_pos"),
                    (
                        self._vbo_static,
                        "3f 1i 4i 4f",
                        "in_normal",
                        "in_part",
                        "in_joints",
                        "in_weights",
                    ),
                ]
                ibo = self._ibo_outline if outline else self._ibo
            vao = self.ctx.vertex_array(prog, content, index_buffer=ibo, skip_errors=True)
            self._vaos[key] = vao
        return vao

    def _base_buffer(self):
        if self._vbo_base is self._vbo_pos and self.skinning == "cpu":
            self._vbo_base = self.ctx.buffer(self._base32.tobytes())
            self._buffers.append(self._vbo_base)
        return self._vbo_base

    def _pose(self, joints) -> None:
        """Make ``joints`` (J, 3) the current pose: offsets for the GPU path, or skinned
        positions written to the vertex buffer for the CPU path."""
        if joints is None:
            joints = self._neutral
        joints = np.asarray(joints, np.float64)
        if joints.shape != self._neutral.shape:
            raise ValueError(f"joints must have shape {self._neutral.shape}, got {joints.shape}")
        self._joints = joints
        offsets = joints - self._neutral
        self._offsets[: len(offsets)] = offsets
        if self.skinning == "cpu" and self._skin_rows is not None:
            key = offsets.tobytes()
            if key != self._posed_key:
                n = self._moving_count
                posed = self._base[:n] + self._skin_rows @ offsets
                self._vbo_pos.write(posed.astype(np.float32).tobytes())
                self._posed_key = key

    def _mask(self, highlight) -> np.ndarray:
        mask = np.zeros(self._max_joints, np.float32)
        if highlight is None:
            return mask
        names = [highlight] if isinstance(highlight, str) else list(highlight)
        rig = self.character.rig
        for name in names:
            mask[rig.region_joints[rig.region(name).name]] = 1.0
        return mask

    def _set(self, prog, name, value) -> None:
        if name in prog:
            u = prog[name]
            if isinstance(value, np.ndarray):
                u.write(value.tobytes())
            else:
                u.value = value

    def _camera_for(self, camera: Camera | None, size) -> Camera:
        w, h = size
        if camera is None:
            return front(self._bounds, w, h)
        if (camera.width, camera.height) != (w, h):
            return camera.resized(w, h)
        return camera

    def _uniforms(self, prog, camera: Camera, flip: bool, highlight, size) -> None:
        proj = camera.proj
        if flip:
            proj = np.diag([1.0, -1.0, 1.0, 1.0]) @ proj
        self._set(prog, "u_view", np.ascontiguousarray(camera.view.T, np.float32))
        self._set(prog, "u_proj", np.ascontiguousarray(proj.T, np.float32))
        self._set(prog, "u_offsets", self._offsets)
        self._set(prog, "u_mask", self._mask(highlight))
        self._set(prog, "u_palette", self._palette)
        self._set(prog, "u_mode", self._modes)
        self._set(prog, "u_light", _normalize(KEY_LIGHT))
        self._set(prog, "u_fill", _normalize(FILL_LIGHT))
        self._set(prog, "u_glow_color", (*GLOW_COLOR, 0.55 if highlight is not None else 0.0))
        self._set(prog, "u_shadow_tint", SHADOW_TINT)
        self._set(prog, "u_ink", INK)
        self._set(prog, "u_viewport", (float(size[0]), float(size[1])))
        width = self.outline_px if self.outline_px is not None else max(1.0, size[1] / 300.0)
        self._set(prog, "u_width_px", float(width))

    def _draw_passes(self, camera, highlight, flip, size) -> None:
        mgl = self.moderngl
        ctx = self.ctx
        gpu = self.skinning == "gpu"
        ctx.enable(mgl.DEPTH_TEST | mgl.CULL_FACE)
        ctx.disable(mgl.BLEND)
        ctx.front_face = "cw" if flip else "ccw"
        ctx.cull_face = "back"
        toon = self._vao("toon", gpu)
        self._uniforms(toon.program, camera, flip, highlight, size)
        toon.render(mgl.TRIANGLES)
        if self._ibo_outline is not None:
            ctx.cull_face = "front"
            outline = self._vao("outline", gpu, outline=True)
            self._uniforms(outline.program, camera, flip, highlight, size)
            outline.render(mgl.TRIANGLES)
            ctx.cull_face = "back"
        ctx.front_face = "ccw"

    # --- the API ----------------------------------------------------------------------------
    def draw(
        self,
        joints=None,
        camera: Camera | None = None,
        highlight=None,
        background=None,
        framebuffer=None,
        viewport: tuple[int, int, int, int] | None = None,
    ) -> None:
        """Draw into ``framebuffer`` (default: the context's current screen, e.g. a pygame
        OPENGL window) without reading back; ``viewport`` (x, y, w, h) in GL pixels (y up).
        ``background`` None leaves the framebuffer's colour as is (only depth is cleared)."""
        fbo = framebuffer if framebuffer is not None else self.ctx.screen
        if viewport is None:
            viewport = (0, 0, *fbo.size)
        self._pose(joints)
        fbo.use()
        fbo.viewport = viewport
        size = (viewport[2], viewport[3])
        cam = self._camera_for(camera, size)
        if background is None:
            mask = fbo.color_mask
            fbo.color_mask = (False, False, False, False)
            fbo.clear(depth=1.0, viewport=viewport)
            fbo.color_mask = mask
        else:
            fbo.clear(*_rgba(background), depth=1.0, viewport=viewport)
        self._draw_passes(cam, highlight, flip=False, size=size)

    def render(
        self,
        joints=None,
        camera: Camera | None = None,
        highlight=None,
        background=(0.0, 0.0, 0.0, 0.0),
    ) -> np.ndarray:
        """Render offscreen at this renderer's size: ``joints`` (J, 3) posed joint positions
        (None: neutral), ``camera`` (None: the front view; resized to the render size when its
        own size differs), ``highlight`` a region name (or names) whose skin glows.

        Returns (h, w, 4) uint8 RGBA, top row first, straight (not premultiplied) alpha."""
        return self._render_to(
            self._target("main", self._size), joints, camera, highlight, background
        )

    def _render_to(self, target: _Target, joints, camera, highlight, background) -> np.ndarray:
        self._pose(joints)
        cam = self._camera_for(camera, target.size)
        bg = _rgba(background)
        target.draw.use()
        target.draw.clear(*bg, depth=1.0)
        self._draw_passes(cam, highlight, flip=True, size=target.size)
        img = target.read(self.ctx)
        if bg[3] < 1.0:
            _unpremultiply(img)
        return img

    def thumbnail(
        self, joints=None, size: tuple[int, int] = (128, 128), background=(0.0, 0.0, 0.0, 0.0)
    ) -> np.ndarray:
        """A small front render (h, w, 4) uint8 for the timeline."""
        target = self._target(("thumb", tuple(size)), size)
        return self._render_to(target, joints, front(self._bounds, *size), None, background)

    def pick(self, camera: Camera, px: float, py: float, joints=None) -> Pick | None:
        """What lies under pixel (px, py) of ``camera`` (top-left origin, y down) on the mesh
        as last posed (or posed by ``joints``): the triangle from a GPU id pass, the point by
        intersecting the camera ray with that posed triangle. None over the background."""
        mgl = self.moderngl
        if joints is not None:
            self._pose(joints)
        w, h = self._size
        x = int(np.floor(px * w / camera.width))
        y = int(np.floor(py * h / camera.height))
        if not (0 <= x < w and 0 <= y < h):
            return None
        cam = self._camera_for(camera, (w, h))
        if self._pick_target is None:
            self._pick_target = self.ctx.framebuffer(
                color_attachments=[self.ctx.renderbuffer((w, h), 1, dtype="i4")],
                depth_attachment=self.ctx.depth_renderbuffer((w, h)),
            )
        fbo = self._pick_target
        fbo.use()
        gl_y = h - 1 - y
        self.ctx.scissor = (x, gl_y, 1, 1)
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        vao = self._vao("pick", self.skinning == "gpu")
        self._uniforms(vao.program, cam, False, None, (w, h))
        self.ctx.enable(mgl.DEPTH_TEST | mgl.CULL_FACE)
        self.ctx.front_face, self.ctx.cull_face = "ccw", "back"
        vao.render(mgl.TRIANGLES)
        self.ctx.scissor = None
        raw = fbo.read(viewport=(x, gl_y, 1, 1), components=1, dtype="i4")
        tri = int(np.frombuffer(raw, np.int32)[0]) - 1
        if tri < 0:
            return None
        corners = self._posed_rows(self._faces[tri])
        origin, direction = camera.rays(np.array([[px, py]], np.float64))
        point = _ray_plane(origin[0], direction[0], corners)
        joint = int(np.argmin(np.linalg.norm(self._joints - point, axis=1)))
        rig = self.character.rig
        part = PARTS[int(self._face_parts[tri])]
        return Pick(tri, point, joint, rig.region_of_joint(joint), part)

    def _posed_rows(self, rows) -> np.ndarray:
        """Posed positions (n, 3) of original vertex indices ``rows`` (numpy skinning)."""
        verts = np.asarray(self.character.mesh.vertices, np.float64)[rows]
        skin = self.character.rig.skin
        if skin is None:
            return verts
        off = (self._joints - self._neutral)[skin.indices[rows]]  # (n, 4, 3)
        return verts + np.einsum("nk,nkc->nc", skin.weights[rows].astype(np.float64), off)

    def gpu_skinned_vertices(self, joints) -> np.ndarray:
        """(V, 3) vertices skinned by the vertex shader, read back with transform feedback, in
        the character mesh's vertex order (the GPU path's check against engine.skinning)."""
        joints = np.asarray(joints, np.float64)
        offsets = np.zeros((self._max_joints, 3), np.float32)
        offsets[: len(joints)] = joints - self._neutral
        vao = self._vao("feedback", True)
        self._set(vao.program, "u_offsets", offsets)
        count = len(self._base)
        out = self.ctx.buffer(reserve=count * 12)
        # a standalone context has no complete default framebuffer, and GL rejects draws
        # (even rasterizer-discarded ones) into an incomplete one
        self._target("main", self._size).draw.use()
        try:
            vao.transform(out, self.moderngl.POINTS, vertices=count)
            posed = np.frombuffer(out.read(), np.float32).reshape(count, 3)
        finally:
            out.release()
        result = np.empty((count, 3), np.float64)
        result[self._perm] = posed
        return result

    def cpu_skinned_vertices(self, joints) -> np.ndarray:
        """(V, 3) vertices as the CPU path writes them (float32 like the vertex buffer), in the
        character mesh's vertex order."""
        self._pose(joints)
        count = len(self._base)
        posed = np.frombuffer(self._vbo_pos.read(), np.float32).reshape(count, 3)
        result = np.empty((count, 3), np.float64)
        result[self._perm] = posed
        return result


def _ray_plane(origin, direction, corners) -> np.ndarray:
    """Where a ray meets the plane of a triangle (3, 3); the triangle's centroid if parallel."""
    a, b, c = corners
    n = np.cross(b - a, c - a)
    denom = float(direction @ n)
    if abs(denom) < 1e-15:
        return corners.mean(axis=0)
    t = float((a - origin) @ n) / denom
    return origin + direction * t


__all__ = ["DEFAULT_COLORS", "OUTLINED", "PART_ID", "Pick", "Renderer"]
