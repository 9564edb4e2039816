"""`buildaface render | retarget | animate | contact-sheet` end to end (real renderer, real
files in tmp_path). Until content/ ships characters, the synthetic face stands in."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from game.cli import main
from tests.render.conftest import shifted_pose


@pytest.fixture()
def fake_content(monkeypatch, face):
    """content.load_character / load_preset / lists, answered with the synthetic face."""
    import game.cli.render as cli

    presets = {
        "neutral": shifted_pose(face.rig, "mouth_lower", 0.0).named("neutral"),
        "surprise": shifted_pose(face.rig, "mouth_lower", 0.6).named("surprise"),
    }

    def load_character(name):
        if name != "testface":
            raise KeyError(name)
        return face

    real_load_pose = cli.load_pose
    monkeypatch.setattr(cli, "load_pose", lambda s: presets.get(s) or real_load_pose(s))
    monkeypatch.setattr(cli, "load_character", lambda n: _wrap(cli, load_character, n))
    monkeypatch.setattr(cli, "character_ids", lambda: ["testface"])
    monkeypatch.setattr(cli, "preset_names", lambda: list(presets))
    return presets


def _wrap(cli, fn, name):
    try:
        return fn(name)
    except KeyError:
        raise cli.CommandError(f"no character {name!r}") from None


def _png(path):
    return np.asarray(Image.open(path).convert("RGBA"))


def test_render_a_pose_file(tmp_path, fake_content, capsys):
    from engine.pose import save_pose

    pose_file = tmp_path / "open.json"
    save_pose(pose_file, fake_content["surprise"])
    out = tmp_path / "face.png"
    rc = main(
        [
            "render",
            "--character",
            "testface",
            "--pose",
            str(pose_file),
            "--size",
            "160x120",
            "--view",
            "three-quarter",
            "--highlight",
            "brow_L",
            "--out",
            str(out),
        ]
    )
    assert rc == 0, capsys.readouterr().err
    img = _png(out)
    assert img.shape == (120, 160, 4)
    bg = np.array([0xE6, 0xF0, 0xFA])
    assert (np.abs(img[..., :3].astype(int) - bg).max(axis=2) > 10).mean() > 0.1


def test_render_bad_inputs_are_friendly(tmp_path, fake_content, capsys):
    out = str(tmp_path / "x.png")
    assert main(["render", "--character", "nobody", "--out", out]) == 2
    assert "no character 'nobody'" in capsys.readouterr().err
    assert main(["render", "--character", "testface", "--size", "big", "--out", out]) == 2
    assert "--size" in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"schema": "buildaface.pose/1", "curves": 3}))
    assert main(["render", "--character", "testface", "--pose", str(bad), "--out", out]) == 2
    err = capsys.readouterr().err
    assert "bad.json" in err and "curves" in err and "Traceback" not in err
    assert main(["render", "--character", "testface", "--highlight", "ear", "--out", out]) == 2
    assert "no region 'ear'" in capsys.readouterr().err


def test_render_without_gl_names_the_packages(tmp_path, fake_content, monkeypatch, capsys):
    import moderngl

    def broken(*a, **k):
        raise Exception("libEGL.so.1: cannot open shared object file")

    monkeypatch.setattr(moderngl, "create_standalone_context", broken)
    rc = main(["render", "--character", "testface", "--out", str(tmp_path / "x.png")])
    err = capsys.readouterr().err
    assert rc == 2
    assert "libegl1" in err and "libgl1-mesa-dri" in err and "Traceback" not in err
    assert not (tmp_path / "x.png").exists()


def test_retarget_and_contact_sheet(tmp_path, fake_content):
    out = tmp_path / "sheet.png"
    rc = main(
        [
            "retarget",
            "--pose",
            "surprise",
            "--characters",
            "testface,testface",
            "--size",
            "96x96",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    img = _png(out)
    assert img.shape[1] == 2 * 96 and img.shape[0] == 96 + 36
    # each tile is exactly what `render` draws for that character and pose: the surprised
    # face, not a blank tile, and not the neutral one
    top = 36
    singles = {}
    for pose in ("surprise", "neutral"):
        singles[pose] = tmp_path / f"{pose}.png"
        render = ["render", "--character", "testface", "--pose", pose, "--size", "96x96"]
        assert main([*render, "--out", str(singles[pose])]) == 0
    surprise, neutral = _png(singles["surprise"]), _png(singles["neutral"])
    assert np.array_equal(img[top:, :96], surprise) and np.array_equal(img[top:, 96:], surprise)
    background = surprise[0, 0].astype(int)
    face_pixels = (np.abs(surprise.astype(int) - background).max(axis=2) > 30).sum()
    assert face_pixels > 0.2 * 96 * 96
    assert (np.abs(surprise.astype(int) - neutral.astype(int)).max(axis=2) > 30).sum() > 20
    out = tmp_path / "contact.png"
    assert main(["contact-sheet", "--size", "64x64", "--out", str(out)]) == 0
    img = _png(out)
    assert img.shape == (36 + 64, 140 + 2 * 64, 4)


def test_a_gif_at_15_fps_plays_at_15_fps(tmp_path, fake_content):
    from engine.timeline import Timeline, save_timeline

    timeline = Timeline.from_durations([fake_content["neutral"], fake_content["surprise"]], [1, 0])
    save_timeline(tmp_path / "t.json", timeline)
    out = tmp_path / "a.gif"
    animate = ["animate", "--timeline", str(tmp_path / "t.json"), "--character", "testface"]
    assert main([*animate, "--size", "32x32", "--samples", "0", "--out", str(out)]) == 0
    gif = Image.open(out)
    delays = []
    for i in range(gif.n_frames):
        gif.seek(i)
        delays.append(gif.info["duration"])
    # 16 frames (1 s at 15 fps, both ends) last 16/15 s, in delays a GIF can store (whole
    # hundredths: 70, 60, 70…; Pillow merges identical frames and adds up their delays)
    assert sum(delays) == 1070 and all(d % 10 == 0 for d in delays)
    assert {60, 70} <= set(delays[:4])


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_animate_a_timeline(tmp_path, fake_content, suffix):
    from engine.timeline import Timeline, save_timeline

    timeline = Timeline.from_durations(
        [fake_content["neutral"], fake_content["surprise"]], [0.4, 0.0]
    )
    tl = tmp_path / "t.json"
    save_timeline(tl, timeline)
    out = tmp_path / f"anim{suffix}"
    rc = main(
        [
            "animate",
            "--timeline",
            str(tl),
            "--character",
            "testface",
            "--fps",
            "10",
            "--size",
            "96x96",
            "--samples",
            "0",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    if suffix == ".gif":
        gif = Image.open(out)
        assert gif.n_frames == 5
        gif.seek(0)
        first = np.asarray(gif.convert("RGB")).astype(int)
        gif.seek(4)
        last = np.asarray(gif.convert("RGB")).astype(int)
        assert (np.abs(first - last).max(axis=2) > 30).sum() > 20  # the mouth opened
    else:
        import imageio_ffmpeg

        reader = imageio_ffmpeg.read_frames(str(out))
        meta = next(reader)
        frames = list(reader)
        assert meta["size"] == (96, 96) and meta["fps"] == 10
        assert len(frames) == 5


def test_animate_bad_output_name(tmp_path, fake_content, capsys):
    assert (
        main(
            [
                "animate",
                "--timeline",
                "t.json",
                "--character",
                "testface",
                "--out",
                str(tmp_path / "a.avi"),
            ]
        )
        == 2
    )
    assert ".gif or .mp4" in capsys.readouterr().err


def test_render_and_retarget_shipped_characters_with_presets(tmp_path, capsys):
    import content

    ids = list(content.shipped_ids())
    assert ids, "content/ ships no characters"  # a regression, never a skip
    neutral, joy = tmp_path / "n.png", tmp_path / "joy.png"
    args = ["--character", ids[0], "--size", "128x128", "--samples", "0"]
    assert main(["render", *args, "--pose", "neutral", "--out", str(neutral)]) == 0
    assert main(["render", *args, "--pose", "joy", "--out", str(joy)]) == 0
    a, b = _png(neutral).astype(int), _png(joy).astype(int)
    assert (np.abs(a - b).max(axis=2) > 30).sum() > 30  # the preset changed the face
    assert main(["render", *args, "--pose", "glee", "--out", str(joy)]) == 2
    err = capsys.readouterr().err
    assert "no preset 'glee'" in err and "joy" in err
    sheet = tmp_path / "retarget.png"
    assert main(["retarget", "--pose", "surprise", "--size", "64x64", "--out", str(sheet)]) == 0
    assert _png(sheet).shape[1] == 64 * len(ids)
