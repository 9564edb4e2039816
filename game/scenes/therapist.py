"""The therapist area (behind the kiosk corner gesture + PIN): the children's profiles.

:func:`install` connects a running :class:`~game.app.App` to the storage: it opens the database
(``$BUILDAFACE_DB_URL`` or the SQLite file in the data dir), moves the interaction log into it,
registers this scene as the therapist area and makes the kiosk PIN pad check the PIN stored
(salted) in the database. A database that cannot be opened never stops the game: the area then
only shows why, and the game keeps its JSON-lines log.

Scenes: :class:`TherapistHomeScene` (this file) -> therapist_child (profile, rename, archive,
delete) -> therapist_session (start a session) / therapist_report (charts, export);
therapist_pin (change the PIN); therapist_name (on-screen keyboard).
"""

from __future__ import annotations

import logging
import types

import pygame

from game import i18n
from game.app import register_therapist_area
from game.i18n import _
from game.scenes.base import UIScene
from game.scenes.pin_pad import PinPadScene
from game.widgets import theme

log = logging.getLogger(__name__)

PAGE = 7  # child tiles per page (plus the "new child" tile)


# The game's own connection runs on the game loop's thread: a write waits at most this long
# for a lock another program holds (then a calm "cannot be reached" line). The child's play is
# written by the writer thread, on its own connection, which waits and retries as long as needed.
GAME_BUSY_TIMEOUT_S = 0.1
WRITER_BUSY_TIMEOUT_S = 2.0  # then the writer reports "unavailable" and retries


def install(app, storage=None, background: bool | None = None):
    """Connect ``app`` to ``storage`` (opened here when None). Returns the storage or None.

    ``background`` (default: when the storage is opened here, as the game does): the
    interaction log, attempts and photos are written by a writer thread
    (game/storage/writer.py); otherwise at once, on the caller's thread (tests, tools)."""
    from game.storage import StorageError, open_storage
    from game.storage.eventlog import StorageEventLog
    from game.storage.writer import BackgroundWriter

    app.storage_error = ""
    if background is None:
        background = storage is None
    if storage is None:
        try:
            storage = open_storage(data_dir=app.data_dir, busy_timeout=GAME_BUSY_TIMEOUT_S)
        except StorageError as exc:
            log.warning("therapist area without a database: %s", exc)
            app.storage_error = str(exc)
            storage = None
    app.storage = storage
    if storage is not None:
        old = app.event_log
        writer = (
            BackgroundWriter(lambda: storage.companion(WRITER_BUSY_TIMEOUT_S))
            if background
            else None
        )
        app.event_log = StorageEventLog(storage, app.wall_clock, writer=writer)
        app.storage_indicator = types.MethodType(draw_storage_indicator, app)
        try:
            old.close()
        except OSError as exc:
            log.warning("closing the old interaction log: %s", exc)
    register_therapist_area(TherapistHomeScene)

    def open_pin_pad(self) -> None:
        if not isinstance(self.top, PinPadScene):
            self.push(StoragePinPadScene(self))

    app.open_pin_pad = types.MethodType(open_pin_pad, app)
    return storage


def draw_storage_indicator(app, surface) -> None:
    """A small grown-ups' sign (an orange dot in the bottom-left corner) while the child's
    play waits in memory for the database (full disk, a lock held by another program, a
    server away); the reason is in the log and the therapist area."""
    writer = getattr(getattr(app, "event_log", None), "writer", None)
    if writer is None or not writer.unavailable:
        return
    h = surface.get_height()
    c = (12, h - 12)  # in the very corner, clear of every scene's buttons
    theme.circle(surface, c, 9, theme.PANEL)
    theme.circle(surface, c, 6, STORAGE_WAIT_COLOR)


STORAGE_WAIT_COLOR = (232, 150, 60)


def check_pin(app, digits: str) -> bool:
    """The database's salted PIN record when one can be read, else the same record kept in
    the game settings; False when neither can be read (game/scenes/pin_pad.py)."""
    from game.scenes.pin_pad import pin_record
    from game.security import PinUnavailable, verify_pin

    try:
        return verify_pin(digits, pin_record(app))
    except PinUnavailable:
        return False


class StoragePinPadScene(PinPadScene):
    """The game's PIN pad while the therapist area is connected (the same checks)."""


class TherapistScene(UIScene):
    """Shared look of the therapist scenes: a title, a back button, a status line."""

    title = ""

    def __init__(self, app) -> None:
        self.status = ""
        super().__init__(app)

    @property
    def storage(self):
        return getattr(self.app, "storage", None)

    def unavailable(self, exc: Exception) -> None:
        log.warning("%s: %s", self.name, exc)
        self.status = _("The database cannot be reached right now; nothing was changed.")

    def guarded(self, fn):
        """``fn`` with database failures turned into a calm status line (never a crash)."""
        from game.storage import StorageError

        def call(*args, **kwargs):
            try:
                return fn(*args, **kwargs)
            except StorageError as exc:
                self.unavailable(exc)
                return None

        return call

    def button(self, rect, icon_name, on_tap=None, label="", **kw):
        return super().button(
            rect, icon_name, self.guarded(on_tap) if on_tap else None, label, **kw
        )

    def layout(self, size) -> None:
        from game.storage import StorageError

        try:
            super().layout(size)
        except StorageError as exc:
            self.unavailable(exc)

    def top_bar(self) -> None:
        m, b = self.px(20), self.px(72)
        self.back_button(m, b)

    def heading(self) -> str:
        return self.title

    def draw(self, surface) -> None:
        super().draw(surface)
        w, _h = self.size
        theme.text(surface, self.heading(), (w // 2, self.px(56)), self.px(44))
        if self.status:
            theme.text(
                surface, self.status, (w // 2, self.size[1] - self.px(28)), self.px(24), theme.INK
            )


class TherapistHomeScene(TherapistScene):
    name = "therapist"

    def __init__(self, app) -> None:
        self.page = 0
        self.show_archived = False
        i18n.set_language(app.settings.language)  # the therapist's language, not a child's
        super().__init__(app)

    def heading(self) -> str:
        return _("Therapist area")

    def children(self):
        if self.storage is None:
            return []
        return self.storage.children(include_archived=self.show_archived)

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        m, b = self.px(20), self.px(72)
        self.top_bar()
        x = w - m - b
        self.button(
            pygame.Rect(x, m, b, b), "exit", self.app.quit, name="leave", fill=theme.PEACH_SOFT
        )
        x -= b + m
        if self.storage is not None:
            self.button(pygame.Rect(x, m, b, b), "lock", self.change_pin, name="pin")
            x -= b + m
        sound = "sound_on" if self.app.sounds.enabled else "sound_off"
        self.button(pygame.Rect(x, m, b, b), sound, self.toggle_sound, name="sound")
        x -= b + m
        self.button(
            pygame.Rect(x, m, b, b),
            None,
            self.toggle_language,
            label=i18n.language().upper(),
            name="language",
        )
        if self.storage is None:
            return
        kids = self.children()
        pages = max(1, -(-len(kids) // PAGE))
        self.page = min(self.page, pages - 1)
        cols, rows = 4, 2
        top = self.px(120)
        bottom = h - self.px(130)
        gap = self.px(20)
        tile_w = min(self.px(230), (w - 2 * (m + b + gap) - (cols - 1) * gap) // cols)
        tile_h = min(self.px(200), (bottom - top - (rows - 1) * gap) // rows)
        x0 = w // 2 - (cols * tile_w + (cols - 1) * gap) // 2
        tiles = [None, *kids[self.page * PAGE : (self.page + 1) * PAGE]]
        for i, child in enumerate(tiles):
            r = pygame.Rect(
                x0 + (i % cols) * (tile_w + gap), top + (i // cols) * (tile_h + gap), tile_w, tile_h
            )
            if child is None:
                self.button(
                    r,
                    "plus",
                    self.new_child,
                    label=_("New child"),
                    name="new_child",
                    fill=theme.GREEN_SOFT,
                )
            else:
                b_ = self.button(
                    r,
                    "person",
                    lambda c=child: self.open_child(c.id),
                    label=child.display_name,
                    name=f"child_{child.id}",
                    fill=theme.PANEL if not child.archived else theme.BG,
                )
                b_.icon_scale = 0.5
        if pages > 1:
            prev = self.button(
                pygame.Rect(m, h // 2 - b // 2, b, b), "back", self.prev_page, name="prev_page"
            )
            nxt = self.button(
                pygame.Rect(w - m - b, h // 2 - b // 2, b, b),
                "next",
                self.next_page,
                name="next_page",
            )
            prev.enabled = self.page > 0
            nxt.enabled = self.page < pages - 1
        runner = self.app.state.get("therapist_session")
        if runner is not None and not runner.ended:
            self.button(
                pygame.Rect(
                    w - self.px(70) - self.px(220), h - self.px(110), self.px(220), self.px(64)
                ),
                None,
                self.end_session,
                label=_("End session"),
                name="end_session",
                fill=theme.PEACH_SOFT,
            )
        arch = self.button(
            pygame.Rect(w // 2 - self.px(170), h - self.px(110), self.px(340), self.px(64)),
            None,
            self.toggle_archived,
            label=_("Show archived profiles"),
            name="show_archived",
        )
        arch.toggled = self.show_archived

    # ----------------------------------------------------------------------------- actions

    def back(self) -> None:
        self.app.pop()

    def toggle_sound(self) -> None:
        self.app.set_sound(not self.app.sounds.enabled)
        self.build()

    def toggle_language(self) -> None:
        langs = i18n.LANGUAGES
        nxt = langs[(langs.index(i18n.language()) + 1) % len(langs)]
        self.app.update_settings(language=nxt)
        i18n.set_language(nxt)
        self.build()

    def end_session(self) -> None:
        runner = self.app.state.pop("therapist_session", None)
        if runner is not None and not runner.ended:
            runner.end()
            self.status = _("Session ended for {name}").format(name=runner.child.display_name)
        self.app.forget_child()  # nothing of the child waits under the grown-ups' area
        self.build()

    def toggle_archived(self) -> None:
        self.show_archived = not self.show_archived
        self.page = 0
        self.build()

    def prev_page(self) -> None:
        self.page = max(0, self.page - 1)
        self.build()

    def next_page(self) -> None:
        self.page += 1
        self.build()

    def new_child(self) -> None:
        from game.scenes.therapist_name import NameEntryScene

        def create(name: str) -> None:
            child = self.storage.create_child(name, now=self.app.wall_clock())
            self.status = _("Profile created: {name}").format(name=child.display_name)

        self.app.push(NameEntryScene(self.app, _("Name or pseudonym"), "", create))

    def open_child(self, child_id: int) -> None:
        from game.scenes.therapist_child import ChildProfileScene

        self.app.push(ChildProfileScene(self.app, child_id))

    def change_pin(self) -> None:
        from game.scenes.therapist_pin import ChangePinScene

        self.app.push(ChangePinScene(self.app))

    def enter(self) -> None:
        i18n.set_language(self.app.settings.language)
        self.build()

    def draw(self, surface) -> None:
        super().draw(surface)
        w, h = self.size
        if self.storage is None:
            msg = _("The database could not be opened; profiles and reports are unavailable.")
            theme.text(surface, msg, (w // 2, h // 2 - self.px(20)), self.px(28))
            detail = getattr(self.app, "storage_error", "")[:110]
            theme.text(surface, detail, (w // 2, h // 2 + self.px(20)), self.px(20), theme.INK_SOFT)
            return
        sa = self.storage.set_aside
        if sa is not None and not self.status:
            msg = _("A damaged database was set aside (nothing deleted): {path}").format(
                path=sa.moved_to
            )
            size = theme.fit_text(msg, w - 40, self.px(22))
            theme.text(surface, msg, (w // 2, self.px(108)), size, theme.INK_SOFT)
        runner = self.app.state.get("therapist_session")
        if runner is not None and not runner.ended:
            msg = _("Session running for {name}").format(name=runner.child.display_name)
            theme.text(surface, msg, (w // 2, h - self.px(140)), self.px(22), theme.INK_SOFT)
