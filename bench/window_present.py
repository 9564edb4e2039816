"""The measurement behind docs/rendering.md "The game's window": two ways to put the avatar
and the 2D UI on screen in a real X window (Xvfb, Mesa llvmpipe), timed per frame.

- ``soft``: what the game does. The avatar is rendered in the offscreen EGL context and read
  back, blitted into SDL's software window surface (``SDL_FRAMEBUFFER_ACCELERATION=0``),
  presented with X11 shared-memory images.
- ``gl``: one GL context owned by an ``OPENGL`` window: the whole 2D UI uploaded as a texture
  each frame and drawn as a full-screen triangle, the renderer drawing the avatar straight into
  the window's framebuffer (``Renderer.draw``), then a buffer swap.

Each is timed with the avatar re-rendered every frame (a stroke being drawn) and UI-only (the
avatar unchanged). ``python -m bench.window_present`` prints the medians; each configuration
runs in its own process (an EGL context and a window GL context do not mix, see "Window
contexts"), twice, alternating.
"""

from __future__ import annotations

import os
import subprocess
import sys

W, H = 1280, 720
AVATAR = (700, 440)  # Build-a-Face's avatar panel at 1280×720
FRAMES = 60


def _one(mode: str, ui_only: bool) -> None:
    import time

    import numpy as np

    if mode == "soft":
        os.environ["SDL_FRAMEBUFFER_ACCELERATION"] = "0"
    import moderngl
    import pygame

    import content
    from engine import camera as cam
    from engine.render import Renderer, create_offscreen_context

    pygame.display.init()
    ch = content.load_character(content.list_characters()[0].id)
    ui = pygame.Surface((W, H))
    ui.fill((230, 240, 238))
    for i in range(40):
        pygame.draw.rect(ui, (200, 210, 220), (i * 30, (i * 17) % H, 60, 60), border_radius=10)
    neutral = np.array([j.neutral for j in ch.rig.joints], np.float64)
    target, dist = cam.framing(ch.mesh.bounds)
    camera = cam.orbit(target, dist * 0.8, 0, 0, *AVATAR)

    def joints(i):
        j = neutral.copy()
        j[-5:] += 0.002 * np.sin(i)
        return j

    times = []
    if mode == "soft":
        screen = pygame.display.set_mode((W, H), pygame.RESIZABLE)
        r = Renderer(create_offscreen_context(), ch, size=AVATAR)
        for i in range(FRAMES + 5):
            t0 = time.perf_counter()
            screen.blit(ui, (0, 0))
            if not ui_only or i == 0:
                img = r.render(joints(i), camera)
                avatar = pygame.image.frombuffer(img.tobytes(), AVATAR, "RGBA")
            screen.blit(avatar, (10, 95))
            pygame.display.flip()
            pygame.event.pump()
            times.append(time.perf_counter() - t0)
    else:
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MAJOR_VERSION, 3)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MINOR_VERSION, 3)
        pygame.display.gl_set_attribute(
            pygame.GL_CONTEXT_PROFILE_MASK, pygame.GL_CONTEXT_PROFILE_CORE
        )
        pygame.display.set_mode((W, H), pygame.OPENGL | pygame.DOUBLEBUF)
        ctx = moderngl.create_context()
        r = Renderer(ctx, ch, size=AVATAR)
        tex = ctx.texture((W, H), 4)
        prog = ctx.program(
            vertex_shader="""#version 330
out vec2 uv;
void main() {
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    uv = vec2(p.x, 1.0 - p.y);
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}""",
            fragment_shader="""#version 330
uniform sampler2D t; in vec2 uv; out vec4 c;
void main() { c = texture(t, uv); }""",
        )
        vao = ctx.vertex_array(prog, [])
        for i in range(FRAMES + 5):
            t0 = time.perf_counter()
            tex.write(pygame.image.tobytes(ui, "RGBA"))
            ctx.screen.use()
            tex.use(0)
            vao.render(moderngl.TRIANGLES, vertices=3)
            # a swapped back buffer is undefined: the avatar is drawn again every frame
            r.draw(joints(0 if ui_only else i), camera, viewport=(10, H - 95 - AVATAR[1], *AVATAR))
            pygame.display.flip()
            pygame.event.pump()
            times.append(time.perf_counter() - t0)
    times = sorted(times[5:])
    print(f"{1000 * times[len(times) // 2]:.1f} {1000 * times[int(len(times) * 0.9)]:.1f}")


def main() -> None:
    from bench.xwindow import XServer

    results: dict[str, list[str]] = {}
    with XServer() as xs:
        env = xs.env()
        for _round in range(2):
            for mode in ("soft", "gl"):
                for ui_only in (False, True):
                    name = f"{mode}{'_ui_only' if ui_only else ''}"
                    out = subprocess.run(
                        [sys.executable, "-m", "bench.window_present", mode, str(int(ui_only))],
                        env=env,
                        capture_output=True,
                        text=True,
                        timeout=300,
                    )
                    line = out.stdout.strip().splitlines()[-1] if out.stdout.strip() else "?"
                    results.setdefault(name, []).append(line if out.returncode == 0 else "error")
    load = os.getloadavg()[0]
    print(f"frame ms (median p90), {W}x{H}, avatar {AVATAR[0]}x{AVATAR[1]}, load {load:.1f}")
    for name, runs in results.items():
        print(f"{name:14s} " + " | ".join(runs))


if __name__ == "__main__":
    if len(sys.argv) == 3:
        _one(sys.argv[1], sys.argv[2] == "1")
    else:
        main()
