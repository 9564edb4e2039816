"""The game's window: SDL settings made before it exists, opening, resizing, fullscreen and
minimise/restore (docs/rendering.md, "The game's window").

The avatar is rendered by moderngl in the App's one offscreen EGL context and blitted into
the window as pixels, so the window itself must never use OpenGL: on X11 SDL would otherwise
present the window surface through a GL texture of its own (GLX) on the same thread as the
renderer's EGL context, and the window froze after the first scene change (a resize then
crashed inside moderngl). :func:`prepare` sets ``SDL_FRAMEBUFFER_ACCELERATION=0`` before SDL's
video starts: the window is presented with plain X11 shared-memory images.
"""

from __future__ import annotations

import logging
import os
import stat
import tempfile
from pathlib import Path

import pygame

log = logging.getLogger(__name__)

# Set by the game itself, whatever the environment says (see the module docstring).
# SDL_NO_SIGNAL_HANDLERS: SDL would turn SIGTERM into a window-close event, which a kiosk
# ignores; the game handles SIGTERM/SIGHUP itself (game/cli/play.py).
FORCED_HINTS = {"SDL_FRAMEBUFFER_ACCELERATION": "0", "SDL_NO_SIGNAL_HANDLERS": "1"}


def prepare(environ: dict | None = None) -> list[str]:
    """Environment the game needs before ``pygame.init()``; returns what it changed (logged).

    - ``SDL_FRAMEBUFFER_ACCELERATION=0``: the window surface is never presented through GL.
    - ``XDG_RUNTIME_DIR``: when unset or unusable (a kiosk started from cron, ``su``, a
      container), a private 0700 folder in the temp dir, so audio and Mesa have a valid one.
    """
    env = os.environ if environ is None else environ
    changed = []
    for key, value in FORCED_HINTS.items():
        if env.get(key) != value:
            if key in env:
                log.info("%s=%s in the environment overridden with %s", key, env[key], value)
            env[key] = value
            changed.append(key)
    if not _usable_runtime_dir(env.get("XDG_RUNTIME_DIR")):
        env["XDG_RUNTIME_DIR"] = str(private_runtime_dir())
        changed.append("XDG_RUNTIME_DIR")
    return changed


def _usable_runtime_dir(path: str | None) -> bool:
    if not path:
        return False
    try:
        st = os.stat(path)
    except OSError:
        return False
    return stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid() and os.access(path, os.W_OK)


def private_runtime_dir() -> Path:
    """A 0700 folder owned by this user under the temp dir (made once, kept between runs)."""
    path = Path(tempfile.gettempdir()) / f"buildaface-runtime-{os.getuid()}"
    path.mkdir(mode=0o700, exist_ok=True)
    if path.stat().st_uid == os.getuid():
        path.chmod(0o700)
    return path


X_ANSWER_TIMEOUT_S = 5.0


def x_server_answers(display: str, timeout_s: float = X_ANSWER_TIMEOUT_S) -> str | None:
    """None when the X server named by ``display`` answers a connection set-up within
    ``timeout_s``, else why not. Checked before SDL connects: SDL (Xlib) waits for ever on
    a server that accepts and never answers, holding the whole interpreter."""
    import socket
    import struct

    host, _, rest = display.rpartition(":")
    number = rest.split(".")[0]
    if not number.isdigit():
        return None  # not a form we know: let SDL try
    addresses = []
    if host in ("", "unix") and hasattr(socket, "AF_UNIX"):
        path = f"/tmp/.X11-unix/X{number}"
        addresses = [(socket.AF_UNIX, "\0" + path), (socket.AF_UNIX, path)]
    else:
        addresses = [(socket.AF_INET, (host, 6000 + int(number)))]
    setup = struct.pack("<cxHHHHxx", b"l", 11, 0, 0, 0)
    reason = f"nothing listens on DISPLAY={display}"
    for family, address in addresses:
        try:
            with socket.socket(family, socket.SOCK_STREAM) as sock:
                sock.settimeout(timeout_s)
                sock.connect(address)
                sock.sendall(setup)
                if sock.recv(8):
                    return None
                reason = f"the X server on DISPLAY={display} closed the connection"
        except TimeoutError:
            return f"the X server on DISPLAY={display} did not answer within {timeout_s:.0f} s"
        except OSError as exc:
            reason = f"no X server on DISPLAY={display} ({exc.strerror or exc})"
    return reason


def check_x_server(environ: dict | None = None) -> None:
    """Raise :class:`WindowUnavailable` when SDL would go to an X server that is not there or
    does not answer (SDL_VIDEODRIVER unset or x11, DISPLAY set, no Wayland)."""
    env = os.environ if environ is None else environ
    driver = env.get("SDL_VIDEODRIVER", "")
    if driver not in ("", "x11") or not env.get("DISPLAY"):
        return
    if env.get("WAYLAND_DISPLAY") and driver != "x11":
        return
    why = x_server_answers(env["DISPLAY"])
    if why is not None:
        raise WindowUnavailable(f"could not open the game's window: {why}")


class WindowUnavailable(RuntimeError):
    """No window could be opened (no display, no video driver): the message says what to do."""


def check_driver(environ: dict | None = None) -> None:
    """After ``pygame.display.init()``: SDL falls back to its invisible ``offscreen`` driver
    when no display works; unless that was asked for (tests, screenshots), it is an error —
    a game running where nobody can see it."""
    env = os.environ if environ is None else environ
    driver = pygame.display.get_driver()
    if driver in ("offscreen", "dummy") and env.get("SDL_VIDEODRIVER") != driver:
        raise WindowUnavailable(no_window_reason(f"SDL found no display, only {driver!r}", env))


def open_window(size: tuple[int, int], fullscreen: bool, kiosk: bool) -> pygame.Surface:
    """Open the game's (software-presented) window."""
    try:
        if fullscreen:
            screen = pygame.display.set_mode((0, 0), pygame.FULLSCREEN)
        else:
            screen = pygame.display.set_mode(size, pygame.RESIZABLE)
    except pygame.error as exc:
        raise WindowUnavailable(no_window_reason(str(exc))) from exc
    if kiosk:
        pygame.mouse.set_visible(True)
    log.debug(
        "window %s via SDL %s (%s)", screen.get_size(), pygame.display.get_driver(), FORCED_HINTS
    )
    return screen


def set_fullscreen(on: bool, windowed_size: tuple[int, int]) -> bool:
    """Switch the same window to desktop fullscreen or back (pygame's ``toggle_fullscreen``
    destroys and re-creates the window on X11, which loses its id and position). False when
    the window system refused."""
    try:
        win = pygame.Window.from_display_module()
        if on:
            win.set_fullscreen(desktop=True)
        else:
            win.set_windowed()
            win.size = windowed_size
    except pygame.error as exc:
        log.warning("fullscreen switch refused: %s", exc)
        return False
    return True


def is_fullscreen(fallback: bool) -> bool:
    """Whether the window is fullscreen now (a window manager may have refused the switch)."""
    try:
        return bool(pygame.display.is_fullscreen())
    except pygame.error:
        return fallback


def no_window_reason(sdl_error: str, environ: dict | None = None) -> str:
    env = os.environ if environ is None else environ
    hint = ""
    if not env.get("DISPLAY") and not env.get("WAYLAND_DISPLAY"):
        hint = (
            ": DISPLAY (X11) and WAYLAND_DISPLAY are unset. Start the game from a desktop "
            "session, or set DISPLAY (e.g. DISPLAY=:0) for a kiosk started as a service"
        )
    elif env.get("DISPLAY"):
        hint = f": is the X server on DISPLAY={env['DISPLAY']} running, and may this user use it?"
    return f"could not open the game's window ({sdl_error}){hint}"


def current_surface(fallback: pygame.Surface) -> pygame.Surface:
    """The window's surface now (SDL gives a new one after a resize or a fullscreen switch)."""
    return pygame.display.get_surface() or fallback


def window_flags_event(ev: pygame.event.Event) -> str | None:
    """'hidden' / 'shown' / 'resized' for the window events that matter, else None."""
    hidden = (pygame.WINDOWMINIMIZED, pygame.WINDOWHIDDEN)
    shown = (pygame.WINDOWRESTORED, pygame.WINDOWSHOWN, pygame.WINDOWEXPOSED)
    if ev.type in hidden:
        return "hidden"
    if ev.type in shown:
        return "shown"
    if ev.type in (pygame.WINDOWSIZECHANGED, pygame.VIDEORESIZE):
        return "resized"
    return None
