"""Translations: every user-visible text goes through ``_()`` (English source strings).

Catalogues live in game/locale/<lang>/LC_MESSAGES/buildaface.po (compiled to .mo by Babel;
``python -m game.locale.tool update|compile|check``). Call ``_()`` when the text is shown, not at
import time, so a language switch takes effect; for module-level constants mark the text with
``N_("...")`` (extracted, left untranslated) and pass it through ``_()`` where it is drawn.
The language comes from the settings, or from the child's profile when a child is playing.
"""

from __future__ import annotations

import gettext
from pathlib import Path

DOMAIN = "buildaface"
LOCALE_DIR = Path(__file__).parent / "locale"
LANGUAGES = ("en", "pt")
# Each language named in itself (shown on the language buttons, never translated).
LANGUAGE_NAMES = {"en": "English", "pt": "Português"}

_current: gettext.NullTranslations = gettext.NullTranslations()
_language = "en"


def set_language(code: str) -> None:
    """Switch every later ``_()`` call to ``code`` ("en" or "pt")."""
    global _current, _language
    code = code if code in LANGUAGES else "en"
    _current = gettext.translation(DOMAIN, LOCALE_DIR, languages=[code], fallback=True)
    _language = code


def language() -> str:
    return _language


def _(text: str) -> str:
    return _current.gettext(text)


def ngettext(singular: str, plural: str, n: int) -> str:
    return _current.ngettext(singular, plural, n)


def N_(text: str) -> str:
    """Mark ``text`` for extraction without translating it now (translate with ``_()`` later)."""
    return text


def language_for(child_language: str | None, fallback: str) -> str:
    """The language to use: the child's own when set, else the installation's."""
    return child_language if child_language in LANGUAGES else fallback
