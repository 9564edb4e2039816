"""How the preset emotion poses in content/poses/ are authored (FACS, thesis §2.3.1).

Each preset is a set of strokes per region, drawn in canvas-normalized coordinates: the
reference character's neutral curve on that canvas, with its edit points moved as the action
units say, sampled densely (as a pointer would) and passed through the same path as a child's
stroke (``content.authoring.sketch_pose``: canonical order, eq. 3.1 edit points). The poses
carry no character numbers, so they retarget to every character of the layout.

Regenerate the files with ``python -m content.presets`` after changing the strokes.

The presets are drawn strong, for children who find faces hard to read: each one is
exaggerated cartoon-style and differs from the others in the mouth *and* in the brows/eyes.
Where a canvas edge would cap a move, the region's d factor (``D_FACTORS``, eq. 3.3) widens its
deformation space; the moves are then canvas units of the widened space. Limits found by
measurement on the four shipped characters (front-visible skin triangles turned over, the lips'
inner points, the brows' visibility):

- upper lids rise at most ~0.3 of their canvas at the top (0.12 at the corners): further, the
  lid shells fold under the skin;
- brows go down at most ~0.32 at d 1.5: on blu and the cat the Z stage's ray from the joint's
  neutral normal then starts inside the head and lands on the back of it (the joint jumps);
  brow moves up hide under the boy's hair and the girl's bangs (so surprise/fear raise them
  moderately);
- the lower lip opens at most ~0.45 at d 1.6 (surprise): further, blu's skin between the lip and
  the chin folds (the chin joint mostly slides back along the jaw instead of dropping).

Action units used (Ekman & Friesen's prototypes):

- joy: AU6 cheek raiser + AU12 lip-corner puller + AU25/26 (a wide open grin showing the upper
  teeth: corners far up and out, the lower lip dropped into a U);
- sadness: AU1 inner-brow raiser + AU4 brow lowerer (brows slanting up to the middle) + AU15
  lip-corner depressor + AU17 chin raiser (a closed, arched mouth), upper lids drooping most
  at the outer corners;
- anger: AU4 brow lowerer (inner brows down and together, outer ends up: a V) + AU5/AU7 (the
  lids slant down towards the nose, a glare) + AU23/AU24 lips pressed into a flat, wide line
  (+ AU38 nostril dilator);
- fear: AU1 + AU2 + AU4 (brows raised in the middle and drawn together) + AU5 (eyes wide) + AU20
  lip stretcher + AU26 jaw drop (a wide, flat open mouth);
- disgust: AU9 nose wrinkler + AU10 upper-lip raiser + AU15 lip-corner depressor + AU16
  lower-lip depressor (AU6 cheeks up, lids narrowed): a one-sided sneer (the character's right
  lip and brow), the other brow staying up, so it cannot be mistaken for an open-mouthed
  surprise or fear;
- surprise: AU1 + AU2 brow raisers + AU5B upper-lid raiser + AU26 jaw drop (a round open
  mouth: corners pulled in, both lips far apart).
"""

from __future__ import annotations

import numpy as np

from content.authoring import sketch_pose, stroke_through
from engine.pose import Pose
from engine.rig import Rig
from engine.solve import neutral_points

REFERENCE = "boy"

# region → per-edit-point (dx, dy) in canvas units (y down: negative dy is up). Sides: the
# character's right side is on the screen's left; for symmetric moves "out" is −x on R, +x on L.
# Edit points are in screen order (left to right), see content/layout.py.


def _mirror(moves):
    """The L-side moves of an R-side list: reversed order, x negated."""
    return [(-dx, dy) for dx, dy in reversed(moves)]


def _brows(outer, mid, inner, inner_dx=0.0):
    r = [(0.0, outer), (0.0, mid), (inner_dx, inner)]  # R: outer, mid, inner
    return {"brow_R": r, "brow_L": _mirror(r)}


def _lids(dy):
    return {"lid_R": [(0.0, dy)] * 3, "lid_L": [(0.0, dy)] * 3}


def _cheeks(dy, dx=0.0):
    r = [(-dx, dy), (-dx, dy), (-dx, dy)]
    return {"cheek_R": r, "cheek_L": [(dx, dy)] * 3}


def _lid_shape(outer, mid, inner):
    r = [(0.0, outer), (0.0, mid), (0.0, inner)]  # R: outer corner, top, inner corner
    return {"lid_R": r, "lid_L": _mirror(r)}


EMOTIONS: dict[str, dict[str, list[tuple[float, float]]]] = {
    "joy": {
        **_brows(-0.08, -0.1, -0.06),
        **_lids(0.06),
        **_cheeks(-0.45, 0.05),
        "mouth_upper": [(-0.1, -0.45), (-0.03, -0.3), (0.0, -0.18), (0.03, -0.3), (0.1, -0.45)],
        "mouth_lower": [(-0.03, 0.2), (0.0, 0.45), (0.03, 0.2)],
        "jaw": [(0.0, 0.15)] * 3,
    },
    "sadness": {
        **_brows(0.3, -0.05, -0.45, 0.06),
        **_lid_shape(0.35, 0.3, 0.2),
        "mouth_upper": [(0.05, 0.5), (0.0, 0.2), (0.0, 0.0), (0.0, 0.2), (-0.05, 0.5)],
        "mouth_lower": [(0.0, 0.08), (0.0, 0.0), (0.0, 0.08)],
        "jaw": [(0.0, -0.15)] * 3,
    },
    "anger": {
        **_brows(-0.35, 0.1, 0.32, 0.06),
        **_lid_shape(0.1, 0.25, 0.3),
        "nose": [(-0.15, -0.1), (0.0, 0.0), (0.15, -0.1)],
        "mouth_upper": [(-0.06, 0.25), (-0.02, 0.1), (0.0, 0.06), (0.02, 0.1), (0.06, 0.25)],
        "mouth_lower": [(0.0, -0.02), (0.0, -0.05), (0.0, -0.02)],
        "jaw": [(0.0, -0.05)] * 3,
    },
    "fear": {
        **_brows(0.08, -0.1, -0.4, 0.1),
        **_lid_shape(-0.12, -0.32, -0.12),
        "mouth_upper": [(-0.14, 0.2), (-0.05, 0.02), (0.0, -0.02), (0.05, 0.02), (0.14, 0.2)],
        "mouth_lower": [(-0.06, 0.35), (0.0, 0.38), (0.06, 0.35)],
        "jaw": [(0.0, 0.35)] * 3,
    },
    "disgust": {
        # a one-sided sneer reads at once: the character's right lowers its brow and lifts
        # its upper lip (AU10), the left brow stays up, both corners are pulled down (AU15)
        "brow_R": [(0.0, 0.25), (0.0, 0.3), (0.06, 0.35)],
        "brow_L": [(-0.06, 0.1), (0.0, 0.0), (0.0, -0.1)],
        **_lid_shape(0.2, 0.3, 0.32),
        **_cheeks(-0.4),
        "nose": [(-0.06, -0.35), (0.0, -0.3), (0.06, -0.35)],
        "mouth_upper": [(0.0, 0.1), (0.0, -0.55), (0.0, -0.3), (0.0, -0.15), (0.0, 0.5)],
        "mouth_lower": [(0.0, 0.3), (0.0, 0.3), (0.0, 0.2)],
    },
    "surprise": {
        **_brows(-0.25, -0.35, -0.3),
        **_lid_shape(-0.12, -0.32, -0.12),
        "mouth_upper": [(0.18, 0.25), (0.06, -0.25), (0.0, -0.3), (-0.06, -0.25), (-0.18, 0.25)],
        "mouth_lower": [(0.05, 0.45), (0.0, 0.45), (-0.05, 0.45)],
        "jaw": [(0.0, 0.5)] * 3,
    },
}

# region → d factor per preset (1 = the character's default reach, eq. 3.3)
D_FACTORS: dict[str, dict[str, float]] = {
    "joy": {"mouth_upper": 2.0, "mouth_lower": 1.3},
    "sadness": {"mouth_upper": 2.0, "brow_R": 1.3, "brow_L": 1.3},
    "anger": {"brow_R": 1.5, "brow_L": 1.5, "mouth_upper": 2.0},
    "fear": {"brow_R": 1.3, "brow_L": 1.3, "mouth_upper": 1.4, "mouth_lower": 1.2, "jaw": 1.3},
    "disgust": {
        "nose": 1.5,
        "mouth_upper": 2.0,
        "brow_R": 1.4,
        "brow_L": 1.4,
        "cheek_R": 1.4,
        "cheek_L": 1.4,
    },
    "surprise": {"brow_R": 1.2, "brow_L": 1.2, "mouth_upper": 1.5, "mouth_lower": 1.6, "jaw": 1.8},
}


def preset_pose(rig: Rig, name: str) -> Pose:
    """Author one preset on ``rig`` (the reference character's rig when writing the files).

    A region's moves are canvas units of its deformation space *at the preset's d factor*
    (``D_FACTORS``): the stroke starts from the neutral curve as it sits on that wider canvas,
    so a factor above 1 lets the same move reach further than the canvas edge would allow."""
    if name == "neutral":
        return Pose(name="neutral")
    factors = D_FACTORS.get(name, {})
    dpose = Pose(d=factors)
    strokes = {}
    for region, moves in EMOTIONS[name].items():
        base = neutral_points(rig, region, "canvas", pose=dpose)
        pts = base + np.asarray(moves, np.float64)
        pts = np.clip(pts, 0.0, 1.0)
        strokes[region] = stroke_through(pts)
    return sketch_pose(rig, strokes, d=factors, name=name)


def write_presets(folder=None) -> list[str]:
    """Write content/poses/<name>.json for every preset (authoring step, not used at run time)."""
    from pathlib import Path

    import content
    from engine.pose import save_pose

    out = Path(folder) if folder else content.POSES_DIR
    rig = content.load_character(REFERENCE).rig
    written = []
    for name in content.PRESETS:
        path = out / f"{name}.json"
        save_pose(path, preset_pose(rig, name))
        written.append(str(path))
    return written


if __name__ == "__main__":  # pragma: no cover
    for p in write_presets():
        print(p)  # noqa: T201
