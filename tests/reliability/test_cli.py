"""Issue 13, case 9: the real CLI (subprocesses) on bad inputs and hostile outputs. Each gets a
one-line error naming the file or field and a non-zero exit: never a traceback, never a
silent wrong result, never a destroyed output."""

from __future__ import annotations

import json
import os
import resource
import shutil
import signal
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import pytest

from engine.timeline import Timeline, save_timeline


def cli(*args, env=None, timeout=300, limit_file_bytes=None):
    def limits():
        if limit_file_bytes is not None:  # a "full disk" for this process only
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit_file_bytes, limit_file_bytes))

    r = subprocess.run(
        [sys.executable, "-m", "game", *map(str, args)],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=limits,
    )
    assert "Traceback" not in r.stderr, r.stderr
    return r


def refused(r, *words):
    """Exit 2 with one line on stderr that says each of ``words``."""
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip() and not ln.startswith("WARNING")]
    assert len(lines) == 1, r.stderr
    for w in words:
        assert str(w) in lines[0], (w, lines[0])
    return lines[0]


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    root = tmp_path_factory.mktemp("cli")
    e = {**os.environ, "BUILDAFACE_DATA_DIR": str(root / "data")}
    e.setdefault("BUILDAFACE_CACHE_DIR", str(root / "cache"))
    return e


@pytest.fixture(scope="module")
def good_pose(tmp_path_factory, env):
    folder = tmp_path_factory.mktemp("poses")
    path = folder / "ok.json"
    r = cli(
        "pose", "sketch", "--stroke", "mouth_lower: 0.1,0.6 0.5,0.9 0.9,0.6", "--out", path,
        env=env,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    return json.loads(path.read_text())


# ------------------------------------------------------------------------------- JSON inputs


def _variant(good, tmp_path, name, change):
    data = json.loads(json.dumps(good))
    text = change(data)
    path = tmp_path / f"{name}.json"
    path.write_text(text if isinstance(text, str) else json.dumps(data))
    return path


@pytest.mark.parametrize(
    "name, change, words",
    [
        ("bigint", lambda d: json.dumps(d).replace('"joints": 3', '"joints": ' + "9" * 400), ["digits"]),
        ("deep", lambda d: '{"schema": "buildaface.pose/1", "curves": ' + "[" * 100_000 + "]" * 100_000 + "}", ["nested"]),
        ("huge_point", lambda d: d["curves"]["mouth_lower"]["points"][0].__setitem__(0, 1e308), ["curves.mouth_lower.points", "1e+308"]),
        ("huge_disp", lambda d: d["curves"]["mouth_lower"].__setitem__("displacement", [0, 1e300, 0]), ["curves.mouth_lower.displacement"]),
        ("infinity", lambda d: json.dumps(d).replace("0.1", "Infinity", 1), ["finite", "Infinity"]),
        ("overflow", lambda d: json.dumps(d).replace("0.1", "1e400", 1), ["finite"]),
        ("nan", lambda d: json.dumps(d).replace("0.1", "NaN", 1), ["finite", "NaN"]),
    ],
)  # fmt: skip
def test_hostile_pose_json_is_refused_naming_file_and_field(
    good_pose, tmp_path, env, name, change, words
):
    path = _variant(good_pose, tmp_path, name, change)
    r = cli("pose", "solve", "--character", "boy", "--pose", path, env=env)
    refused(r, path, *words)


@pytest.mark.parametrize("kind", ["fifo", "dev_zero", "folder"])
def test_a_fifo_dev_zero_or_folder_as_pose_never_hangs_or_fills_memory(tmp_path, env, kind):
    if kind == "fifo":
        path = tmp_path / "pose.json"
        os.mkfifo(path)
    elif kind == "dev_zero":
        path = Path("/dev/zero")
    else:
        path = tmp_path / "poses.json"
        path.mkdir()
    r = cli("pose", "solve", "--character", "boy", "--pose", path, env=env, timeout=60)
    refused(r, path)


def test_pose_sketch_never_writes_infinity(tmp_path, env):
    out = tmp_path / "p.json"
    r = cli("pose", "sketch", "--stroke", "mouth_lower: 0.1,0.6 0.5,1e308 0.9,0.6", "--out", out, env=env)  # fmt: skip
    refused(r, "mouth_lower", "1e308")
    r = cli("pose", "sketch", "--stroke", "mouth_lower: 0.1,0.6 0.5,0.9 0.9,0.6", "--d", "mouth_lower=inf", "--out", out, env=env)  # fmt: skip
    refused(r, "--d mouth_lower")
    assert not out.exists()


def test_a_timeline_with_hostile_numbers_is_refused(good_pose, tmp_path, env):
    path = tmp_path / "t.json"
    path.write_text('{"schema": "buildaface.timeline/1", "loop": false, "keys": [{"time": 1e999}]}')
    r = cli("animate", "--timeline", path, "--character", "boy", "--out", tmp_path / "a.gif", env=env)  # fmt: skip
    refused(r, path, "finite")
    assert not (tmp_path / "a.gif").exists()


# ----------------------------------------------------------------------------------- outputs


def render(out, *extra, env, **kw):
    return cli("render", "--character", "boy", "--size", "64x64", "--samples", "0", "--out", out, *extra, env=env, **kw)  # fmt: skip


def test_render_out_a_symlink_never_overwrites_its_target(tmp_path, env):
    target = tmp_path / "precious.txt"
    target.write_text("a thesis chapter")
    link = tmp_path / "face.png"
    link.symlink_to(target)
    refused(render(link, env=env), link, "symbolic link")
    assert target.read_text() == "a thesis chapter" and link.is_symlink()


def test_render_out_a_folder_and_missing_folders(tmp_path, env):
    refused(render(tmp_path, env=env), "a folder")
    deep = tmp_path / "new" / "folders" / "face.png"
    assert render(deep, env=env).returncode == 0 and deep.stat().st_size > 100


@pytest.fixture
def read_only_dir(tmp_path):
    """A folder nothing can be written to (a read-only tmpfs as root; else chmod 555; else
    /proc, which takes no new files)."""
    d = tmp_path / "ro"
    d.mkdir()
    if os.geteuid() == 0 and shutil.which("mount"):
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(d)])
        if r.returncode == 0:
            yield d
            subprocess.run(["umount", "-l", str(d)])
            return
        yield Path("/proc")
        return
    d.chmod(0o555)
    yield d
    d.chmod(0o755)


def test_a_read_only_folder_is_one_line(read_only_dir, env):
    refused(render(read_only_dir / "face.png", env=env), read_only_dir)


def test_analyze_annotate_into_a_missing_or_read_only_folder_says_so(tmp_path, env, read_only_dir):
    from PIL import Image

    img = tmp_path / "grey.png"
    Image.new("RGB", (120, 120), (180, 180, 180)).save(img)
    out = read_only_dir / "sub" / "annotated.png"
    r = cli("analyze", img, "--annotate", out, env=env)
    refused(r, "annotate", read_only_dir)
    ok = tmp_path / "made" / "annotated.png"  # a missing folder is made, the file is written
    r = cli("analyze", img, "--annotate", ok, env=env)
    assert r.returncode == 0 and ok.stat().st_size > 100, r.stderr


@pytest.fixture
def full_disk(tmp_path):
    """``(folder, limit)``: a folder on a full 1 MiB tmpfs (as root), else a plain folder and
    a per-process file-size limit that makes writes fail the same way (EFBIG, not ENOSPC)."""
    d = tmp_path / "disk"
    d.mkdir()
    if os.geteuid() == 0 and shutil.which("mount"):
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(d)])
        if r.returncode == 0:
            yield d, None
            subprocess.run(["umount", "-l", str(d)])
            return
    yield d, 1024


def fill(folder: Path) -> None:
    fd = os.open(folder / "filler.bin", os.O_WRONLY | os.O_CREAT)
    try:
        for size in (1 << 16, 4096, 512, 1):
            while True:
                try:
                    os.write(fd, b"\0" * size)
                except OSError:
                    break
    finally:
        os.close(fd)


def test_render_and_animate_on_a_full_disk_keep_the_old_files(full_disk, tmp_path, env, good_pose):
    folder, limit = full_disk
    png, gif = folder / "face.png", folder / "face.gif"
    assert render(png, env=env).returncode == 0
    pose = tmp_path / "pose.json"
    pose.write_text(json.dumps(good_pose))
    from engine.pose import load_pose

    t = tmp_path / "t.json"
    save_timeline(t, Timeline.from_durations([load_pose(pose), load_pose(pose)], [0.2, 0]))
    animate = ["animate", "--timeline", t, "--character", "boy", "--size", "64x64", "--samples", "0"]  # fmt: skip
    assert cli(*animate, "--out", gif, env=env).returncode == 0
    old_png, old_gif = png.read_bytes(), gif.read_bytes()
    if limit is None:
        fill(folder)
    refused(render(png, "--view", "side", env=env, limit_file_bytes=limit), png, "unchanged")
    refused(cli(*animate, "--view", "side", "--out", gif, env=env, limit_file_bytes=limit), gif)
    assert png.read_bytes() == old_png and gif.read_bytes() == old_gif
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]  # no temp file left
    fresh = folder / "new.gif"
    r = cli(*animate, "--out", fresh, env=env, limit_file_bytes=limit)
    assert r.returncode == 2 and not fresh.exists()  # never a 0-byte GIF


def test_a_size_beyond_the_renderer_is_refused_before_rendering(tmp_path, env):
    out = tmp_path / "big.png"
    refused(cli("render", "--character", "boy", "--size", "8192x8192", "--out", out, env=env), "--size 8192x8192")  # fmt: skip
    assert not out.exists()


def test_animate_streams_frames_memory_stays_flat(tmp_path, env, good_pose):
    """A 40 s timeline at 15 fps (601 frames) renders with about the memory of a 4 s one."""
    from engine.pose import Pose, load_pose

    pose = tmp_path / "pose.json"
    pose.write_text(json.dumps(good_pose))
    p = load_pose(pose)

    def peak_kb(seconds):
        t = tmp_path / f"t{seconds}.json"
        save_timeline(t, Timeline.from_durations([p, Pose(), p], [seconds / 2, seconds / 2, 0]))
        code = (
            "import resource, sys; from game.cli import main; "
            f"rc = main(['animate', '--timeline', {str(t)!r}, '--character', 'boy', "
            f"'--size', '256x256', '--samples', '0', '--out', {str(tmp_path / f'a{seconds}.gif')!r}]); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss); sys.exit(rc)"
        )
        r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)  # fmt: skip
        assert r.returncode == 0, r.stderr
        return int(r.stdout.strip().splitlines()[-1])

    short, long = peak_kb(4), peak_kb(40)
    # held in memory, 540 more frames of 256x256 RGB would add ~100 MB
    assert long - short < 40_000, (short, long)


# ------------------------------------------------------------------------------ other bounds


def test_a_50000_pixel_png_is_one_line(tmp_path, env):
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))

    w = h = 50_000
    head = chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 1, 0, 0, 0, 0))
    png = tmp_path / "huge.png"
    body = chunk(b"IDAT", zlib.compress(b"\0" * (w // 8 + 1) * 64))
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + head + body + chunk(b"IEND", b""))
    refused(cli("analyze", png, env=env), png, "50000x50000")


def test_match_image_a_folder_is_one_line(tmp_path, env):
    refused(cli("match", "--image", tmp_path, "--character", "boy", env=env), tmp_path, "folder")


def test_a_missing_dlib_model_is_one_line(tmp_path, env):
    from PIL import Image

    img = tmp_path / "grey.png"
    Image.new("RGB", (120, 120)).save(img)
    r = cli("analyze", img, env={**env, "BUILDAFACE_DLIB_MODEL": str(tmp_path / "none.dat")})
    refused(r, "BUILDAFACE_DLIB_MODEL", "none.dat")


def test_a_sidecar_input_size_has_an_upper_bound(tmp_path):
    from analysis.sidecar import MAX_INPUT_SIDE, _input_spec
    from engine.files import FileFormatError

    with pytest.raises(FileFormatError, match=r"input\.size.*4096"):
        _input_spec({"colour": "rgb", "size": [40000, 40000]}, tmp_path / "m.onnx.json", False)
    assert MAX_INPUT_SIDE == 4096


def test_a_setup_d_that_is_not_a_number_names_the_file_and_field(tmp_path, env):
    import content

    boy = content.load_character("boy")
    mesh = tmp_path / "face.obj"
    boy.rig.surface.export(mesh)
    setup = tmp_path / "setup.json"
    setup.write_text(
        json.dumps(
            {
                "schema": "buildaface.setup/1",
                "joints": {j.name: list(j.neutral) for j in boy.rig.joints},
                "regions": [{"name": "jaw", "d": "abc"}],
            }
        )
    )
    r = cli("import", mesh, "--setup", setup, "--out", tmp_path / "pkg", env=env)
    refused(r, setup, "regions.jaw.d", "abc")
    assert not (tmp_path / "pkg").exists()
