"""Translation catalogues (gettext, via Babel): <lang>/LC_MESSAGES/buildaface.po and .mo.

Maintained with ``python -m game.locale.tool`` (extract / update / compile / check); see
docs/storage.md, section "Languages"."""
