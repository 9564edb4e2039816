"""Translations: every user-visible text goes through ``_()`` (English source strings).

Catalogues live in game/locale/<lang>/LC_MESSAGES/buildaface.po (compiled to .mo by Babel).
"""

from __future__ import annotations

import gettext
from pathlib import Path

DOMAIN = "buildaface"
LOCALE_DIR = Path(__file__).parent / "locale"
LANGUAGES = ("en", "pt")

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
