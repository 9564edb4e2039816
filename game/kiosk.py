"""`buildaface kiosk`: keep `buildaface play --kiosk` on screen (docs/kiosk.md).

A small supervisor: it starts the game as a child process and starts it again whenever it
ends for any reason but a grown-up's deliberate quit (exit status 0): the window destroyed
(``xdotool windowclose`` ends the game with an X BadWindow error), the X server restarted (the
game cannot start while there is none: it says so at once and is tried again), a crash, a
kill. Restarts back off (1 s, 2 s, 4 s … up to ``max_backoff_s``) and the back-off is reset
once a child has run for ``stable_s``. Every start and end is logged with why.

A therapist session the dead child left open is ended, and its attempt in progress (marked
``interrupted`` when the database is opened) keeps its scores: nothing is lost. Stopping the
supervisor (SIGTERM from systemd, Ctrl+C) stops the child with SIGTERM, which ends a session
in progress cleanly (attempt ``interrupted``) before it exits.
"""

from __future__ import annotations

import collections
import logging
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

log = logging.getLogger(__name__)

KIOSK_DEVICE = "kiosk"  # the device name kiosk sessions are stored with (therapist_session)


@dataclass(frozen=True)
class Backoff:
    """Seconds to wait before restart number ``n`` (0-based) of a run of quick failures."""

    first_s: float = 1.0
    max_s: float = 30.0

    def delay(self, n: int) -> float:
        return min(self.max_s, self.first_s * (2.0**n))


def describe_exit(code: int | None) -> str:
    """A person's words for a child's exit status."""
    if code is None:
        return "still running"
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"killed by {name}"
    meaning = {
        0: "quit from the grown-ups area",
        1: "crashed (an error; an X error when its window was destroyed)",
        2: "could not open its window (no X server?)",
        3: "its window did not come up in time",
    }
    return f"exit status {code}: {meaning.get(code, 'an error')}"


def recover_sessions(data_dir: Path | None, now: float | None = None) -> int:
    """End the kiosk sessions a dead game left open; returns how many.

    Opening the database marks their attempts in progress ``interrupted`` (the storage layer
    does that). Only for the game's own SQLite file: on a shared PostgreSQL server another
    kiosk may be in the middle of a session, so those are left to the storage layer."""
    from game.storage import StorageError, open_storage

    try:
        storage = open_storage(data_dir=data_dir)
    except StorageError as exc:
        log.warning("could not check for sessions left open: %s", exc)
        return 0
    ended = 0
    try:
        if storage.dialect != "sqlite":
            return 0
        for child in storage.children(include_archived=True):
            for session in storage.sessions(child.id):
                if session.ended_at is not None or session.device != KIOSK_DEVICE:
                    continue
                attempts = storage.attempts(session_id=session.id)
                last = max(
                    [session.started_at]
                    + [a.started_at for a in attempts]
                    + [a.ended_at for a in attempts if a.ended_at is not None]
                )
                storage.end_session(session.id, now=last if now is None else now)
                ended += 1
                log.warning(
                    "session %d of child %d was left open by a stopped game: ended, its "
                    "attempts kept (%d)",
                    session.id,
                    child.id,
                    len(attempts),
                )
    except StorageError as exc:
        log.warning("could not end the sessions left open: %s", exc)
    finally:
        storage.close()
    return ended


class Supervisor:
    """Run ``command`` again and again (see the module docstring)."""

    def __init__(
        self,
        command: Sequence[str],
        *,
        data_dir: Path | None = None,
        backoff: Backoff = Backoff(),
        stable_s: float = 60.0,
        stop_timeout_s: float = 15.0,
        env: dict[str, str] | None = None,
        sleep: Callable[[float], bool] | None = None,
    ) -> None:
        self.command = list(command)
        self.data_dir = data_dir
        self.backoff = backoff
        self.stable_s = stable_s
        self.stop_timeout_s = stop_timeout_s
        self.env = env
        self.child: subprocess.Popen | None = None
        self.starts = 0
        self.exits: list[int] = []
        self._stop = threading.Event()
        self._sleep = sleep or (lambda s: self._stop.wait(s))
        self.tail: collections.deque[str] = collections.deque(maxlen=12)

    # --- control ------------------------------------------------------------------------
    def stop(self, *_args) -> None:
        """Stop supervising; the child gets SIGTERM (it saves and ends a session first)."""
        self._stop.set()
        child = self.child
        if child is not None and child.poll() is None:
            log.info("stopping the game (pid %d)", child.pid)
            child.terminate()

            def kill_if_alive() -> None:
                if child.poll() is None:
                    log.warning("the game did not stop in %.0f s: killed", self.stop_timeout_s)
                    child.kill()

            timer = threading.Timer(self.stop_timeout_s, kill_if_alive)
            timer.daemon = True
            timer.start()

    def install_signal_handlers(self) -> None:
        for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
            signal.signal(sig, self.stop)

    # --- the loop -----------------------------------------------------------------------
    def run(self) -> int:
        recover_sessions(self.data_dir)  # a power cut may have left one open
        failures = 0
        while not self._stop.is_set():
            started = time.monotonic()
            code = self._run_child()
            ran = time.monotonic() - started
            self.exits.append(code)
            if self._stop.is_set():
                log.info("the game stopped (exit status %s); supervisor done", code)
                break
            if code == 0:
                log.info("the game was quit from the grown-ups area; supervisor done")
                return 0
            last = " | ".join(line for line in self.tail if line.strip())[-600:]
            log.warning(
                "the game ended after %.1f s: %s%s",
                ran,
                describe_exit(code),
                f"; its last words: {last}" if last else "",
            )
            recover_sessions(self.data_dir)
            failures = 0 if ran >= self.stable_s else failures + 1
            delay = self.backoff.delay(max(0, failures - 1)) if failures else 0.0
            if delay:
                log.info("starting it again in %.1f s", delay)
            if self._sleep(delay):
                break
        return 0

    def _run_child(self) -> int:
        self.tail.clear()
        env = dict(os.environ if self.env is None else self.env)
        env.setdefault("PYTHONUNBUFFERED", "1")
        self.child = subprocess.Popen(
            self.command,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
        )
        self.starts += 1
        log.info("game started (pid %d, start %d)", self.child.pid, self.starts)
        relay = threading.Thread(target=self._relay, args=(self.child,), daemon=True)
        relay.start()
        try:
            code = self.child.wait()
        finally:
            relay.join(timeout=5)
        return code

    def _relay(self, child: subprocess.Popen) -> None:
        """Copy the child's output to ours (journald, the log file) and keep its last lines."""
        assert child.stdout is not None
        for raw in child.stdout:
            line = raw.decode(errors="replace").rstrip()
            self.tail.append(line)
            sys.stderr.write(f"[game {child.pid}] {line}\n")
        sys.stderr.flush()


def _die_with_parent() -> None:
    """In the child, before exec (Linux): SIGTERM when the supervisor dies, even by SIGKILL, so
    no game is left behind that nobody supervises."""
    import ctypes

    PR_SET_PDEATHSIG = 1
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)


def play_command(extra: Sequence[str] = ()) -> list[str]:
    """The child: this interpreter running ``buildaface play --kiosk``."""
    return [sys.executable, "-m", "game", "play", "--kiosk", *extra]
