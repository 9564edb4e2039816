"""GLSL sources live next to this file as ``<name>.glsl``; they are loaded by name.

A source may ``#include "other.glsl"`` (resolved once, here) and use macros the loader defines
(``MAX_JOINTS``, ``NUM_PARTS``, ``GPU_SKINNING``). The ``#version`` line is added here too."""

from __future__ import annotations

import functools
import re
from importlib import resources

GLSL_VERSION = "#version 330 core"
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.MULTILINE)


@functools.cache
def _read(name: str) -> str:
    return resources.files("engine.render.shaders").joinpath(name).read_text(encoding="utf-8")


def _expand(name: str, seen: tuple[str, ...] = ()) -> str:
    if name in seen:
        raise ValueError(f"shader include cycle: {' -> '.join((*seen, name))}")
    text = _read(name)
    return _INCLUDE.sub(lambda m: _expand(m.group(1), (*seen, name)), text)


def source(name: str, **defines: int | float | str) -> str:
    """The full GLSL source of shader file ``name`` (e.g. ``"toon.vert"``) with the version
    line and ``#define KEY VALUE`` for each keyword argument."""
    if not name.endswith(".glsl"):
        name = name + ".glsl"
    head = [GLSL_VERSION]
    head += [f"#define {k} {int(v) if isinstance(v, bool) else v}" for k, v in defines.items()]
    return "\n".join(head) + "\n#line 1\n" + _expand(name)
