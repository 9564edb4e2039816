"""Character select: big tiles with live rendered thumbnails of every character."""

from __future__ import annotations

import logging

import pygame

from game.avatar_view import AvatarView
from game.i18n import _
from game.scenes.base import UIScene
from game.widgets import theme

log = logging.getLogger(__name__)


def load_characters(app) -> dict:
    """id -> Character for every character the provider lists (cached on the App); a character
    that fails to load is skipped with a log line (never a crash)."""
    cache = app.state.setdefault("characters", {})
    if not cache.get("_listed"):
        try:
            ids = app.provider.list()
        except Exception as exc:
            log.warning("no characters available: %s", exc)
            ids = []
        for cid in ids:
            if cid in cache or cid in cache.get("_failed", ()):
                continue
            try:
                cache[cid] = app.provider.load(cid)
            except Exception as exc:
                log.warning("character %s skipped: %s", cid, exc)
        cache["_listed"] = True
    return {k: v for k, v in cache.items() if not k.startswith("_")}


def preload_step(app) -> bool:
    """Load the next character not loaded yet (one per call, so the start screen keeps
    breathing while they load); True when all are loaded."""
    cache = app.state.setdefault("characters", {})
    if cache.get("_listed"):
        return True
    ids = cache.get("_ids")
    if ids is None:
        try:
            ids = cache["_ids"] = list(app.provider.list())
        except Exception as exc:
            log.warning("no characters available: %s", exc)
            ids = cache["_ids"] = []
        return False
    todo = [cid for cid in ids if cid not in cache and cid not in cache.get("_failed", ())]
    if not todo:
        load_characters(app)
        return True
    try:
        cache[todo[0]] = app.provider.load(todo[0])
    except Exception as exc:
        log.warning("character %s skipped: %s", todo[0], exc)
        cache.setdefault("_failed", set()).add(todo[0])
    return False


def thumbnails(app, size: int) -> dict[str, pygame.Surface]:
    """Rendered neutral thumbnails (cached per size)."""
    cache = app.state.setdefault("thumbs", {})
    out = {}
    chars = load_characters(app)
    view = None
    for cid, ch in chars.items():
        key = (cid, size)
        if key not in cache:
            if view is None:
                view = AvatarView(app, ch, (size, size))
            else:
                view.set_character(ch)
            try:
                cache[key] = view.thumbnail(ch.rig.neutral, (size, size))
            except Exception as exc:
                log.warning("thumbnail of %s failed: %s", cid, exc)
                continue
        out[cid] = cache[key]
    return out


class CharacterSelectScene(UIScene):
    name = "character_select"

    def build(self) -> None:
        self.ui.widgets.clear()
        w, h = self.size
        m = self.px(24)
        b = self.px(80)
        self.back_button(m, b)
        chars = load_characters(self.app)
        n = max(1, len(chars))
        cols = min(n, 4)
        rows = (n + cols - 1) // cols
        top = m + b + self.px(20)
        avail_w, avail_h = w - 2 * m, h - top - m
        side = int(min((avail_w - (cols - 1) * m) / cols, (avail_h - (rows - 1) * m) / rows, 320))
        thumbs = thumbnails(self.app, max(64, side - 20))
        x0 = w // 2 - (cols * side + (cols - 1) * m) // 2
        top = max(top, (h - rows * side - (rows - 1) * m) // 2)
        self.tiles = {}
        for i, (cid, ch) in enumerate(chars.items()):
            r = pygame.Rect(
                x0 + (i % cols) * (side + m), top + (i // cols) * (side + m), side, side
            )
            tile = self.button(
                r,
                None,
                lambda cid=cid: self.choose(cid),
                label=ch.name,
                fill=theme.PANEL,
                name=f"char_{cid}",
                radius=28,
            )
            tile.image = thumbs.get(cid)
            tile.toggled = cid == self.app.state.get("character")
            self.tiles[cid] = tile

    def choose(self, cid: str) -> None:
        from game.scenes.mode_select import ModeSelectScene

        self.app.state["character"] = cid
        self.app.update_settings(character=cid)
        self.app.push(ModeSelectScene(self.app))

    def draw(self, surface) -> None:
        super().draw(surface)
        if not self.tiles:
            w, h = self.size
            theme.text(
                surface, _("No characters yet"), (w // 2, h // 2), self.px(40), theme.INK_SOFT
            )
