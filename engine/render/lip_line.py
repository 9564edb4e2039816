"""The line where nearly closed lips meet, drawn into the toon pass as one-pixel line segments.

Nearly closed lips leave a slit thinner than a pixel or two between the upper and the lower
lip's edge vertices (separate copies, skinned apart): triangle rasterization samples pixel
centres, so the dark mouth interior showed through at some columns and not at others, and the
ink pass drew a dashed line (the contact sheet's anger on Leo and Blu, sadness on Blu). Line
segments are rasterized with no gaps (one pixel per column or row, GL's diamond rule), so
wherever the lips are closer than ``CLOSED_PX`` on the screen the upper lip's edge is drawn as
a line, from the mouth's corner vertices inwards, in the mouth interior's ink group and colour,
a hair in front of the lips: the ink pass then draws one continuous line however thin the slit
is, closed lips included (a cartoon's closed mouth is a line). Where the lips are further apart
the opening is drawn by the ink pass's own outline (the interior shows in whole pixels there),
so an opening mouth goes from a line to an outlined opening without a jump.

Needs the rig's lip seam with its vertex indices (``Rig.lip_seam``); without one (a custom
layout) nothing is drawn."""

from __future__ import annotations

import numpy as np

from engine.camera import Camera
from engine.character import PART_ID, Character

LIFT = 0.002  # head sizes towards the camera: in front of the lips, never z-fighting them
CLOSED_PX = 2.5  # output pixels: lips closer than this on the screen are drawn as a line
CORNERS = ("mouth_corner_R", "mouth_corner_L")


class LipLine:
    """The line's vertices (the mouth's corner vertices and the seam's upper edge between
    them, sorted by x) and their lower partners, as rows of the skin matrix."""

    def __init__(self, character: Character):
        rig = character.rig
        seam = rig.lip_seam
        self.count = 0
        if seam is None or seam.upper is None or not len(seam.upper) or rig.skin is None:
            return
        v = np.asarray(character.mesh.vertices, np.float64)
        order = np.argsort(v[seam.upper, 0], kind="stable")
        upper, lower = np.asarray(seam.upper)[order], np.asarray(seam.lower)[order]
        index = rig.joint_index
        if all(n in index for n in CORNERS):  # the skin vertices at the corner joints
            moving = np.asarray(rig.skin.matrix.getnnz(axis=1)) > 0
            ends = []
            for n in CORNERS:
                d = np.linalg.norm(v - rig.neutral[index[n]], axis=1)
                d[~moving] = np.inf
                ends.append(int(np.argmin(d)))
            upper = np.concatenate([[ends[0]], upper, [ends[1]]])
            lower = np.concatenate([[ends[0]], lower, [ends[1]]])
        self.base_upper, self.base_lower = v[upper], v[lower]
        self.rows_upper, self.rows_lower = rig.skin.matrix[upper], rig.skin.matrix[lower]
        self.count = 2 * (len(upper) - 1)  # vertices of the most segments drawn
        self.head = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))

    def segments(self, offsets: np.ndarray, camera: Camera, scale: int = 1) -> np.ndarray:
        """(2·S, 3) float32 endpoints of the segments to draw (GL_LINES): between neighbours
        of the upper edge where both are within ``CLOSED_PX`` (output pixels; ``scale`` is
        the supersampling factor of ``camera``'s target) of their lower partners, lifted
        towards the camera."""
        p = self.base_upper + self.rows_upper @ offsets
        q = self.base_lower + self.rows_lower @ offsets
        gap = np.linalg.norm(camera.project(p)[:, :2] - camera.project(q)[:, :2], axis=1)
        closed = gap < CLOSED_PX * scale
        keep = np.nonzero(closed[:-1] & closed[1:])[0]
        if not len(keep):
            return np.zeros((0, 3), np.float32)
        towards = camera.eye - p
        towards /= np.maximum(np.linalg.norm(towards, axis=1, keepdims=True), 1e-12)
        p = p + LIFT * self.head * towards
        return np.stack([p[keep], p[keep + 1]], axis=1).reshape(-1, 3).astype(np.float32)

    def static_rows(self) -> np.ndarray:
        """The toon shader's per-vertex attributes for the line: the mouth interior's part,
        a normal facing the camera (the part is unlit), no skin weights (already posed)."""
        rows = np.zeros(
            self.count, dtype=[("n", "f4", 3), ("part", "i4"), ("j", "i4", 4), ("w", "f4", 4)]
        )
        rows["n"] = (0.0, 0.0, 1.0)
        rows["part"] = PART_ID["mouth_interior"]
        return rows
