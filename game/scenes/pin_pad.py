"""The PIN pad scene (kiosk): opened by a 3 s corner press; the right PIN opens the therapist
area, a wrong one just clears the dots (the game stays locked, nothing flashes).

Which PIN (:func:`pin_record`): the database's salted record when the database can be read,
else the same record kept in ``settings.json``. When neither can be read the pad refuses every
PIN and says why, for the grown-ups: it never falls back to the default PIN. Wrong PINs: after
``FREE_TRIES`` a wait that doubles (game.security.Backoff), persisted in ``pin-attempts.json``
so restarting the game does not reset it. A legacy unsalted record is re-hashed (salted
scrypt) on the first correct entry.
"""

from __future__ import annotations

import logging

import pygame

from game import security
from game.i18n import _
from game.scenes.base import Overlay
from game.widgets import theme
from game.widgets.icons import icon
from game.widgets.pinpad import PinPad

log = logging.getLogger(__name__)

BACKOFF_FILE = "pin-attempts.json"


def _storage_errors() -> tuple[type[BaseException], ...]:
    try:
        from game.storage import StorageError
    except ImportError:  # pragma: no cover - the storage package ships with the game
        return ()
    return (StorageError,)


def store_pin_record(app, record: str) -> None:
    """Write ``record`` to the database (when connected; its errors propagate) and then to the
    settings file (an OSError is logged: the database's record still holds)."""
    storage = getattr(app, "storage", None)
    if storage is not None:
        storage.set_pin_record(record)
    app.update_settings(pin_hash=record)


def pin_record(app) -> str:
    """The salted PIN record that opens the therapist area; PinUnavailable (a grown-ups'
    message) when none can be read. Mirrors the database's record into settings.json."""
    storage = getattr(app, "storage", None)
    file_record = app.settings.pin_hash
    problems = []
    db_readable = False
    if storage is not None:
        try:
            db_record = storage.pin_record()
            db_readable = True
        except _storage_errors() as exc:
            db_record = None
            problems.append(_("the database: {why}").format(why=exc))
        if db_record:
            if file_record != db_record:
                app.update_settings(pin_hash=db_record)  # the same record, for next time
            return db_record
    elif getattr(app, "storage_error", ""):
        problems.append(_("the database: {why}").format(why=app.storage_error))
    if file_record:
        return file_record
    if file_record == "" and db_readable and getattr(storage, "set_aside", None) is None:
        # A settings file from before PINs were mirrored, never changed, and a database that
        # has never had a PIN either: the documented default, written now as a real record.
        record = security.hash_pin(security.DEFAULT_PIN)
        store_pin_record(app, record)
        return record
    if file_record is None:
        problems.append(_("settings.json: its PIN record is missing or damaged"))
    else:
        problems.append(_("settings.json: no PIN was ever stored in it"))
    raise security.PinUnavailable(
        _("The PIN cannot be checked, so nothing opens: {problems}.").format(
            problems="; ".join(problems)
        )
    )


class PinPadScene(Overlay):
    name = "pin_pad"
    private_input = True  # tap positions would give the digits/letters away

    def __init__(self, app) -> None:
        self.attempts = 0
        self.backoff_path = app.data_dir / BACKOFF_FILE
        self.backoff = security.load_backoff(self.backoff_path, app.wall_clock())
        self.message = ""
        super().__init__(app)
        self._check_record()

    def _check_record(self) -> str | None:
        try:
            record = pin_record(self.app)
        except security.PinUnavailable as exc:
            self.message = str(exc)
            log.warning("PIN pad: %s", exc)
            return None
        except _storage_errors() as exc:  # writing the first record failed
            self.message = _("The PIN cannot be checked right now: {why}").format(why=exc)
            return None
        self.message = ""
        return record

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        pw = min(self.px(420), w - 40)
        ph = min(self.px(560), h - 40)
        self.card = pygame.Rect(w // 2 - pw // 2, h // 2 - ph // 2, pw, ph)
        self.pad = PinPad(self.card, self.submit, app=self.app)
        self.ui.add(self.pad)
        b = self.px(72)
        self.button(
            pygame.Rect(self.card.right - b // 2, self.card.top - b // 2, b, b),
            "close",
            self.app.pop,
            name="close",
            radius=b // 2,
        )

    def wait_left(self) -> float:
        return self.backoff.wait_left(self.app.wall_clock())

    def submit(self, digits: str) -> None:
        if self.wait_left() > 0:  # locked: this PIN is not even looked at
            self.app.sounds.play("soft")
            return
        record = self._check_record()
        if record is None:
            self.app.sounds.play("soft")
            return
        if security.verify_pin(digits, record):
            self._succeeded(digits, record)
            self.app.pop()
            self.app.open_therapist_area()
            return
        self.attempts += 1
        self.backoff = self.backoff.failed(self.app.wall_clock())
        security.save_backoff(self.backoff_path, self.backoff)
        self.app.event_log.record(
            "kiosk_locked_attempt", via="pin", wait_s=round(self.wait_left(), 1)
        )
        self.app.sounds.play("soft")

    def _succeeded(self, digits: str, record: str) -> None:
        if self.backoff.failures:
            self.backoff = security.Backoff()
            security.save_backoff(self.backoff_path, self.backoff)
        if security.needs_rehash(record):
            try:
                store_pin_record(self.app, security.hash_pin(digits))
                log.info("PIN record re-hashed (salted scrypt)")
            except _storage_errors() as exc:  # try again at the next correct entry
                log.warning("PIN record not re-hashed yet: %s", exc)

    def status_text(self) -> str:
        if self.message:
            return self.message
        left = self.wait_left()
        if left > 0:
            s = int(left + 0.999)
            return _("Too many wrong PINs. Try again in {m}:{s:02d}").format(m=s // 60, s=s % 60)
        return ""

    def draw(self, surface) -> None:
        super().draw(surface)
        img = icon("lock", self.px(36), theme.INK_SOFT)
        surface.blit(img, (self.card.x + self.px(22), self.card.y + self.px(22)))
        msg = self.status_text()
        if msg:
            self._draw_message(surface, msg)

    def _draw_message(self, surface, msg: str) -> None:
        """A small grown-ups' note under the pad (or over its top when there is no room)."""
        w, h = self.size
        size = max(16, self.px(20))
        f = theme.font(size, bold=False)
        width = min(w - 40, self.px(760))
        lines, line = [], ""
        for word in msg.split():
            trial = f"{line} {word}".strip()
            if f.size(trial)[0] > width - 24 and line:
                lines.append(line)
                line = word
            else:
                line = trial
        lines.append(line)
        lh = f.get_linesize()
        box = pygame.Rect(0, 0, width, lh * len(lines) + 16)
        box.centerx = w // 2
        box.top = self.card.bottom + 8
        if box.bottom > h - 4:
            box.bottom = h - 4
        theme.rounded(surface, box, theme.PANEL, 14, shadow=True)
        for i, text in enumerate(lines):
            img = f.render(text, True, theme.INK)
            surface.blit(img, (box.centerx - img.get_width() // 2, box.top + 8 + i * lh))
