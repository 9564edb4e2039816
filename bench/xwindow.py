"""Drive the game in a real X server, the way people run it: Xvfb, SDL's default video driver,
input through xdotool (XTEST), screenshots read back from the X server with python-xlib.

Used by the real-window tests (tests/x11) and the real-window benchmark (bench/window.py).
Nothing here reads pygame's own surface: every pixel comes from the X server.
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

SCREEN = (1600, 1000)


class XUnavailable(RuntimeError):
    """Xvfb, xdotool or python-xlib is missing (the message names the package)."""


def require_tools() -> None:
    missing = [t for t in ("Xvfb", "xdotool") if shutil.which(t) is None]
    if missing:
        pkgs = {"Xvfb": "xvfb", "xdotool": "xdotool"}
        raise XUnavailable(
            "real-window checks need "
            + ", ".join(missing)
            + ": apt-get install "
            + " ".join(pkgs[m] for m in missing)
        )
    try:
        import Xlib  # noqa: F401
    except ImportError as exc:
        raise XUnavailable("real-window checks need python-xlib: pip install python-xlib") from exc


class XServer:
    """One Xvfb on a free display number (``-displayfd``), killed by :meth:`stop`."""

    def __init__(self, size: tuple[int, int] = SCREEN, number: int | None = None) -> None:
        """``number``: this display number (an X server restarted on the same display), else
        the first free one."""
        require_tools()
        self.size = size
        r, w = os.pipe()
        where = [f":{number}"] if number is not None else []
        self.proc = subprocess.Popen(
            [
                "Xvfb",
                *where,
                "-displayfd",
                str(w),
                "-screen",
                "0",
                f"{size[0]}x{size[1]}x24",
                "-nolisten",
                "tcp",
                "-noreset",
            ],
            pass_fds=(w,),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(w)
        with os.fdopen(r) as f:
            number = f.readline().strip()
        if not number:
            self.proc.kill()
            raise XUnavailable("Xvfb did not start")
        self.display = f":{number}"
        self._xlib = None

    def env(self, **extra: str) -> dict[str, str]:
        """The environment a user's desktop would give: DISPLAY set, no SDL driver override."""
        env = {k: v for k, v in os.environ.items() if not k.startswith("SDL_VIDEO")}
        env.pop("SDL_FRAMEBUFFER_ACCELERATION", None)
        env["DISPLAY"] = self.display
        env.update(extra)
        return env

    @property
    def xlib(self):
        if self._xlib is None:
            from Xlib import display

            self._xlib = display.Display(self.display)
        return self._xlib

    def xdotool(self, *args: str | int | float, check: bool = True) -> str:
        out = subprocess.run(
            ["xdotool", *map(str, args)],
            env=self.env(),
            capture_output=True,
            text=True,
            timeout=20,
        )
        if check and out.returncode != 0:
            raise RuntimeError(f"xdotool {args}: {out.stderr.strip()}")
        return out.stdout.strip()

    def game_windows(self, title: str = "Build a Face") -> list[tuple[str, int]]:
        """(window id, pid) of every mapped window titled ``title`` (any process)."""
        found = []
        for wid in self.xdotool("search", "--onlyvisible", "--class", ".", check=False).split():
            if self.xdotool("getwindowname", wid, check=False) != title:
                continue
            pid = self.xdotool("getwindowpid", wid, check=False)
            found.append((wid, int(pid) if pid.isdigit() else 0))
        return found

    def wait_game_window(
        self, timeout: float = 30.0, not_pid: int | None = None
    ) -> tuple[str, int] | None:
        """The first game window (of a process other than ``not_pid``) to appear."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for wid, pid in self.game_windows():
                if pid and pid != not_pid:
                    return wid, pid
            time.sleep(0.1)
        return None

    def screenshot(self, rect: tuple[int, int, int, int] | None = None) -> np.ndarray:
        """(h, w, 3) uint8 RGB of the root window (or ``rect`` = x, y, w, h of it)."""
        from Xlib import X

        root = self.xlib.screen().root
        x, y, w, h = rect if rect is not None else (0, 0, *self.size)
        x0, y0 = max(0, x), max(0, y)
        x1, y1 = min(self.size[0], x + w), min(self.size[1], y + h)
        raw = root.get_image(x0, y0, x1 - x0, y1 - y0, X.ZPixmap, 0xFFFFFFFF)
        img = np.frombuffer(raw.data, np.uint8).reshape(y1 - y0, x1 - x0, 4)
        return img[:, :, 2::-1].copy()  # BGRX -> RGB

    def stop(self) -> None:
        if self._xlib is not None:
            with contextlib.suppress(Exception):
                self._xlib.close()
            self._xlib = None
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)

    def __enter__(self) -> XServer:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


@dataclass(frozen=True)
class Geometry:
    x: int
    y: int
    w: int
    h: int

    @property
    def rect(self) -> tuple[int, int, int, int]:
        return (self.x, self.y, self.w, self.h)


class Game:
    """``buildaface play`` as a subprocess in ``server``, with its own data folder."""

    def __init__(
        self,
        server: XServer,
        *args: str,
        data_dir: Path | None = None,
        env: dict[str, str] | None = None,
        command: list[str] | None = None,
        unset: tuple[str, ...] = (),
    ) -> None:
        self.server = server
        self._tmp = None
        if data_dir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="buildaface-x11-")
            data_dir = Path(self._tmp.name)
        self.data_dir = Path(data_dir)
        self.log_path = self.data_dir / "stderr.txt"
        full_env = server.env(
            BUILDAFACE_DATA_DIR=str(self.data_dir),
            SDL_AUDIODRIVER=os.environ.get("SDL_AUDIODRIVER", "dummy"),
            PYTHONUNBUFFERED="1",
        )
        full_env.update(env or {})
        for key in unset:
            full_env.pop(key, None)
        cmd = command or [sys.executable, "-m", "game", "play", *args]
        self.started = time.perf_counter()
        self._stderr = open(self.log_path, "wb")  # noqa: SIM115 (closed in stop)
        self.proc = subprocess.Popen(
            cmd, env=full_env, stdout=self._stderr, stderr=subprocess.STDOUT
        )
        self.window: str | None = None

    def output(self) -> str:
        self._stderr.flush()
        return self.log_path.read_text(errors="replace")

    def wait_window(self, timeout: float = 30.0) -> str:
        """The X window id of the game's window, once it is mapped."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                raise RuntimeError(f"game exited ({self.proc.returncode}): {self.output()[-2000:]}")
            out = self.server.xdotool(
                "search", "--onlyvisible", "--pid", self.proc.pid, check=False
            )
            if out:
                self.window = out.split()[-1]
                return self.window
            time.sleep(0.05)
        raise TimeoutError(f"no window after {timeout} s: {self.output()[-2000:]}")

    def geometry(self) -> Geometry:
        out = self.server.xdotool("getwindowgeometry", "--shell", self.window)
        vals = dict(line.split("=", 1) for line in out.splitlines() if "=" in line)
        return Geometry(int(vals["X"]), int(vals["Y"]), int(vals["WIDTH"]), int(vals["HEIGHT"]))

    def screenshot(self) -> np.ndarray:
        return self.server.screenshot(self.geometry().rect)

    def to_screen(self, x: float, y: float) -> tuple[int, int]:
        g = self.geometry()
        return int(g.x + x), int(g.y + y)

    def tap(self, x: float, y: float) -> None:
        sx, sy = self.to_screen(x, y)
        self.server.xdotool("mousemove", sx, sy)
        time.sleep(0.05)
        self.server.xdotool("mousedown", 1)
        time.sleep(0.08)
        self.server.xdotool("mouseup", 1)

    def drag(self, points, step_s: float = 0.03, release: bool = True) -> None:
        sx, sy = self.to_screen(*points[0])
        self.server.xdotool("mousemove", sx, sy)
        time.sleep(0.05)
        self.server.xdotool("mousedown", 1)
        for p in points[1:]:
            time.sleep(step_s)
            self.server.xdotool("mousemove", *self.to_screen(*p))
        if release:
            time.sleep(step_s)
            self.server.xdotool("mouseup", 1)

    def wait_change(
        self,
        before: np.ndarray,
        rect: tuple[int, int, int, int] | None = None,
        timeout: float = 15.0,
        min_pixels: int = 200,
        settle_s: float = 0.3,
    ) -> np.ndarray:
        """Poll screenshots until at least ``min_pixels`` differ from ``before`` (cropped to
        ``rect`` in window pixels), then wait for the screen to stop changing (``settle_s``)."""
        end = time.monotonic() + timeout
        last = None
        while time.monotonic() < end:
            now = self.screenshot()
            if changed_pixels(crop(before, rect), crop(now, rect)) >= min_pixels:
                last = now
                break
            time.sleep(0.05)
        if last is None:
            raise TimeoutError(f"the screen did not change in {timeout} s")
        return self.wait_still(settle_s, timeout=max(1.0, end - time.monotonic()))

    def wait_content(self, timeout: float = 30.0) -> float:
        """Seconds from launch until the window shows something (not one flat colour)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.window is not None and self.screenshot().std() > 5:
                return time.perf_counter() - self.started
            if self.proc.poll() is not None:
                raise RuntimeError(f"game exited ({self.proc.returncode}): {self.output()[-2000:]}")
            time.sleep(0.02)
        raise TimeoutError(f"the window stayed blank for {timeout} s: {self.output()[-2000:]}")

    def wait_still(self, still_s: float = 0.3, timeout: float = 10.0) -> np.ndarray:
        """A screenshot once nothing changed for ``still_s`` (animations finished)."""
        end = time.monotonic() + timeout
        prev = self.screenshot()
        since = time.monotonic()
        while time.monotonic() < end:
            time.sleep(0.05)
            now = self.screenshot()
            if now.shape != prev.shape or changed_pixels(prev, now) > 0:
                prev, since = now, time.monotonic()
            elif time.monotonic() - since >= still_s:
                return now
        return prev

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout: float = 10.0) -> int | None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self._stderr.close()
        return self.proc.returncode

    def cleanup(self) -> None:
        self.stop()
        if self._tmp is not None:
            self._tmp.cleanup()


def crop(img: np.ndarray, rect: tuple[int, int, int, int] | None) -> np.ndarray:
    if rect is None:
        return img
    x, y, w, h = rect
    return img[y : y + h, x : x + w]


def changed_pixels(a: np.ndarray, b: np.ndarray, tol: int = 8) -> int:
    """How many pixels differ by more than ``tol`` in any channel (shapes must match)."""
    if a.shape != b.shape:
        return max(a.shape[0] * a.shape[1], b.shape[0] * b.shape[1])
    return int((np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2) > tol).sum())


def save_png(img: np.ndarray, path: Path) -> Path:
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(img).save(path)
    return path


def _named(scene, prefix: str = "") -> dict[str, tuple[int, int]]:
    return {
        w.name: w.rect.center
        for w in scene.ui.widgets
        if getattr(w, "name", None) and w.name.startswith(prefix)
    }


def layout_at(size: tuple[int, int]) -> dict:
    """Where things are in the real window at ``size``: the scenes laid out offscreen by their
    own code, exactly as ``buildaface play`` sets them up (tap centres, the mouth stroke in
    window pixels, the avatar's mouth box, the sketch and avatar panels as x, y, w, h;
    ``modes``: every mode tile by name, ``buttons``: every named Build-a-Face button)."""
    import tempfile

    os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")  # this process needs no window
    import game.scenes.therapist  # noqa: F401 (as `play` does: the camera modes register)
    from game.app import App
    from game.cli.play import canvas_stroke_points
    from game.eventlog import MemoryEventLog
    from game.scenes.build_a_face import BuildAFaceScene
    from game.scenes.character_select import CharacterSelectScene
    from game.scenes.mode_select import ModeSelectScene
    from game.scenes.start import StartScene

    with tempfile.TemporaryDirectory() as data:
        app = App(size, data_dir=Path(data), event_log=MemoryEventLog(), gl="none")
        try:
            first = app.provider.list()[0]
            start = app.push(StartScene(app))
            chars = app.push(CharacterSelectScene(app))
            modes = app.push(ModeSelectScene(app))
            out = {
                "play": start.find_button("play").rect.center,
                "character": chars.find_button(f"char_{first}").rect.center,
                "build": modes.find_button("mode_build").rect.center,
                "back": modes.find_button("back").rect.center,
                "modes": _named(modes, "mode_"),
            }
            app.state["character"] = first
            scene = app.push(BuildAFaceScene(app, first))
            out["buttons"] = _named(scene)
            out["stroke"] = canvas_stroke_points(scene, "mouth_upper", "smile")
            out["frown"] = canvas_stroke_points(scene, "mouth_upper", "frown")
            rig = scene.character.rig
            rows = [i for i, j in enumerate(rig.joints) if j.region.startswith("mouth")]
            joints = np.array([j.neutral for j in rig.joints], np.float64)[rows]
            px = scene.view.camera.project(joints)[:, :2]
            ar = scene.avatar_rect
            x0, y0 = px.min(axis=0) - 12
            x1, y1 = px.max(axis=0) + 12
            out["mouth"] = (int(ar.x + x0), int(ar.y + y0), int(x1 - x0), int(y1 - y0))
            out["sketch"] = tuple(scene.sketch_rect)
            out["avatar"] = tuple(ar)
        finally:
            app.close()
    return out
