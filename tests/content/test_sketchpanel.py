"""The sketch panel background: a face line drawing matching the canvases."""

import numpy as np

import content
from content import layout as L
from content.sketchpanel import PAPER


def test_background_shape_and_features():
    img = content.sketch_background((320, 240))
    assert img.shape == (240, 320, 4) and img.dtype == np.uint8
    assert (img[..., 3] == 255).all()
    ink = np.abs(img[..., :3].astype(int) - PAPER[:3]).sum(axis=2) > 60
    for region in ("brow_R", "brow_L", "lid_R", "lid_L", "mouth_upper", "nose"):
        r = L.CANVASES[region]
        box = ink[int(r.y0 * 240) : int(r.y1 * 240), int(r.x0 * 320) : int(r.x1 * 320)]
        assert box.any(), region  # each feature is drawn inside its canvas
    assert ink.mean() < 0.2  # a line drawing, not a filled picture


def test_canvases_overlay_changes_only_with_the_flag():
    a = content.sketch_background(200)
    b = content.sketch_background(200, canvases=True)
    assert a.shape == (200, 200, 4)
    r = L.CANVASES["cheek_L"]
    y, x = int((r.y0 + 0.02) * 200), int((r.x0 + 0.02) * 200)
    assert not np.array_equal(a[y, x], b[y, x])
    np.testing.assert_array_equal(a, content.sketch_background(200))  # deterministic
