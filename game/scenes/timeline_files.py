"""Open a saved timeline: one big tile per file, newest first, showing its first pose and a dot
per keyframe. A file that cannot be read gets a soft blank tile and is never opened."""

from __future__ import annotations

import logging

import pygame

from engine.timeline import load_timeline
from game.i18n import _
from game.scenes.base import Overlay
from game.widgets import theme

log = logging.getLogger(__name__)

MAX_FILES = 12


class TimelineFilesScene(Overlay):
    name = "timeline_files"

    def __init__(self, app, folder, on_pick, view, editor) -> None:
        self.folder = folder
        self.on_pick = on_pick
        self.view = view
        self.editor = editor
        self.files = (
            sorted(folder.glob("*.json"), reverse=True)[:MAX_FILES] if folder.exists() else []
        )
        self.info: dict = {}
        for path in self.files:
            try:
                tl = load_timeline(path)
                first = tl.keys[0].pose if tl.keys else None
                thumb = (
                    self.view.thumbnail(self.editor.joints_for(first), (128, 128))
                    if first
                    else None
                )
                self.info[path] = (len(tl.keys), thumb)
            except (OSError, ValueError) as exc:
                log.info("timeline file %s skipped: %s", path.name, exc)
        super().__init__(app)

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        m = self.px(20)
        self.card = pygame.Rect(self.px(60), self.px(60), w - 2 * self.px(60), h - 2 * self.px(60))
        b = self.px(72)
        self.button(
            pygame.Rect(self.card.right - b // 2, self.card.top - b // 2, b, b),
            "close",
            self.app.pop,
            name="close",
            radius=b // 2,
        )
        cols = 4 if self.card.w > 900 else 3
        side = min(self.px(200), (self.card.w - (cols + 1) * m) // cols)
        files = [p for p in self.files if p in self.info]
        rows = max(1, (self.card.h - m) // (side + m))
        for i, path in enumerate(files[: cols * rows]):
            r = pygame.Rect(
                self.card.x + m + (i % cols) * (side + m),
                self.card.y + m + (i // cols) * (side + m),
                side,
                side,
            )
            btn = self.button(r, None, lambda p=path: self.pick(p), name=f"file_{i}", radius=24)
            btn.image = self.info[path][1]
        self.shown = files[: cols * rows]

    def pick(self, path) -> None:
        self.app.pop()
        self.on_pick(path)

    def draw_card(self, surface) -> None:
        theme.rounded(surface, self.card, theme.PANEL, 30, shadow=True)

    def draw(self, surface) -> None:
        super().draw(surface)
        for w in self.ui.widgets:  # one dot per keyframe under each tile
            name = getattr(w, "name", "")
            if name.startswith("file_"):
                n = self.info[self.shown[int(name[5:])]][0]
                for k in range(min(n, 12)):
                    x = w.rect.centerx + (k - (min(n, 12) - 1) / 2) * 14
                    theme.circle(surface, (x, w.rect.bottom - 12), 5, theme.ACCENT)
        if not self.shown:  # nothing saved yet (or nothing readable): say so, kindly
            from game.widgets.icons import icon

            img = icon("folder", self.px(120), theme.PANEL_EDGE)
            at = img.get_rect(center=(self.card.centerx, self.card.centery - self.px(30)))
            surface.blit(img, at)
            theme.text(surface, _("No saved animations yet"),
                       (self.card.centerx, at.bottom + self.px(36)), self.px(30), theme.INK_SOFT)  # fmt: skip
