"""Game benchmarks (docs/game.md):

- ``game.frame_ms_drawing``: median frame time (input + fixed update + draw, the avatar
  re-rendered every frame) in Build-a-Face at 1280×720 while a stroke is drawn on the mouth
  canvas, with the first shipped character (the demo face if none is shipped);
- ``game.startup_s``: wall time from starting ``python -m game play`` to its first interactive
  frame (the start screen drawn and flipped), measured by this process;
- ``game.build_a_face_ready_s``: in-process time to open Build-a-Face (character load, renderer,
  thumbnails) — the wait after tapping a character.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench import count

os.environ.setdefault("SDL_VIDEODRIVER", "offscreen")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")


def _provider():
    try:
        import content

        if content.list_characters():
            return None
    except (ImportError, AttributeError):
        pass
    from game.avatar_view import DemoProvider

    return DemoProvider()


def frame_ms_drawing(frames: int = 90) -> tuple[float, str]:
    from game import input as gi
    from game.app import App
    from game.eventlog import MemoryEventLog
    from game.scenes.build_a_face import BuildAFaceScene

    with tempfile.TemporaryDirectory() as data:
        app = App(
            (1280, 720), data_dir=Path(data), event_log=MemoryEventLog(), provider=_provider()
        )
        t0 = time.perf_counter()
        scene = app.push(BuildAFaceScene(app))
        app.step(1 / 60)
        ready = time.perf_counter() - t0
        names = [r.name for r in scene.editor.rig.regions]
        region = "mouth_upper" if "mouth_upper" in names else names[-1]
        rect = scene.panel.canvas_px(scene.editor.rig.region(region).canvas)
        cx, cy = rect.center
        app.step(1 / 60, [gi.mouse_down(cx - rect.w * 0.4, cy)])
        times = []
        for i in range(frames):
            u = (i % 30) / 29
            x = cx - rect.w * 0.4 + rect.w * 0.8 * u
            y = cy + rect.h * 0.35 * (1 if (i // 30) % 2 else -1) * (1 - (2 * u - 1) ** 2)
            t = time.perf_counter()
            app.step(1 / 60, [gi.mouse_move(x, y, buttons=(1, 0, 0))])
            times.append((time.perf_counter() - t) * 1000.0)
        app.step(1 / 60, [gi.mouse_up(x, y)])
        backend = scene.view.backend
        app.close()
    times.sort()
    return round(times[len(times) // 2], 2), backend, round(ready, 3)


def startup_s(repeat: int = 3) -> float:
    env = dict(os.environ, SDL_VIDEODRIVER="offscreen", SDL_AUDIODRIVER="dummy")
    best = []
    with tempfile.TemporaryDirectory() as data:
        env["BUILDAFACE_DATA_DIR"] = data
        for _ in range(repeat):
            t0 = time.perf_counter()
            proc = subprocess.Popen(
                [sys.executable, "-m", "game", "play", "--startup-probe"],
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                text=True,
                env=env,
            )
            elapsed = None
            for line in proc.stdout:
                if line.startswith("first_frame_s"):
                    elapsed = time.perf_counter() - t0
            proc.wait(timeout=60)
            if elapsed is not None:
                best.append(elapsed)
    best.sort()
    return round(best[len(best) // 2], 3) if best else float("nan")


def _compare_one(mode: str, frames: int = 40) -> float:
    """Median ms per frame of the avatar (698×442, re-posed every frame) composited with a
    full-window UI layer: ``offscreen`` (render, read back, blit, as the game does) or
    ``window`` (render into a pygame OPENGL window, UI uploaded as a texture)."""
    import numpy as np
    import pygame

    from engine import camera as cam
    from game.avatar_view import rgba_to_surface

    provider = _provider()
    if provider is None:
        import content

        ch = content.load_character(content.list_characters()[0].id)
    else:
        ch = next(iter(provider.chars.values()))
    w, h, aw, ah = 1280, 720, 698, 442
    camera = cam.orbit(*cam.framing(ch.mesh.bounds), 0, 0, aw, ah)
    rows = ch.rig.region_joints[ch.rig.regions[-1].name]

    def joints(i):
        j = ch.rig.neutral.copy()
        j[rows, 1] += 0.05 * np.sin(i / 5)
        return j

    pygame.init()
    ui = pygame.Surface((w, h), pygame.SRCALPHA)
    times = []
    if mode == "offscreen":
        from engine.render import Renderer, create_offscreen_context

        screen = pygame.display.set_mode((w, h))
        r = Renderer(create_offscreen_context(), ch, size=(aw, ah))
        for i in range(frames):
            t = time.perf_counter()
            img = r.render(joints(i), camera, background=(0, 0, 0, 0))
            screen.fill((200, 220, 230))
            screen.blit(rgba_to_surface(img), (12, 96))
            screen.blit(ui, (0, 0))
            pygame.display.flip()
            times.append((time.perf_counter() - t) * 1000)
    else:
        import moderngl

        from engine.render import Renderer

        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MAJOR_VERSION, 3)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MINOR_VERSION, 3)
        pygame.display.gl_set_attribute(
            pygame.GL_CONTEXT_PROFILE_MASK, pygame.GL_CONTEXT_PROFILE_CORE
        )
        pygame.display.set_mode((w, h), pygame.OPENGL | pygame.DOUBLEBUF)
        ctx = moderngl.create_context()
        r = Renderer(ctx, ch, size=(aw, ah))
        tex = ctx.texture((w, h), 4)
        prog = ctx.program(
            vertex_shader="#version 330\nin vec2 p; out vec2 uv; void main() {"
            " uv = vec2((p.x + 1) / 2, (1 - p.y) / 2); gl_Position = vec4(p, 0, 1); }",
            fragment_shader="#version 330\nuniform sampler2D t; in vec2 uv; out vec4 c;"
            " void main() { c = texture(t, uv); }",
        )
        vbo = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], np.float32).tobytes())
        vao = ctx.vertex_array(prog, [(vbo, "2f", "p")])
        for i in range(frames):
            t = time.perf_counter()
            ctx.screen.use()
            ctx.clear(0.78, 0.86, 0.9, 1.0)
            r.draw(
                joints(i),
                camera,
                background=None,
                framebuffer=ctx.screen,
                viewport=(12, h - 96 - ah, aw, ah),
            )
            tex.write(pygame.image.tobytes(ui, "RGBA"))
            ctx.enable(moderngl.BLEND)
            ctx.disable(moderngl.DEPTH_TEST)
            tex.use(0)
            vao.render(moderngl.TRIANGLE_STRIP)
            pygame.display.flip()
            times.append((time.perf_counter() - t) * 1000)
    pygame.quit()
    times = sorted(times[5:])
    return round(times[len(times) // 2], 2)


def compare_gl(repeat: int = 2) -> dict[str, float]:
    """Both avatar paths, each in its own process (a window's GL mode is per process)."""
    out = {}
    for mode in ("offscreen", "window"):
        vals = []
        for _ in range(repeat):
            res = subprocess.run(
                [sys.executable, "-m", "bench.game", "--compare", mode],
                capture_output=True,
                text=True,
                timeout=120,
                env=dict(
                    os.environ, SDL_VIDEODRIVER=os.environ.get("SDL_VIDEODRIVER", "offscreen")
                ),
            )
            lines = [ln for ln in res.stdout.splitlines() if ln.startswith("ms ")]
            if lines:
                vals.append(float(lines[-1].split()[1]))
        key = "game.avatar_ms_offscreen_blit" if mode == "offscreen" else "game.avatar_ms_gl_window"
        out[key] = min(vals) if vals else float("nan")
    return out


def run() -> dict[str, float | str]:
    frame, backend, ready = frame_ms_drawing(count(90, 4))
    figures = {
        "game.frame_ms_drawing": frame,
        "game.render_backend": backend,
        "game.build_a_face_ready_s": ready,
        "game.startup_s": startup_s(count(3, 1)),
    }
    figures.update(compare_gl(count(2, 1)))
    from bench.game_become import speed as become_speed  # Become's real scene (docs/become.md)

    figures.update(become_speed())
    return figures


if __name__ == "__main__":  # pragma: no cover
    if len(sys.argv) == 3 and sys.argv[1] == "--compare":
        print(f"ms {_compare_one(sys.argv[2], count(40, 8))}")
    else:
        print(run())
