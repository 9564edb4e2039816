"""The sketch panel: the generic face drawing with the region canvases, the curves and their
big draggable edit points. Pure drawing + coordinate maps; the scene decides what a pointer does.

Coordinates: ``panel-normalized`` is [0, 1]² over the panel (y down), the space of
``Region.canvas``; canvas curves hold canvas-normalized points (engine/pose.py)."""

from __future__ import annotations

import logging

import numpy as np
import pygame

from engine.curve import Curve
from game.widgets import theme

log = logging.getLogger(__name__)

POINT_RADIUS = 15  # drawn
POINT_HIT = 34  # the farthest a held touch may be from a point and still grab it
# A touch grabs an edit point at once only on the dot itself (at most GRAB_NOW px away, and
# never more than GRAB_CANVAS of its canvas' height: the lip canvases are ~50 px tall);
# within POINT_HIT it grabs it when it stays still (STILL_PX) for HOLD_S (tap-and-hold);
# any other touch is a new stroke. Dots closer than FAN_GAP are drawn (and grabbed) fanned out.
GRAB_NOW = POINT_RADIUS + 3
GRAB_CANVAS = 0.4
HOLD_S = 0.3
STILL_PX = 8
FAN_GAP = 2 * POINT_RADIUS + 4


def fan_out(points, gap: float = FAN_GAP, steps: int = 12) -> np.ndarray:
    """Spots (n, 2) for dots at ``points`` (n, 2) px: any two closer than ``gap`` are pushed
    apart along the line between them (sideways, in index order, when they coincide), so each
    dot can be seen and grabbed. Points already far enough apart stay exactly where they are."""
    p = np.array(points, np.float64).reshape(-1, 2)
    n = len(p)
    for _ in range(steps):
        moved = False
        for i in range(n):
            for j in range(i + 1, n):
                d = p[j] - p[i]
                dist = float(np.hypot(*d))
                if dist >= gap - 1e-6:
                    continue
                u = d / dist if dist > 1e-6 else np.array([1.0, 0.0])
                push = (gap - dist) / 2 * u
                p[i] -= push
                p[j] += push
                moved = True
        if not moved:
            break
    return p


def fallback_face(size: tuple[int, int]) -> pygame.Surface:
    """A soft generic face line drawing (used when the content package has none)."""
    w, h = size
    big = pygame.Surface((w * 2, h * 2), pygame.SRCALPHA)
    c = (176, 188, 196)
    lw = max(3, w // 110)
    pygame.draw.ellipse(big, c, (w * 0.3, h * 0.12, w * 1.4, h * 1.8), lw)
    for sx in (0.72, 1.28):
        pygame.draw.ellipse(big, c, (w * (sx - 0.14), h * 0.78, w * 0.28, h * 0.14), lw)
        pygame.draw.circle(big, c, (w * sx, h * 0.85), w * 0.035)
    pygame.draw.lines(big, c, False, [(w, h * 0.88), (w * 0.94, h * 1.18), (w * 1.06, h * 1.2)], lw)
    pygame.draw.arc(big, c, (w * 0.72, h * 1.22, w * 0.56, h * 0.3), np.pi * 1.1, np.pi * 1.9, lw)
    return pygame.transform.smoothscale(big, size)


def canvas_points(rig, region: str, curve, pose):
    """``curve``'s edit points in its region's canvas space, or None when it cannot be shown
    there (a mesh or billboard curve that does not convert)."""
    if curve.kind == "canvas":
        return curve.points
    from engine.solve import as_kind

    try:
        return as_kind(rig, region, curve, "canvas", pose).points
    except Exception:
        return None


class SketchPanel:
    def __init__(self, rect, background_fn=None) -> None:
        self.rect = pygame.Rect(rect)
        self.background_fn = background_fn
        self._bg: pygame.Surface | None = None
        self._bg_size = None

    # --- coordinates ------------------------------------------------------------------------
    def to_panel(self, x: float, y: float) -> tuple[float, float]:
        return ((x - self.rect.x) / self.rect.w, (y - self.rect.y) / self.rect.h)

    def to_px(self, pts) -> np.ndarray:
        p = np.asarray(pts, np.float64)
        return np.column_stack(
            [self.rect.x + p[:, 0] * self.rect.w, self.rect.y + p[:, 1] * self.rect.h]
        )

    def canvas_px(self, canvas) -> pygame.Rect:
        r = self.rect
        return pygame.Rect(
            round(r.x + canvas.x0 * r.w),
            round(r.y + canvas.y0 * r.h),
            round((canvas.x1 - canvas.x0) * r.w),
            round((canvas.y1 - canvas.y0) * r.h),
        )

    def canvas_points_px(self, canvas, pts) -> np.ndarray:
        """Canvas-normalized points (n, 2) → window pixels."""
        return self.to_px(canvas.denormalize(pts))

    def px_to_canvas(self, canvas, x, y) -> np.ndarray:
        return canvas.normalize(np.array([self.to_panel(x, y)]))[0]

    def point_spots(self, rig, pose) -> dict[str, np.ndarray]:
        """Region → its edit points' dots in window pixels (m, 2), fanned out (fan_out) over
        the whole panel, as drawn and as grabbed."""
        names, chunks = [], []
        for region in rig.regions:
            curve = pose.curves.get(region.name)
            if curve is None:
                continue
            pts = canvas_points(rig, region.name, curve, pose)
            if pts is None:  # a curve that cannot be shown on the panel is just not drawn
                continue
            names.append(region.name)
            chunks.append(self.canvas_points_px(region.canvas, pts))
        if not chunks:
            return {}
        spots = fan_out(np.vstack(chunks))
        out, k = {}, 0
        for name, c in zip(names, chunks, strict=True):
            out[name] = spots[k : k + len(c)]
            k += len(c)
        return out

    # --- drawing -----------------------------------------------------------------------------
    def background(self) -> pygame.Surface:
        size = self.rect.size
        if self._bg is None or self._bg_size != size:
            img = None
            if self.background_fn is not None:
                try:
                    from game.avatar_view import rgba_to_surface

                    img = rgba_to_surface(self.background_fn(size))
                except Exception as exc:  # missing content must not stop the game
                    log.info("sketch background unavailable (%s), drawing a simple face", exc)
            self._bg = img if img is not None else fallback_face(size)
            self._bg_size = size
        return self._bg

    def base(self, rig, hot) -> pygame.Surface:
        """The panel, the face drawing and the canvases (cached per size and lit canvas)."""
        key = (self.rect.size, id(rig), hot)
        cache = self.__dict__.setdefault("_base", {})
        if key not in cache:
            if len(cache) > 24:
                cache.clear()
            r = self.rect
            img = pygame.Surface(r.size, pygame.SRCALPHA)
            local = pygame.Rect(0, 0, r.w, r.h)
            theme.rounded(img, local, theme.PANEL_EDGE, 20)
            theme.rounded(img, local.inflate(-6, -6), theme.PANEL, 18)
            img.blit(self.background(), (0, 0))
            overlay = pygame.Surface(r.size, pygame.SRCALPHA)
            for region in rig.regions:
                cr = self.canvas_px(region.canvas).move(-r.x, -r.y)
                is_hot = region.name == hot
                fill = theme.CANVAS_HOT if is_hot else theme.CANVAS_FILL
                pygame.draw.rect(overlay, fill, cr, border_radius=12)
                edge = (*theme.GLOW, 230) if is_hot else (*theme.CANVAS_EDGE, 120)
                pygame.draw.rect(overlay, edge, cr, width=3 if is_hot else 2, border_radius=12)
            img.blit(overlay, (0, 0))
            # round the corners (the drawing may be an opaque square) and frame it softly
            mask = pygame.Surface(r.size, pygame.SRCALPHA)
            theme.rounded(mask, local, (255, 255, 255, 255), 20)
            img.blit(mask, (0, 0), special_flags=pygame.BLEND_RGBA_MULT)
            edge = pygame.Surface((r.w * theme.SS, r.h * theme.SS), pygame.SRCALPHA)
            pygame.draw.rect(
                edge,
                theme.PANEL_EDGE,
                edge.get_rect(),
                width=3 * theme.SS,
                border_radius=20 * theme.SS,
            )
            img.blit(pygame.transform.smoothscale(edge, r.size), (0, 0))
            cache[key] = img
        return cache[key]

    def draw(
        self,
        surface,
        rig,
        pose,
        *,
        hot=None,
        selected=None,
        live=None,
        live_px=None,
        dragging=None,
        eraser=False,
        show_points=True,
    ) -> None:
        r = self.rect
        surface.blit(self.base(rig, hot), r.topleft)
        spots = self.point_spots(rig, pose) if show_points else {}

        for region in rig.regions:
            curve = pose.curves.get(region.name)
            if curve is None or region.name == (live or ""):
                continue
            pts = canvas_points(rig, region.name, curve, pose)
            if pts is None:  # a curve that cannot be shown on the panel is just not drawn
                continue
            self._draw_curve(
                surface,
                region.canvas,
                pts,
                region.name == selected,
                dashed=curve.kind != "canvas",
                eraser=eraser,
                faint=not show_points,
                drag_index=dragging[1] if dragging and dragging[0] == region.name else None,
                spots=spots.get(region.name),
            )
        if live_px is not None and len(live_px) >= 2:
            theme.thick_polyline(surface, (*theme.INK_SOFT, 255), live_px, 4)
        if live is not None and live in pose.curves and pose.curves[live].kind == "canvas":
            region = rig.region(live)
            self._draw_curve(surface, region.canvas, pose.curves[live].points, True, faint=True)

    def _draw_curve(
        self,
        surface,
        canvas,
        pts,
        selected,
        *,
        dashed=False,
        faint=False,
        eraser=False,
        drag_index=None,
        spots=None,
    ) -> None:
        try:
            smooth = Curve(pts).sample(48)
        except ValueError:
            smooth = np.asarray(pts)
        line = self.canvas_points_px(canvas, smooth)
        color = theme.PEACH if eraser else theme.CURVE
        width = 6 if selected else 5
        if faint:
            color = theme.ACCENT
            width = 4
        if dashed:
            for i in range(0, len(line) - 1, 4):
                theme.thick_polyline(surface, color, line[i : i + 3], width)
        else:
            theme.thick_polyline(surface, color, line, width)
        if faint:
            return
        dots = self.canvas_points_px(canvas, pts) if spots is None else spots
        for i, (x, y) in enumerate(dots):
            rad = POINT_RADIUS + (4 if i == drag_index else 0)
            theme.circle(surface, (x, y + 2), rad, (0, 0, 0, 35))
            theme.circle(
                surface,
                (x, y),
                rad,
                theme.POINT if not eraser else theme.PEACH_SOFT,
                border=4,
                border_color=theme.WHITE,
            )
