"""Shipped characters: layout, parts, closed geometry, semantic points, expressions."""

import numpy as np
import pytest
import trimesh

import content
from content import layout as L
from content.authoring import sketch_pose, stroke_through
from engine.character import PARTS, SEMANTIC_POINTS
from engine.rig import same_layout
from engine.solve import solve


def test_four_characters_ship(characters):
    assert len(characters) >= 4
    assert {"boy", "girl", "cat", "blu"} <= set(characters)


def test_identical_layout_and_complete_data(characters):
    ref = characters["boy"].rig
    for cid, c in characters.items():
        same_layout(ref, c.rig)
        assert c.rig.layout == L.LAYOUT_ID
        assert c.rig.layout_signature() == L.SIGNATURE
        assert [j.name for j in c.rig.joints] == list(L.JOINTS), cid
        assert c.rig.skin is not None and len(c.rig.skin.indices) == len(c.mesh.vertices)
        assert c.parts.shape == (len(c.mesh.vertices),)
        assert c.parts.min() >= 0 and c.parts.max() < len(PARTS)
        for part in ("skin", "lips", "eye_white", "iris", "pupil", "brow", "mouth_interior"):
            assert part in c.palette, (cid, part)
            assert (c.parts == PARTS.index(part)).any(), (cid, part)
        for pid in np.unique(c.parts):
            rgb = c.palette[PARTS[pid]]  # every part in use has its colour
            assert len(rgb) == 3 and all(0 <= x <= 1 for x in rgb)
        assert c.semantic.names == SEMANTIC_POINTS
        assert 8000 <= len(c.mesh.faces) <= 30000, (cid, len(c.mesh.faces))
        for r in c.rig.regions:
            assert r.default_d > 0
            assert r.canvas.x0 >= 0 and r.canvas.x1 <= 1 and r.canvas.y1 <= 1


def test_joints_in_screen_order_and_on_the_surface(characters):
    for cid, c in characters.items():
        for r in c.rig.regions:
            x = c.rig.region_neutral(r.name)[:, 0]
            assert np.all(np.diff(x) > 0), (cid, r.name, x)
        # R side on negative x
        idx = c.rig.joint_index
        assert c.rig.neutral[idx["mouth_corner_R"], 0] < 0 < c.rig.neutral[idx["mouth_corner_L"], 0]
        _, dist, _ = trimesh.proximity.closest_point(c.rig.surface, c.rig.neutral)
        assert dist.max() < 1e-6
        # the neutral pose solves to the neutral joints (the Z stage keeps them in place)
        from engine.pose import Pose
        from engine.solve import neutral_curve

        pose = Pose({r.name: neutral_curve(c.rig, r.name) for r in c.rig.regions})
        np.testing.assert_allclose(solve(c.rig, pose), c.rig.neutral, atol=2e-3)


def test_parts_have_their_own_vertices_and_geometry_is_closed(characters):
    for cid, c in characters.items():
        f = c.mesh.faces
        assert np.all(c.parts[f] == c.parts[f[:, :1]]), cid  # no face mixes parts
        merged = trimesh.Trimesh(c.mesh.vertices, f, process=True)
        merged.merge_vertices()
        assert merged.is_watertight, cid
        assert merged.is_winding_consistent, cid
        assert np.isfinite(c.mesh.vertices).all()


def test_semantic_points_sit_on_the_right_features(characters):
    for cid, c in characters.items():
        s = c.semantic_points()
        for side, sign in (("R", -1), ("L", 1)):
            assert np.sign(s[f"eye_top_{side}"][0]) == sign, cid
            assert s[f"eye_top_{side}"][1] > s[f"eye_bottom_{side}"][1], cid
            assert s[f"brow_mid_{side}"][1] > s[f"eye_top_{side}"][1], cid
            assert abs(s[f"eye_inner_{side}"][0]) < abs(s[f"eye_outer_{side}"][0]), cid
        assert s["nose_tip"][1] > s["lip_top"][1] > s["lip_bottom"][1] > s["chin"][1], cid
        assert s["mouth_corner_R"][0] < 0 < s["mouth_corner_L"][0]
        assert np.linalg.norm(s["lip_inner_top"] - s["lip_inner_bottom"]) < 0.002


def _stroke(c, region, pts):
    return sketch_pose(c.rig, {region: stroke_through(pts)})


def test_lower_lip_stroke_opens_the_mouth_without_lifting_the_upper_lip(characters):
    for cid, c in characters.items():
        s0 = c.semantic_points()
        j = solve(c.rig, _stroke(c, "mouth_lower", [(0.2, 0.7), (0.5, 1.0), (0.8, 0.7)]))
        s1 = c.semantic_points(j)
        gap0 = np.linalg.norm(s0["lip_inner_top"] - s0["lip_inner_bottom"])
        gap1 = np.linalg.norm(s1["lip_inner_top"] - s1["lip_inner_bottom"])
        assert gap1 > gap0 + 0.08, (cid, gap0, gap1)
        # the upper lip's middle stays (the shared corners follow the U's bend, engine/mouth.py)
        assert abs(s1["lip_inner_top"][1] - s0["lip_inner_top"][1]) < 1e-3, cid
        assert abs(s1["lip_top"][1] - s0["lip_top"][1]) < 1e-3, cid
        # the opening shows the mouth interior: a front ray through the gap hits it
        pv = c.posed_vertices(j)
        mesh = trimesh.Trimesh(pv, c.mesh.faces, process=False)
        mid = (s1["lip_inner_top"] + s1["lip_inner_bottom"]) / 2
        tri = mesh.ray.intersects_first([mid + [0, 0, 2.0]], [[0, 0, -1.0]])[0]
        part = PARTS[c.parts[c.mesh.faces[tri, 0]]]
        assert part in ("mouth_interior", "tongue", "teeth"), (cid, part)


def test_closing_a_lid_closes_the_eye_and_leaves_the_brow(characters):
    for cid, c in characters.items():
        s0 = c.semantic_points()
        pose = sketch_pose(
            c.rig,
            {r: stroke_through([(0.3, 1.0), (0.5, 1.0), (0.7, 1.0)]) for r in ("lid_R", "lid_L")},
        )
        s1 = c.semantic_points(solve(c.rig, pose))
        for side in "RL":
            open_ = np.linalg.norm(s0[f"eye_top_{side}"] - s0[f"eye_bottom_{side}"])
            shut = np.linalg.norm(s1[f"eye_top_{side}"] - s1[f"eye_bottom_{side}"])
            assert shut < 0.5 * open_, (cid, side, open_, shut)
            for k in ("inner", "mid", "outer"):
                np.testing.assert_allclose(s1[f"brow_{k}_{side}"], s0[f"brow_{k}_{side}"])
        # the lids cover the eyeballs: from the front almost none of them stays in view
        assert _visible_eye(c, solve(c.rig, pose)) < 0.06 * _visible_eye(c, c.rig.neutral), cid


def _visible_eye(c, joints):
    pv = c.posed_vertices(joints)
    mesh = trimesh.Trimesh(pv, c.mesh.faces, process=False)
    eye_parts = [PARTS.index(p) for p in ("eye_white", "iris", "pupil", "highlight")]
    ids = np.nonzero(np.isin(c.parts, eye_parts))[0]
    eye = np.array([0.0, 0.0, 6.0])
    dirs = pv[ids] - eye
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    first = mesh.ray.intersects_first(np.tile(eye, (len(ids), 1)), dirs)
    hit = first >= 0
    return int(np.isin(c.parts[mesh.faces[first[hit], 0]], eye_parts).sum())


@pytest.mark.parametrize(
    "region", ["brow_R", "lid_L", "nose", "cheek_R", "mouth_upper", "mouth_lower", "jaw"]
)
def test_whole_canvas_strokes_stay_unbroken(characters, region):
    """Strokes along the canvas edges (the extremes a child can draw) deform strongly but do
    not tear the face: no skin triangle near the face turns over, the lips never cross."""
    for cid, c in characters.items():
        mesh = c.mesh
        front = _visible_skin(c)
        n0 = mesh.face_normals[front]
        for ys in ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 1.0)):
            pts = [(0.0, ys[0]), (0.5, ys[1]), (1.0, ys[2])]
            j = solve(c.rig, _stroke(c, region, pts))
            assert np.isfinite(j).all()
            pv = c.posed_vertices(j)
            tri = pv[mesh.faces[front]]
            n1 = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            flipped = (np.einsum("ij,ij->i", n0, n1) < 0).mean()
            assert flipped < 0.03, (cid, region, ys, flipped)
            s = c.semantic_points(j)
            # pushing one lip into the other presses them together (they may overlap by at
            # most the stroke's reach), they never tear apart
            reach = c.rig.region(region).default_d + 0.03
            assert s["lip_inner_top"][1] >= s["lip_inner_bottom"][1] - reach, (cid, region, ys)
            moved = np.abs(j - c.rig.neutral).max()
            # strong, not timid; a lower lip drawn along the top of its canvas only presses
            # the lips together (engine/mouth.py PRESS: it lifts the upper lip a little)
            pressing = region == "mouth_lower" and ys == (0.0, 0.0, 0.0)
            assert moved > (0.02 if pressing else 0.05), (cid, region, ys, moved)


_VISIBLE = {}


def _visible_skin(c):
    """Skin and lip triangles seen from the front camera at neutral (ray test per centroid)."""
    if c.id not in _VISIBLE:
        mesh = c.mesh
        cand = np.nonzero(
            (mesh.face_normals[:, 2] > 0.2)
            & np.isin(c.parts[mesh.faces[:, 0]], [PARTS.index("skin"), PARTS.index("lips")])
        )[0]
        origins = mesh.triangles_center[cand] + [0, 0, 3.0]
        first = mesh.ray.intersects_first(origins, np.tile([0, 0, -1.0], (len(cand), 1)))
        keep = np.zeros(len(mesh.faces), bool)
        keep[cand[first == cand]] = True
        _VISIBLE[c.id] = keep
    return _VISIBLE[c.id]


def test_cheeks_puff_and_nose_pulls_with_billboard_strokes(characters):
    from engine.camera import orbit
    from engine.sketch import billboard_curve, billboard_for_region

    for cid, c in characters.items():
        for region in ("cheek_R", "nose"):
            # a side camera: the billboard faces ±x, strokes drawn on it move along z
            cam = orbit((0, 0, 0), 6, -90 if region == "cheek_R" else 90, 0)
            board = billboard_for_region(c.rig, region, cam)
            centre = (board.c0 + board.c1) / 2
            pts = centre + np.array([[0, -0.05, 0.0], [0, 0, 0.0], [0, 0.05, 0.0]])
            base = billboard_curve(c.rig, region, pts, board, sketch_pose(c.rig, {}))
            pose = sketch_pose(c.rig, {}).with_curve(region, base)
            pulled = billboard_curve(c.rig, region, pts + [0, 0, 0.12], board, pose)
            j = solve(c.rig, pose.with_curve(region, pulled))
            ids = c.rig.region_joints[region]
            assert (j[ids, 2] - solve(c.rig, pose)[ids, 2]).min() > 0.05, (cid, region)
            pv = c.posed_vertices(j)
            bulge = (pv - c.mesh.vertices)[:, 2].max()
            assert bulge > 0.04, (cid, region)


def test_presets_solve_everywhere_in_the_right_direction(characters):
    for name in content.PRESETS:
        assert content.preset_path(name).exists()
    for cid, c in characters.items():
        idx = c.rig.joint_index
        n = c.rig.neutral
        sol = {p: solve(c.rig, content.load_preset(p)) for p in content.PRESETS}
        for p, j in sol.items():
            assert np.isfinite(j).all(), (cid, p)
        np.testing.assert_allclose(sol["neutral"], n)
        brows = [idx[j] for r in ("brow_R", "brow_L") for j in L.REGION_JOINTS[r]]
        # surprise: AU1+2 every brow joint up, AU26 jaw down, AU5 lids up
        assert np.all(sol["surprise"][brows, 1] > n[brows, 1] + 0.02), cid
        assert sol["surprise"][idx["chin"], 1] < n[idx["chin"], 1] - 0.02
        lids = [idx["lid_R_mid"], idx["lid_L_mid"]]
        assert np.all(sol["surprise"][lids, 1] > n[lids, 1])
        # joy: AU12 corners up and out
        cr, cl = idx["mouth_corner_R"], idx["mouth_corner_L"]
        j = sol["joy"]
        assert j[cr, 1] > n[cr, 1] + 0.02 and j[cl, 1] > n[cl, 1] + 0.02, cid
        assert j[cr, 0] < n[cr, 0] and j[cl, 0] > n[cl, 0], cid
        # sadness: AU15 corners down, AU1 inner brows up
        j = sol["sadness"]
        assert j[cr, 1] < n[cr, 1] - 0.02 and j[cl, 1] < n[cl, 1] - 0.02, cid
        for b in ("brow_R_inner", "brow_L_inner"):
            assert j[idx[b], 1] > n[idx[b], 1]
        # anger: AU4 inner brows down
        for b in ("brow_R_inner", "brow_L_inner"):
            assert sol["anger"][idx[b], 1] < n[idx[b], 1] - 0.02
        # disgust: AU9 nose up, AU10 upper lip up
        assert sol["disgust"][idx["nose_tip"], 1] > n[idx["nose_tip"], 1]
        assert sol["disgust"][idx["lip_upper_mid"], 1] > n[idx["lip_upper_mid"], 1]
        # fear: AU5 lids up, AU26 jaw drop
        assert np.all(sol["fear"][lids, 1] > n[lids, 1])
        assert sol["fear"][idx["chin"], 1] < n[idx["chin"], 1]


def _key_light_along(c, normals, axis: int, lo, hi, across, skip=(0.0, 0.0)):
    """How much n·l (the toon bands' input) goes back and forth along lines of the front skin:
    per line, total variation minus the net change (0 = monotone: each band edge is crossed
    once). Lines run along ``axis`` (0 = x, rows; 1 = y, columns) inside [lo, hi]; lines at
    ``skip`` (lo, hi) are left out."""
    from engine.render.renderer import KEY_LIGHT

    v = np.asarray(c.mesh.vertices)
    light = np.asarray(KEY_LIGHT) / np.linalg.norm(KEY_LIGHT)
    nl = np.asarray(normals) @ light
    skin = (c.parts == PARTS.index("skin")) & (v[:, 2] > 0.2)
    other = 1 - axis
    worst = 0.0
    for at in np.arange(across[0], across[1], 0.01):
        if skip[0] <= at <= skip[1]:
            continue
        m = skin & (np.abs(v[:, other] - at) < 0.004) & (v[:, axis] > lo) & (v[:, axis] < hi)
        if m.sum() < 4:
            continue
        bins = np.floor(v[m, axis] / 0.03)  # averaged in 0.03 steps: two rows of the grid
        s = np.array([nl[m][bins == b].mean() for b in np.unique(bins)])
        if len(s) < 3:
            continue
        worst = max(worst, float(np.abs(np.diff(s)).sum() - abs(s[-1] - s[0])))
    return worst


def test_toon_bands_follow_the_big_form_on_cheeks_and_jaw(characters):
    """The shadow side of the face (away from the key light: the cheek and jaw on the
    screen's right) gets one clean shadow crescent, not blotches: the shading normals' n·l
    only falls going outwards and downwards there, so no band edge wraps around the cheek
    puff or the chin (which made a bruise-like patch). The real normals do wiggle there."""
    for cid, c in characters.items():
        n = c.mesh.vertex_normals
        columns = _key_light_along(c, n, 1, -0.85, -0.1, (0.25, 0.75))
        s = c.semantic_points()
        lips = (s["lip_bottom"][1] - 0.04, s["lip_top"][1] + 0.04)  # the lips keep their form
        rows = _key_light_along(c, n, 0, 0.25, 0.8, (-0.75, -0.1), skip=lips)
        assert columns < 0.02 and rows < 0.02, (cid, columns, rows)
        real = trimesh.Trimesh(c.mesh.vertices, c.mesh.faces, process=False).vertex_normals
        assert _key_light_along(c, real, 1, -0.85, -0.1, (0.25, 0.75)) > 0.03, cid


def _lip_edges(c):
    """Pairs (upper-lip edge vertex, lower-lip edge vertex) meeting where the lips close:
    coincident at neutral, one skinned by the upper lip's joints, the other by the lower's."""
    idx = c.rig.joint_index
    w = c.rig.skin.matrix.toarray()
    v = np.asarray(c.mesh.vertices)
    up = [idx[n] for n in ("lip_upper_R", "lip_upper_mid", "lip_upper_L")]
    lo = [idx[n] for n in ("lip_lower_R", "lip_lower_mid", "lip_lower_L")]
    hw = c.rig.neutral[idx["mouth_corner_L"], 0]
    near = (np.abs(v[:, 0]) < 0.97 * hw) & (v[:, 2] > 0)
    upper = np.nonzero(near & (w[:, up].sum(1) > 1e-3) & (w[:, lo].sum(1) < 1e-6))[0]
    lower = np.nonzero(near & (w[:, lo].sum(1) > 1e-3) & (w[:, up].sum(1) < 1e-6))[0]
    pairs = []
    for i in lower[np.argsort(v[lower, 0])]:  # copies: same x and z, the upper a hair above
        same = upper[np.linalg.norm(v[upper][:, [0, 2]] - v[i, [0, 2]], axis=1) < 1e-9]
        same = same[(v[same, 1] >= v[i, 1]) & (v[same, 1] - v[i, 1] < 1e-3)]
        pairs += [(k, i) for k in same]
    return np.array(pairs)


def test_lips_never_cross_under_random_strokes(characters):
    """Random strokes on both lips (and the jaw), far past the other lip: the upper lip's edge
    stays above (or on) the lower lip's everywhere between the corners. Without the solve's lip order, most of these strokes tore the
    mouth (the upper lip drawn below the lower one)."""
    rng = np.random.default_rng(14)
    for cid, c in characters.items():
        pairs = _lip_edges(c)
        assert len(pairs) >= 10, cid
        for trial in range(40):
            strokes = {}
            for region in ("mouth_upper", "mouth_lower", "jaw"):
                if region == "jaw" and trial % 3:
                    continue
                ys = rng.uniform(-0.1, 1.1, 3)
                strokes[region] = stroke_through([(0.0, ys[0]), (0.5, ys[1]), (1.0, ys[2])])
            j = solve(c.rig, sketch_pose(c.rig, strokes))
            pv = c.posed_vertices(j)
            gap = pv[pairs[:, 0], 1] - pv[pairs[:, 1], 1]
            assert gap.min() > -1e-4, (cid, trial, gap.min())


def _child_stroke(rng):
    """A child's stroke across a lip canvas: left to right or back, starting in the canvas'
    first third (or up to a quarter canvas before it) and ending in its last, wobbling between
    2-4 random heights anywhere a finger reaches (the game clamps samples to a quarter canvas
    past each edge)."""
    n = int(rng.integers(4, 16))
    x = np.linspace(rng.uniform(-0.25, 0.35), rng.uniform(0.65, 1.25), n) + rng.normal(0, 0.02, n)
    k = int(rng.integers(2, 5))
    y = np.interp(np.linspace(0, 1, n), np.linspace(0, 1, k), rng.uniform(-0.25, 1.25, k))
    pts = np.clip(np.column_stack([x, y + rng.normal(0, 0.03, n)]), -0.25, 1.25)
    return pts[::-1] if rng.random() < 0.5 else pts


def _lip_orientation(c, vertices):
    """Signed front-view areas of the lip triangles that face the camera at neutral."""
    lips = c.parts[c.mesh.faces[:, 0]] == PARTS.index("lips")
    f = c.mesh.faces[lips & (c.mesh.face_normals[:, 2] > 0.2)]
    t = np.asarray(vertices)[f][:, :, :2]
    e1, e2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    return e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]


def test_no_lip_triangle_turns_over_under_random_child_strokes(characters):
    """Seeded random strokes a child can draw across the lip canvases (lopsided, past the
    edges, one lip, both, with the jaw) on every shipped character turn no front-facing lip
    triangle over. Before engine/mouth.py's widths (lower joints between the corners, the
    mouth's sideways travel, the chin under the lip, the lower lip's press and slope) every
    lower-lip stroke turned 20-60 lip triangles over near a corner; before its lip sheet
    (``_lips_unfolded``) both lips drawn lopsided in different directions still turned up to
    9 triangles beside a corner in about one stroke in a hundred (here: Leo 2 strokes,
    Blu 3)."""
    combos = (
        ("mouth_upper",),
        ("mouth_lower",),
        ("mouth_upper", "mouth_lower"),
        ("mouth_lower", "jaw"),
        ("mouth_upper", "mouth_lower", "jaw"),
    )
    for cid, c in characters.items():
        rng = np.random.default_rng(1414)
        a0 = _lip_orientation(c, c.mesh.vertices)
        facing = np.abs(a0) > 1e-7
        assert facing.sum() > 100, cid
        turned = []
        for trial in range(160 * len(combos)):
            regions = combos[trial % len(combos)]
            pose = sketch_pose(c.rig, {r: _child_stroke(rng) for r in regions})
            a1 = _lip_orientation(c, c.posed_vertices(solve(c.rig, pose)))
            turned.append(int((facing & (np.sign(a1) != np.sign(a0))).sum()))
        turned = np.array(turned)
        assert turned.max() == 0, (cid, np.nonzero(turned)[0], turned[turned > 0])


def test_no_preset_turns_a_lip_triangle_over(characters):
    """Every preset on every shipped character: no front-facing lip triangle turned over.
    Surprise's O squeezed the lips so narrow that it turned 5 on Leo (to −0.39 of its neutral
    area) and more on Mimi before the lip sheet."""
    from content.presets import EMOTIONS, preset_pose

    for cid, c in characters.items():
        a0 = _lip_orientation(c, c.mesh.vertices)
        facing = np.abs(a0) > 1e-7
        for name in EMOTIONS:
            a1 = _lip_orientation(c, c.posed_vertices(solve(c.rig, preset_pose(c.rig, name))))
            assert not (facing & (np.sign(a1) != np.sign(a0))).any(), (cid, name)


def test_the_lip_sheet_keeps_a_squeezed_lopsided_mouth_unfolded(characters):
    """Known answer (Blu, seeded stroke 302 of the test above): an upper lip drawn down from
    its right end and a lower lip drawn as a lopsided V squeeze the mouth to 2/3 of its width
    with the lower lip's middle pressed up and its left joint pulled far down; the skin between
    those two joints turned 7 lip triangles over. Every front-facing lip triangle now keeps at
    least LIP_AREA of its neutral area, and the mouth still goes where the strokes took it."""
    from engine.mouth import LIP_AREA
    from engine.rig import front_areas

    c = characters["blu"]
    up = [(0.82, 0.54), (0.69, 0.4), (0.6, 0.23), (0.49, 0.23), (0.42, 0.36), (0.35, 0.49)]
    lo = [(0.0, 0.45), (0.4, 0.06), (0.8, 0.1), (1.15, 0.97)]
    strokes = {"mouth_upper": np.array(up), "mouth_lower": np.array(lo)}  # the samples as drawn
    j = solve(c.rig, sketch_pose(c.rig, strokes))
    sheet = c.rig.lip_sheet
    assert len(sheet.triangles) > 100
    a0, a1 = (_lip_orientation(c, v) for v in (c.mesh.vertices, c.posed_vertices(j)))
    assert not ((np.abs(a0) > 1e-7) & (np.sign(a1) != np.sign(a0))).any()
    area = front_areas((sheet.rest + sheet.weights @ (j - c.rig.neutral)[:, :2])[sheet.triangles])
    assert (area / sheet.area).min() >= 0.99 * LIP_AREA
    idx = c.rig.joint_index
    rise = j[:, 1] - c.rig.neutral[:, 1]
    assert rise[idx["lip_lower_L"]] < -0.1 and rise[idx["lip_lower_mid"]] > 0.02, rise
    width = j[idx["mouth_corner_L"], 0] - j[idx["mouth_corner_R"], 0]
    assert width < 0.75 * (2 * c.rig.neutral[idx["mouth_corner_L"], 0])


def test_a_face_line_across_the_mouth_from_past_a_corner_is_a_mouth_stroke(characters):
    """docs/screenshots/09: a line drawn on the face across the mouth, starting just past the
    corner, was taken as a cheek stroke (eq. 3.2: the joint nearest the first hit) and pulled
    the cheek onto the lips (a garbled mouth). The game picks the region nearest the whole
    stroke: the upper lip, whose joints then lie along the line."""
    from engine.camera import front
    from engine.pose import Pose
    from engine.sketch import mesh_stroke

    c = characters["boy"]
    cam = front(c.mesh.bounds, 512, 512)
    s = c.semantic_points()
    ends = cam.project(np.array([s["mouth_corner_R"], s["mouth_corner_L"]]))[:, :2]
    width = ends[1, 0] - ends[0, 0]
    y = ends[:, 1].mean()
    px = [(ends[0, 0] - 0.6 * width + k * 1.6 * width / 19, y) for k in range(20)]
    region, _ = mesh_stroke(c.rig, cam, px, Pose())
    assert region.startswith("cheek")  # eq. 3.2 as the thesis has it
    region, curve = mesh_stroke(c.rig, cam, px, Pose(), whole_stroke=True)
    assert region == "mouth_upper" and curve.kind == "mesh"
    j = solve(c.rig, Pose().with_curve(region, curve))
    rows = c.rig.region_joints["mouth_upper"]
    rise = np.abs(j[rows, 1] - c.rig.neutral[rows, 1])  # along the line: the middle stays,
    assert rise[1:-1].max() < 0.03 and rise.max() < 0.1, rise  # a corner follows the surface


@pytest.mark.parametrize("reach", [-0.35, -0.25, 0.2, 0.3, 0.4])
def test_mouth_corners_pulled_far_out_or_in_fold_no_skin(characters, reach):
    """An upper lip whose corners are drawn far past the mouth (a line across the face, a
    stroke from the canvas' edge a quarter canvas beyond it) or far in: the cheek beside the
    corner stays unfolded (before engine/mouth.py's CORNER_OUT, corners 0.3 of a canvas out
    turned 20-50 visible skin triangles over on Leo, Mia and Blu: the bright wedge beside the
    mouth in the old docs/screenshots/10)."""
    from engine.pose import Pose
    from engine.sketch import curve_from_canvas_points
    from engine.solve import neutral_points

    for cid, c in characters.items():
        front = _visible_skin(c)
        n0 = c.mesh.face_normals[front]
        pts = neutral_points(c.rig, "mouth_upper")
        pts[0, 0] -= reach
        pts[-1, 0] += reach
        j = solve(c.rig, Pose().with_curve("mouth_upper", curve_from_canvas_points(5, pts)))
        tri = c.posed_vertices(j)[c.mesh.faces[front]]
        n1 = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        folded = int((np.einsum("ij,ij->i", n0, n1) < 0).sum())
        corners = c.rig.region_joints["mouth_upper"][[0, -1]]
        moved = np.abs(j[corners, 0] - c.rig.neutral[corners, 0]).min()
        assert folded == 0 and moved > 0.05, (cid, reach, folded, moved)


def test_a_lower_lip_key_blends_without_a_jump_at_the_corners(characters):
    """A key with a lower lip and no upper lip has its corners raised by the lower lip's bend;
    blending fills the upper lip's gap with the curve that implies (engine.solve.implied_curve:
    it solves to the very same joints), so a timeline arriving at that key has no jump."""
    from engine.solve import implied_curve
    from engine.timeline import Timeline

    for cid, c in characters.items():
        smile = sketch_pose(c.rig, {"mouth_lower": [(0.12, 0.25), (0.5, 0.8), (0.88, 0.25)]})
        j = solve(c.rig, smile)
        up = implied_curve(c.rig, "mouth_upper", smile)
        np.testing.assert_allclose(solve(c.rig, smile.with_curve("mouth_upper", up)), j, atol=1e-9)
        frown = sketch_pose(
            c.rig, {"mouth_upper": stroke_through([(0, 0.9), (0.5, 0.2), (1, 0.9)])}
        )
        tl = Timeline.from_durations([frown, smile], [1.0, 1.0])
        near = solve(c.rig, tl.sample(0.999, c.rig))
        corners = c.rig.region_joints["mouth_upper"][[0, -1]]
        assert np.abs(near[corners] - j[corners]).max() < 0.005, cid
