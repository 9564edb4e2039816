"""The sketch panel's background (DESIGN §6): a generic face line drawing, the same for every
character of the standard layout, with each feature drawn where its canvas lies (brows in the
brow canvases, the mouth line between the two mouth canvases…), so a child draws a brow over a
brow. Optionally the canvases are laid over it as soft rounded rectangles."""

from __future__ import annotations

import numpy as np

from content import layout as L

PAPER = (253, 251, 246, 255)
LINE = (122, 132, 160, 255)
SOFT = (196, 202, 220, 255)
CANVAS_FILL = (120, 170, 235, 34)
CANVAS_EDGE = (110, 160, 230, 140)


def _size(size) -> tuple[int, int]:
    if isinstance(size, int | float):
        return int(size), int(size)
    w, h = size
    return int(w), int(h)


def sketch_background(size=(512, 512), canvases: bool = False) -> np.ndarray:
    """(h, w, 4) uint8 RGBA; ``size`` is (width, height) or one number."""
    from PIL import Image, ImageDraw

    w, h = _size(size)
    if w < 8 or h < 8:
        raise ValueError(f"sketch background size must be at least 8×8, got {w}×{h}")
    ss = 3  # supersampling for smooth lines
    W, H = w * ss, h * ss
    img = Image.new("RGBA", (W, H), PAPER)
    dr = ImageDraw.Draw(img)
    lw = max(2, int(round(min(W, H) / 150)))

    def px(x, y):
        return (x * W, y * H)

    def rect(r):
        return r.x0, r.y0, r.x1, r.y1

    def poly(points, width=lw, fill=LINE):
        dr.line([px(x, y) for x, y in points], fill=fill, width=width, joint="curve")
        for x, y in (points[0], points[-1]):
            cx, cy = px(x, y)
            dr.ellipse([cx - width / 2, cy - width / 2, cx + width / 2, cy + width / 2], fill=fill)

    def arc(x0, x1, y, bulge, n=24, width=lw, fill=LINE):
        t = np.linspace(-1, 1, n)
        xs = (x0 + x1) / 2 + t * (x1 - x0) / 2
        ys = y - bulge * (1 - t**2)
        poly(list(zip(xs, ys, strict=True)), width, fill)

    c = L.CANVASES
    # head outline: from the brow canvases' top to the jaw canvas' bottom
    top = c["brow_R"].y0 - 0.06
    chin = c["jaw"].y1 - 0.015
    t = np.linspace(0, 2 * np.pi, 120)
    cx = 0.5
    rx, ry = 0.44, (chin - top) / 2
    cy = (top + chin) / 2
    xs = cx + rx * np.sin(t) * (1 - 0.18 * np.clip(np.cos(t), -1, 0) ** 2 * 0)
    # narrower towards the chin
    taper = 1 - 0.28 * np.clip(-np.cos(t), 0, 1) ** 2
    xs = cx + rx * np.sin(t) * taper
    ys = cy - ry * np.cos(t)
    poly(list(zip(xs, ys, strict=True)), width=int(lw * 1.3), fill=SOFT)
    # ears
    for s in (-1, 1):
        ex = cx + s * (rx + 0.01)
        ey0, ey1 = c["lid_R"].y0 + 0.02, c["cheek_R"].y0 + 0.04
        dr.arc(
            [*px(ex - 0.03, ey0), *px(ex + 0.03, ey1)],
            270 if s > 0 else 90,
            90 if s > 0 else 270,
            fill=SOFT,
            width=lw,
        )
    # brows
    for r in ("brow_R", "brow_L"):
        x0, y0, x1, y1 = rect(c[r])
        arc(
            x0 + 0.26 * (x1 - x0),
            x0 + 0.74 * (x1 - x0),
            y0 + 0.55 * (y1 - y0),
            0.03,
            width=int(lw * 1.6),
        )
    # eyes: almond outline, iris and pupil, under the lid canvases
    for r in ("lid_R", "lid_L"):
        x0, y0, x1, y1 = rect(c[r])
        ex0, ex1 = x0 + 0.28 * (x1 - x0), x0 + 0.72 * (x1 - x0)
        ey = y0 + 0.62 * (y1 - y0)
        arc(ex0, ex1, ey, 0.05)
        arc(ex0, ex1, ey, -0.035)
        ecx = (ex0 + ex1) / 2
        ir = 0.03
        dr.ellipse(
            [*px(ecx - ir * h / w * 1.0, ey - 0.035), *px(ecx + ir * h / w, ey + 0.025)],
            outline=LINE,
            width=lw,
        )
        pr = 0.012
        dr.ellipse([*px(ecx - pr, ey - 0.016), *px(ecx + pr, ey + 0.008)], fill=LINE)
    # nose: a small hook at the bottom of the nose canvas
    x0, y0, x1, y1 = rect(c["nose"])
    nx, ny = (x0 + x1) / 2, y0 + 0.72 * (y1 - y0)
    arc(nx - 0.045, nx + 0.045, ny, -0.02)
    # cheeks: soft circles
    for r in ("cheek_R", "cheek_L"):
        x0, y0, x1, y1 = rect(c[r])
        ccx, ccy = (x0 + x1) / 2, (y0 + y1) / 2 + 0.01
        dr.ellipse(
            [*px(ccx - 0.05, ccy - 0.035), *px(ccx + 0.05, ccy + 0.035)], outline=SOFT, width=lw
        )
    # mouth: the lip line between the mouth canvases, with a soft upper and lower lip
    mu = c["mouth_upper"]
    mx0, mx1 = mu.x0 + 0.14 * (mu.x1 - mu.x0), mu.x0 + 0.86 * (mu.x1 - mu.x0)
    my = mu.y1
    arc(mx0, mx1, my, -0.012, width=int(lw * 1.3))
    arc(mx0 + 0.05, mx1 - 0.05, my - 0.012, 0.025, fill=SOFT)
    arc(mx0 + 0.06, mx1 - 0.06, my + 0.012, -0.035, fill=SOFT)
    # chin
    x0, y0, x1, y1 = rect(c["jaw"])
    arc(x0 + 0.3 * (x1 - x0), x0 + 0.7 * (x1 - x0), y0 + 0.45 * (y1 - y0), -0.012, fill=SOFT)
    if canvases:
        over = Image.new("RGBA", (W, H), (0, 0, 0, 0))
        od = ImageDraw.Draw(over)
        for r in L.REGIONS:
            x0, y0, x1, y1 = rect(c[r])
            box = [*px(x0 + 0.004, y0 + 0.004), *px(x1 - 0.004, y1 - 0.004)]
            od.rounded_rectangle(
                box,
                radius=int(0.02 * min(W, H)),
                fill=CANVAS_FILL,
                outline=CANVAS_EDGE,
                width=max(1, lw // 2),
            )
        img = Image.alpha_composite(img, over)
    img = img.resize((w, h), Image.LANCZOS)
    return np.asarray(img, np.uint8).copy()
