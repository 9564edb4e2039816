"""The toon renderer: a character's skinned mesh → pixels, offscreen (EGL) or in a window.

One class for both: the moderngl context is made outside and passed in (DESIGN §7). The
character's mesh, part ids, normals and skin weights are uploaded once (``set_character``);
a frame only sends the joint offsets (GPU skinning) or the skinned positions (CPU skinning).

Passes per frame: toon (3 bands, tinted shadows, soft rim, glossy eyes with a catch-light, an
unlit dark mouth interior, the region highlight; a second output carries depth and an "ink
group" per part), then ink (a full-screen pass drawing lines where the ink group changes or the
depth creases: silhouettes, eyes, iris, brows, mouth), then readback. See docs/rendering.md."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from engine.camera import Camera, framing, front, orbit
from engine.character import PART_ID, PARTS, Character
from engine.render import glsl
from engine.render.context import GLUnavailable, import_moderngl, is_software
from engine.render.lip_line import LipLine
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
# Ink groups: a line is drawn where neighbouring pixels belong to different groups (NO_LINE:
# never, e.g. the catch-light sitting on the iris). Skin, lips, nose and blush share one group:
# they get lines only where the depth creases (a silhouette), not at their colour borders.
# The toon pass writes the group as its alpha (code / 255); 0 is the background.
NO_LINE = 254
INK_GROUP = {
    "skin": 1,
    "lips": 1,
    "nose": 1,
    "cheek_blush": 1,
    "ear_inner": 1,
    "eye_white": 2,
    "iris": 3,
    "pupil": 3,
    "highlight": NO_LINE,
    "brow": 4,
    "hair": 5,
    "mouth_interior": 6,
    "tongue": 6,
    "teeth": 7,
    "whisker": 8,
    "lash": 9,
}
BACKGROUND_CODE = 0.0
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
GL_MULTISAMPLE = 0x809D  # (moderngl has no flag for it)
CREASE = (0.025, 0.05)  # depth-Laplacian thresholds for crease lines, in head sizes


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


VIEWS = {"front": (0.0, 0.0), "three-quarter": (35.0, 8.0), "side": (80.0, 4.0)}


def portrait_camera(
    bounds, view: str = "front", width: int = 512, height: int = 512, zoom: float = 1.0
) -> Camera:
    """A camera for stills: ``view`` (front, three-quarter, side) framed like
    engine.camera.front (``zoom`` 1) or closer (``zoom`` > 1 fills more of the picture)."""
    if view not in VIEWS:
        raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
    if zoom <= 0:
        raise ValueError(f"zoom must be positive, got {zoom}")
    target, distance = framing(bounds)
    yaw, pitch = VIEWS[view]
    return orbit(target, distance / zoom, yaw, pitch, width, height)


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
    """An offscreen render target: the toon pass's colour (alpha = ink-group code) + depth
    (multisampled when ``samples`` > 1, then resolved into textures), and an RGBA8 output for
    readback."""

    def __init__(self, ctx, width: int, height: int, samples: int, output: bool = True):
        self.size = (int(width), int(height))
        self.samples = samples
        self.scale = 1  # supersampling factor of the renders made with it
        self.state = None  # what the frame in it was drawn with (camera, highlight, …)
        self.offsets = None  # and the joint offsets (J, 3): incremental redraws start here
        w, h = self.size
        nearest = import_moderngl().NEAREST
        self._objects = []
        keep = self._objects.append
        self.color = ctx.texture((w, h), 4)
        self.depth = ctx.depth_texture((w, h))
        self.depth.compare_func = ""
        for tex in (self.color, self.depth):
            tex.filter = (nearest, nearest)
            tex.repeat_x = tex.repeat_y = False
            keep(tex)
        if samples > 1:
            color = ctx.renderbuffer((w, h), 4, samples=samples)
            depth = ctx.depth_renderbuffer((w, h), samples=samples)
            keep(color)
            keep(depth)
            self.resolve = ctx.framebuffer(
                color_attachments=[self.color], depth_attachment=self.depth
            )
            keep(self.resolve)
        else:
            color, depth = self.color, self.depth
            self.resolve = None
        self.scene = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
        keep(self.scene)
        self.output = None
        if output:
            self.output = ctx.framebuffer(color_attachments=[ctx.renderbuffer((w, h), 4)])
            keep(self.output.color_attachments[0])
            keep(self.output)

    def clear(self, background) -> None:
        r, g, b, _a = background
        self.scene.clear(r, g, b, BACKGROUND_CODE, depth=1.0)

    def resolve_scene(self, ctx) -> None:
        if self.resolve is not None:
            ctx.copy_framebuffer(self.resolve, self.scene)

    def read(self) -> np.ndarray:
        w, h = self.size
        out = np.empty((h, w, 4), np.uint8)
        self.output.read_into(out, components=4, alignment=1)
        return out

    def release(self) -> None:
        for obj in reversed(self._objects):
            obj.release()
        self._objects.clear()


class Renderer:
    """Renders one character at a time, posed by joint positions, with a Camera.

    ``skinning``: ``"gpu"`` (vertex shader, joint offsets as a uniform array), ``"cpu"``
    (sparse-matrix skinning in numpy, positions written to the vertex buffer) or ``"auto"``:
    CPU on software rasterizers (llvmpipe: vertex shading is CPU work there; measured equal
    within the noise, and the CPU path's vertex stage reads fewer attributes, see
    docs/rendering.md), GPU on real GPUs.

    ``samples``: MSAA samples (clamped to what the context supports); None picks 0 on software
    rasterizers (MSAA doubles llvmpipe's raster cost; the ink lines hide most stair-steps)
    and 4 on GPUs. ``render(..., samples=4)`` overrides it for one still frame.
    ``supersample``: render at N× the size and average down (stills: soft ink lines).
    ``line_px``: ink-line tap distance (default: 1 px per 480 px of the shorter side).
    ``incremental``: when only joints changed since the last frame of a render target (same
    camera, highlight, background), redraw just the screen rectangle those joints can touch;
    the pixels are the same as a full redraw (tested)."""

    _uploads = 0  # every set_character gets a new id, so old frames are never reused

    def __init__(
        self,
        ctx,
        character: Character,
        size: tuple[int, int] = (512, 512),
        samples: int | None = None,
        skinning: str = "auto",
        line_px: int | None = None,
        supersample: int = 1,
        incremental: bool = True,
    ):
        if skinning not in SKINNING_MODES:
            raise ValueError(f"skinning must be one of {SKINNING_MODES}, got {skinning!r}")
        self.moderngl = import_moderngl()
        self.ctx = ctx
        if skinning == "auto":
            skinning = "cpu" if is_software(ctx) else "gpu"
        self.skinning = skinning
        if samples is None:  # auto: MSAA doubles the raster cost on llvmpipe
            samples = 0 if is_software(ctx) else 4
        self.samples = self._clamp_samples(samples)
        if supersample < 1:
            raise ValueError(f"supersample must be at least 1, got {supersample}")
        self.supersample = int(supersample)
        self.incremental = bool(incremental)
        self.line_px = line_px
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
        for key in [k for k in self._targets if k == ("main",)]:
            self._targets.pop(key).release()
        self._release_pick_target()
        self._size = (width, height)

    def _target(self, key, size, output: bool = True, samples: int | None = None) -> _Target:
        samples = self.samples if samples is None else self._clamp_samples(samples)
        t = self._targets.get(key)
        if t is None or t.size != tuple(size) or t.samples != samples:
            if t is not None:
                t.release()
            t = self._targets[key] = _Target(self.ctx, *size, samples, output)
        return t

    def _clamp_samples(self, samples: int) -> int:
        max_samples = int(getattr(self.ctx, "max_samples", 0) or 0)
        return max(0, min(int(samples), max_samples)) if samples > 1 else 0

    def _program(self, name: str, gpu: bool, highlight: bool = False):
        key = (name, gpu, highlight, self._max_joints)
        prog = self._programs.get(key)
        if prog is None:
            defines = dict(
                MAX_JOINTS=self._max_joints,
                NUM_PARTS=len(PARTS),
                GPU_SKINNING=gpu,
                HIGHLIGHT=highlight,
            )
            try:
                if name == "feedback":
                    prog = self.ctx.program(
                        vertex_shader=glsl.source("skin_feedback.vert", **defines),
                        varyings=["out_pos"],
                    )
                else:
                    prog = self.ctx.program(
                        vertex_shader=glsl.source(f"{name}.vert", **defines),
                        fragment_shader=glsl.source(f"{name}.frag", **defines),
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
        if not np.isfinite(vertices).all():
            bad = int((~np.isfinite(vertices).all(axis=1)).sum())
            raise ValueError(f"character {character.id!r}: {bad} mesh vertices are not finite")
        if len(parts) and (parts.min() < 0 or parts.max() >= len(PARTS)):
            raise ValueError(f"character {character.id!r}: part ids must be 0..{len(PARTS) - 1}")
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
        self._buffers = [self._vbo_pos, self._vbo_static, self._ibo]
        self._lip = LipLine(character)  # the line where the lips meet (lip_line.py)
        if self._lip.count:
            self._vbo_lip = ctx.buffer(reserve=self._lip.count * 12, dynamic=True)
            self._vbo_lip_static = ctx.buffer(self._lip.static_rows().tobytes())
            self._buffers += [self._vbo_lip, self._vbo_lip_static]
        self._posed_key = None  # offsets currently in the position buffer (CPU path)
        self._joints = self._neutral.copy()
        self._offsets = np.zeros((self._max_joints, 3), np.float32)

        palette = np.zeros((len(PARTS), 3), np.float32)
        for i, name in enumerate(PARTS):
            palette[i] = character.palette.get(name, DEFAULT_COLORS[name])
        self._palette = palette
        self._modes = np.array([PART_MODE.get(p, TOON) for p in PARTS], np.int32)
        self._groups = np.array([INK_GROUP.get(p, 1) for p in PARTS], np.float32) / 255.0
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        self._bounds = np.array([lo, hi])
        self._region_masks: dict[str, np.ndarray] = {}
        # per joint, the neutral bounds of the vertices it moves (for incremental redraws)
        boxes = np.full((count, 2, 3), np.nan)
        if matrix is not None:
            csc = matrix.tocsc()
            for jn in range(count):
                rows = csc.indices[csc.indptr[jn] : csc.indptr[jn + 1]]
                if len(rows):
                    boxes[jn] = vertices[rows].min(axis=0), vertices[rows].max(axis=0)
            sums = np.asarray(matrix.sum(axis=1)).ravel()
            self._max_weight = float(max(1.0, sums.max(initial=0.0)))
        else:
            self._max_weight = 1.0
        boxes[np.isnan(boxes).any(axis=(1, 2))] = (lo, hi)  # no vertices: the whole mesh (safe)
        self._joint_boxes = boxes
        Renderer._uploads += 1
        self._upload_id = Renderer._uploads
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
        self._release_pick_target()
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()

    def _release_pick_target(self) -> None:
        if self._pick_target is not None:
            for att in self._pick_target.color_attachments:
                att.release()
            self._pick_target.depth_attachment.release()
            self._pick_target.release()
            self._pick_target = None

    # --- per-frame state ------------------------------------------------------------------
    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) bounding box of the neutral render mesh."""
        return self._bounds

    def front_camera(self, size: tuple[int, int] | None = None) -> Camera:
        w, h = size or self._size
        return front(self._bounds, w, h)

    def _vao(self, name: str, gpu: bool, highlight: bool = False):
        key = (name, gpu, highlight)
        vao = self._vaos.get(key)
        if vao is None:
            prog = self._program("toon" if name == "lip" else name, gpu, highlight)
            ibo = self._ibo
            if name == "feedback":
                content = [
                    (self._base_buffer(), "3f", "in_pos"),
                    (self._vbo_static, "12x 4x 4i 4f", "in_joints", "in_weights"),
                ]
                ibo = None
            elif name == "ink":
                content, ibo = [], None
            else:
                static = ["in_normal", "in_part", "in_joints", "in_weights"]
                layout = ["3f", "1i", "4i", "4f"]
                skip = {
                    "in_normal": "12x",
                    "in_part": "4x",
                    "in_joints": "16x",
                    "in_weights": "16x",
                }
                fmt = " ".join(
                    f if a in prog else skip[a] for a, f in zip(static, layout, strict=True)
                )
                used = [a for a in static if a in prog]
                lip = name == "lip"  # the toon program on the lip line's own buffers
                content = [(self._vbo_lip if lip else self._vbo_pos, "3f", "in_pos")]
                if used:
                    content.append((self._vbo_lip_static if lip else self._vbo_static, fmt, *used))
                if lip:
                    ibo = None
            vao = self.ctx.vertex_array(prog, content, index_buffer=ibo)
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
        self._set(prog, "u_mvp", np.ascontiguousarray((proj @ camera.view).T, np.float32))
        self._set(prog, "u_nview", np.ascontiguousarray(camera.view[:3, :3].T, np.float32))
        self._set(prog, "u_offsets", self._offsets)
        self._set(prog, "u_palette", self._palette)
        self._set(prog, "u_mode", self._modes)
        self._set(prog, "u_group", self._groups)
        self._set(prog, "u_light", _normalize(KEY_LIGHT))
        self._set(prog, "u_fill", _normalize(FILL_LIGHT))
        self._set(prog, "u_shadow_tint", SHADOW_TINT)
        w, h = size
        self._set(prog, "u_screen", (2.0 / w, 2.0 / h, float(proj[0, 0]), float(proj[1, 1])))
        head = float(np.linalg.norm(self._bounds[1] - self._bounds[0]))
        self._depth_params = (float(proj[2, 2]), float(proj[2, 3]), 1.0 / head)
        if highlight is not None:
            self._set(prog, "u_mask", self._mask(highlight))
            self._set(prog, "u_glow_color", (*GLOW_COLOR, 0.55))

    def _line_width(self, size, scale: int = 1) -> int:
        """Ink tap distance in target pixels (the line is about twice as wide); ``scale`` is
        the supersampling factor, so a still's lines match the output size."""
        if self.line_px is not None:
            return max(1, int(self.line_px)) * scale
        return max(1, round(min(size) / scale / 480)) * scale

    def _toon_pass(self, target: _Target, camera, highlight, flip, background, rect=None) -> None:
        mgl = self.moderngl
        ctx = self.ctx
        target.scene.use()
        target.scene.viewport = (0, 0, *target.size)
        if rect is None:
            target.clear(background)
        else:  # redraw only the dirty rectangle; the rest of the frame stays as it was
            r, g, b, _a = background
            target.scene.clear(r, g, b, BACKGROUND_CODE, depth=1.0, viewport=rect)
            ctx.scissor = rect
        ctx.enable(mgl.DEPTH_TEST | mgl.CULL_FACE)
        ctx.disable(mgl.BLEND)
        ctx.front_face = "cw" if flip else "ccw"
        ctx.cull_face = "back"
        vao = self._vao("toon", self.skinning == "gpu", highlight is not None)
        self._uniforms(vao.program, camera, flip, highlight, target.size)
        vao.render(mgl.TRIANGLES)
        if self._lip.count:
            self._lip_pass(target, camera, flip, highlight is not None)
        ctx.scissor = None
        ctx.front_face = "ccw"
        target.resolve_scene(ctx)

    def _lip_pass(self, target: _Target, camera: Camera, flip: bool, highlight: bool) -> None:
        """The line where the lips meet (lip_line.py), after the lips and a hair in front of
        them: whole pixels (no MSAA, so no fractional ink codes along it), as wide as the
        supersampling factor (the ink pass taps that far: a thinner line fell between its
        taps and came out striped)."""
        points = self._lip.segments(self._joints - self._neutral, camera)
        self._vbo_lip.write(points.tobytes())
        lip = self._vao("lip", self.skinning == "gpu", highlight)
        proj = camera.proj
        if flip:
            proj = np.diag([1.0, -1.0, 1.0, 1.0]) @ proj
        mvp = proj @ camera.view
        w, h = target.size
        self.ctx.disable_direct(GL_MULTISAMPLE)
        for dx in range(target.scale):
            for dy in range(target.scale):
                shift = np.eye(4)
                shift[0, 3], shift[1, 3] = 2.0 * dx / w, 2.0 * dy / h
                self._set(lip.program, "u_mvp", np.ascontiguousarray((shift @ mvp).T, np.float32))
                lip.render(self.moderngl.LINES, vertices=len(points))
        self.ctx.enable_direct(GL_MULTISAMPLE)
        self._set(lip.program, "u_mvp", np.ascontiguousarray(mvp.T, np.float32))

    def _ink_pass(
        self,
        target: _Target,
        origin=(0, 0),
        blend: bool = False,
        scissor=None,
        straight=True,
        bg_alpha: float = 1.0,
    ) -> None:
        mgl = self.moderngl
        ctx = self.ctx
        ctx.disable(mgl.DEPTH_TEST | mgl.CULL_FACE)
        if blend:  # premultiplied colour over what the framebuffer holds
            ctx.enable(mgl.BLEND)
            ctx.blend_func = mgl.ONE, mgl.ONE_MINUS_SRC_ALPHA
        vao = self._vao("ink", False)
        prog = vao.program
        target.color.use(0)
        target.depth.use(1)
        self._set(prog, "u_color", 0)
        self._set(prog, "u_depth", 1)
        self._set(prog, "u_depth_params", self._depth_params)
        self._set(prog, "u_bg_alpha", float(bg_alpha))
        self._set(prog, "u_width", self._line_width(target.size, target.scale))
        self._set(prog, "u_ink", INK)
        self._set(prog, "u_crease", CREASE)
        self._set(prog, "u_origin", (int(origin[0]), int(origin[1])))
        self._set(prog, "u_straight", straight and not blend)
        ctx.scissor = scissor
        vao.render(mgl.TRIANGLES, vertices=3)
        ctx.scissor = None
        if blend:
            ctx.disable(mgl.BLEND)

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
        """Draw into ``framebuffer`` (default: the context's screen, e.g. a pygame OPENGL
        window) without reading back. ``viewport`` (x, y, w, h) in GL pixels (origin bottom
        left); ``background`` None composites over what the framebuffer holds."""
        fbo = framebuffer if framebuffer is not None else self.ctx.screen
        if viewport is None:
            viewport = (0, 0, *fbo.size)
        x, y, w, h = (int(v) for v in viewport)
        self._pose(joints)
        target = self._target(("window", w, h), (w, h), output=False)
        cam = self._camera_for(camera, (w, h))
        bg = (0.0, 0.0, 0.0, 0.0) if background is None else _rgba(background)
        clear = (bg[0] * bg[3], bg[1] * bg[3], bg[2] * bg[3], bg[3])
        self._toon_pass(target, cam, highlight, flip=False, background=clear)
        fbo.use()
        fbo.viewport = (x, y, w, h)
        box = self._screen_box(cam, (w, h), flip=False)
        if background is not None and box != (0, 0, w, h):
            fbo.clear(*bg, viewport=(x, y, w, h))
        if box is not None:
            bx, by, bw, bh = box
            self._ink_pass(
                target,
                origin=(x, y),
                blend=background is None,
                scissor=(x + bx, y + by, bw, bh),
                bg_alpha=bg[3],
            )

    def render(
        self,
        joints=None,
        camera: Camera | None = None,
        highlight=None,
        background=(0.0, 0.0, 0.0, 0.0),
        samples: int | None = None,
    ) -> np.ndarray:
        """Render offscreen at this renderer's size: ``joints`` (J, 3) posed joint positions
        (None: neutral), ``camera`` (None: the front view; resized to the render size when its
        own size differs), ``highlight`` a region name (or names) whose skin glows,
        ``background`` RGBA in [0, 1] (or 0..255), ``samples`` overrides the MSAA samples for
        this frame (e.g. 0 while a stroke is drawn, 4 when it rests).

        Returns (h, w, 4) uint8 RGBA, top row first, straight (not premultiplied) alpha."""
        return self._render_sized(
            ("main",), self._size, joints, camera, highlight, background, samples
        )

    def _render_sized(self, key, size, joints, camera, highlight, background, samples=None):
        ss = self.supersample
        w, h = size
        target = self._target(key, (w * ss, h * ss), samples=samples)
        target.scale = ss
        if camera is not None and ss > 1:
            camera = camera.resized(w * ss, h * ss)
        img = self._render_to(target, joints, camera, highlight, background, straight=ss == 1)
        if ss == 1:
            return img
        acc = img.reshape(h, ss, w, ss, 4).astype(np.uint32).sum(axis=(1, 3))
        img = ((acc + ss * ss // 2) // (ss * ss)).astype(np.uint8)
        if _rgba(background)[3] < 1.0:
            _unpremultiply(img)
        return img

    def _render_to(
        self, target: _Target, joints, camera, highlight, background, straight: bool = True
    ) -> np.ndarray:
        previous = target.offsets
        self._pose(joints)
        cam = self._camera_for(camera, target.size)
        bg = _rgba(background)
        premultiplied = (bg[0] * bg[3], bg[1] * bg[3], bg[2] * bg[3], bg[3])
        state = (
            cam.view.tobytes(),
            cam.proj.tobytes(),
            repr(highlight),
            bg,
            straight,
            self._upload_id,
        )
        offsets = self._joints - self._neutral
        rect = None
        if self.incremental and target.state == state and previous is not None:
            moved = np.any(previous != offsets, axis=1)
            if moved.any():
                rect = self._dirty_rect(moved, previous, offsets, cam, target.size)
        target.state, target.offsets = None, None  # invalid until this frame is complete
        box = self._screen_box(cam, target.size, flip=True)
        out = target.output
        if rect is not None:
            ink_rect = _intersect(rect, box) if box is not None else None
            self._toon_pass(target, cam, highlight, True, premultiplied, rect=rect)
            out.use()
            out.viewport = (0, 0, *target.size)
            if ink_rect is not None:
                self._ink_pass(target, scissor=ink_rect, straight=straight, bg_alpha=bg[3])
        else:
            self._toon_pass(target, cam, highlight, flip=True, background=premultiplied)
            out.use()
            out.viewport = (0, 0, *target.size)
            if box is None or box != (0, 0, *target.size):
                # what the ink pass does not touch is background
                out.clear(*((bg if bg[3] > 0 else (0.0,) * 4) if straight else premultiplied))
            if box is not None:
                self._ink_pass(target, scissor=box, straight=straight, bg_alpha=bg[3])
        target.state, target.offsets = state, offsets.copy()
        return target.read()

    def _dirty_rect(self, moved, before, after, camera: Camera, size):
        """GL-pixel rectangle (flipped target) holding every pixel that joints ``moved`` (J,)
        can change between two frames with joint offsets ``before`` and ``after`` (J, 3):
        the neutral bounds of the vertices those joints influence, grown by the largest
        displacement any vertex can have in either frame, projected, padded by the ink
        width. None (redraw everything) when the joints influence no vertex box."""
        boxes = self._joint_boxes[moved]
        if not len(boxes) or not np.isfinite(boxes).all():
            return (0, 0, *size)
        reach = self._max_weight * max(np.abs(before).max(), np.abs(after).max())
        lo = boxes[:, 0].min(axis=0) - reach
        hi = boxes[:, 1].max(axis=0) + reach
        rect = self._project_box(lo, hi, camera, size, flip=True, pad=self._line_width(size) + 3)
        return rect if rect is not None else None

    def _screen_box(self, camera: Camera, size, flip: bool):
        """The pixel rectangle (x, y, w, h), GL convention, that the posed mesh can cover,
        widened by the ink lines; None when it is off screen."""
        lo, hi = self._bounds
        reach = self._max_weight * float(np.abs(self._joints - self._neutral).max(initial=0.0))
        pad = 2 * self._line_width(size) + 4
        return self._project_box(lo - reach, hi + reach, camera, size, flip, pad)

    @staticmethod
    def _project_box(lo, hi, camera: Camera, size, flip: bool, pad: int):
        """A world box's screen rectangle (x, y, w, h) in GL pixels, clipped to ``size``;
        the whole frame when a corner is behind the eye; None when it is off screen."""
        corners = np.array(np.meshgrid(*zip(lo, hi, strict=True))).reshape(3, -1).T
        depth = (np.column_stack([corners, np.ones(8)]) @ camera.view.T)[:, 2]
        if (depth >= -1e-9).any():  # a corner behind the eye: no safe box
            return (0, 0, *size)
        px = camera.project(corners)
        if not np.isfinite(px).all():
            return (0, 0, *size)
        w, h = size
        x0 = int(np.floor(px[:, 0].min())) - pad
        x1 = int(np.ceil(px[:, 0].max())) + pad
        y0 = int(np.floor(px[:, 1].min())) - pad
        y1 = int(np.ceil(px[:, 1].max())) + pad
        if not flip:  # camera pixels are y down; GL's unflipped framebuffer is y up
            y0, y1 = h - y1, h - y0
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
        if x1 <= x0 or y1 <= y0:
            return None
        return (x0, y0, x1 - x0, y1 - y0)

    def thumbnail(
        self, joints=None, size: tuple[int, int] = (128, 128), background=(0.0, 0.0, 0.0, 0.0)
    ) -> np.ndarray:
        """A small front render (h, w, 4) uint8 for the timeline."""
        cam = front(self._bounds, *size)
        return self._render_sized(("thumb", tuple(size)), size, joints, cam, None, background)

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
        self._target(("main",), self._size).scene.use()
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


def _intersect(a, b):
    """Intersection of two (x, y, w, h) rectangles, or None."""
    x0, y0 = max(a[0], b[0]), max(a[1], b[1])
    x1, y1 = min(a[0] + a[2], b[0] + b[2]), min(a[1] + a[3], b[1] + b[3])
    if x1 <= x0 or y1 <= y0:
        return None
    return (x0, y0, x1 - x0, y1 - y0)


def _ray_plane(origin, direction, corners) -> np.ndarray:
    """Where a ray meets the plane of a triangle (3, 3); the triangle's centroid if parallel."""
    a, b, c = corners
    n = np.cross(b - a, c - a)
    denom = float(direction @ n)
    if abs(denom) < 1e-15:
        return corners.mean(axis=0)
    t = float((a - origin) @ n) / denom
    return origin + direction * t


__all__ = ["DEFAULT_COLORS", "INK_GROUP", "PART_ID", "VIEWS", "Pick", "Renderer", "portrait_camera"]
