"""Performance capture (issue 15, "Become the character"): a face's landmarks → canvas curves.

A child's face drives the avatar through the same stroke core as a drawn stroke: for every
region of the standard rig, the child's landmarks of that area, in the face frame of
:mod:`analysis.features` (origin between the eyes, x from the subject's right eye to the left
one, y up, unit = the inter-ocular distance) and taken relative to the child's neutral shape,
become that region's canvas curve::

    curve = the avatar's neutral canvas curve + gain ⊙ the child's displacement

and the result is an ordinary :class:`~engine.pose.Pose` of canvas curves, solved by
``engine.solve`` like any stroke. There is no second deformation path.

- **Which landmarks drive which joint** is written down by hand (:data:`DRIVERS`): a brow
  joint follows its brow point, an upper-lid joint the eye's opening (top − bottom), the lips
  the mouth corners and the lip points, the chin the chin, the cheeks the mouth corner and the
  lower lid (cheeks rise in a smile), the nose the nose base.
- **How far** (the human → avatar correspondence) is fitted: per region group and axis, the
  gain (canvas units per inter-ocular distance) is the ratio of how far the character's presets
  move those joints to how far real labelled faces of the same emotions move their landmarks
  (RMS over the emotions), so a child's fullest expression moves the avatar as far as its
  presets do. The human side (the fitted neutral
  shape, and per emotion the mean and second moment of each joint's driver displacement) is
  in ``analysis/performance.json``, made by ``python -m analysis.performance_fit`` from the
  labelled photos; the avatar side comes from the character's own presets at run time, so an
  imported character with the standard layout gets its own gains without any photo.
- **Limits**: each joint's displacement is clipped to 1.25 × the span its presets reach, and
  each region is expressed in the widest deformation space (d) its presets use, so every
  recorded key is a pose the editor can show and edit (edit points inside their canvas).

Sides: ``mirrored=False`` pairs the subject's R with the avatar's R (a photo seen face to face,
as ``buildaface match``); ``mirrored=True`` pairs them as a mirror does (the child's left eyebrow
moves the avatar's brow on the screen's left, its R), which is how the Become mode shows the
child (the preview is mirrored)."""

from __future__ import annotations

import json
import logging
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.features import face_frame
from analysis.layouts import SEMANTIC_INDEX
from engine.canvas import UNIT, canvas_to_model_xy, deformation_space, model_xy_to_canvas
from engine.character import SEMANTIC_POINTS
from engine.curve import edit_point_count, joint_edit_point_indices
from engine.files import FileFormatError
from engine.pose import Pose, RegionCurve
from engine.rig import Rig
from engine.solve import neutral_points

log = logging.getLogger(__name__)

SCHEMA = "buildaface.performance/1"
PARAMS_PATH = Path(__file__).with_name("performance.json")
EMOTIONS = ("anger", "disgust", "fear", "happiness", "neutral", "sadness", "surprise")
# photo label -> the preset pose of that emotion
LABEL_PRESET = {
    "anger": "anger",
    "disgust": "disgust",
    "fear": "fear",
    "happiness": "joy",
    "neutral": "neutral",
    "sadness": "sadness",
    "surprise": "surprise",
}
# every gain times this: the cartoon moves a little more than the measured correspondence (1.5
# was the best of 1, 1.5 and 2 on the cross-validated validity check, docs/become.md)
EXAGGERATION = 1.5
LIMIT_MARGIN = 1.25  # a joint may go this far beyond the span its presets reach

# joint -> ((semantic point, weight), ...), axes (x, y) it follows. Sides in semantic names are
# the subject's own; ``{s}`` is the joint's side (R/L).
_SIDED = {
    "brow_{s}_outer": ((("brow_outer_{s}", 1.0),), (True, True)),
    "brow_{s}_mid": ((("brow_mid_{s}", 1.0),), (True, True)),
    "brow_{s}_inner": ((("brow_inner_{s}", 1.0),), (True, True)),
    "lid_{s}_outer": ((("eye_top_{s}", 0.4), ("eye_bottom_{s}", -0.4)), (False, True)),
    "lid_{s}_mid": ((("eye_top_{s}", 1.0), ("eye_bottom_{s}", -1.0)), (False, True)),
    "lid_{s}_inner": ((("eye_top_{s}", 0.4), ("eye_bottom_{s}", -0.4)), (False, True)),
    "cheek_{s}_outer": ((("mouth_corner_{s}", 0.5), ("eye_bottom_{s}", 0.5)), (False, True)),
    "cheek_{s}_inner": ((("mouth_corner_{s}", 0.5), ("eye_bottom_{s}", 0.5)), (False, True)),
    "mouth_corner_{s}": ((("mouth_corner_{s}", 1.0),), (True, True)),
    "lip_upper_{s}": ((("mouth_corner_{s}", 0.5), ("lip_top", 0.5)), (True, True)),
    "lip_lower_{s}": ((("mouth_corner_{s}", 0.5), ("lip_bottom", 0.5)), (True, True)),
    "nostril_{s}": ((("nose_base", 1.0),), (False, True)),
}
_CENTRE = {
    "nose_tip": ((("nose_base", 1.0),), (False, True)),
    "lip_upper_mid": ((("lip_top", 1.0),), (True, True)),
    "lip_lower_mid": ((("lip_bottom", 1.0),), (False, True)),
    "chin": ((("chin", 1.0),), (False, True)),
}
DRIVERS: dict[str, tuple[tuple[tuple[str, float], ...], tuple[bool, bool]]] = dict(_CENTRE)
for _pattern, (_terms, _axes) in _SIDED.items():
    for _s in ("R", "L"):
        DRIVERS[_pattern.format(s=_s)] = (
            tuple((p.format(s=_s), w) for p, w in _terms),
            _axes,
        )

# regions whose two sides share one fitted gain (the gain is a property of the face, not of a
# side; a one-sided preset such as the disgust sneer still teaches both sides)
GROUPS = {
    "brow_R": "brow",
    "brow_L": "brow",
    "lid_R": "lid",
    "lid_L": "lid",
    "cheek_R": "cheek",
    "cheek_L": "cheek",
}

# subject's R <-> L for every semantic point (a mirror swaps them and flips x)
_SWAP = [
    SEMANTIC_INDEX[n[:-2] + ("_L" if n.endswith("_R") else "_R") if n[-2:] in ("_R", "_L") else n]
    for n in SEMANTIC_POINTS
]


def group_of(region: str) -> str:
    return GROUPS.get(region, region)


def face_shape(points: np.ndarray, y_down: bool = True) -> np.ndarray:
    """Semantic points (S, 2) (image pixels, y down) → the face-frame shape (S, 2)."""
    return face_frame(points, y_down)


def mirror_shape(shape: np.ndarray) -> np.ndarray:
    """The shape of the face seen in a mirror: sides swapped, x flipped (S, 2) → (S, 2)."""
    out = np.asarray(shape, np.float64)[_SWAP].copy()
    out[:, 0] *= -1.0
    return out


def driver_matrix(joints: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(J, S) weights and (J, 2) axis mask: joint displacement = (W @ shape_delta) * mask."""
    w = np.zeros((len(joints), len(SEMANTIC_POINTS)))
    mask = np.zeros((len(joints), 2))
    for i, name in enumerate(joints):
        if name not in DRIVERS:
            raise ValueError(f"no landmarks drive joint '{name}' (not the standard layout?)")
        terms, axes = DRIVERS[name]
        for point, weight in terms:
            w[i, SEMANTIC_INDEX[point]] += weight
        mask[i] = axes
    return w, mask


def joint_displacements(
    shape: np.ndarray, neutral: np.ndarray, joints: tuple[str, ...], mirrored: bool = False
) -> np.ndarray:
    """The child's displacement (J, 2) for each rig joint, in canvas directions (x right on the
    screen, y *down*) and inter-ocular distances: the drivers' move from the neutral shape."""
    shape, neutral = np.asarray(shape, np.float64), np.asarray(neutral, np.float64)
    if mirrored:
        shape, neutral = mirror_shape(shape), mirror_shape(neutral)
    w, mask = driver_matrix(joints)
    d = (w @ (shape - neutral)) * mask
    d[:, 1] *= -1.0  # face frame y up -> canvas y down
    return d


# --- the human side (fitted on photos, a committed file) ---------------------------------------
@dataclass(frozen=True, eq=False)
class HumanModel:
    """What the labelled photos say about human faces, in face-frame units.

    ``neutral``: the neutral shape (S, 2) (median of the neutral photos' face-frame shapes), the
    stand-in for a calibration; ``joints``: the rig joints the statistics are for; per emotion,
    ``mean[e]`` and ``square[e]`` (J, 2): the mean and the mean square of each joint's driver
    displacement (canvas directions) over that emotion's photos; ``count[e]`` photos."""

    neutral: np.ndarray
    joints: tuple[str, ...]
    mean: Mapping[str, np.ndarray]
    square: Mapping[str, np.ndarray]
    count: Mapping[str, int]
    source: str = ""

    def to_dict(self) -> dict:
        return {
            "schema": SCHEMA,
            "source": self.source,
            "neutral_shape": {
                n: np.round(p, 5).tolist()
                for n, p in zip(SEMANTIC_POINTS, self.neutral, strict=True)
            },
            "joints": list(self.joints),
            "emotions": {
                e: {
                    "count": int(self.count[e]),
                    "mean": np.round(self.mean[e], 6).tolist(),
                    "square": np.round(self.square[e], 7).tolist(),
                }
                for e in self.mean
            },
        }

    @classmethod
    def from_dict(cls, data: dict, path=None) -> HumanModel:
        if data.get("schema") != SCHEMA:
            raise FileFormatError(path, "schema", f'"{SCHEMA}", found {data.get("schema")!r}')
        try:
            shape = data["neutral_shape"]
            neutral = np.array([shape[n] for n in SEMANTIC_POINTS], np.float64)
            joints = tuple(str(j) for j in data["joints"])
            mean, square, count = {}, {}, {}
            for e, entry in data["emotions"].items():
                mean[e] = np.array(entry["mean"], np.float64).reshape(len(joints), 2)
                square[e] = np.array(entry["square"], np.float64).reshape(len(joints), 2)
                count[e] = int(entry["count"])
        except (KeyError, TypeError, ValueError) as exc:
            raise FileFormatError(path, "emotions", f"the fitted statistics ({exc})") from None
        if neutral.shape != (len(SEMANTIC_POINTS), 2) or not np.all(np.isfinite(neutral)):
            raise FileFormatError(path, "neutral_shape", "one (x, y) per semantic point")
        return cls(neutral, joints, mean, square, count, str(data.get("source", "")))

    @classmethod
    def from_displacements(cls, neutral, joints, displacements, labels, source="") -> HumanModel:
        """Statistics of per-photo joint displacements (N, J, 2) with labels (N,)."""
        d = np.asarray(displacements, np.float64)
        labels = np.asarray(labels)
        mean, square, count = {}, {}, {}
        for e in sorted(set(labels.tolist())):
            rows = d[labels == e]
            mean[e], square[e], count[e] = rows.mean(axis=0), (rows**2).mean(axis=0), len(rows)
        return cls(np.asarray(neutral, np.float64), tuple(joints), mean, square, count, source)


def load_human_model(path: str | Path | None = None) -> HumanModel:
    """The committed human statistics (``analysis/performance.json``)."""
    p = Path(path) if path is not None else PARAMS_PATH
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise FileFormatError(p, "", f"a readable {SCHEMA} file ({exc})") from None
    return HumanModel.from_dict(data, p)


# --- the avatar side: one character's mapping ----------------------------------------------------
def _region_d(presets: Mapping[str, Pose], region: str) -> float:
    return max([1.0] + [p.d_factor(region) for p in presets.values()])


def preset_displacements(rig: Rig, pose: Pose) -> np.ndarray:
    """Where ``pose`` moves each joint's driving edit point (J, 2), in canvas units of the
    default deformation space (d factor 1), from the neutral canvas curve."""
    out = np.zeros((len(rig.joints), 2))
    for region, curve in pose.curves.items():
        if curve.kind != "canvas":
            continue
        r = rig.region(region)
        neutral = rig.region_neutral(region)
        t = len(r.joints)
        idx = joint_edit_point_indices(t)
        b0, b1 = deformation_space(neutral, r.default_d * pose.d_factor(region))
        model = canvas_to_model_xy(curve.points[idx], UNIT, b0, b1)
        c0, c1 = deformation_space(neutral, r.default_d)
        canvas = model_xy_to_canvas(model, UNIT, c0, c1)
        out[rig.region_joints[region]] = canvas - neutral_points(rig, region)[idx]
    return out


class Performance:
    """One character's mapping from a face to a Pose (see the module docstring).

    ``presets`` (name -> Pose) teach it how far the avatar moves; ``human`` is the fitted human
    side (default: the committed file). ``gain_scale`` multiplies every fitted gain."""

    def __init__(
        self,
        rig: Rig,
        presets: Mapping[str, Pose],
        human: HumanModel | None = None,
        gain_scale: float = EXAGGERATION,
    ) -> None:
        self.rig = rig
        self.human = human if human is not None else load_human_model()
        self.joints = tuple(j.name for j in rig.joints)
        missing = [j for j in self.joints if j not in self.human.joints]
        if missing:
            raise ValueError(f"the fitted statistics lack joints {missing}")
        order = [self.human.joints.index(j) for j in self.joints]
        self._drivers = driver_matrix(self.joints)
        moves = {
            LABEL_PRESET[e]: preset_displacements(rig, presets[LABEL_PRESET[e]])
            for e in self.human.mean
            if LABEL_PRESET.get(e) in presets
        }
        self.gains = self._fit_gains(order, moves) * gain_scale
        self.d = {r.name: _region_d(presets, r.name) for r in rig.regions}
        spans = np.stack([np.zeros((len(self.joints), 2)), *moves.values()])
        centre = 0.5 * (spans.max(axis=0) + spans.min(axis=0))
        half = 0.5 * (spans.max(axis=0) - spans.min(axis=0)) * LIMIT_MARGIN
        self.low, self.high = centre - half, centre + half
        self._neutral = {r.name: neutral_points(rig, r.name) for r in rig.regions}
        self._spaces = {
            r.name: (
                deformation_space(rig.region_neutral(r.name), r.default_d),
                deformation_space(rig.region_neutral(r.name), r.default_d * self.d[r.name]),
            )
            for r in rig.regions
        }

    def _fit_gains(self, order, moves) -> np.ndarray:
        """(J, 2) gains, one per region group and axis: the ratio of how far the avatar's presets
        move that group (RMS over the emotions and the group's joints) to how far real faces of
        the same emotions move it (RMS over the photos of those emotions, from each emotion's
        mean square displacement). A typical real expression then moves the avatar about as far
        as a preset does, and a landmark that mostly jitters between photos (the eye opening)
        gets no larger gain than its real spread earns. (Tried and measured in docs/become.md:
        a least-squares fit of the preset moves, whose gains labels that disagree in direction
        with real faces cancel to near zero, and the RMS of the class means alone, which
        amplifies the lids' jitter ×22.)"""
        num: dict[tuple[str, int], float] = {}
        den: dict[tuple[str, int], float] = {}
        for e in self.human.mean:
            preset = LABEL_PRESET.get(e)
            if preset not in moves or preset == "neutral":
                continue
            target, sq = moves[preset], self.human.square[e][order]
            for j in range(len(self.joints)):
                g = group_of(self.rig.region_of_joint(j))
                for axis in (0, 1):
                    key = (g, axis)
                    num[key] = num.get(key, 0.0) + float(target[j, axis] ** 2)
                    den[key] = den.get(key, 0.0) + float(sq[j, axis])
        gains = np.zeros((len(self.joints), 2))
        for j in range(len(self.joints)):
            g = group_of(self.rig.region_of_joint(j))
            for axis in (0, 1):
                d = den.get((g, axis), 0.0)
                gains[j, axis] = np.sqrt(num.get((g, axis), 0.0) / d) if d > 1e-12 else 0.0
        return gains * self._drivers[1]

    def gain_table(self) -> dict[str, tuple[float, float]]:
        """Group -> (x gain, y gain) in canvas units per inter-ocular distance (for the docs)."""
        out: dict[str, tuple[float, float]] = {}
        for j in range(len(self.joints)):
            g = group_of(self.rig.region_of_joint(j))
            prev = out.get(g, (0.0, 0.0))
            out[g] = (max(prev[0], float(self.gains[j, 0])), max(prev[1], float(self.gains[j, 1])))
        return out

    # --- face -> pose -------------------------------------------------------------------------
    def displacements(self, shape, neutral=None, mirrored: bool = False) -> np.ndarray:
        """The avatar's joint moves (J, 2) in default canvas units for a face-frame ``shape``."""
        neutral = self.human.neutral if neutral is None else neutral
        human = joint_displacements(shape, neutral, self.joints, mirrored)
        return np.clip(human * self.gains, self.low, self.high)

    def pose_from_displacements(self, moves: np.ndarray, name: str = "") -> Pose:
        """Canvas curves: each region's neutral canvas curve plus its joints' moves."""
        curves, d = {}, {}
        for region in self.rig.regions:
            rows = self.rig.region_joints[region.name]
            t = len(rows)
            pts = self._neutral[region.name].copy()
            idx = joint_edit_point_indices(t)
            mv = np.asarray(moves)[rows]
            if t == 1:  # the short stroke around a lone joint moves with it
                pts += mv[0]
            else:
                pts[idx] += mv
                if t == 2:  # the third edit point continues the line past the second joint
                    pts[2] += mv[1]
            assert len(pts) == edit_point_count(t)
            (c0, c1), (b0, b1) = self._spaces[region.name]
            if self.d[region.name] != 1.0:  # the same joints, in the region's widest canvas
                pts = model_xy_to_canvas(canvas_to_model_xy(pts, UNIT, c0, c1), UNIT, b0, b1)
                d[region.name] = self.d[region.name]
            curves[region.name] = RegionCurve("canvas", t, np.clip(pts, 0.0, 1.0))
        return Pose(curves, d, name)

    def pose(self, shape, neutral=None, mirrored: bool = False, name: str = "") -> Pose:
        """The Pose for a face-frame ``shape`` (S, 2) relative to ``neutral`` (default: the
        fitted human neutral shape)."""
        return self.pose_from_displacements(self.displacements(shape, neutral, mirrored), name)

    def pose_from_points(self, points, neutral=None, mirrored: bool = False) -> Pose:
        """The Pose for semantic points (S, 2) in image pixels (y down)."""
        return self.pose(face_shape(points), neutral, mirrored)

    def neutral_pose(self) -> Pose:
        return self.pose_from_displacements(np.zeros((len(self.joints), 2)))


def neutral_shape(shapes) -> np.ndarray:
    """A calibrated neutral shape: the per-coordinate median of face-frame shapes (N, S, 2)."""
    s = np.asarray(shapes, np.float64)
    if s.ndim != 3 or len(s) == 0:
        raise ValueError("a neutral shape needs at least one face-frame shape")
    return np.median(s, axis=0)
