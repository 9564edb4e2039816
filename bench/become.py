"""Become the character (docs/become.md): what the poses mean. Its speed in the real scene is
measured by bench/game_become.py (``game.become_*``, in the game group).

Meaning (needs ../shared/data/faces; ``become.validity`` = "skipped: ..." without it): the
person-disjoint 5-fold check of analysis.performance_fit on every shipped character:
``become.top1_prior`` / ``become.top1_calibrated`` (share of photos whose pose's nearest preset
is the label), ``become.balanced_*`` (the mean of the per-class figures; chance 1/6) and
``become.top1_<tag>.<class>``. ``python -m bench.become --sheet docs/become_contact_sheet.png``
draws the contact sheet."""

from __future__ import annotations

from pathlib import Path

FACES = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "faces"


def validity() -> dict:
    if not (FACES / "labels.csv").exists():
        return {"become.validity": f"skipped: no labelled photos at {FACES}"}
    import numpy as np

    from analysis.performance_fit import _load_content, check, load_photos, summary
    from bench import quick

    photos = load_photos(FACES, limit=240 if quick() else None)
    chars, presets = _load_content()
    if quick():  # a smoke run: one character, a few photos
        chars = dict(list(chars.items())[:1])
    checks = check(photos, chars, presets)
    out = summary(checks)
    for calibrated, tag in ((False, "prior"), (True, "calibrated")):
        sel = [c for c in checks if c.calibrated == calibrated and c.total]
        out[f"become.balanced_{tag}"] = round(float(np.mean([c.balanced for c in sel])), 4)
    out["become.faces_found"] = round(float(photos.found.mean()), 4)
    return out


def contact_sheet(path, per_class: int = 4, character: str = "boy", tile: int = 150) -> Path:
    """Photos beside the poses the mapping made of them (held-out folds, prior neutral): per
    class ``per_class`` photos of different people, each as photo | avatar, labelled with the
    nearest preset (green when it is the photo's label)."""
    import cv2
    import numpy as np
    from PIL import Image, ImageDraw, ImageFont

    from analysis.performance import LABEL_PRESET
    from analysis.performance_fit import CLASSES, _load_content, check, load_photos
    from engine.render import Renderer, create_offscreen_context
    from engine.solve import solve

    photos = load_photos(FACES)
    chars, presets = _load_content()
    ch = chars[character]
    chosen: dict[int, tuple] = {}
    wanted = set()
    for label in CLASSES:
        people = set()
        for i in np.flatnonzero((photos.labels == label) & photos.found):
            if photos.persons[i] in people:
                continue
            people.add(photos.persons[i])
            wanted.add(int(i))
            if len(people) == per_class:
                break

    def keep(_cid, i, pose, answer):
        if i in wanted:
            chosen[i] = (pose, answer)

    check(photos, {character: ch}, presets, keep=keep)
    renderer = Renderer(create_offscreen_context(), ch, size=(tile, tile))
    cols, rows = 2 * per_class, len(CLASSES)
    left, top, cap = 130, 10, 24
    img = Image.new("RGB", (left + cols * tile, top + rows * (tile + cap)), (250, 249, 245))
    draw = ImageDraw.Draw(img)
    try:
        font = ImageFont.load_default(size=18)
    except TypeError:  # pillow < 10.1
        font = ImageFont.load_default()
    for r, label in enumerate(CLASSES):
        y = top + r * (tile + cap)
        draw.text((left - 10, y + tile / 2), label, fill=(60, 50, 70), font=font, anchor="rm")
        rows_i = [i for i in sorted(chosen) if photos.labels[i] == label][:per_class]
        for c, i in enumerate(rows_i):
            pose, answer = chosen[i]
            x = left + 2 * c * tile
            photo = cv2.imread(str(FACES / "images" / str(photos.files[i])))
            photo = cv2.resize(photo, (tile - 6, tile - 6), interpolation=cv2.INTER_AREA)
            img.paste(Image.fromarray(photo[..., ::-1]), (x + 3, y + 3))
            face = renderer.thumbnail(solve(ch.rig, pose), (2 * tile, 2 * tile))
            ys, xs = np.nonzero(face[..., 3] > 8)  # the head, cropped with a small margin
            pad = 8
            box = (max(xs.min() - pad, 0), max(ys.min() - pad, 0), xs.max() + pad, ys.max() + pad)
            side = max(box[2] - box[0], box[3] - box[1])
            cx, cy = (box[0] + box[2]) // 2, (box[1] + box[3]) // 2
            head = Image.fromarray(face, "RGBA").crop(
                (cx - side // 2, cy - side // 2, cx + side // 2, cy + side // 2)
            )
            cell = Image.new("RGBA", head.size, (214, 231, 238, 255))
            cell.alpha_composite(head)
            img.paste(cell.convert("RGB").resize((tile, tile), Image.LANCZOS), (x + tile, y))
            ok = LABEL_PRESET[label] == answer
            colour = (40, 140, 70) if ok else (190, 70, 60)
            draw.text((x + tile, y + tile + cap / 2), f"{answer} {'(right)' if ok else ''}".strip(),
                      fill=colour, font=font, anchor="mm")  # fmt: skip
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    img.save(path)
    return path


def run() -> dict:
    return validity()


if __name__ == "__main__":  # pragma: no cover
    import json
    import sys

    if len(sys.argv) == 3 and sys.argv[1] == "--sheet":
        sys.stdout.write(f"wrote {contact_sheet(sys.argv[2])}\n")
    else:
        sys.stdout.write(json.dumps(run(), indent=2) + "\n")
