"""Frame sources: files, folders, stills, memory, and a webcam driven by a fake capture."""

import threading
import time

import cv2
import numpy as np
import pytest

from analysis.frames import (
    ArraySource,
    FolderSource,
    FrameSource,
    SourceState,
    StillSource,
    VideoSource,
    WebcamSource,
    load_image,
    open_source,
)


def frame(i: int, shape=(48, 64)) -> np.ndarray:
    f = np.zeros((*shape, 3), np.uint8)
    f[0, 0, 0] = i % 256
    f[0, 1, 0] = i // 256
    return f


def frame_id(f: np.ndarray) -> int:
    return int(f[0, 0, 0]) + 256 * int(f[0, 1, 0])


def test_array_source_reads_in_order_then_ends():
    with ArraySource([frame(i) for i in range(3)]) as src:
        assert isinstance(src, FrameSource)
        assert [frame_id(src.read()) for _ in range(3)] == [0, 1, 2]
        assert src.read() is None and src.state is SourceState.ENDED
    assert src.state is SourceState.CLOSED
    looped = ArraySource([frame(0), frame(1)], loop=True)
    assert [frame_id(looped.read()) for _ in range(5)] == [0, 1, 0, 1, 0]


def test_still_source_once_or_repeated(tmp_path):
    path = tmp_path / "photo.png"
    cv2.imwrite(str(path), frame(7))
    once = StillSource(path)
    assert frame_id(once.read()) == 7 and once.read() is None
    repeated = StillSource(path, repeat=True)
    assert all(frame_id(repeated.read()) == 7 for _ in range(4))
    grey = StillSource(np.full((5, 6), 9, np.uint8))
    assert grey.read().shape == (5, 6, 3)


def test_folder_source_reads_images_in_name_order_and_skips_broken_ones(tmp_path):
    for i in (2, 0, 1):
        cv2.imwrite(str(tmp_path / f"f{i}.png"), frame(i))
    (tmp_path / "f15.jpg").write_bytes(b"not a jpeg")
    (tmp_path / "notes.txt").write_text("ignored")
    src = FolderSource(tmp_path)
    assert len(src) == 4
    assert [frame_id(f) for f in src] == [0, 1, 2]
    assert src.state is SourceState.ENDED
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no images"):
        FolderSource(tmp_path / "empty")


def test_video_source_reads_a_recorded_file(tmp_path):
    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10, (64, 48))
    for i in range(5):
        writer.write(np.full((48, 64, 3), 40 * i, np.uint8))
    writer.release()
    src = open_source(path)
    assert isinstance(src, VideoSource)
    means = [float(f.mean()) for f in src]
    assert len(means) == 5 and means == sorted(means)
    assert src.state is SourceState.ENDED
    src.close()


def test_bad_files_get_clear_messages(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such file"):
        load_image(tmp_path / "missing.png")
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"\x89PNG garbage")
    with pytest.raises(ValueError, match="not an image"):
        load_image(bad)
    text = tmp_path / "clip.mp4"
    text.write_text("not a video")
    with pytest.raises(ValueError, match="not a video"):
        VideoSource(text)
    with pytest.raises(FileNotFoundError):
        FolderSource(tmp_path / "nowhere")


class FakeCamera:
    """Stands in for cv2.VideoCapture. ``world`` says whether the device is plugged in and
    whether it is busy; frames carry an increasing id."""

    def __init__(self, world, device):
        self.world = world
        self.device = device
        self.opened = world["present"]
        self.settings = {}
        world["opens"] += 1

    def isOpened(self):
        return self.opened

    def set(self, prop, value):
        self.settings[prop] = value
        self.world["settings"] = dict(self.settings)
        return True

    def read(self):
        time.sleep(0.002)
        if not self.world["present"] or self.world["busy"]:
            return False, None
        self.world["count"] += 1
        return True, frame(self.world["count"])

    def release(self):
        self.opened = False


def fake_world(**kw):
    world = {"present": True, "busy": False, "count": 0, "opens": 0, "settings": {}}
    world.update(kw)
    return world


def wait_for(predicate, timeout=3.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.005)
    return False


def test_webcam_delivers_only_the_newest_frame_and_applies_settings():
    world = fake_world()
    cam = WebcamSource(3, 320, 240, 30, capture_factory=lambda i: FakeCamera(world, i))
    try:
        first = cam.wait_frame()
        assert first is not None and cam.state is SourceState.OK
        time.sleep(0.05)  # many frames arrive meanwhile; only the newest is kept
        newest = cam.read()
        assert frame_id(newest) > frame_id(first) + 3
        assert wait_for(lambda: world["count"] > frame_id(newest))
        assert cam.read() is not None and cam.read() is None  # nothing new right after a read
        assert world["settings"] == {
            cv2.CAP_PROP_FRAME_WIDTH: 320.0,
            cv2.CAP_PROP_FRAME_HEIGHT: 240.0,
            cv2.CAP_PROP_FPS: 30.0,
        }
    finally:
        cam.close()
    assert cam.state is SourceState.CLOSED


def test_no_camera_is_a_state_not_a_crash_and_it_is_found_when_plugged_in():
    world = fake_world(present=False)
    cam = WebcamSource(0, capture_factory=lambda i: FakeCamera(world, i), retry_s=0.02)
    try:
        assert wait_for(lambda: cam.state is SourceState.NO_CAMERA)
        assert cam.read() is None
        assert SourceState.NO_CAMERA.message.startswith("No camera found")
        world["present"] = True
        assert wait_for(lambda: cam.state is SourceState.OK)
        assert cam.wait_frame() is not None
    finally:
        cam.close()


def test_busy_camera_and_unplugged_mid_session_then_reconnect():
    world = fake_world(busy=True)
    cam = WebcamSource(
        0, capture_factory=lambda i: FakeCamera(world, i), retry_s=0.02, busy_s=0.05, lost_s=0.05
    )
    try:
        assert wait_for(lambda: cam.state is SourceState.BUSY)
        world["busy"] = False
        assert wait_for(lambda: cam.state is SourceState.OK)
        assert cam.wait_frame() is not None
        world["present"] = False  # unplugged
        assert wait_for(lambda: cam.state is SourceState.LOST)
        opens = world["opens"]
        assert wait_for(lambda: world["opens"] > opens + 1)  # it keeps trying
        world["present"] = True  # plugged back in
        assert wait_for(lambda: cam.state is SourceState.OK)
        before = world["count"]
        got = cam.wait_frame()
        assert got is not None and frame_id(got) >= before
        assert cam.reconnects >= 2
    finally:
        cam.close()


def test_a_capture_factory_that_raises_is_no_camera():
    def broken(i):
        raise RuntimeError("driver exploded")

    threads_before = set(threading.enumerate())
    cam = WebcamSource(0, capture_factory=broken, retry_s=0.02)
    try:
        assert wait_for(lambda: cam.state is SourceState.NO_CAMERA)
        assert cam._thread.is_alive()
    finally:
        cam.close()
    assert not cam._thread.is_alive()
    assert set(threading.enumerate()) <= threads_before  # close() leaves no thread behind


def test_open_source_dispatches_on_the_spec(tmp_path):
    cv2.imwrite(str(tmp_path / "a.png"), frame(1))
    assert isinstance(open_source(tmp_path), FolderSource)
    assert isinstance(open_source(tmp_path / "a.png"), StillSource)
    cam = open_source("5", capture_factory=lambda i: FakeCamera(fake_world(present=False), i))
    try:
        assert isinstance(cam, WebcamSource) and cam.device == 5
    finally:
        cam.close()


def test_mirroring_a_preview_moves_points_with_the_pixels():
    from analysis.frames import mirror_frame, mirror_points

    f = np.zeros((4, 10, 3), np.uint8)
    f[2, 1] = 255
    m = mirror_frame(f)
    ys, xs = np.nonzero(m[..., 0])
    np.testing.assert_allclose(mirror_points(np.array([[1.0, 2.0]]), 10), [[xs[0], ys[0]]])


def test_a_camera_warming_up_is_not_called_busy():
    world = fake_world(busy=True)

    class WarmingUp(FakeCamera):
        reads = 0

        def read(self):
            WarmingUp.reads += 1
            if WarmingUp.reads > 8:
                world["busy"] = False
            return super().read()

    cam = WebcamSource(0, capture_factory=lambda i: WarmingUp(world, i), busy_s=2.0)
    try:
        assert cam.wait_frame() is not None and cam.state is SourceState.OK
        assert world["opens"] == 1  # never given up and reopened
    finally:
        cam.close()
