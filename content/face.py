"""The cartoon-face generator: one parametric head → render mesh, parts, skin weights, the
reference surface, the standard-rig joints and the semantic points.

Model space: y up, the face looks towards +z, the head about 2 units tall centred near the
origin. Everything is placed from ``FaceParams`` (joints too), so four very different
characters share one rig layout.

Construction (see docs/characters.md for the reasons):

- **skin**: a latitude-longitude grid p(u, v) = d(u, v)·r(d), an ellipsoid plus Gaussian bumps
  (cheeks, chin, nose, muzzle, brow ridge), denser at the front. The mouth is a *slit*: one
  grid row, between the mouth corners, is cut (the lower lip gets its own copies of the row's
  vertices). Behind the slit a lens-shaped **mouth pouch** (inner lip, then the dark
  ``mouth_interior``) closes the surface, so pulling the lower lip down opens a dark mouth and
  the skin stays one closed surface. Paint-on parts (lips, nose, blush, muzzle) are cut along
  smooth contours snapped into the grid.
- **eyes**: eyeballs (eye white, iris, pupil rings, highlight) sitting in the skin; an upper
  **lid** shell over each, concentric with the eyeball at the rim and widening towards the top
  (buried in the skin), with a dark lash band at the rim. Translation skinning cannot rotate
  a lid, so the lid's rows get weights falling off from the rim, and the widening keeps every
  row in front of the eyeball when the rim is pulled down to the lower lid.
- **reference surface** (Rig.surface): the same skin grid without the slit (continuous across
  the closed lips) and with a dome over each eye that the lid joints slide on when closing.
- brows (tubes lying on the skin), ears, hair (the head surface offset outwards above a
  hairline and sunk below the skin elsewhere, so the hairline is the intersection), teeth,
  tongue, whiskers, horns — each a closed piece.
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass, fields

import numpy as np
import trimesh

from content import geometry as geo
from content import layout as L
from engine.character import PART_ID
from engine.weights import Group, group_weights, top_influences

log = logging.getLogger(__name__)

P = PART_ID
LID_PHI = 58.0  # yaw of the outer/inner lid joints on the rim (degrees, eye frame)
LID_GROW, LID_POW, LID_SPAN, LID_FORWARD = 0.45, 0.5, 88.0, 0.35
LID_WPOW = 3.0
MOUTH_GAP = 0.00002  # half the opening between the closed lips
HAIR_EDGE = 0.012  # the hair shell's height over the skin at the hairline
HAIR_FALL = 3.0  # how fast it sinks below the skin outside the hairline (per unit of y)
SHADE_DETAIL = 0.2  # the share of the skin's real normal in its shading (_shading_proxy)
POUCH_MARGIN = 0.05  # the mouth pouch lies at least this far behind the skin


CHOICES = {
    "nose": ("button", "cat", "snub", "none"),
    "ears": ("human", "cat", "creature", "none"),
    "hair": ("none", "short", "bob"),
}


@dataclass(frozen=True)
class FaceParams:
    # head shape (base ellipsoid radii) and modifiers
    head_radii: tuple[float, float, float] = (0.92, 1.0, 0.9)
    head_center_z: float = 0.0
    jaw_taper: float = 0.22
    chin: float = 0.05
    cheek_puff: float = 0.05
    cheek_y: float = -0.28
    brow_ridge: float = 0.02
    forehead: float = 0.03
    # eyes
    eye_x: float = 0.34
    eye_y: float = 0.06
    eye_radius: float = 0.19
    eye_aspect: float = 1.12  # height / width of the eyeball
    eye_depth: float = 0.8  # z squash of the eyeball
    eye_protrude: float = 0.55  # fraction of the eyeball's depth in front of the skin
    iris_deg: float = 33.0
    pupil_deg: float = 17.0
    lid_open_deg: float = 24.0  # pitch of the upper lid rim above the eye's centre
    lashes: bool = False  # girl-style flicked lashes at the outer corner
    lid_fold: float = 0.5  # swelling of the skin over the eye, in eye radii
    # brows
    brow_gap: float = 0.17  # from the eye centre's top to the brow
    brow_length: float = 0.30
    brow_thickness: float = 0.035
    brow_arch: float = 0.03
    brow_tilt: float = 0.0  # inner end up (+) or down (−)
    # nose
    nose: str = "button"  # button | cat | snub
    nose_y: float = -0.17
    nose_size: float = 0.11
    nose_protrude: float = 0.10
    # mouth
    mouth_y: float = -0.5
    mouth_width: float = 0.52
    lip_upper: float = 0.05
    lip_lower: float = 0.07
    smile: float = 0.02
    mouth_depth: float = 0.32
    muzzle: float = 0.0  # cat / creature muzzle bump height
    muzzle_size: tuple[float, float] = (0.34, 0.22)
    muzzle_color: bool = False  # paint the muzzle (palette "cheek_blush")
    blush: float = 0.0  # radius of painted cheek blush, 0 = none
    teeth: bool = True
    fangs: bool = False
    # ears and hair
    ears: str = "human"  # human | cat | creature | none
    ear_size: float = 0.22
    hair: str = "none"  # none | short | bob
    hair_front_y: float = 0.55
    hair_thickness: float = 0.08
    hair_tufts: int = 0
    pigtails: bool = False
    whiskers: bool = False
    horns: bool = False
    # resolution
    skin_cols: int = 96
    skin_rows: int = 72
    hair_cols: int = 64
    hair_rows: int = 40

    @classmethod
    def from_dict(cls, data: dict) -> FaceParams:
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise ValueError(f"unknown generator parameters: {', '.join(unknown)}")
        values = {}
        for k, v in data.items():
            default = getattr(cls, k)
            if isinstance(default, tuple):
                v = tuple(float(x) for x in v)
                if len(v) != len(default):
                    raise ValueError(f"generator parameter '{k}' needs {len(default)} numbers")
            elif isinstance(default, bool):
                if not isinstance(v, bool):
                    raise ValueError(f"generator parameter '{k}' must be true or false")
            elif isinstance(default, int):
                v = int(v)
            elif isinstance(default, float):
                v = float(v)
            elif isinstance(default, str):
                v = str(v)
            values[k] = v
        for k, allowed in CHOICES.items():
            if k in values and values[k] not in allowed:
                raise ValueError(f"generator parameter '{k}' must be one of {', '.join(allowed)}")
        for k in ("eye_radius", "nose_size", "mouth_width", "brow_length", "ear_size"):
            if k in values and not values[k] > 0:
                raise ValueError(f"generator parameter '{k}' must be positive")
        for k in ("skin_cols", "skin_rows", "hair_cols", "hair_rows"):
            if k in values and not 12 <= values[k] <= 400:
                raise ValueError(f"generator parameter '{k}' must be between 12 and 400")
        return cls(**values)

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


# ----------------------------------------------------------------------------------------
# the head surface


def _gauss(b: np.ndarray, centre, sigma) -> np.ndarray:
    q = (b - np.asarray(centre, np.float64)) / np.asarray(sigma, np.float64)
    return np.exp(-0.5 * (q * q).sum(axis=-1))


class Head:
    """p(u, v): u longitude (0 = front, +x to the character's left), v colatitude (0 = top)."""

    def __init__(self, pr: FaceParams):
        self.pr = pr
        self.rx, self.ry, self.rz = pr.head_radii

    def front_z(self, x, y) -> np.ndarray:
        q = 1 - (np.asarray(x) / self.rx) ** 2 - (np.asarray(y) / self.ry) ** 2
        return self.rz * np.sqrt(np.clip(q, 0.02, None))

    def direction(self, u, v) -> np.ndarray:
        u, v = np.asarray(u, np.float64), np.asarray(v, np.float64)
        return np.stack([np.sin(v) * np.sin(u), np.cos(v), np.sin(v) * np.cos(u)], axis=-1)

    def point(self, u, v, detail: bool = True) -> np.ndarray:
        """The head at (u, v). ``detail=False`` leaves out the small bumps (cheeks, brow ridge,
        lid folds, chin, lips): the big form the toon bands follow (shading normals)."""
        pr = self.pr
        d = self.direction(u, v)
        r_e = 1.0 / np.sqrt(
            (d[..., 0] / self.rx) ** 2 + (d[..., 1] / self.ry) ** 2 + (d[..., 2] / self.rz) ** 2
        )
        b = d * r_e[..., None]
        r = r_e.copy()
        fz = self.front_z
        # fuller cranium at the back and top, a rounder forehead
        r += pr.forehead * _gauss(b, (0, 0.55, fz(0, 0.55)), (0.5, 0.3, 0.5))
        if not detail:
            return self._taper(d * r[..., None], d)
        for s in (-1, 1):
            cx = 0.42 * s
            r += pr.cheek_puff * _gauss(b, (cx, pr.cheek_y, fz(cx, pr.cheek_y)), (0.2, 0.18, 0.3))
            bx = pr.eye_x * s
            by = pr.eye_y + pr.eye_radius * pr.eye_aspect + 0.05
            r += pr.brow_ridge * _gauss(b, (bx, by, fz(bx, by)), (0.16, 0.06, 0.3))
            # the upper-lid fold: skin swelling over the top of the eye, under which the lid
            # shell's upper rows are tucked
            my = pr.eye_y + 0.85 * pr.eye_radius * pr.eye_aspect
            mr = pr.eye_radius
            r += pr.lid_fold * mr * _gauss(b, (bx, my, fz(bx, my)), (1.0 * mr, 0.42 * mr, 0.3))
        r += pr.chin * _gauss(b, (0, -0.86, fz(0, -0.86)), (0.17, 0.12, 0.3))
        if pr.muzzle:
            my = pr.mouth_y + 0.13
            sx, sy = pr.muzzle_size
            r += pr.muzzle * _gauss(b, (0, my, fz(0, my)), (sx * 0.55, sy * 0.6, 0.3))
        if pr.nose != "none":
            ny = pr.nose_y
            sz = pr.nose_size
            shape = (sz * 0.62, sz * 0.5, 0.25) if pr.nose != "cat" else (sz * 0.7, sz * 0.5, 0.3)
            bump = _gauss(b, (0, ny, fz(0, ny)), shape)
            r += pr.nose_protrude * bump**0.85
        # lips: a gentle fullness around the mouth
        r += 0.018 * _gauss(
            b, (0, pr.mouth_y, fz(0, pr.mouth_y)), (pr.mouth_width * 0.45, 0.06, 0.3)
        )
        return self._taper(d * r[..., None], d)

    def _taper(self, p: np.ndarray, d: np.ndarray) -> np.ndarray:
        """A narrower jaw and chin."""
        pr = self.pr
        low = geo.smoothstep(0.0, -1.0, p[..., 1])
        p[..., 0] *= 1 - pr.jaw_taper * low
        p[..., 2] *= 1 - 0.25 * pr.jaw_taper * low * geo.smoothstep(0.0, -1.0, d[..., 2])
        p[..., 2] += pr.head_center_z
        return p


def _density_grid(
    count: int, lo: float, hi: float, centre: float, width: float, boost: float, endpoint: bool
) -> np.ndarray:
    """``count`` monotone samples in [lo, hi) (or [lo, hi]) denser around ``centre``."""
    x = np.linspace(lo, hi, 4001)
    rho = 1.0 + boost * np.exp(-(((x - centre) / width) ** 2))
    cdf = np.concatenate([[0], np.cumsum((rho[1:] + rho[:-1]) / 2 * np.diff(x))])
    cdf /= cdf[-1]
    t = np.linspace(0, 1, count + (0 if endpoint else 1))
    if not endpoint:
        t = t[:-1]
    return np.interp(t, cdf, x)


def _bisect(fn, lo: float, hi: float, target: float, iters: int = 60) -> float:
    flo = fn(lo) - target
    for _ in range(iters):
        mid = (lo + hi) / 2
        fm = fn(mid) - target
        if (fm > 0) == (flo > 0):
            lo, flo = mid, fm
        else:
            hi = mid
    return (lo + hi) / 2


# ----------------------------------------------------------------------------------------
# the generator


@dataclass
class FaceModel:
    """Plain arrays of one generated character (what the cache stores)."""

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray  # (V, 3) shading normals (the renderer's vertex normals)
    lip_seam: np.ndarray  # (K, 2) vertex pairs (upper lip's edge, lower lip's) where they meet
    parts: np.ndarray
    skin_indices: np.ndarray
    skin_weights: np.ndarray
    ref_vertices: np.ndarray
    ref_faces: np.ndarray
    joints: np.ndarray  # (J, 3) in layout.JOINTS order
    default_d: np.ndarray  # (R,) in layout.REGIONS order
    semantic: np.ndarray  # (S,) vertex index per engine.character.SEMANTIC_POINTS name

    def arrays(self) -> dict[str, np.ndarray]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


class _Builder:
    def __init__(self, pr: FaceParams):
        self.pr = pr
        self.head = Head(pr)
        self.pieces: list[geo.Piece] = []
        self.anchor: dict[str, tuple[int, int]] = {}  # semantic name → (piece, local vertex)
        self.joint_pos: dict[str, np.ndarray] = {}

    # --- skin grid -------------------------------------------------------------------
    def build_skin(self):
        pr, head = self.pr, self.head
        nu, nv = pr.skin_cols, pr.skin_rows
        u = _density_grid(nu, -np.pi, np.pi, 0.0, 0.75, 3.0, endpoint=False)
        v = _density_grid(nv + 2, 0.0, np.pi, 0.58 * np.pi, 0.45, 2.2, endpoint=True)[1:-1]
        # the mouth row and the corner columns exactly on the grid
        v_m = _bisect(lambda t: head.point(0.0, t)[1], 0.5 * np.pi, 0.98 * np.pi, pr.mouth_y)
        k_m = int(np.argmin(np.abs(v - v_m)))
        v[k_m] = v_m
        hw = pr.mouth_width / 2
        u_c = _bisect(lambda t: head.point(t, v_m)[0], 0.0, 1.2, hw)
        c_l = int(np.argmin(np.abs(u - u_c)))
        c_r = int(np.argmin(np.abs(u + u_c)))
        u[c_l], u[c_r] = u_c, -u_c
        self.u_c, self.v_m, self.k_m, self.c_r, self.c_l = u_c, v_m, k_m, c_r, c_l
        uu, vv = np.meshgrid(u, v)  # (nv, nu)
        params = np.vstack(
            [[0.0, 1e-4], np.column_stack([uu.ravel(), vv.ravel()]), [0.0, np.pi - 1e-4]]
        )
        faces, _ = geo.sphere_grid(nv, nu)
        self.nu, self.nv = nu, nv

        # paint-on contours, snapped into the grid (in parameter space)
        masks = self._paint_masks()
        locked = np.zeros(len(params), bool)
        locked[0] = locked[-1] = True
        locked[1 + k_m * nu + np.arange(nu)] = True  # keep the mouth row straight in u
        params = geo.snap_to_contours(
            params,
            faces,
            [lambda p, f=f: f(self.skin_point(p)) for _, f in masks],
            locked=locked,
        )
        params[0], params[-1] = (0.0, 0.0), (0.0, np.pi)
        verts = self.skin_point(params)
        self.skin_params = params

        # face labels (priority: first mask wins)
        cent = verts[faces].mean(axis=1)
        fparts = np.full(len(faces), P["skin"])
        assigned = np.zeros(len(faces), bool)
        for part, f in masks:
            inside = (f(cent) < 0) & ~assigned
            fparts[inside] = P[part]
            assigned |= inside
        self.ref_skin = (verts.copy(), faces.copy())
        proxy_n, keep = self._shading_proxy(params, faces)

        # the slit: lower-lip copies of the mouth row between the corners
        row0 = 1 + k_m * nu
        inner_cols = np.arange(c_r + 1, c_l)
        upper_ids = row0 + np.arange(c_r, c_l + 1)
        dup_ids = len(verts) + np.arange(len(inner_cols))
        verts = np.vstack([verts, verts[row0 + inner_cols]])
        remap = {int(row0 + c): int(dup_ids[i]) for i, c in enumerate(inner_cols)}
        # faces of the band below the mouth row: rows k_m and k_m + 1

        in_row = (faces >= row0) & (faces < row0 + nu)
        in_next = (faces >= row0 + nu) & (faces < row0 + 2 * nu)
        band = in_row.any(axis=1) & in_next.any(axis=1)
        sub = faces[band]
        lut = np.arange(len(verts))
        for a, b in remap.items():
            lut[a] = b
        faces[band] = lut[sub]
        lower_ids = np.concatenate([[row0 + c_r], dup_ids, [row0 + c_l]])
        # a hairline gap between the closed lips: the slit stays a real opening (the skin is
        # one closed surface even when coincident vertices are merged) and reads as the lip line
        xs = verts[row0 + inner_cols, 0]
        gap = MOUTH_GAP * np.sqrt(np.clip(1 - (xs / hw) ** 2, 0, 1))
        verts[row0 + inner_cols, 1] += gap
        verts[dup_ids, 1] -= gap
        self.upper_seam, self.lower_seam = upper_ids, lower_ids

        # the pouch behind the slit
        pv, pf, pparts, depth, side_of_v, rim_of = self._pouch(verts, upper_ids, dup_ids)
        base = len(verts)
        verts = np.vstack([verts, pv])
        faces = np.vstack([faces, pf + 0])
        fparts = np.concatenate([fparts, pparts])
        n_skin = base
        lowerness = np.zeros(len(verts))
        # lowerness of the grid from the parameters
        pu, pvv = params[:, 0], params[:, 1]
        beyond = np.maximum(0.0, np.abs(pu[: len(params)]) - u_c)
        width = 0.004 + 1.2 * beyond
        low_grid = geo.smoothstep(-width, width, pvv - v_m)
        low_grid[row0 + np.arange(c_r, c_l + 1)] = np.where(
            np.abs(pu[row0 + np.arange(c_r, c_l + 1)]) >= u_c - 1e-9, 0.5, 0.0
        )
        lowerness[: len(params)] = low_grid
        lowerness[dup_ids] = 1.0
        lowerness[base:] = side_of_v
        depth_all = np.zeros(len(verts))
        depth_all[base:] = depth
        rim = np.full(len(verts), -1)
        rim[base:] = rim_of
        faces = geo.fix_winding(verts, faces, (0, 0, 0))
        if not trimesh.Trimesh(verts, faces, process=False).is_winding_consistent:
            faces[-len(pf) :] = faces[-len(pf) :, ::-1]
        piece = geo.Piece(
            "skin", verts, faces, fparts, {"lower": lowerness, "depth": depth_all, "rim": rim}
        )
        self.skin_index = len(self.pieces)
        self.pieces.append(piece)
        self.n_skin_grid = n_skin
        # shading normals of every skin-piece vertex: the grid's own, the slit's copies take
        # their row's, the pouch (keep = 1) keeps its real normals
        self.shade_proxy = np.zeros((len(verts), 3))
        self.shade_keep = np.ones(len(verts))
        self.shade_proxy[: len(params)], self.shade_keep[: len(params)] = proxy_n, keep
        self.shade_proxy[dup_ids] = proxy_n[row0 + inner_cols]
        self.shade_keep[dup_ids] = keep[row0 + inner_cols]
        mid = int(np.argmin(np.abs(pu[upper_ids])))
        self.anchor["lip_inner_top"] = (self.skin_index, int(upper_ids[mid]))
        self.anchor["lip_inner_bottom"] = (self.skin_index, int(lower_ids[mid]))
        self.anchor["mouth_corner_R"] = (self.skin_index, int(upper_ids[0]))
        self.anchor["mouth_corner_L"] = (self.skin_index, int(upper_ids[-1]))
        return piece

    def _shading_proxy(self, params, faces):
        """Normals of the head's big form at the skin grid, and how much of the real normal to
        keep (``keep``, 0..1) per grid vertex.

        The toon bands are hard edges on n·l: on the real skin every small bump (the cheek
        puffs, the chin, the lid folds, the lip fullness and the neutral smile's lift across
        the cheeks) bends the shadow edge into blotches, which on the side away from the key
        light read as a bruise on the cheek and jaw. Shading with the normals of the smooth
        form (ellipsoid, forehead, jaw taper) gives one clean crescent; the nose and the
        muzzle keep their real normals, so they still look round."""
        pr = self.pr
        proxy = self.head.point(params[:, 0], params[:, 1], detail=False)
        n = np.asarray(trimesh.Trimesh(proxy, faces, process=False).vertex_normals, np.float64)
        real = self.head.point(params[:, 0], params[:, 1])
        keep = np.full(len(params), SHADE_DETAIL)
        if pr.nose != "none":
            sz = pr.nose_size
            near = _gauss(real[:, :2], (0, pr.nose_y), (1.3 * sz, 1.1 * sz))
            keep = np.maximum(keep, near * (real[:, 2] > 0))
        if pr.muzzle:
            sx, sy = pr.muzzle_size
            near = _gauss(real[:, :2], (0, pr.mouth_y + 0.13), (sx * 0.8, sy * 0.9))
            keep = np.maximum(keep, 0.8 * near * (real[:, 2] > 0))
        # the lips keep their roundness and the line between them
        lip_h = 0.6 * (pr.lip_upper + pr.lip_lower)
        near = _gauss(real[:, :2], (0, pr.mouth_y), (0.42 * pr.mouth_width, lip_h))
        keep = np.maximum(keep, 0.9 * near * (real[:, 2] > 0))
        return n, keep

    def skin_point(self, params):
        """The skin at parameters (n, 2): the head plus the neutral smile (corners lifted)."""
        pr = self.pr
        verts = self.head.point(params[:, 0], params[:, 1])
        x, y = verts[:, 0], verts[:, 1]
        near = np.exp(-(((y - pr.mouth_y) / 0.12) ** 2)) * (verts[:, 2] > 0)
        hw = pr.mouth_width / 2
        verts[:, 1] += pr.smile * (np.clip(np.abs(x) / hw, 0, 1.4) ** 2) * near
        return verts

    def _lip_line(self, x):
        pr = self.pr
        hw = pr.mouth_width / 2
        return pr.mouth_y + pr.smile * np.clip(np.abs(x) / hw, 0, 1.4) ** 2

    def _paint_masks(self):
        """[(part, f(points (n, 3)) → (n,) negative inside)] in priority order."""
        pr = self.pr
        hw = pr.mouth_width / 2
        masks = []

        def lips(p):
            x, y, z = p[:, 0], p[:, 1], p[:, 2]
            xx = np.clip(np.abs(x) / (hw * 1.04), 0, 1.5)
            line = self._lip_line(x)
            bow = 1 - 0.35 * np.exp(-((x / (0.06 + 0.1 * hw)) ** 2))  # cupid's bow
            up_t = pr.lip_upper * np.clip(1 - xx**2, 0, 1) ** 0.55 * bow + 0.005
            lo_t = pr.lip_lower * np.clip(1 - xx**2, 0, 1) ** 0.6 + 0.005
            t = np.where(y >= line, (y - line) / up_t, (line - y) / lo_t)
            f = t - 1.0
            f = np.where(xx >= 1, np.maximum(f, xx - 1 + 0.01), f)
            return np.where(z > 0.2, f, 1.0)

        masks.append(("lips", lips))
        if pr.nose == "cat":

            def cat_nose(p):
                x, y, z = p[:, 0], p[:, 1], p[:, 2]
                s = pr.nose_size
                top = pr.nose_y + 0.45 * s
                # rounded inverted triangle
                ty = (top - y) / (1.05 * s)
                half = 0.8 * s * (1 - ty) + 0.02
                f = np.maximum(np.abs(x) / np.maximum(half, 1e-3) - 1, np.maximum(-ty, ty - 1))
                return np.where(z > 0.2, f, 1.0)

            masks.append(("nose", cat_nose))
        elif pr.nose != "none":

            def nose(p):
                x, y, z = p[:, 0], p[:, 1], p[:, 2]
                s = pr.nose_size
                f = (x / (0.75 * s)) ** 2 + ((y - pr.nose_y + 0.01) / (0.62 * s)) ** 2 - 1
                return np.where(z > 0.2, f, 1.0)

            masks.append(("nose", nose))
        if pr.muzzle_color:

            def muzzle(p):
                x, y, z = p[:, 0], p[:, 1], p[:, 2]
                sx, sy = pr.muzzle_size
                cy = pr.mouth_y + 0.1
                # two puffy lobes beside the nose plus the chin below the lip
                lobes = np.minimum(
                    ((x - 0.45 * sx) / (0.62 * sx)) ** 2 + ((y - cy) / sy) ** 2,
                    ((x + 0.45 * sx) / (0.62 * sx)) ** 2 + ((y - cy) / sy) ** 2,
                )
                chin = (x / (0.55 * sx)) ** 2 + ((y - pr.mouth_y + 0.1) / (0.8 * sy)) ** 2
                return np.where(z > 0.2, np.minimum(lobes, chin) - 1, 1.0)

            masks.append(("cheek_blush", muzzle))
        elif pr.blush:

            def blush(p):
                x, y, z = p[:, 0], p[:, 1], p[:, 2]
                r = pr.blush
                cx = pr.eye_x + 0.1
                cy = pr.cheek_y + 0.02
                f = np.minimum(
                    ((x - cx) / (1.25 * r)) ** 2 + ((y - cy) / r) ** 2,
                    ((x + cx) / (1.25 * r)) ** 2 + ((y - cy) / r) ** 2,
                )
                return np.where(z > 0.2, f - 1, 1.0)

            masks.append(("cheek_blush", blush))
        return masks

    def _pouch(self, verts, upper_ids, dup_ids):
        """The mouth bag behind the slit: rings from the lips inwards, closed by a fan."""
        pr = self.pr
        lower_inner = dup_ids[::-1]
        loop = np.concatenate([upper_ids, lower_inner])  # corner R → corner L → back
        m = len(loop)
        side = np.concatenate(
            [np.zeros(1), np.ones(len(upper_ids) - 2), np.zeros(1), -np.ones(len(lower_inner))]
        )
        rim = verts[loop]
        hw = pr.mouth_width / 2
        xf = np.clip(np.abs(rim[:, 0]) / hw, 0, 1)
        qs = np.array([0.004, 0.06, 0.2, 0.38, 0.58, 0.78, 0.92])
        height = 0.13 + 0.35 * pr.lip_lower
        depth = pr.mouth_depth
        rings, ring_q = [], []
        for q in qs:
            pos = rim.copy()
            pos[:, 0] = rim[:, 0] * (1 - 0.35 * q**1.5)
            open_ = height * np.sin(np.pi * min(q, 0.9) / 1.1) ** 0.7 * np.sqrt(1 - xf**2 * 0.85)
            pos[:, 1] = rim[:, 1] + side * open_ - 0.04 * q
            if q < 0.01:  # the lips' inner edge, right behind the slit
                pos[:, 1] = rim[:, 1] - side * 0.00025
                pos[:, 2] = rim[:, 2] - 0.0025
            elif q < 0.1:
                pos[:, 1] = rim[:, 1] + side * 0.012 * np.sqrt(1 - xf**2)
            if q >= 0.01:
                pos[:, 2] = rim[:, 2] - depth * q - 0.01
            rings.append(pos)
            ring_q.append(np.full(m, q))
        centre = np.array([[0.0, pr.mouth_y - 0.04, rim[:, 2].max() - depth * 1.02]])
        pv = np.vstack(rings + [centre])
        pv[m:] = self._inside_skin(pv[m:], verts, POUCH_MARGIN)  # the inner edge stays at the slit
        rings = [pv[k * m : (k + 1) * m] for k in range(len(qs))]
        base = len(verts)
        faces = []
        prev = loop
        for k in range(len(qs)):
            cur = base + k * m + np.arange(m)
            nxt = np.roll(np.arange(m), -1)
            faces.append(np.column_stack([prev, prev[nxt], cur[nxt]]))
            faces.append(np.column_stack([prev, cur[nxt], cur]))
            prev = cur
        c = base + len(qs) * m
        faces.append(np.column_stack([prev, prev[np.roll(np.arange(m), -1)], np.full(m, c)]))
        pf = np.vstack(faces)
        nf_ring0 = 4 * m  # the lips roll in over the first two rings
        pparts = np.full(len(pf), P["mouth_interior"])
        pparts[:nf_ring0] = P["lips"]
        depth_v = np.concatenate(ring_q + [np.ones(1)])
        side_v = np.concatenate(
            [np.tile(np.where(side < 0, 1.0, np.where(side > 0, 0.0, 0.5)), len(qs)), [0.5]]
        )
        rim_of = np.concatenate([np.tile(loop, len(qs)), [loop[len(upper_ids) // 2]]])
        self.pouch_rings = rings
        self.pouch_side = side
        # orientation: the pouch faces must agree with the skin (checked at the end)
        return pv, pf, pparts, depth_v, side_v, rim_of

    def _inside_skin(self, pts, skin_verts=None, margin=0.03, rigid=False):
        """Push points (n, 3) back (−z) so they lie at least ``margin`` behind the skin;
        ``rigid`` moves the whole piece by the largest push (its shape stays intact)."""
        pts = np.asarray(pts, np.float64).copy()
        hits, _ = self.front_hit(pts[:, :2])
        limit = hits[:, 2] - margin
        if rigid:
            pts[:, 2] -= max(0.0, float((pts[:, 2] - limit).max()))
        else:
            pts[:, 2] = np.minimum(pts[:, 2], limit)
        return pts

    # --- ray helpers -----------------------------------------------------------------
    def surface_mesh(self):
        if not hasattr(self, "_skin_tm"):
            v, f = self.ref_skin
            self._skin_tm = trimesh.Trimesh(v, f, process=False)
        return self._skin_tm

    def front_hit(self, xy, from_z=3.0):
        """Skin points and normals under front-view points (n, 2)."""
        xy = np.atleast_2d(np.asarray(xy, np.float64))
        tm = self.surface_mesh()
        origins = np.column_stack([xy, np.full(len(xy), from_z)])
        dirs = np.tile([0.0, 0.0, -1.0], (len(xy), 1))
        loc, ray, tri = tm.ray.intersects_location(origins, dirs, multiple_hits=False)
        out = np.zeros((len(xy), 3))
        nrm = np.tile([0.0, 0.0, 1.0], (len(xy), 1))
        out[:, :2] = xy
        out[ray] = loc
        nrm[ray] = tm.face_normals[tri]
        missing = np.setdiff1d(np.arange(len(xy)), ray)
        if len(missing):
            out[missing, 2] = self.head.front_z(xy[missing, 0], xy[missing, 1])
        return out, nrm

    # --- eyes ------------------------------------------------------------------------
    def eye_frame(self, s: int):
        pr = self.pr
        (surf,), (n,) = self.front_hit([[pr.eye_x * s, pr.eye_y]])
        fwd = 0.3 * n + 0.7 * np.array([0.0, 0.0, 1.0])
        fwd[0] += 0.04 * s  # a touch outwards: friendlier, less cross-eyed
        fwd /= np.linalg.norm(fwd)
        right = np.cross([0.0, 1.0, 0.0], fwd)
        right /= np.linalg.norm(right)
        up = np.cross(fwd, right)
        r = pr.eye_radius
        scale = np.array([r, r * pr.eye_aspect, r * pr.eye_depth])
        rot = np.column_stack([right, up, fwd])
        centre = surf - fwd * scale[2] * (1 - pr.eye_protrude)
        return centre, rot, scale

    def to_model(self, frame, unit):
        centre, rot, scale = frame
        return centre + (np.asarray(unit) * scale) @ rot.T

    def to_unit(self, frame, pts):
        centre, rot, scale = frame
        return ((np.asarray(pts) - centre) @ rot) / scale

    def build_eye(self, s: int):
        pr = self.pr
        frame = self.eye_frame(s)
        tp, ti = np.radians(pr.pupil_deg), np.radians(pr.iris_deg)
        theta = np.concatenate(
            [
                np.linspace(0, tp, 4)[1:],
                np.linspace(tp, ti, 5)[1:],
                np.linspace(ti, np.pi, 16)[1:-1],
            ]
        )
        cols = 32
        phi = np.linspace(0, 2 * np.pi, cols, endpoint=False)
        t, p = np.meshgrid(theta, phi, indexing="ij")
        ring = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1)
        unit = np.vstack([[0, 0, 1], ring.reshape(-1, 3), [0, 0, -1]])
        faces, _ = geo.sphere_grid(len(theta), cols)
        verts = self.to_model(frame, unit)
        faces = geo.fix_winding(verts, faces, frame[0])
        th_v = np.concatenate([[0], t.ravel(), [np.pi]])
        th_f = th_v[faces].max(axis=1)
        fparts = np.where(
            th_f <= tp + 1e-9, P["pupil"], np.where(th_f <= ti + 1e-9, P["iris"], P["eye_white"])
        )
        self.pieces.append(
            geo.Piece(f"eye_{s}", verts, faces, fparts, {"static": np.ones(len(verts))})
        )
        # highlight: a small flat blob up and to the screen-left of the pupil, under the lid
        hdir = np.array([-0.36, 0.42, 0.0])
        hdir[2] = np.sqrt(1 - (hdir**2).sum())
        hrot = _frame_from_z(hdir)
        hl = geo.ellipsoid(
            hdir * 0.985,
            (0.15, 0.15, 0.045),
            6,
            12,
            rotation=hrot,
            part=P["highlight"],
            name="highlight",
        )
        hl.vertices = self.to_model(frame, hl.vertices)
        hl.faces = geo.fix_winding(hl.vertices, hl.faces, hl.vertices.mean(axis=0))
        hl.attrs["static"] = np.ones(len(hl.vertices))
        self.pieces.append(hl)
        return frame

    def lid_rows(self, phi, srow):
        """Unit-frame lid points for yaw ``phi`` and row ``srow`` (0 rim … 1 top), (…, 3)."""
        pr = self.pr
        p_rim = np.radians(pr.lid_open_deg) - 0.35 * phi**2
        p_top = np.radians(82.0)
        pitch = p_rim + (p_top - p_rim) * srow
        radius = 1.07 + LID_GROW * srow**LID_POW
        return np.stack(
            [
                radius * np.cos(pitch) * np.sin(phi),
                radius * np.sin(pitch),
                radius * np.cos(pitch) * np.cos(phi),
            ],
            axis=-1,
        )

    def build_lid(self, s: int, frame):
        pr = self.pr
        phis = np.radians(np.linspace(-LID_SPAN, LID_SPAN, 26))
        srows = np.concatenate([[0.0, 0.02, 0.05], np.linspace(0.09, 1.0, 10)])
        ph, sr = np.meshgrid(phis, srows)  # (rows, cols)
        outer = self.lid_rows(ph, sr)
        norm = np.linalg.norm(outer, axis=-1, keepdims=True)
        inner = outer * (norm - 0.035) / norm
        # a thicker rounded rim: pull the inner rim row in a little
        uv, uf = geo.closed_patch(outer, inner)
        verts = self.to_model(frame, uv)
        faces = geo.fix_winding(verts, uf, self.to_model(frame, [0, 0.2, 0])[0])
        srow_v = np.concatenate([sr.ravel(), sr.ravel()])
        phi_v = np.concatenate([ph.ravel(), ph.ravel()])
        s_face = srow_v[faces].mean(axis=1)
        phi_face = np.abs(phi_v[faces]).max(axis=1)
        # the lash band along the visible rim only (not the shell's buried side edges)
        fparts = np.where((s_face < 0.045) & (phi_face < np.radians(68)), P["lash"], P["skin"])
        piece = geo.Piece(f"lid_{s}", verts, faces, fparts, {"lid_s": srow_v, "lid_phi": phi_v})
        self.pieces.append(piece)
        # the rim's middle vertex (outer surface) is eye_top
        cols = len(phis)
        mid_col = cols // 2
        name = "R" if s < 0 else "L"
        self.anchor[f"eye_top_{name}"] = (len(self.pieces) - 1, mid_col)
        if pr.lashes:
            self._lashes(s, frame)
        return piece

    def _lashes(self, s, frame):
        """Three flicked lashes at the outer corner (screen-outward), lash-coloured tubes."""
        for k, phi_deg in enumerate((52, 66, 80)):
            phi = np.radians(phi_deg) * s
            base = self.lid_rows(np.array(phi), np.array(0.0))
            t = np.linspace(0, 1, 8)[:, None]
            outdir = np.array([s * 0.9, 0.5 + 0.15 * k, 0.2])
            path = base * 1.0 + t * 0.32 * outdir + t**2 * np.array([0, 0.25, 0])
            piece = geo.tube(
                self.to_model(frame, path),
                0.012 * (1 - 0.7 * t[:, 0]),
                0.008 * (1 - 0.7 * t[:, 0]),
                (0, 0, 1),
                6,
                P["lash"],
                "lash",
            )
            piece.attrs["lid_s"] = np.zeros(len(piece.vertices))
            piece.attrs["lid_phi"] = np.full(len(piece.vertices), phi)
            piece.attrs["lid_of"] = np.full(len(piece.vertices), s)
            self.lash_pieces = getattr(self, "lash_pieces", []) + [(len(self.pieces), s)]
            self.pieces.append(piece)

    def eye_outline(self, frame, s):
        """Points where the eyeball leaves the skin (unit frame angles → model), for the
        semantic eye_bottom/inner/outer and the lid's closing target."""
        out = {}
        for key, direc in (
            ("bottom", (0.0, -1.0)),
            ("inner", (-s * 1.0, 0.0)),
            ("outer", (s * 1.0, 0.0)),
        ):
            best = None
            for ang in np.radians(np.linspace(0, 88, 89)):
                dx, dy = direc
                unit = np.array([dx * np.sin(ang), dy * np.sin(ang), np.cos(ang)])
                pt = self.to_model(frame, unit[None])[0]
                (hit,), _ = self.front_hit([pt[:2]])
                if pt[2] < hit[2]:
                    break
                best = (pt, unit)
            out[key] = best
        return out

    # --- brows -----------------------------------------------------------------------
    def build_brow(self, s: int, frame):
        pr = self.pr
        top = self.to_model(frame, [[0, 1.0, 0.2]])[0][1]
        cx = pr.eye_x * s + 0.02 * s
        t = np.linspace(-1, 1, 30)  # −1 inner, +1 outer
        x = cx + s * t * pr.brow_length / 2
        y = top + pr.brow_gap + pr.brow_arch * (1 - t**2) - pr.brow_tilt * 0.5 * (-t) - 0.015 * t
        hits, nrm = self.front_hit(np.column_stack([x, y]))
        thick = pr.brow_thickness * (1.0 - 0.55 * ((t + 1) / 2) ** 1.5) * np.sqrt(1 - t**2 * 0.9)
        path = hits + nrm * 0.004
        piece = geo.tube(path, thick, 0.018 + 0.3 * thick, nrm, 10, P["brow"], f"brow_{s}")
        piece.attrs["brow_t"] = np.concatenate([np.repeat(t, 10), [t[0], t[-1]]])
        self.pieces.append(piece)
        name = "R" if s < 0 else "L"
        order = {"inner": 3, "mid": 15, "outer": 26}
        for k, i in order.items():
            self.joint_pos[f"brow_{name}_{k}"] = hits[i]
            self.anchor[f"brow_{k}_{name}"] = (len(self.pieces) - 1, i * 10 + 2)  # front-top
        return piece

    # --- ears, hair, extras ------------------------------------------------------------
    def build_ears(self):
        pr = self.pr
        for s in (-1, 1):
            if pr.ears == "human":
                (side,), _ = self._side_hit(s, 0.0)
                c = side + np.array([s * 0.05, -0.03, -0.04])
                rot = _rot_y(s * np.radians(20)) @ _rot_z(s * np.radians(-8))
                ear = geo.ellipsoid(
                    c,
                    (0.065, pr.ear_size * 0.62, pr.ear_size * 0.42),
                    12,
                    20,
                    rotation=rot,
                    part=P["skin"],
                    name="ear",
                )
                local = (ear.vertices - c) @ rot
                fc = ear.faces
                lc = local[fc].mean(axis=1)
                inner = (lc[:, 0] * s > 0.01) & (
                    (lc[:, 1] / (pr.ear_size * 0.5)) ** 2 + (lc[:, 2] / (pr.ear_size * 0.3)) ** 2
                    < 1
                )
                ear.face_parts = np.where(inner, P["ear_inner"], P["skin"])
                ear.attrs["static"] = np.ones(len(ear.vertices))
                self.pieces.append(ear)
            elif pr.ears in ("cat", "creature"):
                tall = pr.ear_size
                ang = np.radians(28 if pr.ears == "cat" else 62)
                base_dir = np.array([s * np.sin(ang), np.cos(ang), -0.05])
                base_dir /= np.linalg.norm(base_dir)
                # the head point along base_dir
                u = np.arctan2(base_dir[0], base_dir[2])
                v = np.arccos(base_dir[1])
                base = self.head.point(u, v) * 0.94
                t = np.linspace(0, 1, 14)
                tip = base_dir + (
                    np.array([s * 0.35, 0.2, 0.0])
                    if pr.ears == "creature"
                    else np.array([s * 0.05, 0.1, 0.0])
                )
                tip /= np.linalg.norm(tip)
                bend = np.array([0, 0, 0.05])
                path = (
                    base[None] + t[:, None] * tall * 1.4 * tip[None] + (t * (1 - t))[:, None] * bend
                )
                width = tall * 0.55 * (1 - t**1.3) + 0.012
                depth = tall * 0.18 * (1 - t) + 0.01
                ear = geo.tube(path, width, depth, (0, 0, 1), 18, P["skin"], "ear")
                # inner ear: the front faces away from the outline
                ring = np.repeat(np.arange(14), 18)
                angle = np.tile(np.linspace(0, 2 * np.pi, 18, endpoint=False), 14)
                ring = np.concatenate([ring, [0, 13]])
                angle = np.concatenate([angle, [0, 0]])
                fr = ring[ear.faces].mean(axis=1)
                fa = np.sin(angle[ear.faces]).mean(axis=1)
                ear.face_parts = np.where(
                    (fa > 0.55) & (fr > 1.5) & (fr < 11.5), P["ear_inner"], P["skin"]
                )
                ear.attrs["static"] = np.ones(len(ear.vertices))
                self.pieces.append(ear)

    def _side_hit(self, s, y):
        tm = self.surface_mesh()
        origins = np.array([[s * 3.0, y, -0.05]])
        dirs = np.array([[-s * 1.0, 0.0, 0.0]])
        loc, ray, tri = tm.ray.intersects_location(origins, dirs, multiple_hits=False)
        if len(loc) == 0:
            return np.array([[s * self.head.rx, y, 0.0]]), None
        return loc, tm.face_normals[tri]

    def build_hair(self):
        pr = self.pr
        if pr.hair == "none":
            return
        head = self.head
        nu, nv = pr.hair_cols, pr.hair_rows
        # denser at the front and around the hairline's height, where the edge is in view
        u = _density_grid(nu, -np.pi, np.pi, 0.0, 0.9, 2.0, endpoint=False)
        v = _density_grid(nv + 2, 0.0, np.pi, 0.3 * np.pi, 0.35, 1.5, endpoint=True)[1:-1]
        uu, vv = np.meshgrid(u, v)
        params = np.column_stack([uu.ravel(), vv.ravel()])

        def hairline(pp):
            # front_y at the front, dipping in front of the ears, low at the nape
            au = np.abs(pp[:, 0])
            front = pr.hair_front_y
            ss = geo.smoothstep
            if pr.hair == "bob":
                bangs = 0.045 * np.abs(np.sin(pp[:, 0] * 9)) ** 0.6 * (1 - ss(0.45, 0.7, au))
                line = front - bangs + 0.12 * ss(0.35, 0.7, au)
                line = line + (-0.62 - front - 0.12) * ss(0.7, 1.05, au)
                line = line + 0.04 * np.cos(pp[:, 0] * 7) * ss(1.1, 1.5, au)
            else:  # short
                line = front + 0.09 * ss(0.25, 0.7, au) - 0.015 * np.cos(pp[:, 0] * 14)
                line = line + (0.1 - front - 0.09) * ss(0.75, 1.35, au)
                line = line + (-0.42 - 0.1) * ss(1.45, 2.5, au)
            return line

        faces, _ = geo.sphere_grid(nv, nu)
        grid_params = np.vstack([[0.0, 1e-4], params, [0.0, np.pi - 1e-4]])
        locked = np.zeros(len(grid_params), bool)
        locked[[0, -1]] = True
        grid_params = geo.snap_to_contours(
            grid_params,
            faces,
            [lambda pp: head.point(pp[:, 0], pp[:, 1])[:, 1] - hairline(pp)],
            locked=locked,
        )
        params = grid_params[1:-1]
        base = head.point(params[:, 0], params[:, 1])
        d = head.direction(params[:, 0], params[:, 1])
        au = np.abs(params[:, 0])
        line = hairline(params)
        y = base[:, 1]
        thick = pr.hair_thickness * (0.55 + 0.45 * geo.smoothstep(-0.2, 0.8, y))
        if pr.hair == "bob":
            thick = thick + 0.06 * geo.smoothstep(0.3, -0.4, y) * (au > 1.0)
        for k in range(pr.hair_tufts):
            ang = (k - (pr.hair_tufts - 1) / 2) * 0.35
            cdir = np.array([np.sin(ang) * 0.45, 0.88, 0.35 + 0.1 * np.cos(ang * 3)])
            cdir /= np.linalg.norm(cdir)
            thick = thick + 0.13 * np.exp(-((1 - d @ cdir) / 0.012)) ** 1.0
        # The shell's height over the skin is one continuous function of the signed distance
        # to the hairline: rising from just above the skin (HAIR_EDGE) on the line to the full
        # thickness inside, falling steadily below the skin outside, then deep into the head
        # (hidden, and never in view through an open mouth). The hairline in view is where the
        # shell crosses the skin, so between two vertices it lands where this height crosses
        # zero: on the contour. (A jump from the full thickness to deep inside made that
        # crossing land at a different place in every triangle: a jagged edge with notches.)
        s = y - line
        rise = geo.smoothstep(0.0, 0.06, s)
        height = np.where(s >= 0, HAIR_EDGE + (thick - HAIR_EDGE) * rise, HAIR_EDGE + HAIR_FALL * s)
        deep = -0.55 * np.linalg.norm(base, axis=1)
        height = np.maximum(height, deep)
        verts = base + d * height[:, None]
        verts = np.vstack(
            [
                head.point(0.0, 0.0) + [0, pr.hair_thickness, 0],
                verts,
                head.point(0.0, np.pi) * 0.45,
            ]
        )
        faces = geo.fix_winding(verts, faces, (0, 0, 0))
        piece = geo.Piece("hair", verts, faces, P["hair"], {"static": np.ones(len(verts))})
        self.pieces.append(piece)
        if pr.pigtails:
            for s in (-1, 1):
                c = np.array([s * (head.rx + 0.12), 0.12, -0.3])
                rot = _rot_z(s * np.radians(-35))
                tail = geo.ellipsoid(
                    c, (0.16, 0.3, 0.16), 14, 20, rotation=rot, part=P["hair"], name="pigtail"
                )
                tail.attrs["static"] = np.ones(len(tail.vertices))
                self.pieces.append(tail)
                tie = geo.ellipsoid(
                    c + rot @ np.array([0, 0.28, 0]) - [s * 0.04, 0, 0],
                    (0.07, 0.05, 0.07),
                    8,
                    12,
                    rotation=rot,
                    part=P["cheek_blush"],
                    name="tie",
                )
                tie.attrs["static"] = np.ones(len(tie.vertices))
                self.pieces.append(tie)

    def build_mouth_parts(self):
        pr = self.pr
        rings = self.pouch_rings
        side = self.pouch_side
        if pr.teeth:
            # a curved band just behind the upper lip, its bottom edge at the lip line: hidden
            # while the lips are closed, in view as soon as the lower lip drops
            up = side > 0
            r1 = rings[0][up]
            order = np.argsort(r1[:, 0])
            r1 = r1[order]
            x = np.linspace(r1[0, 0] * 0.78, r1[-1, 0] * 0.78, 24)
            z = np.interp(x, r1[:, 0], r1[:, 2]) - 0.045
            y = np.interp(x, r1[:, 0], r1[:, 1])
            h = 0.03 * np.sqrt(1 - (np.linspace(-1, 1, 24) ** 2) * 0.7)
            path = np.column_stack([x, y + h - 0.004, z])
            teeth = geo.tube(path, 0.016, h, (0, 1, 0), 8, P["teeth"], "teeth")
            teeth.vertices = self._inside_skin(teeth.vertices, margin=0.03, rigid=True)
            teeth.attrs["static"] = np.ones(len(teeth.vertices))
            self.pieces.append(teeth)
            if pr.fangs:
                for sx in (-1, 1):
                    px = sx * r1[-1, 0] * 0.45
                    py = np.interp(px, r1[:, 0], r1[:, 1])
                    pz = np.interp(px, r1[:, 0], r1[:, 2]) - 0.05
                    t = np.linspace(0, 1, 6)
                    path = np.column_stack([np.full(6, px), py + 0.02 - 0.05 * t, np.full(6, pz)])
                    fang = geo.tube(
                        path,
                        0.018 * (1 - t) + 0.002,
                        0.01 * (1 - t) + 0.002,
                        (0, 0, 1),
                        8,
                        P["teeth"],
                        "fang",
                    )
                    fang.vertices = self._inside_skin(fang.vertices, margin=0.03, rigid=True)
                    fang.attrs["static"] = np.ones(len(fang.vertices))
                    self.pieces.append(fang)
        # tongue: resting on the floor of the pouch
        lo = rings[4][side < 0]
        cz = lo[:, 2].mean() + 0.03
        cy = rings[0][:, 1].mean() - 0.075
        width = (lo[:, 0].max() - lo[:, 0].min()) * 0.42
        tongue = geo.ellipsoid(
            (0, cy, cz),
            (width, 0.04, pr.mouth_depth * 0.38),
            10,
            20,
            part=P["tongue"],
            name="tongue",
        )
        tongue.vertices = self._inside_skin(tongue.vertices, margin=0.045, rigid=True)
        tongue.attrs["tongue"] = np.ones(len(tongue.vertices))
        self.pieces.append(tongue)

    def build_whiskers(self):
        pr = self.pr
        if not pr.whiskers:
            return
        for s in (-1, 1):
            for dy, ang in ((0.03, 10), (-0.02, 0), (-0.07, -12)):
                sx = pr.muzzle_size[0]
                (root,), (n,) = self.front_hit([[s * sx * 0.75, pr.mouth_y + 0.12 + dy]])
                t = np.linspace(0, 1, 10)
                a = np.radians(ang)
                dirv = np.array([s * np.cos(a), np.sin(a), 0.15])
                path = root[None] - n[None] * 0.01 + t[:, None] * 0.42 * dirv[None]
                path[:, 1] -= 0.05 * t**2
                w = geo.tube(
                    path,
                    0.006 * (1 - 0.7 * t) + 0.002,
                    0.006 * (1 - 0.7 * t) + 0.002,
                    (0, 0, 1),
                    6,
                    P["whisker"],
                    "whisker",
                )
                w.attrs["follow"] = np.full(len(w.vertices), 1.0)
                w.attrs["root"] = np.tile(root, (len(w.vertices), 1))
                self.pieces.append(w)

    def build_horns(self):
        pr = self.pr
        if not pr.horns:
            return
        for s in (-1, 1):
            dirv = np.array([s * 0.42, 0.9, 0.1])
            dirv /= np.linalg.norm(dirv)
            u, v = np.arctan2(dirv[0], dirv[2]), np.arccos(dirv[1])
            base = self.head.point(u, v) * 0.96
            t = np.linspace(0, 1, 12)
            path = base[None] + t[:, None] * 0.3 * (dirv + np.array([s * 0.3, 0.0, 0.0]))[None]
            path[:, 0] += s * 0.06 * t**2
            horn = geo.tube(
                path,
                0.08 * (1 - t**1.2) + 0.01,
                0.08 * (1 - t**1.2) + 0.01,
                (0, 0, 1),
                14,
                P["hair"],
                "horn",
            )
            horn.attrs["static"] = np.ones(len(horn.vertices))
            self.pieces.append(horn)


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _frame_from_z(z):
    z = np.asarray(z, np.float64) / np.linalg.norm(z)
    x = np.cross([0, 1, 0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


# ----------------------------------------------------------------------------------------
# assembly: reference surface, joints, weights, semantic points


def _closest(mesh: trimesh.Trimesh, pts) -> np.ndarray:
    return np.asarray(trimesh.proximity.closest_point(mesh, np.atleast_2d(pts))[0])


def generate(pr: FaceParams) -> FaceModel:
    """Build one character from its parameters (deterministic)."""
    b = _Builder(pr)
    b.build_skin()
    frames = {}
    for s in (-1, 1):
        frames[s] = b.build_eye(s)
        b.build_lid(s, frames[s])
        b.build_brow(s, frames[s])
    b.build_ears()
    b.build_hair()
    b.build_mouth_parts()
    b.build_whiskers()
    b.build_horns()

    # --- the reference surface: the closed skin with a dome over each eye -----------------
    ref_v, ref_f = b.ref_skin
    ref_v = ref_v.copy()
    lid_targets = {}
    for s, frame in frames.items():
        outline = b.eye_outline(frame, s)
        j0 = b.lid_rows(np.array(0.0), np.array(0.0))
        bottom_unit = outline["bottom"][1] if outline["bottom"] else np.array([0, -0.85, 0.5])
        y_close = bottom_unit[1] - 0.06
        cz = j0[2] + LID_FORWARD
        yc = (j0[1] ** 2 + j0[2] ** 2 - y_close**2 - cz**2) / (2 * (j0[1] - y_close))
        rd = np.sqrt(j0[0] ** 2 + (j0[1] - yc) ** 2 + j0[2] ** 2)
        q = b.to_unit(frame, ref_v)
        rr = np.sqrt(q[:, 0] ** 2 + ((q[:, 1] - 0.0) / 1.0) ** 2)
        mask = 1.0 - geo.smoothstep(1.05, 1.45, rr)
        inside = rd**2 - q[:, 0] ** 2 - (q[:, 1] - yc) ** 2
        dome_z = np.sqrt(np.clip(inside, 0, None))
        # over the eye the lid joints ride the dome: in front of the eyeball below the rim (so
        # a closing lid stays in front of it) and tucked under the skin above it (so a raised
        # lid slides under the brow instead of onto it)
        target = np.maximum(dome_z, q[:, 2] - 0.3)
        above = geo.smoothstep(j0[1], j0[1] + 0.3, q[:, 1])
        target = target - above * np.maximum(0.0, target - (q[:, 2] - 0.12))
        push = np.where((inside > 0) & (q[:, 2] > -0.5), target - q[:, 2], 0)
        q[:, 2] += push * mask
        moved = np.abs(push * mask) > 0
        ref_v[moved] = b.to_model(frame, q[moved])
        lid_targets[s] = (outline, y_close)
    ref = trimesh.Trimesh(ref_v, ref_f, process=False)

    # --- joints -------------------------------------------------------------------------
    jp = dict(b.joint_pos)
    hw = pr.mouth_width / 2
    skin = b.pieces[b.skin_index]
    for s, frame in frames.items():
        name = "R" if s < 0 else "L"
        rim = b.to_model(frame, b.lid_rows(np.radians([-LID_PHI, 0.0, LID_PHI]), np.zeros(3)))
        keys = ["outer", "mid", "inner"] if s < 0 else ["inner", "mid", "outer"]
        for k, p in zip(keys, rim, strict=True):
            jp[f"lid_{name}_{k}"] = p
    ns = pr.nose_size
    nose_pts, _ = b.front_hit(
        [
            [-0.5 * ns, pr.nose_y - 0.3 * ns],
            [0, pr.nose_y - 0.05 * ns],
            [0.5 * ns, pr.nose_y - 0.3 * ns],
        ]
    )
    jp["nostril_R"], jp["nose_tip"], jp["nostril_L"] = nose_pts
    cx_o, cx_i = pr.eye_x + 0.17, max(pr.eye_x - 0.06, 0.16)
    cheeks, _ = b.front_hit(
        [
            [-cx_o, pr.cheek_y],
            [-cx_i, pr.cheek_y - 0.06],
            [cx_i, pr.cheek_y - 0.06],
            [cx_o, pr.cheek_y],
        ]
    )
    jp["cheek_R_outer"], jp["cheek_R_inner"], jp["cheek_L_inner"], jp["cheek_L_outer"] = cheeks
    jp["mouth_corner_R"] = skin.vertices[b.upper_seam[0]]
    jp["mouth_corner_L"] = skin.vertices[b.upper_seam[-1]]
    xs = np.array([-0.5 * hw, 0.0, 0.5 * hw])
    up, _ = b.front_hit(np.column_stack([xs, b._lip_line(xs) + 0.45 * pr.lip_upper]))
    lo, _ = b.front_hit(np.column_stack([xs, b._lip_line(xs) - 0.45 * pr.lip_lower]))
    jp["lip_upper_R"], jp["lip_upper_mid"], jp["lip_upper_L"] = up
    jp["lip_lower_R"], jp["lip_lower_mid"], jp["lip_lower_L"] = lo
    (chin,), _ = b.front_hit([[0.0, -0.86]])
    jp["chin"] = chin
    joints = _closest(ref, np.array([jp[n] for n in L.JOINTS]))
    J = {n: i for i, n in enumerate(L.JOINTS)}

    # --- default d per region ------------------------------------------------------------
    d = {}
    for s in (-1, 1):
        name = "R" if s < 0 else "L"
        ids = [J[n] for n in L.REGION_JOINTS[f"lid_{name}"]]
        y_close_model = b.to_model(frames[s], [[0, lid_targets[s][1], 0.6]])[0][1]
        d[f"lid_{name}"] = max(float(joints[ids, 1].min() - y_close_model), 0.05)
        d[f"brow_{name}"] = 0.55 * pr.eye_radius + 0.02
        d[f"cheek_{name}"] = 0.09
    d["nose"] = 0.07
    d["mouth_upper"] = 0.08 + 0.12 * hw
    d["mouth_lower"] = 0.19 + 0.15 * hw
    d["jaw"] = 0.2
    default_d = np.array([d[r] for r in L.REGIONS])

    # --- skin weights ---------------------------------------------------------------------
    verts, faces, fparts, owner, offsets = geo.merge_pieces(b.pieces)
    dense = np.zeros((len(verts), len(L.JOINTS)))
    groups = []
    for r in ("brow_R", "brow_L", "nose", "cheek_R", "cheek_L", "jaw"):
        ids = tuple(J[n] for n in L.REGION_JOINTS[r])
        core, radius, spread = {
            "brow": (0.05, 0.26, 0.09),
            "nose": (0.045, 0.2, 0.06),
            "cheek": (0.07, 0.3, 0.12),
            "jaw": (0.14, 0.6, 0.3),
        }[r.split("_")[0]]
        groups.append(Group(r, ids, (ids,), core, radius, spread))
    up_ids = tuple(J[n] for n in L.REGION_JOINTS["mouth_upper"])
    lo_ids = tuple(J[n] for n in L.REGION_JOINTS["mouth_lower"])
    groups.append(
        Group(
            "mouth",
            up_ids + lo_ids,
            (up_ids, (up_ids[0], *lo_ids, up_ids[-1])),
            0.035,
            0.27 + 0.1 * hw,
            0.07,
        )
    )
    sk = b.skin_index
    srows = np.nonzero(owner == sk)[0]
    sv = verts[srows]
    low = skin.attrs["lower"]
    allow = np.ones((len(srows), len(L.JOINTS)))
    for n in L.REGION_JOINTS["mouth_upper"][1:-1] + L.REGION_JOINTS["nose"]:
        allow[:, J[n]] = 1 - low
    for n in L.REGION_JOINTS["mouth_lower"] + ("chin",):
        allow[:, J[n]] = low
    for s in (-1, 1):
        name = "R" if s < 0 else "L"
        eye_c = frames[s][0]
        above = geo.smoothstep(eye_c[1], eye_c[1] + 0.1, sv[:, 1])
        for n in L.REGION_JOINTS[f"brow_{name}"]:
            allow[:, J[n]] = above
        for n in L.REGION_JOINTS[f"lid_{name}"]:
            allow[:, J[n]] = 0.0
    grid = skin.attrs["rim"] < 0
    w_skin = np.zeros((len(srows), len(L.JOINTS)))
    w_skin[grid] = group_weights(sv[grid], joints, groups, allow[grid])
    # the pouch follows its rim, fading towards the back
    pouch = ~grid
    rim_rows = skin.attrs["rim"][pouch]
    fade = (1 - skin.attrs["depth"][pouch]) ** 1.3
    w_skin[pouch] = w_skin[rim_rows] * fade[:, None]
    dense[srows] = w_skin
    lip_bottom_row = b.anchor["lip_inner_bottom"][1]
    for i, pc in enumerate(b.pieces):
        rows = np.nonzero(owner == i)[0]
        if i == sk or "static" in pc.attrs:
            continue
        if pc.name.startswith("lid_") or pc.name == "lash":
            s = -1 if (pc.name == "lid_-1" or pc.attrs.get("lid_of", [1])[0] < 0) else 1
            name = "R" if s < 0 else "L"
            ids = [J[n] for n in L.REGION_JOINTS[f"lid_{name}"]]
            phis = np.radians([-LID_PHI, 0.0, LID_PHI])
            g = np.exp(-((pc.attrs["lid_phi"][:, None] - phis[None]) ** 2) / (2 * 0.55**2))
            g /= g.sum(axis=1, keepdims=True)
            w = (1 - np.clip(pc.attrs["lid_s"], 0, 1)) ** LID_WPOW
            dense[np.ix_(rows, ids)] = g * w[:, None]
        elif pc.name.startswith("brow_"):
            s = -1 if pc.name == "brow_-1" else 1
            name = "R" if s < 0 else "L"
            ids = [J[f"brow_{name}_{k}"] for k in ("inner", "mid", "outer")]
            tj = np.array([-1 + 2 * 3 / 29, -1 + 2 * 15 / 29, -1 + 2 * 26 / 29])
            g = np.exp(-((pc.attrs["brow_t"][:, None] - tj[None]) ** 2) / (2 * 0.42**2))
            dense[np.ix_(rows, ids)] = g / g.sum(axis=1, keepdims=True)
        elif pc.name == "tongue":
            dense[rows] = dense[srows[lip_bottom_row]] * 0.75
        elif pc.name == "whisker":
            near = np.argmin(np.linalg.norm(sv[grid] - pc.attrs["root"][0], axis=1))
            dense[rows] = w_skin[np.nonzero(grid)[0][near]]
    skin_w = top_influences(dense)

    # --- shading normals: smooth across part seams, the skin's from its big form -------------
    normals = np.array(trimesh.Trimesh(verts, faces, process=False).vertex_normals, np.float64)
    keep = b.shade_keep[:, None]
    mixed = keep * normals[srows] + (1 - keep) * b.shade_proxy
    normals[srows] = mixed / np.linalg.norm(mixed, axis=1, keepdims=True).clip(1e-12)

    # --- split parts, semantic anchors -------------------------------------------------------
    out_v, out_f, vparts, source = geo.split_by_part(verts, faces, fparts)
    first = np.full(len(verts), -1)
    first[source[::-1]] = np.arange(len(source))[::-1]

    def skin_vertex_near(p):
        cand = srows[grid]
        return int(cand[np.argmin(np.linalg.norm(verts[cand] - p, axis=1))])

    sem = {}
    for name, (pi, local) in b.anchor.items():
        sem[name] = offsets[pi] + local
    for s, frame in frames.items():
        name = "R" if s < 0 else "L"
        outline = lid_targets[s][0]
        for key in ("bottom", "inner", "outer"):
            pt = outline[key][0] if outline[key] else frame[0]
            sem[f"eye_{key}_{name}"] = skin_vertex_near(pt)
    sem["nose_tip"] = skin_vertex_near(joints[J["nose_tip"]])
    (nb,), _ = b.front_hit([[0.0, pr.nose_y - 0.62 * ns]])
    sem["nose_base"] = skin_vertex_near(nb)
    (lt,), _ = b.front_hit([[0.0, b._lip_line(0.0) + pr.lip_upper * 0.95]])
    (lb,), _ = b.front_hit([[0.0, b._lip_line(0.0) - pr.lip_lower * 0.95]])
    sem["lip_top"] = skin_vertex_near(lt)
    sem["lip_bottom"] = skin_vertex_near(lb)
    sem["chin"] = skin_vertex_near(chin)
    from engine.character import SEMANTIC_POINTS

    semantic = np.array([first[sem[n]] for n in SEMANTIC_POINTS], np.int64)
    # the lips' edges between the corners: the slit's upper row and its lower-lip copies
    off = offsets[sk]
    lip_seam = np.column_stack(
        [first[off + b.upper_seam[1:-1]], first[off + b.lower_seam[1:-1]]]
    ).astype(np.int64)
    return FaceModel(
        vertices=out_v,
        faces=out_f,
        normals=normals[source].astype(np.float32),
        lip_seam=lip_seam,
        parts=vparts.astype(np.int32),
        skin_indices=skin_w.indices[source],
        skin_weights=skin_w.weights[source],
        ref_vertices=ref_v,
        ref_faces=np.asarray(ref_f, np.int64),
        joints=joints,
        default_d=default_d,
        semantic=semantic,
    )
