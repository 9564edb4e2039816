"""Start a session for a child: modes, emotions, difficulty (the score that counts as a
match), length, idle timeout, sound and music, whether photos may be saved."""

from __future__ import annotations

import pygame

import game.scenes.become_tile  # noqa: F401  (registers the "become" icon)
from game import i18n
from game.i18n import _
from game.reports import emotion_label, mode_label
from game.scenes.therapist import TherapistScene
from game.storage.models import EMOTIONS, MODES, SessionConfig
from game.widgets import theme
from game.widgets.slider import Slider

EMOTION_ICONS = {
    "happy": "face_joy",
    "sad": "face_sadness",
    "angry": "face_anger",
    "surprised": "face_surprise",
    "afraid": "face_fear",
    "disgusted": "face_disgust",
    "neutral": "face_neutral",
}
MODE_ICONS = {"build": "draw_on_panel", "mimic": "face", "mirror": "camera", "become": "become"}
# (field, lo, hi, step)
SLIDERS = (("difficulty", 30, 95, 5), ("length_min", 5, 60, 5), ("idle_timeout_min", 1, 30, 1))


class SessionSetupScene(TherapistScene):
    name = "therapist_session"

    def __init__(self, app, child_id: int) -> None:
        self.child_id = child_id
        self.child = app.storage.child(child_id)  # read once, not at every frame
        last = app.storage.sessions(child_id)
        base = last[-1].config if last else SessionConfig()
        self.values = base.to_dict()
        self.values["sound"] = app.sounds.enabled
        self.sliders: dict[str, Slider] = {}
        super().__init__(app)

    def heading(self) -> str:
        return _("New session for {name}").format(name=self.child.display_name)

    def slider_label(self, field: str) -> str:
        v = self.values[field]
        if field == "difficulty":
            return _("Match score: {score}").format(score=round(v))
        if field == "length_min":
            return _("Session length: {minutes} min").format(minutes=round(v))
        return _("Back to the start screen after {minutes} min idle").format(minutes=round(v))

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        self.top_bar()
        m = self.px(40)
        gap = self.px(14)
        tb = self.px(96)
        y = self.px(104)
        for i, mode in enumerate(MODES):
            r = pygame.Rect(m + i * (tb + gap), y, tb, tb)
            bt = self.button(
                r,
                MODE_ICONS[mode],
                lambda mo=mode: self.toggle("modes", mo),
                label=mode_label(mode),
                name=f"mode_{mode}",
            )
            bt.toggled = mode in self.values["modes"]
        flags = (("sound", "sound_on"), ("music", "music_on"), ("photos_allowed", "camera"))
        labels = {"sound": _("Sound"), "music": _("Music"), "photos_allowed": _("Photos")}
        for i, (field, ic) in enumerate(flags):
            r = pygame.Rect(w - m - (len(flags) - i) * (tb + gap) + gap, y, tb, tb)
            bt = self.button(
                r, ic, lambda f=field: self.toggle_flag(f), label=labels[field], name=field
            )
            bt.toggled = bool(self.values[field])
            if field == "photos_allowed" and not self.child.settings.photo_consent:
                bt.enabled = False
                bt.toggled = False
        y2 = y + tb + self.px(22)
        for i, emo in enumerate(EMOTIONS):
            r = pygame.Rect(m + i * (tb + gap), y2, tb, tb)
            bt = self.button(
                r,
                EMOTION_ICONS[emo],
                lambda e=emo: self.toggle("emotions", e),
                label=emotion_label(emo),
                name=f"emotion_{emo}",
            )
            bt.toggled = emo in self.values["emotions"]
        sy = y2 + tb + self.px(56)
        b = self.px(130)
        sw = min(self.px(640), w - 2 * m - b - self.px(40))
        self.sliders = {}
        for i, (field, lo, hi, step) in enumerate(SLIDERS):
            r = pygame.Rect(m, sy + i * self.px(92), sw, self.px(60))
            sl = Slider(
                r,
                lo,
                hi,
                min(hi, max(lo, self.values[field])),
                on_change=lambda v, f=field, st=step: self.set_value(f, v, st),
                vertical=False,
            )
            self.ui.add(sl)
            self.sliders[field] = sl
        self.button(
            pygame.Rect(w - m - b, h - b - self.px(50), b, b),
            "play",
            self.start,
            label=_("Start"),
            name="start",
            fill=theme.GREEN_SOFT,
        )

    def toggle(self, key: str, item: str) -> None:
        items = list(self.values[key])
        if item in items:
            if len(items) > 1:  # at least one mode and one emotion stay chosen
                items.remove(item)
        else:
            order = MODES if key == "modes" else EMOTIONS
            items = [x for x in order if x in items or x == item]
        self.values[key] = items
        self.build()

    def toggle_flag(self, field: str) -> None:
        self.values[field] = not self.values[field]
        self.build()

    def set_value(self, field: str, v: float, step: float) -> None:
        self.values[field] = float(round(v / step) * step)

    def config(self) -> SessionConfig:
        return SessionConfig.from_dict(self.values)

    def start(self) -> None:
        from game.storage.session import SessionRunner

        config = self.config()
        old = self.app.state.get("therapist_session")
        if old is not None and not old.ended:
            old.end()
        self.app.forget_child()  # the next child starts from nothing of the last one's
        child = self.child = self.storage.child(self.child_id)
        log = getattr(self.app.event_log, "bind", None) and self.app.event_log
        runner = SessionRunner.start(
            self.storage,
            child,
            config,
            log,
            self.app.wall_clock,
            device="kiosk" if self.app.kiosk else "",
        )
        self.app.state["therapist_session"] = runner
        if child.avatar:
            self.app.state["character"] = child.avatar
        self.app.set_sound(config.sound)
        self.app.update_settings(music=config.music, idle_minutes=config.idle_timeout_min)
        i18n.set_language(i18n.language_for(child.language, self.app.settings.language))
        self.app.go_start()

    def draw(self, surface) -> None:
        super().draw(surface)
        for field, s in self.sliders.items():
            theme.text(
                surface,
                self.slider_label(field),
                (s.rect.left, s.rect.top - self.px(6)),
                self.px(24),
                anchor="bottomleft",
            )
        if not self.child.settings.photo_consent:
            r = self.find_button("photos_allowed").rect
            theme.text(
                surface,
                _("(not allowed in the profile)"),
                (r.centerx, r.bottom + self.px(16)),
                self.px(18),
                theme.INK_SOFT,
            )
