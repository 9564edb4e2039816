"""A child's progress report: the charts of game.reports drawn into the game, exported as
PNG, PDF and CSV into the data folder's ``exports`` directory (never off the machine)."""

from __future__ import annotations

import logging
import re
import shutil
import time
from pathlib import Path

import pygame

from game import reports
from game.i18n import _
from game.scenes.therapist import TherapistScene
from game.widgets import theme

log = logging.getLogger(__name__)


def export_stem(name: str, t: float) -> str:
    """A file name for ``name`` (letters, digits, dashes) plus the UTC date and time."""
    safe = re.sub(r"[^\w-]+", "-", name, flags=re.UNICODE).strip("-") or "child"
    return f"{safe}-{time.strftime('%Y%m%d-%H%M%S', time.gmtime(t))}"


def export_dir(app, child_id: int) -> Path:
    """Where a child's exports go: one folder per child, so deleting the child removes them."""
    return Path(app.data_dir) / "exports" / f"child-{child_id}"


def exported_files(app, child_id: int) -> list[Path]:
    folder = export_dir(app, child_id)
    return sorted(p for p in folder.rglob("*") if p.is_file()) if folder.exists() else []


def delete_exports(app, child_id: int) -> int:
    files = exported_files(app, child_id)
    shutil.rmtree(export_dir(app, child_id), ignore_errors=True)
    return len(files)


class ReportScene(TherapistScene):
    name = "therapist_report"

    def __init__(self, app, child_id: int) -> None:
        self.child_id = child_id
        self.progress = reports.child_progress(app.storage, child_id)
        self.image: pygame.Surface | None = None
        self.exported: list = []
        super().__init__(app)

    def heading(self) -> str:
        return _("Progress of {name}").format(name=self.progress.child)

    def chart_rect(self) -> pygame.Rect:
        w, h = self.size
        top = self.px(100)
        side = self.px(150)
        return pygame.Rect(self.px(20), top, w - side - self.px(40), h - top - self.px(60))

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        self.top_bar()
        b = self.px(110)
        x = w - b - self.px(24)
        for i, (kind, label) in enumerate((("png", "PNG"), ("pdf", "PDF"), ("csv", "CSV"))):
            r = pygame.Rect(x, self.px(110) + i * (b + self.px(20)), b, b)
            self.button(
                r, "disk", lambda k=kind: self.export(k), label=label, name=f"export_{kind}"
            )
        self.image = None  # re-rendered at the new size on the next draw

    def render(self) -> pygame.Surface:
        r = self.chart_rect()
        rgba = reports.render_rgba(self.progress, (r.w, r.h), title=False)
        return pygame.image.frombuffer(rgba.tobytes(), (r.w, r.h), "RGBA").copy()

    def export(self, kind: str) -> None:
        folder = export_dir(self.app, self.child_id)
        # the file name names the child by id, never by name (a folder listing, a USB stick)
        stem = export_stem(f"child-{self.child_id}-report", self.app.wall_clock())
        try:
            if kind == "png":
                path = reports.save_png(self.progress, folder / f"{stem}.png")
            elif kind == "pdf":
                path = reports.save_pdf(self.progress, folder / f"{stem}.pdf")
            else:
                path = reports.export_csv(self.progress, folder / f"{stem}.csv")
        except OSError as exc:
            log.warning("export failed: %s", exc)
            self.status = _("Could not save the file: {reason}").format(reason=exc.strerror or "")
            return
        self.exported.append(path)
        self.status = _("Saved: {path}").format(path=str(path))

    def draw(self, surface) -> None:
        super().draw(surface)
        r = self.chart_rect()
        if self.image is None or self.image.get_size() != r.size:
            self.image = self.render()
        theme.rounded(surface, r.inflate(8, 8), theme.WHITE, 12)
        surface.blit(self.image, r)
