"""With no camera, OpenCV's "can't open camera by index" must not reach stderr on every retry:
the source logs the missing camera once (issue 10, item 5)."""

from __future__ import annotations

import subprocess
import sys

SNIPPET = """
import logging, time
logging.basicConfig(level=logging.INFO, format="LOG %(name)s: %(message)s")
from analysis.frames import SourceState, WebcamSource
src = WebcamSource(device=37, retry_s=0.5)
time.sleep(3.0)
assert src.state is SourceState.NO_CAMERA, src.state
src.close()
"""


def test_a_missing_camera_is_logged_once_and_opencv_stays_quiet():
    done = subprocess.run(
        [sys.executable, "-c", SNIPPET], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    opencv = [ln for ln in lines if "VIDEOIO" in ln or "WARN:" in ln or "camera by index" in ln]
    assert opencv == [], opencv  # about six retries in 3 s, none of them printed by OpenCV
    ours = [ln for ln in lines if ln.startswith("LOG analysis.frames: camera 37:")]
    assert len(ours) == 1 and "camera" in ours[0], lines
