"""Catalogue maintenance with Babel.

    python -m game.locale.tool update    # extract game/**.py, merge into en and pt .po files
    python -m game.locale.tool compile   # .po -> .mo
    python -m game.locale.tool check     # list msgids missing or untranslated (exit 1 if any)
    python -m game.locale.tool apply pt pt.json   # set translations from {msgid: msgstr}

English is the source language: its catalogue maps every msgid to itself, so "every string is
in both catalogues" is checkable. A new string gets an empty Portuguese msgstr on ``update``,
which ``check`` (and tests/storage/test_i18n.py) reports until someone translates it.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

from babel.messages.catalog import Catalog
from babel.messages.extract import DEFAULT_KEYWORDS, extract_from_dir
from babel.messages.mofile import write_mo
from babel.messages.pofile import read_po, write_po

from game.i18n import DOMAIN, LANGUAGES, LOCALE_DIR

GAME_DIR = Path(__file__).resolve().parents[1]
KEYWORDS = {**DEFAULT_KEYWORDS, "N_": None}
SKIP_DIRS = ("locale",)
# GNU gettext's plural rules (Babel's CLDR-derived ones give Portuguese a third "many" form).
PLURAL_FORMS = {"en": "nplurals=2; plural=(n != 1);", "pt": "nplurals=2; plural=(n != 1);"}
TEAM = {"en": "English", "pt": "Portuguese"}


def extract(root: Path = GAME_DIR) -> Catalog:
    """All translatable messages in ``root``'s Python files (with their locations)."""
    cat = Catalog(domain=DOMAIN, project="buildaface", charset="utf-8")
    for filename, lineno, message, comments, context in extract_from_dir(
        str(root), method_map=[("**.py", "python")], keywords=KEYWORDS
    ):
        if filename.split("/")[0] in SKIP_DIRS:
            continue
        cat.add(
            message,
            None,
            [(f"game/{filename}", lineno)],
            auto_comments=comments,
            context=context,
        )
    return cat


def po_path(lang: str) -> Path:
    return LOCALE_DIR / lang / "LC_MESSAGES" / f"{DOMAIN}.po"


def load(lang: str) -> Catalog:
    path = po_path(lang)
    if not path.exists():
        return Catalog(locale=lang, domain=DOMAIN, project="buildaface", charset="utf-8")
    with open(path, "rb") as fh:
        return read_po(fh, locale=lang, domain=DOMAIN)


def save(cat: Catalog, lang: str) -> None:
    path = po_path(lang)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    write_po(buf, cat, width=100, omit_header=False, sort_output=True, ignore_obsolete=False)
    path.write_bytes(buf.getvalue())


def update() -> dict[str, int]:
    """Merge the extracted messages into every catalogue. Returns untranslated counts."""
    template = extract()
    untranslated = {}
    for lang in LANGUAGES:
        old = load(lang)
        new = Catalog(
            locale=lang,
            domain=DOMAIN,
            project="buildaface",
            charset="utf-8",
            revision_date=old.revision_date,
            creation_date=old.creation_date,
        )
        headers = [(k, v) for k, v in new.mime_headers if k != "Plural-Forms"]
        new.mime_headers = [*headers, ("Plural-Forms", PLURAL_FORMS[lang])]
        new.fuzzy = False
        new.last_translator = "buildaface team"
        new.language_team = f"{TEAM[lang]} <buildaface>"
        new.copyright_holder = "the buildaface authors"
        missing = 0
        for msg in template:
            if not msg.id:
                continue
            prev = old.get(msg.id, msg.context) or old.obsolete.get(
                msg.id if isinstance(msg.id, str) else msg.id[0]
            )
            if lang == "en":
                string = msg.id
            elif prev is not None and prev.string and not prev.fuzzy:
                string = prev.string
            else:
                string = ("", "") if isinstance(msg.id, tuple | list) else ""
            if not (string if isinstance(string, str) else all(string)):
                missing += 1
            new.add(
                msg.id, string, msg.locations, auto_comments=msg.auto_comments, context=msg.context
            )
        if lang != "en":
            for msg in list(old) + list(old.obsolete.values()):
                if msg.id and msg.string and new.get(msg.id, msg.context) is None:
                    key = msg.id if isinstance(msg.id, str) else msg.id[0]
                    new.obsolete[key] = msg
        save(new, lang)
        untranslated[lang] = missing
    return untranslated


def apply(lang: str, translations: dict[str, str]) -> int:
    """Set msgstrs of ``lang`` from ``{msgid: translation}`` (plural msgids: the singular as key,
    a list as value). Returns how many were set."""
    cat = load(lang)
    n = 0
    for msg in cat:
        key = msg.id if isinstance(msg.id, str) else msg.id[0] if msg.id else None
        if key and key in translations:
            value = translations[key]
            msg.string = tuple(value) if isinstance(value, list) else value
            msg.flags.discard("fuzzy")
            n += 1
    save(cat, lang)
    return n


def compile_all() -> list[Path]:
    out = []
    for lang in LANGUAGES:
        cat = load(lang)
        mo = po_path(lang).with_suffix(".mo")
        buf = io.BytesIO()
        write_mo(buf, cat, use_fuzzy=False)
        mo.write_bytes(buf.getvalue())
        out.append(mo)
    return out


def problems(root: Path = GAME_DIR) -> dict[str, list[str]]:
    """lang -> msgids used in the code but absent or untranslated in that catalogue."""
    wanted = [m for m in extract(root) if m.id]
    out = {}
    for lang in LANGUAGES:
        cat = load(lang)
        bad = []
        for m in wanted:
            entry = cat.get(m.id, m.context)
            strings = (
                []
                if entry is None
                else (
                    list(entry.string) if isinstance(entry.string, tuple | list) else [entry.string]
                )
            )
            if entry is None or entry.fuzzy or not strings or not all(strings):
                bad.append(m.id if isinstance(m.id, str) else m.id[0])
        out[lang] = bad
    return out


def main(argv: list[str]) -> int:
    cmd = argv[0] if argv else "check"
    if cmd == "update":
        for lang, n in update().items():
            sys.stdout.write(f"{po_path(lang)}: {n} untranslated\n")
        return 0
    if cmd == "apply" and len(argv) == 3:
        import json

        n = apply(argv[1], json.loads(Path(argv[2]).read_text(encoding="utf-8")))
        sys.stdout.write(f"{po_path(argv[1])}: {n} translations set\n")
        return 0
    if cmd == "compile":
        for path in compile_all():
            sys.stdout.write(f"wrote {path}\n")
        return 0
    if cmd == "check":
        bad = problems()
        for lang, ids in bad.items():
            for msgid in ids:
                sys.stdout.write(f"{lang}: missing {msgid!r}\n")
        return 1 if any(bad.values()) else 0
    sys.stdout.write(__doc__ or "")
    return 2


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
