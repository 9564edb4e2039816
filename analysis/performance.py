"""Performance capture (issue 15, "Become the character"): a face → canvas curves → SKC.

A child's face drives the avatar through the same stroke core as a drawn stroke. Each frame's
human descriptor (:func:`analysis.fitted.descriptor`: the face-frame landmarks and raw features,
and whatever else the fitted model reads) is placed by the **fitted human → avatar
correspondence of the scoring** (:mod:`analysis.fitted`): per area, a softmax over the basis
poses (the preset poses, and the mirror image of the one-sided disgust sneer) gives how much of
each pose the face shows. For every region of the standard rig::

    curve = the avatar's neutral canvas curve
            + BLEND × Σ_k (q_k(face) − q_k(neutral)) × (preset k's curve − the neutral curve)
            + LIVELY × gain ⊙ the child's own landmark displacement

with q the probabilities p of the area that region belongs to (brows → the brows' model, lids →
the eyes', the rest → the mouth's; one "face" model drives every region), sharpened
(q ∝ p^SHARPEN). Centred like the fitted placement (``Placement.place``), a face exactly at its
neutral gives exactly the avatar's neutral, and with BLEND = SHARPEN = 1 the avatar's features
are (to the solve's non-linearity) the features the fitted placement gives that face: the pose
means what ``buildaface match`` says the face means. The result is an ordinary
:class:`~engine.pose.Pose` of canvas curves, solved by
``engine.solve`` like any stroke. There is no second deformation path.

- **One neutral**: the fitted model's human neutral descriptor (no calibration), or the child's
  calm descriptor shrunk towards it by the model's ``calibration_weight`` (a webcam calibration
  of this very session counts fully: ``weight=1``, as in analysis.pipeline).
- **The weights** (LIVELY, BLEND, SHARPEN, MIX, TEMPERATURE: :func:`fitted_weights`) are
  fitted person-disjoint for each kind of meter (docs/become.md); with a meter that blends in
  the placement's own posterior, the blend weights are a softmax of the meter's scores instead
  of the placement's probabilities (those scores then know more than the probabilities).
- **Liveliness**: a fraction LIVELY of the child's own landmark moves is added on top
  (blinks, a single raised brow, the mouth opening while talking), the landmarks that drive
  each joint written down by hand (:data:`analysis.drivers.DRIVERS`), the gain per region group and axis the
  ratio of how far the presets move those joints to how far real faces move their landmarks
  (the fitted descriptor spread).
- **The reading check** (:class:`Reading`, :meth:`Performance.solved`): the pose is solved and
  read back on the character (the preset the fitted meter ranks first against the avatar's
  features); when it reads as another preset than the one ``match`` ranks first for the face,
  it is pulled along the straight line towards that preset by the smallest share (bisection)
  that makes it read so. The avatar then reads as what ``match`` reads, and follows the face
  between (most poses are not pulled at all; near the line between two answers a little).
- **Limits**: each edit point's move is clipped to 1.25 × the span the basis poses reach, and
  each region is expressed in the widest deformation space (d) its presets use, so every
  recorded key is a pose the editor can show and edit (edit points inside their canvas).

Sides: ``mirrored=False`` pairs the subject's R with the avatar's R (a photo seen face to face,
as ``buildaface match``); ``mirrored=True`` pairs them as a mirror does (the child's left eyebrow
moves the avatar's brow on the screen's left, its R), which is how the Become mode shows the
child (the preview is mirrored)."""

from __future__ import annotations

import inspect
import logging
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from analysis.drivers import driver_matrix, group_of, joint_displacements
from analysis.fitted import DESCRIPTOR_INDEX, FittedModel, descriptor, load_model, mirror_descriptor
from analysis.reading import READ_CLASSES, READ_STEPS, Reading
from engine.canvas import UNIT, canvas_to_model_xy, deformation_space, model_xy_to_canvas
from engine.character import SEMANTIC_POINTS
from engine.curve import edit_point_count, joint_edit_point_indices
from engine.pose import Pose, RegionCurve
from engine.rig import Rig
from engine.solve import neutral_points, solve

log = logging.getLogger(__name__)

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
# The mapping's weights, (LIVELY, BLEND, SHARPEN, MIX, TEMPERATURE):
# - LIVELY: the fraction of the child's own landmark moves added to the fitted blend;
# - BLEND: the blend's weights times this (1: as the placement says; more: livelier);
# - SHARPEN: the placement's probabilities raised to this power (then normalized) before they
#   blend (1: as placed; more: a face leans further towards its likeliest pose), MIX the share
#   of the sharpened ones (0: the placement's own);
# - TEMPERATURE: None, the blend weights are the placement's probabilities; a number, they are a
#   softmax at this temperature of the fitted meter's scores (0-100) of the face against every
#   preset, the scores ``buildaface match`` ranks by.
# Fitted on the labelled photos, person-disjoint (analysis.performance_fit, docs/become.md),
# for each kind of meter: one that scores geometry alone, and one that blends the placement's
# own emotion posterior into the score (``FittedModel.own_blend`` > 0), whose scores then
# carry what the posterior knows.
WEIGHTS_GEOMETRY = (0.1, 1.0, 2.0, 1.0, None)
# (With the eye band the rule on all folds picks LIVELY 0.2, one photo in 2,045 better for the
# mapping alone and the same with the reading check, but it doubles the frames the live mode
# redraws (the landmarks' jitter shows twice as much): 31 fps against 35-38, docs/become.md.)
WEIGHTS_POSTERIOR = (0.1, 1.0, 1.0, 1.0, 2.0)
WEIGHT_NAMES = ("lively", "blend", "sharpen", "mix", "temperature")


def fitted_weights(model) -> tuple:
    """The fitted weights for this model's kind of meter."""
    return WEIGHTS_POSTERIOR if float(getattr(model, "own_blend", 0.0)) > 0 else WEIGHTS_GEOMETRY


LIMIT_MARGIN = 1.25  # an edit point may go this far beyond the span the basis poses reach
MIRROR_SUFFIX = "~mirror"  # analysis.fit's name for the mirror image of a one-sided basis pose
# rig region group -> the fitted area whose probabilities move it (others: "mouth"; a model
# with one area, e.g. "face", moves every region)
REGION_AREA = {"brow": "brows", "lid": "eyes"}


# --- descriptors ----------------------------------------------------------------------------
_SHAPE_COLUMNS = np.array(
    [[DESCRIPTOR_INDEX[f"{n}.x"], DESCRIPTOR_INDEX[f"{n}.y"]] for n in SEMANTIC_POINTS]
)
_DESCRIPTOR_TAKES_IMAGE = "image" in inspect.signature(descriptor).parameters


def face_descriptor(points: np.ndarray, image: np.ndarray | None = None) -> np.ndarray:
    """The fitted model's human descriptor (D,) of semantic points (S, 2) (image pixels, y
    down), with the grey frame they come from when the model reads appearance too."""
    if _DESCRIPTOR_TAKES_IMAGE and image is not None:
        return descriptor(points, image=image)
    return descriptor(points)


def descriptor_shape(d: np.ndarray) -> np.ndarray:
    """The face-frame shape (S, 2) inside a human descriptor (D,)."""
    return np.asarray(d, np.float64)[_SHAPE_COLUMNS]


# --- the avatar side: presets as edit-point moves ----------------------------------------------
def _partner(name: str) -> str:
    """brow_R <-> brow_L, mouth_upper -> itself."""
    parts = name.split("_")
    return "_".join({"R": "L", "L": "R"}.get(p, p) for p in parts)


def _region_d(presets: Mapping[str, Pose], region: str) -> float:
    return max([1.0] + [p.d_factor(region) for p in presets.values()])


@dataclass(frozen=True, eq=False)
class Solved:
    """A face's pose and its solved joints. With a reading check: ``want`` is the preset
    ``match`` ranks first for the face, ``read`` what the mapping's own pose read as, and
    ``pull`` how far the pose was pulled towards ``want``'s preset to read as it (0: not at
    all; the shown pose is (1 − pull) × the mapping's + pull × the preset)."""

    pose: Pose
    joints: np.ndarray
    want: str | None = None
    read: str | None = None
    pull: float = 0.0


class Performance:
    """One character's mapping from a face to a Pose (see the module docstring).

    ``presets`` (name -> Pose) are the basis poses the fitted model blends (its
    ``basis_names``; a character lacking one cannot follow a face: ValueError); ``model`` the
    fitted scoring (default: the committed one); ``weights`` (LIVELY, BLEND, SHARPEN, MIX,
    TEMPERATURE) the mapping's weights (default: :func:`fitted_weights` for the model), each
    also settable alone (``lively=0.0``). ``reading`` (a :class:`Reading` of the character):
    the reading check, every pose then reads as the preset ``match`` ranks first for the face
    (:meth:`solved`)."""

    def __init__(
        self,
        rig: Rig,
        presets: Mapping[str, Pose],
        model: FittedModel | None = None,
        weights: tuple | None = None,
        reading: Reading | None = None,
        **overrides,
    ) -> None:
        self.rig = rig
        self.reading = reading
        self.model = model if model is not None else load_model()
        unknown = set(overrides) - set(WEIGHT_NAMES)
        if unknown:
            raise TypeError(f"unknown weights {sorted(unknown)}")
        values = dict(zip(WEIGHT_NAMES, weights or fitted_weights(self.model), strict=True))
        values.update(overrides)
        self.settings = tuple(values[n] for n in WEIGHT_NAMES)  # the weights in use
        self.lively = float(values["lively"])
        self.blend = float(values["blend"])
        self.sharpen = float(values["sharpen"])
        self.mix = float(values["mix"])
        t = values["temperature"]
        self.temperature = None if t is None else float(t)
        self.joints = tuple(j.name for j in rig.joints)
        self.regions = tuple(r.name for r in rig.regions)
        self.d = {r: _region_d(presets, r) for r in self.regions}
        self._spaces = {
            r.name: (
                deformation_space(rig.region_neutral(r.name), r.default_d),
                deformation_space(rig.region_neutral(r.name), r.default_d * self.d[r.name]),
            )
            for r in rig.regions
        }
        # every region's edit points, stacked: rows [start, stop) of region r
        self._rows, start = {}, 0
        for r in self.regions:
            n = edit_point_count(len(rig.region_joints[r]))
            self._rows[r] = slice(start, start + n)
            start += n
        self._neutral = np.vstack([self._wide(r, neutral_points(rig, r)) for r in self.regions])
        self._joint_rows = self._joint_row_matrix()
        self._drivers = driver_matrix(self.joints)
        self._preset_poses = dict(presets)
        self._moves: dict[str, np.ndarray] = {}  # preset and mirror-image moves, by basis name
        self._bases: dict[tuple[str, ...], np.ndarray] = {}  # basis names -> (K, P, 2)
        self._masks: dict[tuple[str, tuple[str, ...]], np.ndarray] = {}
        placements = list(dict.fromkeys(self.model.placements.values()))
        for placement in placements:  # every basis the model can use (ValueError when lacking)
            for area in placement.areas:
                self._area_basis(area)
        basis = np.concatenate(list(self._bases.values()))
        # the limits are the same on both sides (the one-sided sneer reaches one side only: a
        # limit it set on one side alone would clip a wide smile on the other, a lopsided face)
        mirrored = np.array([self._mirror_moves(b) for b in basis])
        spans = np.concatenate([np.zeros((1, *self._neutral.shape)), basis, mirrored])
        centre = 0.5 * (spans.max(axis=0) + spans.min(axis=0))
        half = 0.5 * (spans.max(axis=0) - spans.min(axis=0)) * LIMIT_MARGIN
        self.low, self.high = centre - half, centre + half
        self.gains = self._fit_gains(presets)

    # --- construction ---------------------------------------------------------------------
    def _wide(self, region: str, pts: np.ndarray, d: float = 1.0) -> np.ndarray:
        """Edit points of ``region`` in a canvas of d factor ``d`` → the region's widest one."""
        (c0, c1), (b0, b1) = self._spaces[region]
        r = self.rig.region(region)
        if d != 1.0:
            c0, c1 = deformation_space(self.rig.region_neutral(region), r.default_d * d)
        if self.d[region] == 1.0 and d == 1.0:
            return np.asarray(pts, np.float64)
        return model_xy_to_canvas(canvas_to_model_xy(pts, UNIT, c0, c1), UNIT, b0, b1)

    def _preset_moves(self, pose: Pose) -> np.ndarray:
        """A preset's edit-point moves (P, 2) from the neutral curves, in each region's widest
        canvas (regions it leaves alone: 0)."""
        out = np.zeros_like(self._neutral)
        for region, curve in pose.curves.items():
            if curve.kind != "canvas" or region not in self._rows:
                raise ValueError(f"preset '{pose.name}': only canvas curves of this rig blend")
            rows = self._rows[region]
            pts = self._wide(region, curve.points, pose.d_factor(region))
            out[rows] = pts - self._neutral[rows]
        return out

    def _mirror_moves(self, moves: np.ndarray) -> np.ndarray:
        """The mirror image of edit-point moves: each region's moves go to its partner region,
        in reverse order (edit points run left to right on the screen), x negated. A 2-joint
        region's edit points are (joint, joint, past the second joint): its two joints swap and
        the third point moves with the new second joint."""
        out = np.zeros_like(moves)
        for region, rows in self._rows.items():
            other = self._rows[_partner(region)]
            mine = moves[rows] * (-1.0, 1.0)
            if len(self.rig.region_joints[region]) == 2:
                out[other] = mine[[1, 0, 0]]
            else:
                out[other] = mine[::-1]
        return out

    def _basis_moves(self, name: str) -> np.ndarray:
        """The moves (P, 2) of basis pose ``name``: a preset, or "NAME~mirror" its mirror."""
        if name not in self._moves:
            base = name[: -len(MIRROR_SUFFIX)] if name.endswith(MIRROR_SUFFIX) else name
            if base not in self._preset_poses:
                raise ValueError(f"no preset '{base}' to blend")
            moves = self._preset_moves(self._preset_poses[base])
            self._moves[name] = self._mirror_moves(moves) if base != name else moves
        return self._moves[name]

    def _area_basis(self, area) -> np.ndarray:
        """An area's basis poses' moves (K, P, 2), in its basis order."""
        if area.kind != "softmax" or not area.basis_names:
            raise ValueError(f"area '{area.name}' is not a blend of basis poses")
        key = tuple(area.basis_names)
        if key not in self._bases:
            self._bases[key] = np.array([self._basis_moves(n) for n in key])
        return self._bases[key]

    def _area_mask(self, area, names: tuple[str, ...]) -> np.ndarray:
        """(P, 1): the edit points an area moves among a placement's areas ``names``."""
        key = (area.name, names)
        if key not in self._masks:
            mask = np.zeros((len(self._neutral), 1))
            for region, sl in self._rows.items():
                mine = REGION_AREA.get(region.split("_")[0], "mouth")
                if len(names) == 1 or mine == area.name or mine not in names:
                    mask[sl] = 1.0
            self._masks[key] = mask
        return self._masks[key]

    def _joint_row_matrix(self) -> np.ndarray:
        """(P, J): how each joint's move moves the edit points (the joint's own edit point; a
        lone joint's short stroke moves whole; a 2-joint region's third point follows the
        second joint)."""
        m = np.zeros((len(self._neutral), len(self.joints)))
        for region, sl in self._rows.items():
            joints = self.rig.region_joints[region]
            t = len(joints)
            idx = joint_edit_point_indices(t)
            for k, j in enumerate(joints):
                if t == 1:
                    m[sl.start : sl.stop, j] = 1.0
                else:
                    m[sl.start + idx[k], j] = 1.0
            if t == 2:
                m[sl.start + 2, joints[1]] = 1.0
        return m

    def _fit_gains(self, presets: Mapping[str, Pose]) -> np.ndarray:
        """(J, 2) liveliness gains, one per region group and axis (the two sides of brows, lids
        and cheeks share one): the RMS of how far the expressive presets move the group's joints
        (their edit points, widest canvas) over the RMS of how far real faces move the
        landmarks that drive them (the fitted spread of the descriptor deltas)."""
        spread = np.asarray(self.model.placements["prior"].spread, np.float64)
        sigma = spread[_SHAPE_COLUMNS]  # (S, 2) per landmark and axis, IOD
        w, mask = self._drivers
        human = np.sqrt((w**2) @ (sigma**2)) * mask  # (J, 2)
        idx = np.argmax(self._joint_rows, axis=0)  # each joint's own edit point row
        moves = [self._preset_moves(p)[idx] for n, p in presets.items() if n != "neutral"]
        moves = np.array(moves) if moves else np.zeros((1, len(self.joints), 2))
        num: dict[tuple[str, int], float] = {}
        den: dict[tuple[str, int], float] = {}
        groups = [group_of(self.rig.region_of_joint(j)) for j in range(len(self.joints))]
        for j, g in enumerate(groups):
            for axis in (0, 1):
                num[(g, axis)] = num.get((g, axis), 0.0) + float(np.mean(moves[:, j, axis] ** 2))
                den[(g, axis)] = den.get((g, axis), 0.0) + float(human[j, axis] ** 2)
        gains = np.zeros((len(self.joints), 2))
        for j, g in enumerate(groups):
            for axis in (0, 1):
                d = den[(g, axis)]
                gains[j, axis] = np.sqrt(num[(g, axis)] / d) if d > 1e-12 else 0.0
        return gains * mask

    def gain_table(self) -> dict[str, tuple[float, float]]:
        """Group -> (x gain, y gain) in canvas units per inter-ocular distance (for the docs)."""
        out: dict[str, tuple[float, float]] = {}
        for j in range(len(self.joints)):
            g = group_of(self.rig.region_of_joint(j))
            prev = out.get(g, (0.0, 0.0))
            out[g] = (max(prev[0], float(self.gains[j, 0])), max(prev[1], float(self.gains[j, 1])))
        return out

    # --- face -> pose ---------------------------------------------------------------------
    def _delta(self, d, neutral, weight):
        """(the placement, the descriptor delta, the neutral used) as
        ``FittedModel.place_descriptor`` picks them (``FittedModel.placement_for``: the
        landmarks-only placement without an image, the calibration's look rule)."""
        d = np.asarray(d, np.float64)
        placement, delta = self.model.placement_for(d, neutral, weight)
        return placement, delta, d - delta

    def weights(self, d, neutral=None, weight: float | None = None, mirrored: bool = False):
        """Per area of the placement used, (the area, the centred basis weights
        p(face) − p(neutral) (K,)) of descriptor ``d`` relative to ``neutral`` (a descriptor;
        None: the fitted human neutral)."""
        placement, delta, _own = self._delta(d, neutral, weight)
        if mirrored:
            delta = mirror_descriptor(delta)
        # an unknown entry (NaN: no image for the appearance) counts as neutral, as in Placement
        z = np.nan_to_num(delta / placement.spread, nan=0.0)
        zero = np.zeros_like(z)
        return [(a, self._sharp(a.probabilities(z)) - self._sharp(a.probabilities(zero)))
                for a in placement.areas]  # fmt: skip

    def _sharp(self, p: np.ndarray) -> np.ndarray:
        if self.sharpen == 1.0 or self.mix == 0.0:
            return p
        q = np.power(p, self.sharpen)
        return (1.0 - self.mix) * p + self.mix * q / q.sum(axis=-1, keepdims=True)

    def _candidates(self) -> list[tuple[str, np.ndarray]]:
        """(basis name, the preset's relative features) for every preset the meter ranks, and
        the mirror image of each one-sided one (the meter takes either side)."""
        from analysis.features import MIRROR

        if not hasattr(self, "_cands"):
            out = []
            for name, rel in self.model.presets.items():
                rel = np.asarray(rel, np.float64)
                out.append((name, rel))
                flipped = rel[list(MIRROR)]
                if not np.allclose(flipped, rel, atol=0.05):  # one-sided (as analysis.fit)
                    out.append((name + MIRROR_SUFFIX, flipped))
            self._cands = out
        return self._cands

    def _scores(self, placement, delta) -> np.ndarray:
        """The fitted meter's overall scores of a descriptor delta against every candidate."""
        m = self.model
        placed = placement.place(delta)
        posterior = getattr(placement, "emotions", None)
        own = posterior(delta) if posterior is not None else None
        out = []
        for name, rel in self._candidates():
            base = name.split("~")[0]
            if own is None:
                out.append(m.score(placed, rel).overall)
            else:
                out.append(m.score(placed, rel, False, own, base).overall)
        return np.array(out)

    def meter_scores(self, d, neutral=None, weight: float | None = None,
                     mirrored: bool = False) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """The fitted meter's scores (K,) of descriptor ``d`` against every candidate
        (``_candidates``, in the avatar's sides when ``mirrored``), and the same at the neutral
        itself."""
        placement, delta, _own = self._delta(d, neutral, weight)
        if mirrored:
            delta = mirror_descriptor(delta)
        delta = np.where(np.isnan(delta), 0.0, delta)
        key = id(placement)
        if getattr(self, "_rest_scores", (None,))[0] != key:
            self._rest_scores = (key, self._scores(placement, 0.0 * delta))
        return self._scores(placement, delta), self._rest_scores[1]

    def score_weights(self, d, neutral=None, weight: float | None = None,
                      mirrored: bool = False, scores=None) -> np.ndarray:  # fmt: skip
        """Centred weights (K,) over the candidates (``_candidates``): a softmax of the meter's
        scores at ``temperature``, minus the same at the neutral itself (``scores``: those of
        ``meter_scores``, when already known)."""
        face, rest = (
            scores if scores is not None else self.meter_scores(d, neutral, weight, mirrored)
        )
        t = self.temperature

        def soft(x):
            e = np.exp((x - x.max()) / t)
            return e / e.sum()

        return soft(face) - soft(rest)

    def first(self, scores: np.ndarray) -> str:
        """The candidate the meter ranks first among the reading's classes (match's answer,
        on the side the meter prefers for a one-sided preset)."""
        classes = self.reading.targets if self.reading is not None else READ_CLASSES
        names = [n for n, _rel in self._candidates()]
        ok = [k for k, n in enumerate(names) if n.split("~")[0] in classes]
        return names[max(ok, key=lambda k: scores[k])]

    def moves(self, d, neutral=None, weight: float | None = None, mirrored: bool = False,
              scores=None):  # fmt: skip
        """The edit-point moves (P, 2) (widest canvases) for descriptor ``d`` (``scores``: its
        ``meter_scores`` when already known)."""
        total = np.zeros_like(self._neutral)
        if self.temperature is not None:
            dw = self.score_weights(d, neutral, weight, mirrored, scores)
            basis = np.array([self._basis_moves(n) for n, _rel in self._candidates()])
            total += self.blend * np.tensordot(dw, basis, axes=1)
            areas = []
        else:
            areas = self.weights(d, neutral, weight, mirrored)
        names = tuple(a.name for a, _dp in areas)
        for area, dp in areas:
            basis = self._area_basis(area)
            total += self.blend * self._area_mask(area, names) * np.tensordot(dp, basis, axes=1)
        if self.lively:
            _p, _delta, own = self._delta(d, neutral, weight)
            human = joint_displacements(
                descriptor_shape(d), descriptor_shape(own), self.joints, mirrored
            )
            total += self._joint_rows @ (self.lively * self.gains * human)
        return np.clip(total, self.low, self.high)

    def pose_from_moves(self, moves: np.ndarray, name: str = "") -> Pose:
        """Canvas curves: each region's neutral canvas curve plus its edit points' moves."""
        pts = self._neutral + np.asarray(moves, np.float64)
        curves, d = {}, {}
        for region, rows in self._rows.items():
            t = len(self.rig.region_joints[region])
            curves[region] = RegionCurve("canvas", t, np.clip(pts[rows], 0.0, 1.0))
            if self.d[region] != 1.0:
                d[region] = self.d[region]
        return Pose(curves, d, name)

    def pose(self, d, neutral=None, weight: float | None = None, mirrored: bool = False,
             name: str = "") -> Pose:  # fmt: skip
        """The Pose for a face's human descriptor ``d`` (D,) relative to ``neutral`` (the
        person's calm descriptor, None: the fitted human neutral), ``weight`` as in
        ``FittedModel.place_descriptor`` (with a reading check: :meth:`solved`'s pose)."""
        if self.reading is not None:
            return self.solved(d, neutral, weight, mirrored, name).pose
        return self.pose_from_moves(self.moves(d, neutral, weight, mirrored), name)

    def solved(self, d, neutral=None, weight: float | None = None, mirrored: bool = False,
               name: str = "") -> Solved:  # fmt: skip
        """The pose of :meth:`pose` and its joints. With a reading check, the pose reads as the
        preset ``match`` ranks first for the face: when the mapping's own pose reads as another
        one, it is pulled along the straight line towards that preset's pose (edit points,
        the child's own moves included) by the smallest share that makes it read so, found by
        bisection to 1 / 2**READ_STEPS (the preset itself, the end of the line, reads as
        itself). A face the meter finds clear never needs it; near the line between two
        answers the pull is small, and the avatar still follows the face."""
        scores = None
        if self.temperature is not None or self.reading is not None:
            scores = self.meter_scores(d, neutral, weight, mirrored)
        moves = self.moves(d, neutral, weight, mirrored, scores)
        pose = self.pose_from_moves(moves, name)
        joints = solve(self.rig, pose)
        if self.reading is None:
            return Solved(pose, joints)
        top = self.first(scores[0])
        want = top.split("~")[0]
        read = self.reading.answer(self.model, joints)
        if read == want:
            return Solved(pose, joints, want, read)
        goal = self._basis_moves(top)
        lo, hi, best = 0.0, 1.0, None
        for _ in range(READ_STEPS):
            mid = 0.5 * (lo + hi)
            p = self.pose_from_moves((1.0 - mid) * moves + mid * goal, name)
            j = solve(self.rig, p)
            if self.reading.answer(self.model, j) == want:
                hi, best = mid, (p, j)
            else:
                lo = mid
        if best is None:
            p = self.pose_from_moves(goal, name)
            best = (p, solve(self.rig, p))
        return Solved(best[0], best[1], want, read, hi)

    def pose_from_points(self, points, neutral=None, weight: float | None = None,
                         mirrored: bool = False, image=None) -> Pose:  # fmt: skip
        """The Pose for semantic points (S, 2) in image pixels (y down)."""
        return self.pose(face_descriptor(points, image), neutral, weight, mirrored)

    def neutral_pose(self) -> Pose:
        return self.pose_from_moves(np.zeros_like(self._neutral))

    def basis_pose(self, name: str) -> Pose:
        """A basis pose as this mapping writes it (the preset in the widest canvases)."""
        return self.pose_from_moves(self._basis_moves(name), name)
