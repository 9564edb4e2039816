"""The sketch panel's and the avatar's pointers in Build-a-Face (and Mimic): one role per
pointer id, so fingers never disturb each other.

``stroke`` (drawing on a canvas; one at a time), ``pending`` (a touch next to an edit point:
held still it grabs the point, moved first it is a new stroke), ``edit`` (dragging an edit
point), ``erase`` (rubbing canvases with the eraser), ``orbit`` (right button, two fingers, or
one finger on the avatar outside draw-on-face mode), ``face`` (a stroke drawn on the 3D
avatar). Stroke intent is described in docs/game.md. The scene (``scene``) owns the editor, the
panel, the avatar view and the tool state (selected region, eraser, draw-on-face mode)."""

from __future__ import annotations

import logging

import numpy as np

from engine.sketch import canvas_curve, mesh_stroke
from engine.stroke import Stroke
from game.input import CANCEL, Pointer
from game.widgets.sketch_panel import (
    GRAB_CANVAS,
    GRAB_NOW,
    HOLD_S,
    POINT_HIT,
    POINT_RADIUS,
    STILL_PX,
)

log = logging.getLogger(__name__)

FACE_PREVIEW_EVERY = 4  # updates between live previews of a stroke drawn on the face
EDGE_MARGIN = 0.25  # strokes and point drags may reach a quarter canvas past its edges


class SketchPointers:
    def __init__(self, scene) -> None:
        self.scene = scene
        self.roles: dict[int, dict] = {}
        self.hot: str | None = None  # the canvas being drawn or hovered
        self._stroke_dirty = False
        self._face_tick = 0

    def update(self, dt: float) -> None:
        """Holds that grab a point, and the live previews of strokes in progress."""
        editor = self.scene.editor
        for pid, role in list(self.roles.items()):
            if role["role"] == "pending":
                role["age"] += dt
                if role["age"] >= HOLD_S:  # held still: grab the point
                    self._start_edit(pid, *role["hit"], role["start"])
        if self._stroke_dirty:  # the region follows the stroke live
            self._stroke_dirty = False
            for role in self.roles.values():
                if role["role"] == "stroke" and len(role["samples"]) >= 2:
                    samples = np.array(role["samples"], np.float64)
                    if np.ptp(samples[:, :2], axis=0).max() > 0.002:
                        curve = canvas_curve(editor.rig, role["region"], Stroke(samples))
                        editor.preview(editor.pose.with_curve(role["region"], curve))
        self._face_tick += 1
        if self._face_tick % FACE_PREVIEW_EVERY == 0:
            for role in self.roles.values():
                if role["role"] == "face" and role.get("dirty") and len(role["px"]) >= 2:
                    role["dirty"] = False
                    result = self._face_curve(role["px"])
                    if result is not None:
                        editor.preview(editor.pose.with_curve(*result))
                        role["region"] = result[0]

    def face_region(self) -> str | None:
        """The region a stroke on the face is changing, while one is drawn."""
        for role in self.roles.values():
            if role["role"] == "face" and role.get("region"):
                return role["region"]
        return None

    def face_strokes(self):
        """Pixel polylines (avatar-local) of the strokes being drawn on the face."""
        return [r["px"] for r in self.roles.values() if r["role"] == "face" and len(r["px"]) >= 2]

    def live_stroke(self):
        """(region, window pixels) of the canvas stroke being drawn, or (None, None)."""
        for role in self.roles.values():
            if role["role"] == "stroke":
                return role["region"], role["px"]
        return None, None

    def dragging(self):
        """(region, edit point index) being dragged, or None."""
        return next(
            ((r["region"], r["index"]) for r in self.roles.values() if r["role"] == "edit"), None
        )

    def edit_point_at(self, x: float, y: float):
        """(region, index, distance px) of the edit point dot nearest (x, y) within POINT_HIT,
        or None. A point of the canvas under the finger wins over a nearer one of the canvas
        next door (the lip canvases touch) unless that one is under the finger itself."""
        under = self.scene.editor.rig.region_at(*self.scene.panel.to_panel(x, y))
        best, best_d = None, float(POINT_HIT)
        for region, pts in self.scene.panel.point_spots(
            self.scene.editor.rig, self.scene.editor.pose
        ).items():
            d = np.hypot(pts[:, 0] - x, pts[:, 1] - y)
            i = int(np.argmin(d))
            cost = float(d[i]) + (POINT_RADIUS if under and region != under else 0.0)
            if cost < best_d:
                best, best_d = (region, i, float(d[i])), cost
        return best

    def _grab_now(self, hit, region_under) -> bool:
        """Grab at once (on the dot, or a touch off every canvas) or wait for a hold."""
        name, _, dist = hit
        h = self.scene.panel.canvas_px(self.scene.editor.rig.region(name).canvas).h
        return region_under is None or dist <= min(GRAB_NOW, GRAB_CANVAS * h)

    def _start_edit(self, pid, region: str, index: int, at) -> None:
        origin = self.scene.editor.canvas_points(region)[index]
        self.roles[pid] = {
            "role": "edit",
            "region": region,
            "index": index,
            "moved": False,
            "point": None,
            "anchor": at,  # the finger moves the point by its own motion: no jump
            "origin": np.asarray(origin, np.float64),
        }
        self.hot = region

    def _clamped_sample(self, region: str, x: float, y: float):
        """A stroke sample at (x, y) px, clamped to the region's canvas with the margin edit
        point drags have (a quarter canvas each side): a pointer far outside the window never
        reaches the stroke. Returns (panel-normalized xy, window px)."""
        canvas = self.scene.editor.rig.region(region).canvas
        c = np.clip(self.scene.panel.px_to_canvas(canvas, x, y), -EDGE_MARGIN, 1 + EDGE_MARGIN)
        xy = canvas.denormalize(c[None])[0]
        px = self.scene.panel.to_px(xy[None])[0]
        return (float(xy[0]), float(xy[1])), (float(px[0]), float(px[1]))

    def _start_stroke(self, pid, region: str, samples, px) -> bool:
        if any(r["role"] == "stroke" for r in self.roles.values()):
            return False
        self.roles[pid] = {"role": "stroke", "region": region, "samples": samples, "px": px}
        self.hot = region
        self.scene.app.sounds.play("draw")
        return True

    def _region_at(self, x, y, margin: float = 0.0) -> str | None:
        """The canvas under (x, y); with ``margin`` px, the nearest canvas that close (a small
        finger that lands just outside a canvas still draws there)."""
        if not self.scene.sketch_rect.collidepoint(x, y):
            return None
        region = self.scene.editor.rig.region_at(*self.scene.panel.to_panel(x, y))
        if region is not None or margin <= 0:
            return region
        best, best_d = None, margin
        for r in self.scene.editor.rig.regions:
            cr = self.scene.panel.canvas_px(r.canvas)
            dx = max(cr.left - x, 0, x - cr.right)
            dy = max(cr.top - y, 0, y - cr.bottom)
            d = float(np.hypot(dx, dy))
            if d <= best_d:
                best, best_d = r.name, d
        return best

    def down(self, ev: Pointer) -> None:
        if self.scene.sketch_rect.collidepoint(ev.x, ev.y):
            if ev.button != 1:
                return
            self.scene.stop()
            if self.scene.eraser:
                self.roles[ev.id] = {"role": "erase"}
                self._erase_at(ev.x, ev.y)
                return
            hit = self.edit_point_at(ev.x, ev.y)
            region = self._region_at(ev.x, ev.y, margin=self.scene.px(24))
            if hit is not None and self._grab_now(hit, region):
                self._start_edit(ev.id, hit[0], hit[1], (ev.x, ev.y))
                return
            if region is None:
                return
            xy, px = self._clamped_sample(region, ev.x, ev.y)
            if hit is not None:  # near a point: a hold grabs it, a move draws a new stroke
                self.roles[ev.id] = {
                    "role": "pending",
                    "hit": hit[:2],
                    "region": region,
                    "start": (ev.x, ev.y),
                    "age": 0.0,
                    "samples": [(*xy, ev.t)],
                    "px": [px],
                }
                return
            self._start_stroke(ev.id, region, [(*xy, ev.t)], [px])
            return
        if self.scene.avatar_rect.collidepoint(ev.x, ev.y):
            on_avatar = [p for p, r in self.roles.items() if r.get("avatar")]
            if ev.button == 3 or on_avatar:
                for p in on_avatar:  # a second finger turns the gesture into an orbit
                    if self.roles[p]["role"] == "face":
                        self.scene.editor.preview(None)
                    self.roles[p] = {
                        "role": "orbit",
                        "avatar": True,
                        "last": self.roles[p].get("last", (ev.x, ev.y)),
                    }
                self.roles[ev.id] = {"role": "orbit", "avatar": True, "last": (ev.x, ev.y)}
                return
            local = (ev.x - self.scene.avatar_rect.x, ev.y - self.scene.avatar_rect.y)
            if self.scene.eraser:
                region = self.scene.view.pick_region(*local)
                if region is not None and self.scene.editor.erase(region):
                    self.scene.app.sounds.play("erase")
                return
            if self.scene.face_mode and ev.button == 1:
                self.scene.stop()
                self.roles[ev.id] = {
                    "role": "face",
                    "avatar": True,
                    "px": [local],
                    "last": (ev.x, ev.y),
                }
                return
            self.roles[ev.id] = {
                "role": "orbit",
                "avatar": True,
                "last": (ev.x, ev.y),
                "start": (ev.x, ev.y),
                "tap": True,
            }

    def move(self, ev: Pointer) -> None:
        role = self.roles.get(ev.id)
        if role is None:
            if not ev.pressed:
                self.hot = self._region_at(ev.x, ev.y)
            return
        kind = role["role"]
        if kind == "pending":
            xy, px = self._clamped_sample(role["region"], ev.x, ev.y)
            role["samples"].append((*xy, ev.t))
            role["px"].append(px)
            if np.hypot(ev.x - role["start"][0], ev.y - role["start"][1]) > STILL_PX:
                self.roles.pop(ev.id)  # it moved before the hold: a new stroke
                if self._start_stroke(ev.id, role["region"], role["samples"], role["px"]):
                    self._stroke_dirty = True
            return
        if kind == "stroke":
            xy, px = self._clamped_sample(role["region"], ev.x, ev.y)
            if np.hypot(*(np.subtract(px, role["px"][-1]))) >= 1.0:
                role["samples"].append((*xy, ev.t))
                role["px"].append(px)
                self._stroke_dirty = True
        elif kind == "edit":
            canvas = self.scene.editor.rig.region(role["region"]).canvas
            moved = self.scene.panel.px_to_canvas(
                canvas, ev.x, ev.y
            ) - self.scene.panel.px_to_canvas(canvas, *role["anchor"])
            p = np.clip(role["origin"] + moved, -EDGE_MARGIN, 1 + EDGE_MARGIN)
            role["point"], role["moved"] = p, True
            self.scene.editor.preview(
                self.scene.editor.moved_point_pose(role["region"], role["index"], p)
            )
        elif kind == "erase":
            self._erase_at(ev.x, ev.y)
        elif kind == "orbit":
            lx, ly = role["last"]
            n = max(1, sum(1 for r in self.roles.values() if r["role"] == "orbit"))
            self.scene.view.orbit((ev.x - lx) / n, (ev.y - ly) / n)
            role["last"] = (ev.x, ev.y)
            if role.get("tap") and np.hypot(ev.x - role["start"][0], ev.y - role["start"][1]) > 10:
                role["tap"] = False
        elif kind == "face":
            ar = self.scene.avatar_rect
            local = (
                min(max(ev.x, ar.left), ar.right) - ar.x,
                min(max(ev.y, ar.top), ar.bottom) - ar.y,
            )
            if np.hypot(*(np.subtract(local, role["px"][-1]))) >= 1.0:
                role["px"].append(local)
                role["dirty"] = True

    def up(self, ev: Pointer) -> None:
        role = self.roles.pop(ev.id, None)
        if role is None:
            return
        kind = role["role"]
        cancelled = ev.kind == CANCEL
        if kind == "pending":  # a quick still tap next to a point: it just picks the region
            self.scene.selected = role["hit"][0]
            return
        if kind == "stroke":
            self.hot = None
            self._stroke_dirty = False
            samples = np.array(role["samples"], np.float64)
            if cancelled:
                self.scene.editor.preview(None)
                return
            if len(samples) >= 2 and np.ptp(samples[:, :2], axis=0).max() > 0.004:
                curve = canvas_curve(self.scene.editor.rig, role["region"], Stroke(samples))
                self.scene.editor.set_curve(role["region"], curve, "canvas", len(samples))
                self.scene.app.sounds.play("curve")
            else:
                self.scene.editor.preview(None)
            self.scene.selected = role["region"]
        elif kind == "edit":
            self.hot = None
            if role["moved"] and not cancelled:
                self.scene.editor.move_point(role["region"], role["index"], role["point"])
                self.scene.app.sounds.play("edit")
            else:
                self.scene.editor.preview(None)
            self.scene.selected = role["region"]
        elif kind == "orbit":
            if not any(r["role"] == "orbit" for r in self.roles.values()):
                self.scene.view.release()  # the head springs back to the front
            if role.get("tap") and not cancelled:
                local = (ev.x - self.scene.avatar_rect.x, ev.y - self.scene.avatar_rect.y)
                region = self.scene.view.pick_region(*local)
                if region is not None:
                    self.scene.selected = region
        elif kind == "face":
            self.scene.editor.preview(None)
            if cancelled or len(role["px"]) < 2:
                return
            result = self._face_curve(role["px"])
            if result is not None:
                region, curve = result
                self.scene.editor.set_curve(region, curve, curve.kind, len(role["px"]))
                self.scene.selected = region
                self.scene.app.sounds.play("curve")

    def _face_curve(self, px):
        try:
            return mesh_stroke(
                self.scene.editor.rig,
                self.scene.view.camera,
                np.asarray(px, np.float64),
                self.scene.editor.pose,
                self.scene.editor.joints,
                whole_stroke=True,
            )
        except ValueError as exc:
            log.debug("face stroke ignored: %s", exc)
            return None

    def _erase_at(self, x, y) -> None:
        region = self._region_at(x, y)
        if region is not None and self.scene.editor.erase(region):
            self.scene.app.sounds.play("erase")
            if self.scene.selected == region:
                self.scene.selected = None
            self.scene._sync_widgets()
