"""Choosing a photo file for Mimic your picture: big thumbnails of the image files in the photo
folders (``$BUILDAFACE_PHOTOS_DIR``, ``<data dir>/photos``, the user's Pictures folder) and a
sample photo when scikit-image is installed; tap one."""

from __future__ import annotations

from pathlib import Path

import pygame

from game.camera.photo import SAMPLE, sample_photo
from game.camera.photo_files import list_photos, photo_folders, thumbnail
from game.camera.worker import Job
from game.i18n import _
from game.scenes.base import UIScene
from game.widgets.camera_view import draw_card, draw_wrapped


class PhotoPickerScene(UIScene):
    """Big thumbnails of the photos on this computer (and the sample photo); tap one."""

    name = "mimic_picker"
    COLS, ROWS = 4, 2

    def __init__(self, app, on_file, *, threaded: bool = True, folders=None) -> None:
        self.on_file = on_file
        self.threaded = threaded
        self.folders = list(folders) if folders is not None else photo_folders(app)
        self.items: list = list_photos(self.folders)
        if sample_photo() is not None:
            self.items.append(SAMPLE)
        self.page = 0
        self.thumbs: dict = {}
        self.jobs: dict = {}
        super().__init__(app)

    @property
    def per_page(self) -> int:
        return self.COLS * self.ROWS

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        m = self.px(16)
        b = self.px(72)
        self.back_button(m, b)
        top = b + 2 * m
        gw = w - 2 * (b + 2 * m)
        gh = h - top - m
        tw = (gw - (self.COLS - 1) * m) // self.COLS
        th = min((gh - (self.ROWS - 1) * m) // self.ROWS, tw * 3 // 4)
        self.tile_size = (tw, th)
        x0 = (w - (self.COLS * tw + (self.COLS - 1) * m)) // 2
        self.tiles = []
        start = self.page * self.per_page
        for k, item in enumerate(self.items[start : start + self.per_page]):
            r = pygame.Rect(x0 + (k % self.COLS) * (tw + m), top + (k // self.COLS) * (th + m),
                            tw, th)  # fmt: skip
            btn = self.button(r, "face", lambda it=item: self.choose(it), name=f"photo_{k}",
                              radius=18, icon_scale=0.4)  # fmt: skip
            btn.image = self.thumbs.get(item)
            self.tiles.append((item, btn))
        mid = top + gh // 2 - b // 2
        self.prev_button = self.button(pygame.Rect(m, mid, b, b), "back", self.prev_page,
                                       name="prev_page")  # fmt: skip
        self.next_button = self.button(pygame.Rect(w - m - b, mid, b, b), "next",
                                       self.next_page, name="next_page")  # fmt: skip
        self.prev_button.visible = self.page > 0
        self.next_button.visible = start + self.per_page < len(self.items)
        self._load_page()

    def _load_page(self) -> None:
        for item, _btn in self.tiles:
            if item not in self.thumbs and item not in self.jobs:
                self.jobs[item] = Job(thumbnail, item, self.tile_size, threaded=self.threaded)

    def prev_page(self) -> None:
        self.page = max(0, self.page - 1)
        self.build()

    def next_page(self) -> None:
        if (self.page + 1) * self.per_page < len(self.items):
            self.page += 1
            self.build()

    def choose(self, item) -> None:
        self.app.event_log.record(
            "photo_chosen", mode="mimic", photo="sample" if item == SAMPLE else Path(item).name
        )
        self.app.pop()
        self.on_file(item)

    def update(self, dt: float) -> None:
        super().update(dt)
        for item, job in list(self.jobs.items()):
            if job.done:
                del self.jobs[item]
                if job.result is not None:
                    img = job.result
                    surf = pygame.image.frombuffer(img.tobytes(), img.shape[1::-1], "RGB").copy()
                    self.thumbs[item] = surf
                    for it, btn in self.tiles:
                        if it == item:
                            btn.image = surf

    def draw(self, surface) -> None:
        self.draw_background(surface)
        w, _h = self.size
        if not self.items:
            folder = str(self.folders[0]) if self.folders else ""
            r = pygame.Rect(0, 0, min(w - 80, self.px(760)), self.px(360))
            r.center = (w // 2, self.size[1] // 2)
            draw_card(surface, r, _("No photos yet. Put some photos in this folder: {folder}").format(
                folder=folder), "folder", self.s)  # fmt: skip
        else:
            draw_wrapped(surface, _("Choose a photo"), pygame.Rect(self.px(110), 0, w - self.px(220), 10),
                         self.px(52), self.s, 36)  # fmt: skip
        self.ui.draw(surface)
