"""10,000 random pointer events (random fingers, positions, orders) on Build-a-Face."""

import numpy as np

from engine.solve import check_pose, solve
from game import input as gi
from game.scenes import export as export_module
from game.scenes.build_a_face import BuildAFaceScene


def test_random_pointer_storm_raises_nothing_and_leaves_a_valid_pose(app, monkeypatch):
    exports = []
    monkeypatch.setattr(
        export_module.ExportScene, "export", lambda self, fmt: exports.append(fmt) or self.app.pop()
    )
    # the avatar is rendered once: the storm tests the game's logic and 2D drawing, and 900
    # llvmpipe renders would take most of the test's time (rendering has its own tests)
    from game import avatar_view

    real_surface = avatar_view.AvatarView.surface
    frames = {}

    def surface_once(self, joints, highlight=None):
        if self not in frames:
            frames[self] = real_surface(self, joints, highlight)
        assert np.all(np.isfinite(joints))
        return frames[self]

    monkeypatch.setattr(avatar_view.AvatarView, "surface", surface_once)
    scene = app.push(BuildAFaceScene(app))
    rng = np.random.default_rng(1234)
    w, h = app.size
    pressed: dict[int, tuple[float, float]] = {}
    mouse_down = False
    batch = []
    for _ in range(10_000):
        r = rng.random()
        x, y = float(rng.uniform(-20, w + 20)), float(rng.uniform(-20, h + 20))
        if rng.random() < 0.6:  # most events land on the panels where drawing happens
            rect = scene.sketch_rect if rng.random() < 0.6 else scene.avatar_rect
            x, y = (
                float(rng.uniform(rect.left, rect.right)),
                float(rng.uniform(rect.top, rect.bottom)),
            )
        if r < 0.45:  # fingers, including ids that never went down and double downs
            fid = int(rng.integers(0, 5))
            kind = rng.choice([gi.DOWN, gi.MOVE, gi.MOVE, gi.MOVE, gi.UP])
            if kind == gi.MOVE and fid in pressed and rng.random() < 0.8:
                px, py = pressed[fid]
                x, y = px + float(rng.normal(0, 12)), py + float(rng.normal(0, 12))
            batch.append(
                gi.finger(kind, fid, min(max(x, 0), w - 1), min(max(y, 0), h - 1), app.size)
            )
            if kind == gi.DOWN:
                pressed[fid] = (x, y)
            elif kind == gi.UP:
                pressed.pop(fid, None)
        else:
            button = int(rng.choice([1, 1, 1, 3]))
            k = rng.random()
            if k < 0.15:
                batch.append(gi.mouse_down(x, y, button))
                mouse_down = True
            elif k < 0.3:
                batch.append(gi.mouse_up(x, y, button))
                mouse_down = False
            else:
                batch.append(gi.mouse_move(x, y, buttons=(int(mouse_down), 0, 0)))
        if len(batch) >= int(rng.integers(1, 40)):
            app.step(float(rng.choice([0.0, 1 / 60, 1 / 30, 0.2])), batch)
            batch = []
            if app.top is not scene:  # an overlay or a "back": return to the game
                while len(app.scenes) > 1 and app.top is not scene:
                    app.pop()
                if app.top is not scene:
                    scene = app.push(BuildAFaceScene(app))
    app.step(1 / 60, batch)
    top = app.find(BuildAFaceScene)
    pose = top.editor.pose
    check_pose(top.editor.rig, pose)
    joints = solve(top.editor.rig, pose)
    assert joints.shape == top.editor.rig.neutral.shape and np.all(np.isfinite(joints))
    assert np.all(np.isfinite(top.display_joints()))
    assert app.event_log.count("tap") > 1000
