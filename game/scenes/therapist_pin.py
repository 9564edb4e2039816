"""Change the therapist PIN: type it twice on the PIN pad; stored as a salted hash."""

from __future__ import annotations

import pygame

from game.i18n import _
from game.scenes.therapist import TherapistScene
from game.security import PinError, validate_pin
from game.widgets.pinpad import PinPad


class ChangePinScene(TherapistScene):
    name = "therapist_pin"
    private_input = True  # tap positions would give the digits/letters away

    def __init__(self, app) -> None:
        self.first: str | None = None
        self.done = False
        super().__init__(app)

    def heading(self) -> str:
        if self.done:
            return _("PIN changed")
        return _("Type the new PIN") if self.first is None else _("Type the new PIN again")

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        self.top_bar()
        pw = min(self.px(400), w - 40)
        ph = min(self.px(540), h - self.px(130))
        self.pad = PinPad(
            pygame.Rect(w // 2 - pw // 2, self.px(100), pw, ph), self.submit, app=self.app
        )
        self.ui.add(self.pad)

    def submit(self, digits: str) -> None:
        try:
            validate_pin(digits)
        except PinError:
            self.status = _("A PIN has 4 to 8 digits")
            return
        if self.first is None:
            self.first = digits
            self.status = ""
            return
        if digits != self.first:
            self.first = None
            self.status = _("The two PINs were different; start again")
            return
        from game.scenes.pin_pad import store_pin_record
        from game.security import hash_pin
        from game.storage import StorageError

        record = hash_pin(digits)  # the same salted record in the database and settings.json
        try:
            store_pin_record(self.app, record)
        except StorageError:
            self.first = None
            self.status = _("The database cannot be reached right now; the PIN was not changed.")
            return
        self.done = True
        self.status = _("The new PIN opens the therapist area from now on")
        self.app.event_log.record("pin_changed")
