"""Export the timeline as an animated GIF or an MP4 (two big buttons); the files go to
``<data dir>/exports`` (a therapist's session: ``exports/child-<id>/``, never a name).
Rendering is offscreen at ``EXPORT_SIZE`` and ``EXPORT_FPS``, a few frames per update with a
progress bar (frames done / total), streamed to a temporary file that is renamed when
complete; then a "saved" card says where the file is (or a calm card that it failed)."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
import pygame

from game.i18n import _
from game.scenes.base import Overlay
from game.widgets import theme
from game.widgets.icons import icon

log = logging.getLogger(__name__)

EXPORT_SIZE = 320
EXPORT_FPS = 15


def frame_count(timeline, fps=EXPORT_FPS) -> int:
    """How many frames one pass over ``timeline`` has."""
    from engine.timeline import Timeline

    return max(1, int(round(Timeline(timeline.keys, False).duration * fps)) + 1)


def iter_frames(view, editor, timeline, fps=EXPORT_FPS, size=EXPORT_SIZE):
    """RGB frames (h, w, 3) uint8 of one pass over ``timeline`` (front view, soft background),
    one at a time (frame_count of them)."""
    from engine.timeline import Timeline

    once = Timeline(timeline.keys, False)
    n = frame_count(timeline, fps)
    bg = np.array(theme.AVATAR_BG, np.float64)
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
        yield (rgba * alpha + bg * (1 - alpha)).astype(np.uint8)


def render_frames(view, editor, timeline, fps=EXPORT_FPS, size=EXPORT_SIZE) -> list[np.ndarray]:
    """All the frames of iter_frames as a list."""
    return list(iter_frames(view, editor, timeline, fps, size))


def open_writer(path: Path, fps: int = EXPORT_FPS):
    """A frame writer for ``path`` (GIF by Pillow, MP4 by imageio-ffmpeg, by its suffix)."""
    import imageio.v2 as iio

    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".gif":
        return iio.get_writer(path, format="GIF", mode="I", duration=1000.0 / fps, loop=0)
    return iio.get_writer(
        path, format="FFMPEG", mode="I", fps=fps, codec="libx264", quality=7, macro_block_size=16
    )


def write_animation(path: Path, frames: list[np.ndarray], fps: int = EXPORT_FPS) -> Path:
    """GIF (Pillow) or MP4 (imageio-ffmpeg), chosen by ``path``'s suffix."""
    import imageio.v2 as iio

    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".gif":
        iio.mimsave(path, frames, duration=1000.0 / fps, loop=0)
    else:
        iio.mimsave(path, frames, fps=fps, codec="libx264", quality=7, macro_block_size=16)
    return path


FRAMES_PER_UPDATE = 2  # rendering a few frames per update keeps the progress bar moving


class ExportScene(Overlay):
    """Choose GIF or MP4 → progress (frames done / total) → a "saved" card with the file's
    folder and name (or a calm "it did not work" card). Close or OK returns to the timeline."""

    name = "export"

    def __init__(self, app, build_scene) -> None:
        self.scene = build_scene
        self.phase = "choose"  # choose | rendering | saved | failed
        self.done = self.total = 0
        self.path: Path | None = None
        self._frames = None
        self._writer = None
        self._tmp: Path | None = None
        self._fmt = ""
        super().__init__(app)

    @property
    def busy(self) -> bool:
        return self.phase == "rendering"

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        b = self.px(150)
        gap = self.px(52)
        self.card = pygame.Rect(0, 0, 2 * b + 3 * gap, b + 2 * gap)
        if self.phase in ("saved", "failed"):
            self.card.size = (max(self.card.w, self.px(620)), self.px(330))
        self.card.center = (w // 2, h // 2)
        c = self.px(72)
        if self.phase == "choose":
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
        if self.phase in ("saved", "failed"):
            ok = self.px(96)
            self.button(
                pygame.Rect(
                    self.card.centerx - ok // 2, self.card.bottom - ok - self.px(22), ok, ok
                ),
                "check",
                self.finish,
                name="ok",
                radius=ok // 2,
            )
        if self.phase != "rendering":
            self.button(
                pygame.Rect(self.card.right - c // 2, self.card.top - c // 2, c, c),
                "close",
                self.finish,
                name="close",
                radius=c // 2,
            )

    def export(self, fmt: str) -> Path | None:
        """Start the export; update() renders it. Returns the file it will write."""
        if self.phase != "choose":
            return None
        s = self.scene
        stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(self.app.wall_clock()))
        from game.storage.files import child_folder

        runner = self.app.state.get("therapist_session")  # a child's exports go with them
        child = runner.child.id if runner is not None and not runner.ended else None
        self.path = child_folder(self.app.data_dir, "exports", child) / f"faces-{stamp}.{fmt}"
        self._tmp = self.path.with_name(f".{self.path.stem}.part{self.path.suffix}")
        self._fmt = fmt
        try:
            timeline = s.timeline()
            self.total = frame_count(timeline)
            self._frames = iter_frames(s.view, s.editor, timeline)
            self._writer = open_writer(self._tmp)
        except Exception as exc:  # a missing codec, a read-only disk: a calm card, no crash
            return self._failed(exc)
        self.done = 0
        self.phase = "rendering"
        self.build()
        return self.path

    def update(self, dt) -> None:
        super().update(dt)
        if self.phase != "rendering":
            return
        try:
            for _frame in range(FRAMES_PER_UPDATE):
                frame = next(self._frames, None)
                if frame is None:
                    self._complete()
                    return
                self._writer.append_data(frame)
                self.done += 1
        except Exception as exc:  # the disk filled up, the codec broke
            self._failed(exc)

    def _complete(self) -> None:
        self._writer.close()
        self._writer = None
        self._tmp.replace(self.path)  # the file appears only when it is whole
        self.app.event_log.record(
            "timeline_exported", file=self.path.name, frames=self.done, format=self._fmt
        )
        self.app.sounds.play("save")
        self.scene.last_export = self.path
        self.phase = "saved"
        self.build()

    def _failed(self, exc: Exception) -> None:
        log.warning("export failed: %s", exc)
        if self._writer is not None:
            try:
                self._writer.close()
            except Exception as close_exc:  # the writer is broken too: just drop it
                log.info("closing the broken export writer: %s", close_exc)
            self._writer = None
        if self._tmp is not None:
            self._tmp.unlink(missing_ok=True)
        self.phase = "failed"
        self.build()
        return None

    def finish(self) -> None:
        saved = self.phase == "saved"
        self.app.pop()
        if saved:
            self.scene.toast("check", self.scene.find_button("export").rect.center)

    def leave(self) -> None:
        if self.phase == "rendering":  # closed half-way (the idle reset): no half file
            self._failed(RuntimeError("export interrupted"))
        super().leave()

    def draw_card(self, surface) -> None:
        theme.rounded(surface, self.card, theme.PANEL, 30, shadow=True)
        c = self.card
        if self.phase == "rendering":
            bar = pygame.Rect(0, 0, c.w - self.px(120), self.px(28))
            bar.center = (c.centerx, c.centery + self.px(10))
            theme.rounded(surface, bar, theme.PANEL_EDGE, bar.h // 2)
            fill = bar.copy()
            fill.w = max(bar.h, int(bar.w * self.done / max(self.total, 1)))
            theme.rounded(surface, fill, theme.GREEN, bar.h // 2)
            surface.blit(
                icon("film", self.px(56)),
                icon("film", self.px(56)).get_rect(midbottom=(c.centerx, bar.top - self.px(16))),
            )
            theme.text(
                surface,
                f"{self.done} / {self.total}",
                (c.centerx, bar.bottom + self.px(30)),
                self.px(30),
            )
        elif self.phase == "saved":
            img = icon("check", self.px(64), theme.GREEN)
            surface.blit(img, img.get_rect(midtop=(c.centerx, c.top + self.px(18))))
            theme.text(surface, _("Saved"), (c.centerx, c.top + self.px(104)), self.px(34))
            where = str(self.path.parent)
            theme.text(surface, self.path.name, (c.centerx, c.top + self.px(146)), self.px(24))
            theme.text(
                surface,
                _short(where, 60),
                (c.centerx, c.top + self.px(176)),
                self.px(20),
                theme.INK_SOFT,
            )
        elif self.phase == "failed":
            img = icon("close", self.px(64), theme.PEACH)
            surface.blit(img, img.get_rect(midtop=(c.centerx, c.top + self.px(24))))
            theme.text(
                surface,
                _("The film could not be saved"),
                (c.centerx, c.top + self.px(120)),
                self.px(30),
            )


def _short(text: str, n: int) -> str:
    """``text`` with its middle replaced by … when longer than ``n`` characters."""
    return text if len(text) <= n else text[: n // 3] + "…" + text[-(2 * n // 3) :]
