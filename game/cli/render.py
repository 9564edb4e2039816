"""`buildaface render | retarget | animate | contact-sheet`: the renderer from the command line.

- ``render``: one character, one pose (a pose file or a preset name), one view → PNG;
- ``retarget``: one pose on every character side by side, labelled (thesis §3.6.4);
- ``animate``: a timeline file on a character → GIF (pillow) or MP4 (imageio-ffmpeg);
- ``contact-sheet``: every character × every preset, the picture in the README.

Heavy imports (moderngl, content, pillow) happen inside the handlers."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from game.cli import CommandError

VIEWS = ("front", "three-quarter", "side")
DEFAULT_BACKGROUND = "#e6f0fa"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="render a character in a pose to a PNG")
    p.add_argument("--character", required=True, help="character id or package folder")
    p.add_argument("--pose", default="neutral", help="a pose file (.json) or a preset name")
    _common(p, "512x512")
    p.add_argument("--highlight", default=None, help="a region whose skin glows")
    p.add_argument("--out", required=True, help="output PNG")
    p.set_defaults(handler=cmd_render)

    p = sub.add_parser("retarget", help="one pose on every character, side by side")
    p.add_argument("--pose", required=True, help="a pose file (.json) or a preset name")
    p.add_argument("--characters", default="", help="comma-separated ids (default: all)")
    _common(p, "320x320")
    p.add_argument("--out", required=True, help="output PNG")
    p.set_defaults(handler=cmd_retarget)

    p = sub.add_parser("animate", help="render a timeline to a GIF or MP4")
    p.add_argument("--timeline", required=True, help="a timeline file (buildaface.timeline/1)")
    p.add_argument("--character", required=True, help="character id or package folder")
    p.add_argument("--fps", type=int, default=15, help="frames per second (default 15)")
    _common(p, "384x384")
    p.add_argument("--out", required=True, help="output .gif or .mp4")
    p.set_defaults(handler=cmd_animate)

    p = sub.add_parser("contact-sheet", help="every character x every preset in one image")
    p.add_argument("--characters", default="", help="comma-separated ids (default: all)")
    p.add_argument("--presets", default="", help="comma-separated presets (default: all)")
    _common(p, "220x220")
    p.add_argument("--out", required=True, help="output PNG")
    p.set_defaults(handler=cmd_contact_sheet)


def _common(p: argparse.ArgumentParser, size: str) -> None:
    p.add_argument("--size", default=size, help=f"WxH in pixels (default {size})")
    p.add_argument("--view", default="front", choices=VIEWS)
    p.add_argument(
        "--background",
        default=DEFAULT_BACKGROUND,
        help=f"#RRGGBB, #RRGGBBAA or 'transparent' (default {DEFAULT_BACKGROUND})",
    )
    p.add_argument("--samples", type=int, default=4, help="MSAA samples (default 4)")


# --- parsing helpers ----------------------------------------------------------------------
def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise CommandError(f"--size must look like 640x480, got {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise CommandError(f"--size must be between 16 and 8192 pixels a side, got {text!r}")
    return w, h


def parse_color(text: str) -> tuple[float, float, float, float]:
    if text.lower() in ("transparent", "none"):
        return (0.0, 0.0, 0.0, 0.0)
    h = text.lstrip("#")
    if len(h) not in (6, 8) or any(c not in "0123456789abcdefABCDEF" for c in h):
        raise CommandError(f"--background must be #RRGGBB, #RRGGBBAA or transparent: {text!r}")
    vals = [int(h[i : i + 2], 16) / 255.0 for i in range(0, len(h), 2)]
    return tuple(vals + [1.0] * (4 - len(vals)))  # type: ignore[return-value]


def _content():
    try:
        import content
    except ImportError as exc:
        raise CommandError(f"the characters package (content/) is not available: {exc}") from None
    return content


def load_character(name: str):
    """A shipped character by id, or a character package folder."""
    content = _content()
    loader = getattr(content, "load_character", None)
    if loader is None:
        raise CommandError("content/ has no load_character yet (characters are not built)")
    try:
        return loader(name)
    except (KeyError, FileNotFoundError, LookupError) as exc:
        known = ", ".join(character_ids()) or "none"
        raise CommandError(f"no character {name!r} ({exc}); shipped characters: {known}") from None


def character_ids() -> list[str]:
    content = _content()
    lister = getattr(content, "list_characters", None)
    if lister is None:
        return []
    ids = []
    for item in lister():
        ids.append(item if isinstance(item, str) else getattr(item, "id", str(item)))
    return ids


def preset_names() -> list[str]:
    content = _content()
    for attr in ("list_presets", "preset_names"):
        fn = getattr(content, attr, None)
        if fn is not None:
            return list(fn())
    names = getattr(content, "PRESETS", None)
    return list(names) if names else []


def load_pose(spec: str):
    """A pose file (an existing path or a name ending in .json) or a preset name."""
    from engine.pose import Pose
    from engine.pose import load_pose as load_pose_file

    if spec.endswith(".json") or os.path.sep in spec or Path(spec).is_file():
        if not Path(spec).is_file():
            raise CommandError(f"pose file not found: {spec}")
        return load_pose_file(spec)
    content = _content()
    loader = getattr(content, "load_preset", None)
    if loader is None:
        if spec == "neutral":
            return Pose(name="neutral")
        raise CommandError("content/ has no load_preset yet (presets are not built)")
    try:
        return loader(spec)
    except (KeyError, FileNotFoundError, LookupError) as exc:
        known = ", ".join(preset_names()) or "none"
        raise CommandError(f"no preset {spec!r} ({exc}); presets: {known}") from None


RENDER_MEMORY_BYTES = 1 << 30  # llvmpipe refuses framebuffers much beyond this


def gl_size_limit(ctx) -> int:
    """The largest image side this GL context can render to."""
    info = ctx.info
    limits = [int(info.get(k, 0) or 0) for k in ("GL_MAX_RENDERBUFFER_SIZE", "GL_MAX_TEXTURE_SIZE")]
    viewport = info.get("GL_MAX_VIEWPORT_DIMS")
    if viewport:
        limits.append(int(min(viewport)))
    limits = [v for v in limits if v > 0]
    return min(limits) if limits else 8192


def _renderer(character, size, samples):
    import moderngl

    from engine.render import GLUnavailable, Renderer, create_offscreen_context

    try:
        ctx = create_offscreen_context()
    except GLUnavailable as exc:
        raise CommandError(str(exc)) from None
    limit = gl_size_limit(ctx)
    if max(size) > limit:
        raise CommandError(
            f"--size {size[0]}x{size[1]} is larger than this renderer can draw "
            f"(at most {limit} pixels a side here)"
        )
    w, h = size
    layers = max(1, samples) * 2  # colour + depth, per sample

    def need(ss: int) -> int:
        return (w * ss) * (h * ss) * 4 * layers

    supersample = 2 if 2 * max(size) <= limit and need(2) <= RENDER_MEMORY_BYTES else 1
    if need(supersample) > RENDER_MEMORY_BYTES:
        raise CommandError(
            f"--size {w}x{h} with --samples {samples} needs {need(1) / 2**30:.1f} GiB of render "
            f"memory (at most {RENDER_MEMORY_BYTES / 2**30:.0f} GiB): use a smaller --size or "
            "fewer --samples"
        )
    try:
        return Renderer(ctx, character, size=size, samples=samples, supersample=supersample)
    except (moderngl.Error, MemoryError) as exc:
        raise CommandError(
            f"the renderer cannot make a {size[0]}x{size[1]} image ({exc}); try a smaller --size"
        ) from None


def _camera(renderer, view: str, size, zoom: float = 1.3):
    from engine.render import portrait_camera

    return portrait_camera(renderer.bounds, view, *size, zoom=zoom)


def _solve(character, pose):
    from engine.solve import solve

    return solve(character.rig, pose)


def check_out(out: str, suffixes: tuple[str, ...] = ()) -> Path:
    """``--out`` checked before any work: not a folder, not a symbolic link (its target would
    be overwritten), a folder that exists or can be made. Returns the path."""
    path = Path(out)
    if suffixes and path.suffix.lower() not in suffixes:
        raise CommandError(f"--out must end in {' or '.join(suffixes)}, got {out!r}")
    if path.is_symlink():
        raise CommandError(f"--out {out}: a symbolic link; give a plain file path (not written)")
    if path.is_dir():
        raise CommandError(f"--out {out}: a folder; give a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CommandError(
            f"--out {out}: cannot create the folder {path.parent} ({exc.strerror or exc})"
        ) from None
    if not os.access(path.parent, os.W_OK | os.X_OK):
        raise CommandError(f"--out {out}: the folder {path.parent} is not writable")
    return path


def write_atomic_with(out: Path, write) -> None:
    """``write(tmp_path)`` into a temporary file beside ``out``, then rename it over ``out``:
    a full disk or a failure leaves the old file as it was and no partial file behind."""
    import tempfile

    fd, tmp = tempfile.mkstemp(prefix=f".{out.stem}.", suffix=f".tmp{out.suffix}", dir=out.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        if out.is_symlink():  # appeared meanwhile: still never write through it
            raise CommandError(f"--out {out}: a symbolic link; give a plain file path")
        os.replace(tmp, out)
    except OSError as exc:
        _unlink(tmp)
        why = exc.strerror or str(exc)
        raise CommandError(
            f"could not write {out}: {why} (an existing file is unchanged)"
        ) from None
    except BaseException:
        _unlink(tmp)
        raise


def _unlink(path) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


def _save_png(img, out: str) -> None:
    from PIL import Image

    path = check_out(out)
    write_atomic_with(path, lambda tmp: Image.fromarray(img, "RGBA").save(tmp, format="PNG"))


# --- commands ----------------------------------------------------------------------------
def cmd_render(args: argparse.Namespace) -> int:
    size = parse_size(args.size)
    bg = parse_color(args.background)
    check_out(args.out)
    character = load_character(args.character)
    pose = load_pose(args.pose)
    if args.highlight is not None and args.highlight not in character.rig.region_index:
        regions = ", ".join(r.name for r in character.rig.regions)
        raise CommandError(f"no region {args.highlight!r}; regions: {regions}")
    joints = _solve(character, pose)
    r = _renderer(character, size, args.samples)
    img = r.render(joints, _camera(r, args.view, size), highlight=args.highlight, background=bg)
    _save_png(img, args.out)
    print(f"wrote {args.out} ({size[0]}x{size[1]}, {character.id}, {args.pose}, {args.view})")
    return 0


def _label_font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # pillow < 10.1
        return ImageFont.load_default()


def sheet(tiles, rows: int, cols: int, tile, row_labels=(), col_labels=(), bg=(1, 1, 1, 1)):
    """Lay out (h, w, 4) uint8 tiles row-major on one RGBA image with labels."""
    import numpy as np
    from PIL import Image, ImageDraw

    w, h = tile
    left = 140 if row_labels else 0
    top = 36 if col_labels else 0
    colour = tuple(int(round(c * 255)) for c in bg)
    img = Image.new("RGBA", (left + cols * w, top + rows * h), colour)
    draw = ImageDraw.Draw(img)
    font = _label_font(20)
    for i, t in enumerate(tiles):
        r, c = divmod(i, cols)
        img.alpha_composite(Image.fromarray(np.asarray(t), "RGBA"), (left + c * w, top + r * h))
    ink = (60, 50, 70, 255)
    for c, label in enumerate(col_labels):
        x = left + c * w + w / 2
        draw.text((x, top / 2), label, fill=ink, font=font, anchor="mm")
    for r, label in enumerate(row_labels):
        draw.text((left - 12, top + r * h + h / 2), label, fill=ink, font=font, anchor="rm")
    return np.asarray(img)


def cmd_retarget(args: argparse.Namespace) -> int:
    size = parse_size(args.size)
    bg = parse_color(args.background)
    check_out(args.out)
    ids = [c for c in args.characters.split(",") if c] or character_ids()
    if not ids:
        raise CommandError("no characters to show: pass --characters a,b,…")
    pose = load_pose(args.pose)
    characters = [load_character(c) for c in ids]
    r = _renderer(characters[0], size, args.samples)
    tiles = []
    for character in characters:
        r.set_character(character)
        joints = _solve(character, pose)
        tiles.append(r.render(joints, _camera(r, args.view, size), background=bg))
    labels = [getattr(c, "name", c.id) or c.id for c in characters]
    _save_png(sheet(tiles, 1, len(tiles), size, col_labels=labels, bg=bg), args.out)
    print(f"wrote {args.out}: {args.pose} on {', '.join(ids)}")
    return 0


def cmd_contact_sheet(args: argparse.Namespace) -> int:
    size = parse_size(args.size)
    bg = parse_color(args.background)
    check_out(args.out)
    ids = [c for c in args.characters.split(",") if c] or character_ids()
    presets = [p for p in args.presets.split(",") if p] or preset_names()
    if not ids or not presets:
        raise CommandError("no characters or presets found in content/")
    poses = [load_pose(p) for p in presets]
    characters = [load_character(c) for c in ids]
    r = _renderer(characters[0], size, args.samples)
    tiles = []
    for character in characters:
        r.set_character(character)
        cam = _camera(r, args.view, size)
        for pose in poses:
            tiles.append(r.render(_solve(character, pose), cam, background=bg))
    names = [getattr(c, "name", c.id) or c.id for c in characters]
    img = sheet(tiles, len(characters), len(poses), size, names, presets, bg)
    _save_png(img, args.out)
    print(f"wrote {args.out}: {len(ids)} characters x {len(presets)} presets")
    return 0


def cmd_animate(args: argparse.Namespace) -> int:
    import numpy as np

    from engine.timeline import load_timeline

    size = parse_size(args.size)
    bg = parse_color(args.background)
    if not 1 <= args.fps <= 60:
        raise CommandError(f"--fps must be between 1 and 60, got {args.fps}")
    out = check_out(args.out, (".gif", ".mp4"))
    kind = out.suffix.lower()
    if not Path(args.timeline).is_file():
        raise CommandError(f"timeline file not found: {args.timeline}")
    timeline = load_timeline(args.timeline)
    if not timeline.keys:
        raise CommandError(f"{args.timeline}: the timeline has no keyframes")
    character = load_character(args.character)
    r = _renderer(character, size, args.samples)
    cam = _camera(r, args.view, size)
    count = max(1, int(round(timeline.duration * args.fps)) + 1)
    opaque = bg if bg[3] > 0 else (1.0, 1.0, 1.0, 1.0)  # video frames have no alpha

    def frames():  # rendered one at a time, straight to the writer: memory stays flat
        for i in range(count):
            pose = timeline.sample(i / args.fps, character.rig)
            img = r.render(_solve(character, pose), cam, background=opaque)
            yield np.ascontiguousarray(img[..., :3])

    if kind == ".gif":
        from game.cli.gif import GifStream

        # GIF delays are whole hundredths of a second: 15 fps alternates 70 and 60 ms so the
        # animation keeps its rate (one fixed 67 ms would be written as 60: 16.7 fps)
        ends = [round(k * 100 / args.fps) * 10 for k in range(1, count + 1)]
        delays = [b - a for a, b in zip([0, *ends[:-1]], ends, strict=True)]

        def write_gif(tmp: Path) -> None:
            with open(tmp, "wb") as fh, GifStream(fh, size) as gif:
                for frame, delay in zip(frames(), delays, strict=True):
                    gif.add(frame, delay)

        write_atomic_with(out, write_gif)
    else:
        try:
            import imageio.v2 as imageio
        except ImportError as exc:
            raise CommandError(f"MP4 needs imageio and imageio-ffmpeg ({exc})") from None

        def write_mp4(tmp: Path) -> None:
            try:
                with imageio.get_writer(
                    tmp, fps=args.fps, codec="libx264", macro_block_size=2, pixelformat="yuv420p"
                ) as writer:
                    for f in frames():
                        writer.append_data(f[: f.shape[0] // 2 * 2, : f.shape[1] // 2 * 2])
            except (RuntimeError, OSError) as exc:
                raise CommandError(f"could not write {out} with ffmpeg: {exc}") from None

        write_atomic_with(out, write_mp4)
    print(f"wrote {out}: {count} frames at {args.fps} fps ({timeline.duration:.2f} s)")
    return 0
