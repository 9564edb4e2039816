"""Become the character (docs/become.md): what the poses mean. Its speed in the real scene is
measured by bench/game_become.py (``game.become_*``, in the game group).

Meaning (needs the labelled photos, ``../shared/data/faces`` or ``BUILDAFACE_FACES_DIR``;
``become.validity`` = "skipped: ..." without them): the person-disjoint 5-fold check of
analysis.performance_fit on every shipped character, on the folds, photos and per-fold fits of
the scoring's validity check, in one run:

- ``become.top1_prior`` / ``become.top1_calibrated``: the share of photos whose pose's nearest
  preset (by the fitted meter) is the label, the mean over the characters
  (``become.top1_<tag>.<character>`` each); ``become.balanced_*`` the mean of the per-class
  figures (chance 1/6); ``become.top1_<tag>.<class>``; ``become.confusion_<tag>`` (label ->
  answer counts, the characters pooled, a JSON string);
- ``become.match_top1_<tag>`` (and ``.<class>``, ``match_confusion_<tag>``): ``match``'s answer
  (the fitted placement's nearest preset) on the same photos and folds, the goal;
  ``become.match_top1_fit_prior``: ``analysis.fit.validity``'s own top-1, run alongside (equal
  to ``match_top1_prior`` while this check fits the folds as analysis.fit does);
- ``become.weights_picked``: the weights (analysis.performance.fitted_weights) picked per fold
  on the other folds, ``become.weights_all_folds`` the same rule on all folds (what the
  committed weights for this kind of meter should be), ``become.grid_top1`` every candidate's
  top-1;
- the reading check (``Performance.solved``): ``become.unread_top1_<tag>`` the poses' top-1
  before it (the mapping alone), ``become.pulled_<tag>`` the share of poses it pulled towards
  ``match``'s answer, ``become.pull_max_<tag>`` / ``become.pull_median_pulled_<tag>`` how far;
- does the avatar follow the face (``analysis.performance_fit.continuity``, the boy, the
  committed model): each person's neutral photo morphed into each of their expressive photos
  in 40 steps, ``become.morph_largest_step_max`` / ``_median`` the largest edit-point change
  from one step to the next (canvas units) over the sequences, ``become.morph_unread_*`` the
  same without the reading check, ``become.morph_step_growth_max`` the largest ratio of a
  sequence's largest step with it to without, ``become.morph_pulled_sequences`` / ``_frames``.

``python -m bench.become --sheet docs/become_contact_sheet.png`` draws the contact sheet."""

from __future__ import annotations

from pathlib import Path


def faces_dir() -> Path:
    from bench.validity import faces_dir as validity_faces

    return validity_faces()


def _photos():
    from analysis.fit import load_photos
    from bench import quick

    photos = load_photos(faces_dir())
    return photos[::8] if quick() else photos


def validity() -> dict:
    if not (faces_dir() / "labels.csv").exists():
        return {"become.validity": f"skipped: no labelled photos at {faces_dir()}"}
    import numpy as np

    from analysis.fitted import load_model
    from analysis.performance import fitted_weights
    from analysis.performance_fit import SELECT_ON, check, load_content, summary
    from bench import quick

    photos = _photos()
    chars, poses = load_content()
    grid, folds = None, {}
    if quick():  # a smoke run: one character, the committed weights, an eighth of the photos,
        # two folds, each fitting its meter on two inner folds (not five: three placement fits
        # a fold instead of six, each ~10 s however few the photos)
        chars = dict(list(chars.items())[:1])
        grid, folds = (fitted_weights(load_model()),), {"k": 2, "inner": 2}
    result = check(photos, chars, poses, **({"grid": grid} if grid else {}), **folds)
    out = summary(result, list(chars))
    out["become.faces_found"] = round(float(np.mean([p.points is not None for p in photos])), 4)
    if not quick():
        from analysis.fit import validity as fit_validity

        out["become.match_top1_fit_prior"] = round(fit_validity(photos).top1, 4)
        from analysis.performance_fit import continuity

        out.update(continuity(photos, chars.get(SELECT_ON) or next(iter(chars.values())), poses))
    return out


def contact_sheet(path, per_class: int = 4, character: str = "boy", tile: int = 150) -> Path:
    """Photos beside the poses the mapping made of them (held-out folds, prior neutral): per
    class ``per_class`` photos of different people, each as photo | avatar, labelled with the
    nearest preset (green when it is the photo's label)."""
    import cv2
    import numpy as np
    from PIL import Image, ImageDraw, ImageFont

    from analysis.fit import EMOTION_PRESET, SIX
    from analysis.performance_fit import check, load_content
    from engine.render import Renderer, create_offscreen_context
    from engine.solve import solve

    photos = _photos()
    chars, poses = load_content()
    ch = chars[character]
    by_class = {c: [] for c in SIX}
    people: dict[str, set] = {c: set() for c in SIX}
    for i, p in enumerate(photos):
        c = EMOTION_PRESET.get(p.emotion)
        if c in by_class and p.points is not None and p.person not in people[c]:
            if len(by_class[c]) < per_class:
                by_class[c].append(i)
                people[c].add(p.person)
    wanted = {i for rows in by_class.values() for i in rows}
    chosen: dict[int, tuple] = {}

    def keep(_cid, i, pose, answer):
        if i in wanted:
            chosen[i] = (pose, answer)

    check(photos, {character: ch}, poses, keep=keep)
    renderer = Renderer(create_offscreen_context(), ch, size=(tile, tile))
    cols, rows = 2 * per_class, len(SIX)
    left, top, cap = 130, 10, 24
    img = Image.new("RGB", (left + cols * tile, top + rows * (tile + cap)), (250, 249, 245))
    draw = ImageDraw.Draw(img)
    try:
        font = ImageFont.load_default(size=18)
    except TypeError:  # pillow < 10.1
        font = ImageFont.load_default()
    for r, label in enumerate(SIX):
        y = top + r * (tile + cap)
        draw.text((left - 10, y + tile / 2), label, fill=(60, 50, 70), font=font, anchor="rm")
        for c, i in enumerate(by_class[label]):
            pose, answer = chosen[i]
            x = left + 2 * c * tile
            photo = cv2.imread(str(faces_dir() / "images" / photos[i].file))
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
            ok = label == answer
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
