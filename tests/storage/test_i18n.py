"""Every user-visible string of the game is in the English and the Portuguese catalogue.

The strings are extracted from game/**.py with Babel's extractor (the ``_()``, ``ngettext()``
and ``N_()`` calls); a msgid missing from a catalogue, or untranslated, fails. A lint catches
text literals handed to the drawing calls without ``_()``.
"""

from __future__ import annotations

import ast
import gettext
import re
import string
from pathlib import Path

import pytest

from game import i18n
from game.locale import tool

GAME = Path(tool.GAME_DIR)


def test_every_extracted_string_is_in_both_catalogues():
    messages = [m for m in tool.extract() if m.id]
    assert len(messages) >= 30  # the extractor really found the game's strings
    problems = tool.problems()
    assert problems == {"en": [], "pt": []}, (
        "strings missing from a catalogue; run `python -m game.locale.tool update`, translate "
        f"game/locale/pt/LC_MESSAGES/buildaface.po, then `... compile`: {problems}"
    )


def test_a_new_untranslated_string_fails_the_check(tmp_path):
    pkg = tmp_path / "game"
    pkg.mkdir()
    (pkg / "new_scene.py").write_text(
        "from game.i18n import _\n\nTITLE = _('A brand-new zebra sign')\nOK = _('Back')\n",
        encoding="utf-8",
    )
    problems = tool.problems(pkg)
    assert problems["pt"] == ["A brand-new zebra sign"]
    assert problems["en"] == ["A brand-new zebra sign"]


def _fields(text: str) -> set[str]:
    return {f for _, f, _, _ in string.Formatter().parse(text) if f is not None}


@pytest.mark.parametrize("lang", i18n.LANGUAGES)
def test_compiled_catalogue_matches_the_po_and_keeps_placeholders(lang):
    po = tool.load(lang)
    mo_path = tool.po_path(lang).with_suffix(".mo")
    with open(mo_path, "rb") as fh:
        mo = gettext.GNUTranslations(fh)
    n = 0
    for msg in po:
        if not msg.id:
            continue
        if isinstance(msg.id, str):
            assert mo.gettext(msg.id) == msg.string, (lang, msg.id)
            assert _fields(msg.string) == _fields(msg.id), (lang, msg.id, msg.string)
        else:
            assert mo.ngettext(msg.id[0], msg.id[1], 1) == msg.string[0]
            assert mo.ngettext(msg.id[0], msg.id[1], 5) == msg.string[1]
            assert all(_fields(s) == _fields(msg.id[1]) | _fields(msg.id[0]) for s in msg.string)
        n += 1
    assert n >= 30
    assert po.num_plurals == 2


def test_portuguese_is_really_portuguese():
    try:
        i18n.set_language("pt")
        assert i18n.language() == "pt"
        assert i18n._("Back") == "Voltar"
        assert i18n._("Progress of {name}").format(name="Ana") == "Progresso de Ana"
        i18n.set_language("en")
        assert i18n._("Back") == "Back"
        i18n.set_language("xx")  # unknown: English
        assert i18n.language() == "en"
    finally:
        i18n.set_language("en")
    assert i18n.language_for("pt", "en") == "pt" and i18n.language_for(None, "pt") == "pt"


# ------------------------------------------------------------------------------------- lint

TEXT_KWARGS = {"label", "title", "text", "message", "caption", "hint"}
WORD = re.compile(r"[A-Za-z]{2,}")


def _is_text(node: ast.AST) -> str | None:
    """The literal text of ``node`` when it is user-facing words, else None."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        s = node.value
    elif isinstance(node, ast.JoinedStr):
        s = " ".join(
            v.value for v in node.values if isinstance(v, ast.Constant) and isinstance(v.value, str)
        )
    else:
        return None
    words = WORD.findall(s)
    # words with a lowercase letter; acronyms such as "GIF", "MP4", "PIN" are the same in pt
    if any(any(c.islower() for c in w) for w in words):
        return s
    return None


def untranslated_literals(root: Path) -> list[str]:
    out = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root.parent)
        if rel.parts[1] in ("cli", "locale"):
            continue  # the command line is for developers, English only
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            candidates = []
            if name == "text" and len(node.args) >= 2:  # theme.text(surface, msg, ...)
                candidates.append(node.args[1])
            if name in ("set_caption",) and node.args:
                candidates.append(node.args[0])
            if name == "render" and node.args and "font" in ast.unparse(f.value).lower():
                candidates.append(node.args[0])
            candidates += [k.value for k in node.keywords if k.arg in TEXT_KWARGS]
            for c in candidates:
                s = _is_text(c)
                if s is not None:
                    out.append(f"{rel}:{node.lineno}: {s!r}")
    return out


def test_lint_finds_a_literal_without_underscore(tmp_path):
    pkg = tmp_path / "game"
    pkg.mkdir()
    (pkg / "s.py").write_text(
        "def draw(theme, s, n, b):\n"
        "    theme.text(s, 'Hello there', (0, 0))\n"
        "    theme.text(s, _('Fine'), (0, 0))\n"
        "    b(label=f'{n} min')\n"
        "    b(label='GIF')\n",
        encoding="utf-8",
    )
    found = untranslated_literals(pkg)
    assert [f.split(": ", 1)[1] for f in found] == ["'Hello there'", "' min'"]


def test_no_user_visible_literal_skips_translation():
    found = untranslated_literals(GAME)
    assert found == [], "wrap these in _() (game.i18n):\n" + "\n".join(found)
