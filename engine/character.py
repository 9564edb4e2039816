"""A character: a rig plus the render mesh, its parts and colours, and its semantic points.

Built by content/ (shipped generators, character packages, imported meshes); used by the
renderer (engine/render), the analysis layer (semantic points) and the game."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh

from engine.rig import Rig
from engine.skinning import skin

# Part names a render mesh labels its vertices with (index = part id). Each has a colour in the
# character's palette; the renderer shades some of them specially (eyes glossy, the mouth
# interior dark and unlit, outlines only around the skin and hair).
PARTS = (
    "skin",
    "lips",
    "eye_white",
    "iris",
    "pupil",
    "highlight",
    "brow",
    "hair",
    "mouth_interior",
    "teeth",
    "tongue",
    "nose",
    "ear_inner",
    "whisker",
    "lash",
    "cheek_blush",
)
PART_ID = {name: i for i, name in enumerate(PARTS)}

SEMANTIC_POINTS = (
    "brow_inner_R",
    "brow_mid_R",
    "brow_outer_R",
    "brow_inner_L",
    "brow_mid_L",
    "brow_outer_L",
    "eye_top_R",
    "eye_bottom_R",
    "eye_inner_R",
    "eye_outer_R",
    "eye_top_L",
    "eye_bottom_L",
    "eye_inner_L",
    "eye_outer_L",
    "nose_tip",
    "nose_base",
    "mouth_corner_R",
    "mouth_corner_L",
    "lip_top",
    "lip_bottom",
    "lip_inner_top",
    "lip_inner_bottom",
    "chin",
)


@dataclass(frozen=True, eq=False)
class SemanticAnchors:
    """Semantic points anchored to the render mesh: for each name, a triangle (vertex indices
    (3,)) and barycentric weights (3,). They move with the skinned surface."""

    names: tuple[str, ...]
    vertices: np.ndarray  # (S, 3) int vertex indices
    barycentric: np.ndarray  # (S, 3) float weights summing to 1

    def positions(self, mesh_vertices: np.ndarray) -> np.ndarray:
        """(S, 3) positions on a (possibly skinned) vertex array (V, 3)."""
        return np.einsum("sk,skc->sc", self.barycentric, mesh_vertices[self.vertices])

    def as_dict(self, mesh_vertices: np.ndarray) -> dict[str, np.ndarray]:
        return dict(zip(self.names, self.positions(mesh_vertices), strict=True))


@dataclass(frozen=True, eq=False)
class Character:
    """Everything needed to pose, render and compare one character.

    - ``mesh``: the render mesh (neutral), with ``parts`` (V,) int part ids into PARTS;
    - ``palette``: part name → RGB in [0, 1];
    - ``rig``: joints, regions, reference surface and the render mesh's skin weights;
    - ``semantic``: semantic points anchored to ``mesh``."""

    id: str
    name: str
    style: str
    mesh: trimesh.Trimesh
    parts: np.ndarray
    palette: dict[str, tuple[float, float, float]]
    rig: Rig
    semantic: SemanticAnchors
    source: str = ""  # folder or generator it came from
    extra: dict = field(default_factory=dict)

    @property
    def vertex_colors(self) -> np.ndarray:
        """(V, 3) float32 colours from the palette by part."""
        table = np.array([self.palette.get(p, (1.0, 0.0, 1.0)) for p in PARTS], dtype=np.float32)
        return table[self.parts]

    def posed_vertices(self, joints: np.ndarray) -> np.ndarray:
        """Render-mesh vertices (V, 3) skinned to joint positions (J, 3) (numpy path)."""
        return skin(self.mesh.vertices, self.rig.skin, joints - self.rig.neutral)

    def semantic_points(self, joints: np.ndarray | None = None) -> dict[str, np.ndarray]:
        verts = self.mesh.vertices if joints is None else self.posed_vertices(joints)
        return self.semantic.as_dict(np.asarray(verts))
