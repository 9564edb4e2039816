"""Export the timeline as an animated GIF or an MP4 (two big buttons); the files go to
``<data dir>/exports``. Rendering is offscreen at ``EXPORT_SIZE`` and ``EXPORT_FPS``."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
import pygame

from game.scenes.base import Overlay
from game.widgets import theme

log = logging.getLogger(__name__)

EXPORT_SIZE = 320
EXPORT_FPS = 15


def render_frames(view, editor, timeline, fps=EXPORT_FPS, size=EXPORT_SIZE) -> list[np.ndarray]:
    """RGB frames (h, w, 3) uint8 of one pass over ``timeline`` (front view, soft background)."""
    from engine.timeline import Timeline

    once = Timeline(timeline.keys, False)
    n = max(1, int(round(once.duration * fps)) + 1)
    bg = np.array(theme.AVATAR_BG, np.float64)
    frames = []
    # one framing for the whole clip (the head fills it; a per-frame crop would jitter)
    big = 2 * size
    neutral = view.thumbnail(editor.rig.neutral, (big, big), crop=False)
    alpha = pygame.surfarray.pixels_alpha(neutral).T
    ys, xs = np.nonzero(alpha > 8)
    if len(ys):
        side = int(max(np.ptp(ys), np.ptp(xs)) * 1.25)
        cy, cx = (ys.min() + ys.max()) // 2, (xs.min() + xs.max()) // 2
        x0 = int(np.clip(cx - side // 2, 0, big - side))
        y0 = int(np.clip(cy - side // 2, 0, big - side))
        box = pygame.Rect(x0, y0, min(side, big), min(side, big))
    else:
        box = pygame.Rect(0, 0, big, big)
    del alpha
    for i in range(n):
        pose = once.sample(i / fps, editor.rig)
        joints = editor.joints_for(pose)
        full = view.thumbnail(joints, (big, big), crop=False)
        surf = pygame.transform.smoothscale(full.subsurface(box), (size, size))
        rgba = pygame.surfarray.pixels3d(surf).transpose(1, 0, 2).astype(np.float64)
        alpha = pygame.surfarray.pixels_alpha(surf).T[..., None] / 255.0
        frames.append((rgba * alpha + bg * (1 - alpha)).astype(np.uint8))
    return frames


def write_animation(path: Path, frames: list[np.ndarray], fps: int = EXPORT_FPS) -> Path:
    """GIF (Pillow) or MP4 (imageio-ffmpeg), chosen by ``path``'s suffix."""
    import imageio.v2 as iio

    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".gif":
        iio.mimsave(path, frames, duration=1000.0 / fps, loop=0)
    else:
        iio.mimsave(path, frames, fps=fps, codec="libx264", quality=7, macro_block_size=16)
    return path


class ExportScene(Overlay):
    name = "export"

    def __init__(self, app, build_scene) -> None:
        self.scene = build_scene
        self.busy = False
        super().__init__(app)

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        b = self.px(150)
        gap = self.px(52)
        self.card = pygame.Rect(0, 0, 2 * b + 3 * gap, b + 2 * gap)
        self.card.center = (w // 2, h // 2)
        self.button(
            pygame.Rect(self.card.x + gap, self.card.y + gap, b, b),
            "film",
            lambda: self.export("gif"),
            label="GIF",
            name="gif",
        )
        self.button(
            pygame.Rect(self.card.x + 2 * gap + b, self.card.y + gap, b, b),
            "film",
            lambda: self.export("mp4"),
            label="MP4",
            name="mp4",
        )
        c = self.px(72)
        self.button(
            pygame.Rect(self.card.right - c // 2, self.card.top - c // 2, c, c),
            "close",
            self.app.pop,
            name="close",
            radius=c // 2,
        )

    def export(self, fmt: str) -> Path | None:
        s = self.scene
        stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(self.app.wall_clock()))
        from game.storage.files import child_folder

        runner = self.app.state.get("therapist_session")  # a child's exports go with them
        child = runner.child.id if runner is not None and not runner.ended else None
        path = child_folder(self.app.data_dir, "exports", child) / f"faces-{stamp}.{fmt}"
        try:
            frames = render_frames(s.view, s.editor, s.timeline())
            write_animation(path, frames)
        except Exception as exc:  # a missing codec must not stop the game
            log.warning("export failed: %s", exc)
            self.app.pop()
            return None
        self.app.event_log.record(
            "timeline_exported", file=path.name, frames=len(frames), format=fmt
        )
        self.app.sounds.play("save")
        self.app.pop()
        s.toast("check", s.find_button("export").rect.center)
        s.last_export = path
        return path

    def draw_card(self, surface) -> None:
        theme.rounded(surface, self.card, theme.PANEL, 30, shadow=True)
