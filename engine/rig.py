"""The rig: joints, ordered regions with their canvases and default d, the reference mesh."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh

from engine import surface
from engine.canvas import Rect
from engine.skinning import SkinWeights


@dataclass(frozen=True)
class Joint:
    name: str
    region: str
    neutral: tuple[float, float, float]


@dataclass(frozen=True)
class Region:
    """Region K: joints in screen order (left to right in the front view), the 2D canvas on the
    sketch panel (normalized [0, 1]² panel coordinates, y down) and the default d."""

    name: str
    joints: tuple[str, ...]
    canvas: Rect
    default_d: float


class LayoutMismatch(ValueError):
    """A pose or rig does not fit another rig's layout; the message names the differences."""


@dataclass(frozen=True, eq=False)
class LipSeam:
    difference: np.ndarray  # (K, J)
    gap: np.ndarray  # (K,)
    # the render mesh's vertex indices of the pairs (K,) each, upper edge / lower edge
    upper: np.ndarray | None = None
    lower: np.ndarray | None = None

    @classmethod
    def from_vertices(cls, skin: SkinWeights, vertices, upper, lower) -> LipSeam:
        """From a render mesh's skin weights and the vertex indices of its lip edges."""
        w = skin.matrix
        vertices = np.asarray(vertices, np.float64)
        diff = np.asarray((w[np.asarray(upper)] - w[np.asarray(lower)]).todense(), np.float64)
        upper, lower = (np.asarray(i, np.int64) for i in (upper, lower))
        gap = np.maximum(vertices[upper, 1] - vertices[lower, 1], 0.0)
        return cls(diff, gap, upper, lower)


@dataclass(frozen=True, eq=False)
class LipSheet:
    """The lips' front-facing triangles, for keeping them from turning over
    (engine.mouth.keep_lips_apart): ``triangles`` (F, 3) index ``rest`` (U, 2), the neutral
    front-view (x, y) of the skin vertices they use, and ``weights`` (U, J) their skin weights
    (dense: the lips are a few hundred vertices); ``area`` (F,) the triangles' neutral signed
    front-view areas (> 0: every triangle is wound to face the camera)."""

    triangles: np.ndarray
    rest: np.ndarray
    weights: np.ndarray
    area: np.ndarray

    @classmethod
    def from_faces(cls, skin: SkinWeights, vertices, faces) -> LipSheet:
        """From a render mesh's skin weights, its vertices and the lip faces that face the
        front camera (each wound so that its front-view area is positive)."""
        faces = np.asarray(faces, np.int64).reshape(-1, 3)
        used, tri = np.unique(faces, return_inverse=True)
        tri = tri.reshape(-1, 3)
        rest = np.asarray(vertices, np.float64)[used][:, :2]
        area = front_areas(rest[tri])
        keep = np.abs(area) > 1e-7
        tri = np.where((area < 0)[:, None], tri[:, ::-1], tri)[keep]
        weights = np.asarray(skin.matrix[used].todense(), np.float64)
        return cls(tri, rest, weights, np.abs(area[keep]))


def front_areas(t: np.ndarray) -> np.ndarray:
    """Signed front-view (x, y) areas × 2 of triangles (F, 3, 2)."""
    e1, e2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    return e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]


@dataclass(frozen=True, eq=False)
class Rig:
    """Joints + regions + the hidden reference mesh R_m (the undeformed surface joints slide
    on). ``skin`` holds the sparse skin weights of the render mesh, when there is one.
    ``ray_offset`` is the length of n in eq. 3.6 (default: the surface's diagonal, so p_aux is
    always outside the head, however far a stroke pulled j1 inside it)."""

    layout: str
    joints: tuple[Joint, ...]
    regions: tuple[Region, ...]
    surface: trimesh.Trimesh
    skin: SkinWeights | None = None
    ray_offset: float = 0.0
    # the lip edges, for keeping the lips from crossing (engine.solve.keep_lips_apart): one row
    # per pair of skin vertices that meet where the lips close (upper edge, lower edge),
    # ``difference`` (K, J) = the upper vertex's skin weights minus the lower one's,
    # ``gap`` (K,) their neutral height difference (≥ 0)
    lip_seam: LipSeam | None = None
    # the lips' front-facing triangles (skinned), so that none turns over (LipSheet)
    lip_sheet: LipSheet | None = None
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        names = [j.name for j in self.joints]
        if len(set(names)) != len(names):
            raise ValueError("joint names must be unique")
        index = {n: i for i, n in enumerate(names)}
        seen: set[str] = set()
        for r in self.regions:
            if not r.joints:
                raise ValueError(f"region '{r.name}' has no joints")
            for j in r.joints:
                if j not in index:
                    raise ValueError(f"region '{r.name}' names unknown joint '{j}'")
                if j in seen:
                    raise ValueError(f"joint '{j}' belongs to more than one region")
                if self.joints[index[j]].region != r.name:
                    raise ValueError(f"joint '{j}' says region '{self.joints[index[j]].region}'")
                seen.add(j)
        missing = set(names) - seen
        if missing:
            raise ValueError(f"joints in no region: {sorted(missing)}")
        if self.skin is not None and self.skin.joint_count != len(names):
            raise ValueError("skin weights were made for a different number of joints")
        if not self.ray_offset:
            object.__setattr__(self, "ray_offset", float(self.surface.scale))
        neutral = np.array([j.neutral for j in self.joints], dtype=np.float64)
        neutral.setflags(write=False)
        object.__setattr__(self, "neutral", neutral)
        object.__setattr__(self, "joint_index", index)
        object.__setattr__(self, "region_index", {r.name: i for i, r in enumerate(self.regions)})
        object.__setattr__(
            self,
            "region_joints",
            {r.name: np.array([index[j] for j in r.joints]) for r in self.regions},
        )

    # --- derived, cached --------------------------------------------------------------
    @property
    def normals(self) -> np.ndarray:
        """(J, 3) unit surface normals at the joints' neutral positions."""
        if "normals" not in self._cache:
            self._cache["normals"] = surface.normals_at(self.surface, self.neutral)
        return self._cache["normals"]

    def warm(self) -> Rig:
        """Build the ray and nearest-point accelerators now (≈ 0.1 s on 100k triangles)."""
        _ = self.normals
        self.surface.ray.intersects_any(self.neutral[:1] + 1.0, -np.ones((1, 3)))
        return self

    @property
    def size(self) -> float:
        """The head size: the reference surface's bounding-box diagonal."""
        return float(self.surface.scale)

    # --- lookups ------------------------------------------------------------------------
    def region(self, name: str) -> Region:
        try:
            return self.regions[self.region_index[name]]
        except KeyError:
            raise KeyError(f"no region '{name}' in layout {self.layout}") from None

    def region_neutral(self, name: str) -> np.ndarray:
        return self.neutral[self.region_joints[name]]

    def region_of_joint(self, joint: int) -> str:
        return self.joints[joint].region

    def region_at(self, x: float, y: float) -> str | None:
        """The region whose canvas contains panel point (x, y), the smallest one if several."""
        hits = [r for r in self.regions if r.canvas.contains(x, y)]
        if not hits:
            return None
        return min(hits, key=lambda r: r.canvas.size.prod()).name

    def layout_signature(self) -> tuple[tuple[str, int], ...]:
        return tuple((r.name, len(r.joints)) for r in self.regions)


def check_layout(expected: dict[str, int], found: dict[str, int], what: str = "pose") -> None:
    """Raise LayoutMismatch naming the regions and joint counts that differ."""
    problems = []
    for name in sorted(set(expected) | set(found)):
        if name not in found:
            continue
        if name not in expected:
            problems.append(f"region '{name}' does not exist in this rig")
        elif expected[name] != found[name]:
            problems.append(
                f"region '{name}' has {expected[name]} joints here but {found[name]} in the {what}"
            )
    if problems:
        raise LayoutMismatch(f"the {what} does not fit this rig: " + "; ".join(problems))


def same_layout(a: Rig, b: Rig) -> None:
    """Raise LayoutMismatch unless rigs ``a`` and ``b`` share region names and joint counts."""
    sa, sb = dict(a.layout_signature()), dict(b.layout_signature())
    missing = sorted(set(sa) - set(sb))
    problems = [f"region '{m}' is missing" for m in missing]
    try:
        check_layout(sa, sb, "other rig")
    except LayoutMismatch as exc:
        problems.append(str(exc))
    if problems:
        raise LayoutMismatch("; ".join(problems))
