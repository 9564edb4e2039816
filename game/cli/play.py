"""`buildaface play`: start the game (windowed, fullscreen or kiosk).

Also ``--screenshots DIR`` (every scene at 1280×720 and 1024×768, driven by synthetic events;
used by ``make screenshots``) and ``--startup-probe`` (print the seconds from process start to
the first interactive frame, then exit; used by the benchmark)."""

from __future__ import annotations

import argparse
import faulthandler
import logging
import os
import signal
import sys
import threading
import time
import traceback

PROCESS_START = time.perf_counter()
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
log = logging.getLogger(__name__)


def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 1280x720, got {text!r}") from None
    if not (320 <= w <= 8192 and 240 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"size {w}x{h} is outside 320x240 .. 8192x8192")
    return w, h


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("play", help="play Build a Face")
    p.add_argument("--fullscreen", action="store_true", help="fill the screen")
    p.add_argument(
        "--kiosk",
        action="store_true",
        help="fullscreen, no exit by keys or window controls; hold a screen corner "
        "for 3 s for the grown-ups PIN pad",
    )
    p.add_argument(
        "--size",
        type=parse_size,
        default=(1280, 720),
        metavar="WxH",
        help="window size (default 1280x720)",
    )
    p.add_argument("--screenshots", metavar="DIR", help="save a screenshot of every scene, exit")
    p.add_argument("--startup-probe", action="store_true", help=argparse.SUPPRESS)
    p.set_defaults(handler=run)

    k = sub.add_parser(
        "kiosk",
        help="keep `play --kiosk` on screen: start it again whenever it ends (docs/kiosk.md)",
    )
    k.add_argument("--first-backoff", type=float, default=1.0, metavar="S", help=argparse.SUPPRESS)
    k.add_argument(
        "--max-backoff",
        type=float,
        default=30.0,
        metavar="S",
        help="longest wait between restarts (default 30 s)",
    )
    k.add_argument("--stable", type=float, default=60.0, metavar="S", help=argparse.SUPPRESS)
    k.add_argument("--log", metavar="FILE", help="also log here (default DATA_DIR/logs/kiosk.log)")
    k.set_defaults(handler=run_kiosk)


def connect_therapist_area(app) -> None:
    """Plug the therapist area and its database in when they are installed; the game plays
    without them (built-in grown-ups area, JSON-lines interaction log)."""
    import logging

    try:
        from game.scenes.therapist import install
    except ImportError:
        return
    try:
        install(app)
    except Exception as exc:  # the child's game must start even if the database cannot
        logging.getLogger(__name__).warning("therapist area not connected: %s", exc)


def _screenshot_provider(args):
    """The shipped characters; the renderer's synthetic test face while none are shipped."""
    try:
        import content

        if content.list_characters():
            return None
    except (ImportError, AttributeError) as exc:
        print(f"no shipped characters yet ({exc}); screenshots use the synthetic test face")
    from game.avatar_view import DemoProvider

    return DemoProvider()


def run(args: argparse.Namespace) -> int:
    if args.screenshots:
        os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
        os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
        for path in take_screenshots(args.screenshots, _screenshot_provider(args)):
            print(path)
        return 0
    from game.app import App
    from game.window import WindowUnavailable

    started = start_watchdog(float(os.environ.get(START_TIMEOUT_ENV, START_TIMEOUT_S)))
    holder: dict = {}
    stop_on_signals(holder)  # from the very start: a stop during start-up is a clean exit too
    try:
        try:
            app = holder["app"] = App(args.size, fullscreen=args.fullscreen, kiosk=args.kiosk)
        except WindowUnavailable as exc:
            started.set()
            print(f"buildaface play: {exc}", file=sys.stderr)
            return 2
        from game.scenes.start import StartScene

        start = StartScene(app)
        app.show_splash(start)  # something on screen at once; the database opens next
        connect_therapist_area(app)
        app.push(start)

        def ready():
            started.set()
            if args.startup_probe:
                print(f"first_frame_s {time.perf_counter() - PROCESS_START:.3f}", flush=True)

        app.run(max_frames=1 if args.startup_probe else None, on_first_frame=ready)
    except (GameStopped, Exception) as exc:
        # after a stop signal any error is the stop: it can land inside a library that keeps
        # every exception and fails later (trimesh's optional imports keep GameStopped too and
        # raise a TypeError on first use)
        if "stopping" not in holder:
            raise
        started.set()
        log.info("stopped by %s (%s); everything saved", holder["stopping"], type(exc).__name__)
        if "app" in holder:
            holder["app"].close()
    return 0


def run_kiosk(args: argparse.Namespace) -> int:
    from pathlib import Path

    from game import kiosk
    from game.settings import user_data_dir

    data_dir = user_data_dir()
    log_file = Path(args.log) if args.log else data_dir / "logs" / "kiosk.log"
    sup_log = logging.getLogger("game.kiosk")
    sup_log.setLevel(logging.INFO)
    try:
        log_file.parent.mkdir(parents=True, exist_ok=True)
        handler = logging.FileHandler(log_file)
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
        sup_log.addHandler(handler)
    except OSError as exc:
        sup_log.warning("kiosk log not written to %s: %s", log_file, exc)
    sup = kiosk.Supervisor(
        kiosk.play_command(),
        data_dir=data_dir,
        backoff=kiosk.Backoff(args.first_backoff, args.max_backoff),
        stable_s=args.stable,
    )
    sup.install_signal_handlers()
    return sup.run()


# --- start-up watchdog and signals --------------------------------------------------------------
START_TIMEOUT_S = 30.0
START_TIMEOUT_ENV = "BUILDAFACE_START_TIMEOUT"
EXIT_STUCK = 3


def start_watchdog(seconds: float) -> _Started:
    """Exit (status 3) with a message saying where it hangs when the first frame has not been
    shown ``seconds`` after start: a window that never appears is never silent (the kiosk
    supervisor starts the game again). Set the returned event once the first frame is up."""
    done = threading.Event()

    def watch() -> None:
        if done.wait(seconds):
            return
        frame = sys._current_frames().get(threading.main_thread().ident)
        where = " ".join(traceback.format_stack(frame)[-1].split()) if frame is not None else "?"
        log.error("no first frame %.0f s after start; the main thread is at %s", seconds, where)
        print(
            f"buildaface play: the game window did not come up within {seconds:.0f} s "
            f"(stuck at: {where}); check DISPLAY, the X server and the audio device",
            file=sys.stderr,
            flush=True,
        )
        os._exit(EXIT_STUCK)

    threading.Thread(target=watch, name="start-watchdog", daemon=True).start()
    # the last resort, for a C call that holds the interpreter (an X server that accepts the
    # connection and never answers): faulthandler's own thread dumps the stack and exits
    faulthandler.dump_traceback_later(seconds + 5.0, exit=True)
    return _Started(done)


class _Started:
    """The watchdog's "first frame shown" switch."""

    def __init__(self, done: threading.Event) -> None:
        self._done = done

    def set(self) -> None:
        if not self._done.is_set():
            self._done.set()
            faulthandler.cancel_dump_traceback_later()


class GameStopped(BaseException):
    """Raised in the main thread by SIGTERM/SIGHUP (like KeyboardInterrupt for Ctrl+C), so a
    stop is immediate even in the middle of a long step (loading a character)."""


def stop_on_signals(holder: dict) -> None:
    """SIGTERM/SIGHUP (a supervisor, systemd, a closing terminal) end the game at once, like a
    normal exit: a therapist session in progress is ended (attempt interrupted) and saved.
    ``holder["app"]`` is the App once it exists."""

    def stop(signum, _frame) -> None:
        log.warning("stopping on signal %d", signum)
        holder["stopping"] = signal.Signals(signum).name
        app = holder.get("app")
        if app is not None:
            app.interrupted = True
            app.running = False
        if app is None or not app._closed:
            raise GameStopped(signal.Signals(signum).name)

    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, stop)
    if hasattr(signal, "SIGUSR1"):  # `kill -USR1 PID` prints where a stuck game is
        faulthandler.register(signal.SIGUSR1, all_threads=True)


# --- the screenshot tour ------------------------------------------------------------------------
SHOT_SIZES = ((1280, 720), (1024, 768))


def _stroke(app, points, finger_id=None):
    """Feed a drag along ``points`` (window pixels) as mouse or finger events."""
    from game import input as gi

    if finger_id is None:
        app.step(1 / 60, [gi.mouse_down(*points[0])])
        for p in points[1:]:
            app.step(1 / 60, [gi.mouse_move(*p, buttons=(1, 0, 0))])
        return lambda: app.step(1 / 60, [gi.mouse_up(*points[-1])])
    app.step(1 / 60, [gi.finger(gi.DOWN, finger_id, *points[0], app.size)])
    for p in points[1:]:
        app.step(1 / 60, [gi.finger(gi.MOVE, finger_id, *p, app.size)])
    return lambda: app.step(1 / 60, [gi.finger(gi.UP, finger_id, *points[-1], app.size)])


def canvas_stroke_points(scene, region: str, shape: str = "smile", n: int = 24):
    """Window pixels of a stroke across ``region``'s canvas (smile, frown or raise)."""
    rect = scene.panel.canvas_px(scene.editor.rig.region(region).canvas)
    pts = []
    for i in range(n):
        u = i / (n - 1)
        x = rect.x + rect.w * (0.06 + 0.88 * u)
        bend = (2 * u - 1) ** 2
        if shape == "smile":
            y = rect.y + rect.h * (0.15 + 0.7 * (1 - bend))
        elif shape == "frown":
            y = rect.y + rect.h * (0.85 - 0.7 * (1 - bend))
        else:
            y = rect.y + rect.h * (0.2 + 0.1 * bend)
        pts.append((x, y))
    # canvases may overlap (the smaller one wins): start where the stroke lands in ``region``
    rig = scene.editor.rig
    first = next(
        (i for i, p in enumerate(pts) if rig.region_at(*scene.panel.to_panel(*p)) == region), 0
    )
    return pts[first:] if len(pts) - first >= 6 else pts


def take_screenshots(out_dir, provider=None, sizes=SHOT_SIZES) -> list[str]:
    """Drive every scene with synthetic pointer events and save PNGs into ``out_dir``."""
    import tempfile
    from pathlib import Path

    from game.app import App
    from game.eventlog import MemoryEventLog
    from game.scenes.attract import AttractScene
    from game.scenes.build_a_face import BuildAFaceScene
    from game.scenes.character_select import CharacterSelectScene
    from game.scenes.export import ExportScene
    from game.scenes.grownups import GrownUpsScene
    from game.scenes.mode_select import ModeSelectScene
    from game.scenes.pin_pad import PinPadScene
    from game.scenes.start import StartScene
    from game.scenes.timeline_files import TimelineFilesScene

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    saved = []
    with tempfile.TemporaryDirectory() as data:
        for w, h in sizes:
            app = App(
                (w, h),
                data_dir=Path(data),
                event_log=MemoryEventLog(),
                provider=provider,
                wall_clock=lambda: 1_700_000_000.0,
            )

            def shot(name, app=app, w=w, h=h):
                path = out / f"{name}-{w}x{h}.png"
                app.screenshot(path)
                saved.append(str(path))

            def settle(seconds=0.5, app=app):
                for _ in range(int(seconds * 60)):
                    app.step(1 / 60)

            app.push(StartScene(app))
            settle(0.3)
            shot("01-start")
            app.push(CharacterSelectScene(app))
            settle(0.1)
            shot("02-character-select")
            app.push(ModeSelectScene(app))
            settle(0.1)
            shot("03-mode-select")
            scene = app.push(BuildAFaceScene(app))
            settle(0.1)
            shot("04-build-a-face")
            rig = scene.editor.rig
            names = {r.name for r in rig.regions}
            mouth = "mouth_upper" if "mouth_upper" in names else rig.regions[-1].name
            finish = _stroke(app, canvas_stroke_points(scene, mouth, "smile"), finger_id=1)
            settle(0.05)
            shot("05-drawing")
            finish()
            for region in ("brow_R", "brow_L"):
                if region in names:
                    _stroke(app, canvas_stroke_points(scene, region, "raise"))()
            scene.save_pose()
            # drag the middle edit point of the mouth curve down (a bigger smile)
            curve = scene.editor.pose.curves[mouth]
            canvas = rig.region(mouth).canvas
            pts = scene.panel.canvas_points_px(canvas, curve.points)
            mid = pts[len(pts) // 2]
            drag = [(mid[0], mid[1] + k * 3) for k in range(10)]
            finish = _stroke(app, drag)
            settle(0.05)
            shot("06-edit-point")
            finish()
            scene.save_pose()
            presets = scene._preset_names()
            for name in ("surprise", "sadness", "joy"):
                if name in presets:
                    scene.use_preset(name)
                    scene.save_pose()
            scene.tap_key(1)
            settle(1.6)
            shot("07-timeline")
            scene.tap_key(1)
            scene.toggle_play()
            settle(1.3)
            shot("08-playing")
            scene.toggle_play()
            scene.stop()
            scene.toggle_face_mode()
            scene.view.orbit(-70, -25)
            ar = scene.avatar_rect
            face_pts = [
                (ar.centerx - ar.w * 0.12 + k * ar.w * 0.012, ar.centery + ar.h * 0.18)
                for k in range(20)
            ]
            finish = _stroke(app, face_pts)
            settle(0.1)
            shot("09-draw-on-face")
            finish()
            scene.toggle_chooser()
            settle(0.1)
            shot("10-switch-character")
            scene.toggle_chooser()
            scene.save_timeline()
            app.push(ExportScene(app, scene))
            settle(0.1)
            shot("11-export")
            app.pop()
            app.push(
                TimelineFilesScene(
                    app, scene.timelines_dir(), scene.load_timeline_file, scene.view, scene.editor
                )
            )
            settle(0.1)
            shot("12-open-timeline")
            app.pop()
            app.push(PinPadScene(app))
            for d in "12":
                app.find(PinPadScene).pad.press(d)
            settle(0.1)
            shot("13-pin-pad")
            app.pop()
            app.push(GrownUpsScene(app))
            settle(0.1)
            shot("14-grown-ups")
            app.reset(AttractScene(app))
            settle(2.0)
            shot("15-attract")
            app.close()
    return saved
