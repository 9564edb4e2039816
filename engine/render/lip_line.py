"""The line where the lips meet, drawn into the toon pass as one-pixel line segments.

Nearly closed lips leave a slit thinner than a pixel or two between the upper and the lower
lip's edge vertices (separate copies, skinned apart): triangle rasterization samples pixel
centres, so the dark mouth interior showed through at some columns and not at others, and the
ink pass drew a dashed line (the contact sheet's anger on Leo and Blu, sadness on Blu). Line
segments are rasterized with no gaps (one pixel per column or row, GL's diamond rule), so the
upper lip's edge is drawn as a line from one corner vertex of the mouth to the other, in the
mouth interior's ink group and colour, a hair in front of the lips: the ink pass then draws one
continuous line however thin the slit is, closed lips included (a cartoon's closed mouth is a
line). Where the mouth is open the line lies on the opening's upper rim, inside the outline
the ink pass draws there anyway. (Drawn only where the lips were closer than 2.5 px on the
screen, a smile drawn in the real window came out as three dashes: the lower lip's front
hid a slit wider than that.)

Needs the rig's lip seam with its vertex indices (``Rig.lip_seam``) and a slit (pairs closer
than ``SLIT_GAP`` at rest); without them (a custom layout, an imported mouth of closed skin)
nothing is drawn."""

from __future__ import annotations

import numpy as np

from engine.camera import Camera
from engine.character import PART_ID, Character

LIFT = 0.002  # head sizes towards the camera: in front of the lips, never z-fighting them
SLIT_GAP = 0.001  # head sizes: seam pairs this close at rest are a slit's two edges
CORNERS = ("mouth_corner_R", "mouth_corner_L")


class LipLine:
    """The line's vertices (the mouth's corner vertices and the seam's upper edge between
    them, sorted by x) as rows of the skin matrix."""

    def __init__(self, character: Character):
        rig = character.rig
        seam = rig.lip_seam
        self.count = 0
        if seam is None or seam.upper is None or not len(seam.upper) or rig.skin is None:
            return
        v = np.asarray(character.mesh.vertices, np.float64)
        head = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
        # the slit's own pairs (the lower lip's copies of the upper edge), not the looser
        # pairs an imported mesh's seam adds (content/lips.py): a line through those zigzags
        upper = np.asarray(seam.upper)[np.asarray(seam.gap) <= SLIT_GAP * head]
        if not len(upper):
            return
        upper = upper[np.argsort(v[upper, 0], kind="stable")]
        index = rig.joint_index
        if all(n in index for n in CORNERS):  # the skin vertices at the corner joints
            moving = np.asarray(rig.skin.matrix.getnnz(axis=1)) > 0
            ends = []
            for n in CORNERS:
                d = np.linalg.norm(v - rig.neutral[index[n]], axis=1)
                d[~moving] = np.inf
                ends.append(int(np.argmin(d)))
            upper = np.concatenate([[ends[0]], upper, [ends[1]]])
        self.base, self.rows = v[upper], rig.skin.matrix[upper]
        self.count = 2 * (len(upper) - 1)  # GL_LINES: two vertices per segment
        self.head = head

    def segments(self, offsets: np.ndarray, camera: Camera) -> np.ndarray:
        """(count, 3) float32 endpoints of the segments (GL_LINES), posed by the joints'
        ``offsets`` and lifted towards the camera."""
        p = self.base + self.rows @ offsets
        towards = camera.eye - p
        towards /= np.maximum(np.linalg.norm(towards, axis=1, keepdims=True), 1e-12)
        p = p + LIFT * self.head * towards
        return np.stack([p[:-1], p[1:]], axis=1).reshape(-1, 3).astype(np.float32)

    def static_rows(self) -> np.ndarray:
        """The toon shader's per-vertex attributes for the line: the mouth interior's part,
        a normal facing the camera (the part is unlit), no skin weights (already posed)."""
        rows = np.zeros(
            self.count, dtype=[("n", "f4", 3), ("part", "i4"), ("j", "i4", 4), ("w", "f4", 4)]
        )
        rows["n"] = (0.0, 0.0, 1.0)
        rows["part"] = PART_ID["mouth_interior"]
        return rows
