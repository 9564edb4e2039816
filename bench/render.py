"""Renderer benchmarks (issue 4 §3): one interactive frame and the bare render floor.

- ``render.frame_ms_{10k,50k,100k,200k}``: one interactive frame while a stroke is drawn on
  the mouth_lower canvas: the stroke so far → canvas curve → ``engine.solve.solve`` → skinning
  → toon pass + ink-line pass at 1280×720 → readback to numpy. Every frame
  has a new stroke sample (so a new pose); median over 40 frames.
- ``render.floor_ms_*``: the bare render + readback of the same mesh, unposed, same settings,
  always a full redraw. A frame is an incremental redraw (only the rectangle the moved joints
  can touch; pixel-identical to a full redraw, tested), which is why it can be below the floor.
- ``render.ratio_100k``: frame / floor at 100k triangles (target ≤ 1.5).
- ``render.frame_ms_100k_gpu_skinning`` / ``..._cpu_skinning``: the frame with each skinning
  path forced (the default, "auto", picks CPU skinning on llvmpipe; see docs/rendering.md);
  ``render.frame_full_ms_100k_*``: the same with incremental redraws off (every frame redrawn
  whole: the cost when the camera moves), ``render.ratio_full_100k_*`` its ratio to a floor
  measured interleaved with it.
- ``render.frame_ms_100k_msaa4`` / ``render.floor_ms_100k_msaa4``: the same with 4x MSAA (the
  main figures use ``samples=0``, the interactive setting on llvmpipe).
- ``render.triangles_*``: the actual triangle counts of the meshes measured.
Meshes are made by subdividing the smallest shipped character
(engine.render.synthetic.scaled_character); a target below its size (10k) regenerates it from
its character.json with a coarser generator grid first. Until content/ ships characters, the
synthetic test face.
"""

from __future__ import annotations

import logging
import os
import time

import numpy as np

from bench import count, median_ms, quick

log = logging.getLogger(__name__)

SIZE = (1280, 720)
TARGETS = {"10k": 10_000, "50k": 50_000, "100k": 100_000, "200k": 200_000}
FRAMES = 40
# The interactive setting on llvmpipe: no MSAA (4x MSAA doubles the raster cost there; the
# ink lines hide most stair-steps). The 4x numbers are measured too (render.*_msaa4).
SAMPLES = 0


def base_character():
    """The smallest shipped character (so every target can be reached by subdividing it),
    or the synthetic test face when content/ has none yet."""
    try:
        from content import list_characters, load_character

        chars = [load_character(c.id) for c in list_characters() if c.shipped]
        if chars:
            return min(chars, key=lambda c: len(c.mesh.faces))
    except Exception as exc:  # content not built yet (or broken): still measure the renderer
        log.warning("no shipped characters (%s); benchmarking the synthetic test face", exc)
    from engine.render.synthetic import synthetic_face

    return synthetic_face(subdivisions=4)


def _regenerated(character, scale: float):
    """The same character.json with the generator's grid resolution scaled by ``scale``,
    loaded from a temp folder."""
    import json
    import tempfile
    from pathlib import Path

    from content import load_character
    from content.face import FaceParams

    manifest = json.loads((Path(character.source) / "character.json").read_text())
    params = manifest["generator"]["params"]
    defaults = FaceParams()
    for key in ("skin_cols", "skin_rows", "hair_cols", "hair_rows"):
        params[key] = max(12, int(round(params.get(key, getattr(defaults, key)) * scale)))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / character.id
        folder.mkdir()
        (folder / "character.json").write_text(json.dumps(manifest))
        return load_character(folder)


def coarser(character, triangles: int):
    """A shipped (generated) character with at most ``triangles`` triangles: regenerated with a
    coarser grid (eyes, teeth and brows keep their own fixed resolution, so the count is
    fitted as fixed + variable·scale²). None if the character is not generated."""
    try:
        full = len(character.mesh.faces)
        probe = _regenerated(character, 0.5)
        variable = (full - len(probe.mesh.faces)) / 0.75
        fixed = full - variable
        if fixed >= triangles or variable <= 0:
            return None
        # below a fifth of the grid the generator's thin pieces degenerate
        scale = max(0.2, float(np.sqrt(max(triangles - fixed, 1.0) / variable)) * 0.97)
        small = _regenerated(character, scale)
        ok = np.isfinite(small.mesh.vertices).all()
        return small if ok and len(small.mesh.faces) <= 1.05 * triangles else None
    except Exception as exc:  # not a generated character, or an older generator
        log.warning("could not make a coarser %s (%s)", character.id, exc)
        return None


def at_triangles(base, triangles: int):
    """``base`` with about ``triangles`` triangles: subdivided, or regenerated coarser."""
    from engine.render.synthetic import scaled_character

    if len(base.mesh.faces) > triangles * 1.05:
        small = coarser(base, triangles)
        if small is not None:
            return scaled_character(small, triangles)
    return scaled_character(base, triangles)


def stroke_frames(character, region: str = "mouth_lower", frames: int = FRAMES):
    """Callables, one per frame: each draws the stroke up to one more sample, solves and
    returns the joints — the engine side of an interactive frame."""
    from engine.sketch import canvas_curve
    from engine.solve import solve
    from engine.stroke import Stroke

    rig = character.rig
    canvas = rig.region(region).canvas
    t = np.linspace(0.0, 1.0, frames + 4)
    pts = np.column_stack([0.05 + 0.9 * t, 0.3 + 0.5 * np.sin(np.pi * t)])  # a big frown-down
    panel = canvas.denormalize(pts)
    state = {"k": 3}

    def frame(pose_base):
        k = state["k"]
        state["k"] = 3 + (k - 2) % (len(panel) - 3)
        curve = canvas_curve(rig, region, Stroke.from_points(panel[:k]))
        return solve(rig, pose_base.with_curve(region, curve))

    return frame


def measure(renderer, character, camera, floor_renderer=None, frames: int = FRAMES):
    """(frame_ms, floor_ms): medians over ``frames`` of an interactive frame on ``renderer``
    and of a bare unposed full render on ``floor_renderer`` (the same mesh, incremental
    redraws off; default: ``renderer`` itself with incremental redraws switched off),
    interleaved (floor, frame, floor, …) so that load from other processes on the machine
    hits both alike."""
    frames = count(frames)
    from engine.pose import Pose

    next_joints = stroke_frames(character)
    pose = Pose()
    floor_r = floor_renderer
    if floor_r is None:
        floor_r = renderer

    def floor():
        keep = floor_r.incremental
        floor_r.incremental = False
        floor_r.render(None, camera)
        floor_r.incremental = keep

    def frame():
        renderer.render(next_joints(pose), camera)

    for _ in range(3):
        floor()
        frame()
    times: dict[str, list[float]] = {"floor": [], "frame": []}
    for _ in range(frames):
        for name, fn in (("floor", floor), ("frame", frame)):
            t0 = time.perf_counter()
            fn()
            times[name].append((time.perf_counter() - t0) * 1000.0)
    return (
        round(float(np.median(times["frame"])), 3),
        round(float(np.median(times["floor"])), 3),
    )


def _details(ctx, character, camera) -> dict[str, float | str]:
    """The 100k extras: each skinning path forced, MSAA, and the engine-side parts."""
    from engine.pose import Pose
    from engine.render import Renderer

    out: dict[str, float | str] = {}
    floor = Renderer(ctx, character, size=SIZE, samples=SAMPLES, incremental=False)
    for mode in ("gpu", "cpu"):
        forced = Renderer(ctx, character, size=SIZE, samples=SAMPLES, skinning=mode)
        out[f"render.frame_ms_100k_{mode}_skinning"] = measure(forced, character, camera, floor)[0]
        forced.incremental = False
        full, floor_ms = measure(forced, character, camera, floor)
        out[f"render.frame_full_ms_100k_{mode}_skinning"] = full
        out[f"render.ratio_full_100k_{mode}_skinning"] = round(full / floor_ms, 3)
        forced.release()
    floor.release()
    msaa = Renderer(ctx, character, size=SIZE, samples=4)
    frame, floor_ms = measure(msaa, character, camera)
    out["render.frame_ms_100k_msaa4"], out["render.floor_ms_100k_msaa4"] = frame, floor_ms
    msaa.release()
    next_joints = stroke_frames(character)
    out["render.solve_ms_100k"] = median_ms(lambda: next_joints(Pose()), FRAMES)
    joints = next_joints(Pose())
    out["render.skin_numpy_ms_100k"] = median_ms(lambda: character.posed_vertices(joints), FRAMES)
    return out


def run() -> dict[str, float | str]:
    from engine.camera import front
    from engine.render import Renderer, create_offscreen_context

    ctx = create_offscreen_context()
    base = base_character()
    base.rig.warm()
    figures: dict[str, float | str] = {
        "render.character": base.id,
        "render.samples": SAMPLES,
        "render.load_avg_1min": round(os.getloadavg()[0], 2),
    }
    renderer = None
    targets = {"10k": TARGETS["10k"]} if quick() else TARGETS
    for label, target in targets.items():
        t0 = time.perf_counter()
        character = at_triangles(base, target)
        log.info(
            "scaled %s to %d triangles in %.1f s",
            base.id,
            len(character.mesh.faces),
            time.perf_counter() - t0,
        )
        if renderer is None:
            renderer = Renderer(ctx, character, size=SIZE, samples=SAMPLES)
        else:
            renderer.set_character(character)
        camera = front(renderer.bounds, *SIZE)
        frame, floor = measure(renderer, character, camera)
        figures[f"render.frame_ms_{label}"] = frame
        figures[f"render.floor_ms_{label}"] = floor
        figures[f"render.triangles_{label}"] = float(len(character.mesh.faces))
        if label == "100k":
            figures["render.ratio_100k"] = round(frame / floor, 3)
            figures["render.skinning_auto"] = renderer.skinning
            figures.update(_details(ctx, character, camera))
    renderer.release()
    ctx.release()
    return figures


if __name__ == "__main__":  # pragma: no cover
    import json

    logging.basicConfig(level=logging.INFO)
    print(json.dumps(run(), indent=2))
