"""OpenGL contexts for the renderer. moderngl is imported here (and in renderer.py) only.

The offscreen context is a moderngl standalone EGL context: it works headless on Mesa's
llvmpipe given Debian's EGL/GL libraries. A window context (``moderngl.create_context()``
inside a pygame OPENGL window) is made by the game and passed to the same Renderer."""

from __future__ import annotations

import logging

log = logging.getLogger(__name__)

DEBIAN_PACKAGES = ("libegl1", "libgl1", "libegl-mesa0", "libgl1-mesa-dri")
INSTALL_HINT = "sudo apt-get install " + " ".join(DEBIAN_PACKAGES)


class GLUnavailable(RuntimeError):
    """No usable OpenGL context; the message says what to install."""


def import_moderngl():
    """The moderngl module, or GLUnavailable saying how to install it."""
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - moderngl is a hard dependency
        raise GLUnavailable(
            f"the renderer needs the Python package moderngl ({exc}); "
            "install it with: pip install moderngl"
        ) from exc
    return moderngl


def create_offscreen_context(require: int = 330):
    """A headless moderngl context (EGL). Raises GLUnavailable whose message names the Debian
    packages to install when EGL/OpenGL cannot be loaded or is too old."""
    moderngl = import_moderngl()
    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=require)
    except Exception as exc:  # glcontext raises plain Exceptions for missing libraries
        raise GLUnavailable(
            "could not create an offscreen OpenGL context with EGL "
            f"({type(exc).__name__}: {exc}). The renderer needs EGL and Mesa's OpenGL "
            f"drivers: install the Debian packages {' '.join(DEBIAN_PACKAGES)} "
            f"({INSTALL_HINT})"
        ) from exc
    log.debug("offscreen GL context: %s, GL %s", ctx.info.get("GL_RENDERER"), ctx.version_code)
    return ctx


def is_software(ctx) -> bool:
    """True on CPU rasterizers (Mesa llvmpipe/softpipe/swrast), where vertex work is costly."""
    name = str(ctx.info.get("GL_RENDERER", "")).lower()
    return any(s in name for s in ("llvmpipe", "softpipe", "swrast", "software"))
