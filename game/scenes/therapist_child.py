"""One child's profile: start a session, progress report, rename, photo consent, language,
archive, delete (which first says exactly what will be removed)."""

from __future__ import annotations

import logging

import pygame

from game import i18n
from game.i18n import _, ngettext
from game.scenes.base import Overlay
from game.scenes.therapist import TherapistScene
from game.widgets import theme

log = logging.getLogger(__name__)


class ChildProfileScene(TherapistScene):
    name = "therapist_child"

    def __init__(self, app, child_id: int) -> None:
        self.child_id = child_id
        self.captions: list = []
        self.gone = False
        self._child = None
        super().__init__(app)

    @property
    def child(self):
        return self.storage.child(self.child_id)

    def heading(self) -> str:
        c = self._child
        if c is None:
            return ""
        return c.display_name + ("  " + _("(archived)") if c.archived else "")

    def build(self) -> None:
        from game.storage import NotFound

        self.ui.widgets.clear()
        w, h = self.size
        self.top_bar()
        try:
            c = self._child = self.child
        except NotFound:  # deleted (here or on another device sharing the database)
            self.gone = True
            return
        b = self.px(150)
        gap = self.px(24)
        actions = [
            ("play", _("Start session"), self.start_session, "start_session", theme.GREEN_SOFT),
            ("star", _("Progress"), self.report, "report", theme.ACCENT_SOFT),
            ("pencil", _("Rename"), self.rename, "rename", theme.PANEL),
        ]
        x0 = w // 2 - (len(actions) * b + (len(actions) - 1) * gap) // 2
        y = self.px(130)
        for i, (ic, label, fn, name, fill) in enumerate(actions):
            self.button(
                pygame.Rect(x0 + i * (b + gap), y, b, b), ic, fn, label=label, name=name, fill=fill
            )
        y2 = y + b + self.px(50)
        lang = c.language.upper() if c.language else "—"
        settings = [
            ("camera", _("Photos"), self.toggle_photos, "photos", c.settings.photo_consent),
            (None, lang, self.cycle_language, "language", False),
            (
                "folder",
                _("Unarchive") if c.archived else _("Archive"),
                self.toggle_archive,
                "archive",
                c.archived,
            ),
            ("trash", _("Delete"), self.ask_delete, "delete", False),
        ]
        x0 = w // 2 - (len(settings) * b + (len(settings) - 1) * gap) // 2
        self.captions = []
        for i, (ic, label, fn, name, on) in enumerate(settings):
            fill = theme.PEACH_SOFT if name == "delete" else theme.PANEL
            r = pygame.Rect(x0 + i * (b + gap), y2, b, b)
            bt = self.button(r, ic, fn, label=label, name=name, fill=fill)
            bt.toggled = on
            if name == "photos":
                self.captions.append((r, _("allowed") if on else _("not allowed")))
            elif name == "language":
                self.captions.append((r, _("Language")))

    def enter(self) -> None:
        self.build()
        if self.gone:
            self.app.pop()

    # ----------------------------------------------------------------------------- actions

    def start_session(self) -> None:
        from game.scenes.therapist_session import SessionSetupScene

        self.app.push(SessionSetupScene(self.app, self.child_id))

    def report(self) -> None:
        from game.scenes.therapist_report import ReportScene

        self.app.push(ReportScene(self.app, self.child_id))

    def rename(self) -> None:
        from game.scenes.therapist_name import NameEntryScene

        def done(name: str) -> None:
            self.storage.rename_child(self.child_id, name)

        self.app.push(NameEntryScene(self.app, _("New name"), self.child.display_name, done))

    def toggle_photos(self) -> None:
        from dataclasses import replace

        c = self.child
        self.storage.set_child_settings(
            c.id, replace(c.settings, photo_consent=not c.settings.photo_consent)
        )
        self.status = (
            _("Photos of this child may be saved")
            if not c.settings.photo_consent
            else _("Photos will not be saved; the ones kept were deleted")
        )
        self.build()

    def cycle_language(self) -> None:
        order = [None, *i18n.LANGUAGES]
        cur = self.child.language
        nxt = order[(order.index(cur) + 1) % len(order)] if cur in order else None
        self.storage.set_child_language(self.child_id, nxt)
        self.build()

    def toggle_archive(self) -> None:
        c = self.child
        self.storage.archive_child(c.id, not c.archived)
        self.status = _("Archived: hidden from the list, nothing deleted") if not c.archived else ""
        self.build()

    def ask_delete(self) -> None:
        self.app.push(DeleteChildScene(self.app, self.child_id))

    def draw(self, surface) -> None:
        super().draw(surface)
        for r, text in self.captions:
            theme.text(
                surface, text, (r.centerx, r.bottom + self.px(20)), self.px(22), theme.INK_SOFT
            )


class DeleteChildScene(Overlay):
    """Says what deleting removes, then does it only on a second, explicit tap."""

    name = "therapist_delete"

    def __init__(self, app, child_id: int) -> None:
        self.child_id = child_id
        storage = app.storage
        self.child = storage.child(child_id)
        self.footprint = storage.child_footprint(child_id)
        from game.storage.files import child_files

        self.exports = len(child_files(app.data_dir, child_id, "exports"))
        self.timeline_files = len(child_files(app.data_dir, child_id, "timelines"))
        super().__init__(app)

    @property
    def animations(self) -> int:
        return self.footprint.timelines + self.timeline_files

    def lines(self) -> list[str]:
        f = self.footprint
        return [
            _("Delete {name}?").format(name=self.child.display_name),
            _("This removes the profile and everything kept about this child:"),
            ", ".join(
                (
                    ngettext("{n} session", "{n} sessions", f.sessions).format(n=f.sessions),
                    ngettext("{n} attempt", "{n} attempts", f.attempts).format(n=f.attempts),
                    ngettext("{n} logged action", "{n} logged actions", f.events).format(
                        n=f.events
                    ),
                )
            ),
            ", ".join(
                (
                    ngettext("{n} saved pose", "{n} saved poses", f.poses).format(n=f.poses),
                    ngettext("{n} animation", "{n} animations", self.animations).format(
                        n=self.animations
                    ),
                    ngettext("{n} photo", "{n} photos", f.photos).format(n=f.photos),
                    ngettext("{n} exported file", "{n} exported files", self.exports).format(
                        n=self.exports
                    ),
                )
            ),
            _("This cannot be undone."),
        ]

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        cw, ch = min(self.px(820), w - 40), min(self.px(460), h - 40)
        self.card = pygame.Rect(w // 2 - cw // 2, h // 2 - ch // 2, cw, ch)
        b = self.px(110)
        y = self.card.bottom - b - self.px(24)
        self.button(
            pygame.Rect(self.card.centerx - b - self.px(30), y, b, b),
            "back",
            self.app.pop,
            label=_("Keep"),
            name="keep",
            fill=theme.GREEN_SOFT,
        )
        self.button(
            pygame.Rect(self.card.centerx + self.px(30), y, b, b),
            "trash",
            self.confirm,
            label=_("Delete"),
            name="confirm_delete",
            fill=theme.PEACH_SOFT,
        )

    def confirm(self) -> None:
        from game.storage import StorageError
        from game.storage.files import remove_child_files

        try:
            self.app.storage.delete_child(self.child_id)
        except StorageError as exc:
            log.warning("delete failed: %s", exc)
            self.app.pop()  # nothing was deleted (one transaction); the profile stays
            return
        remove_child_files(self.app.data_dir, self.child_id)
        runner = self.app.state.get("therapist_session")
        if runner is not None and runner.child.id == self.child_id:
            runner.ended = True
            if runner.event_log is not None:
                runner.event_log.bind(child_id=None, session_id=None, attempt_id=None)
            self.app.state.pop("therapist_session", None)
            self.app.forget_child()
        self.app.pop()  # the profile beneath sees the child gone and closes too

    def draw_card(self, surface) -> None:
        theme.rounded(surface, self.card, theme.PANEL, 28, shadow=True)
        y = self.card.top + self.px(44)
        for i, line in enumerate(self.lines()):
            size = self.px(34) if i == 0 else self.px(25)
            size = theme.fit_text(line, self.card.w - 40, size)
            theme.text(surface, line, (self.card.centerx, y), size)
            y += self.px(46) if i == 0 else self.px(36)
