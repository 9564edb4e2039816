"""`buildaface analyze`, `buildaface score`, `buildaface match`: the analysis layer on photos and
videos (DESIGN §5, docs/analysis.md)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

EMOTION_PRESETS = ("neutral", "joy", "sadness", "anger", "fear", "disgust", "surprise")


def _model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--model",
        action="append",
        default=[],
        metavar="M.onnx",
        help="a user ONNX model with its sidecar M.onnx.json (docs/analysis.md): a landmark "
        "model (replaces dlib's 68 points), an emotion classifier (its probabilities are "
        "reported and blended into the score) or a face detector; repeatable. A refused model "
        "falls back to the built-in dlib path with a warning",
    )
    p.add_argument(
        "--detector",
        metavar="D.onnx",
        help='a user ONNX face detector (sidecar role "detector") instead of dlib\'s HOG '
        "detector; falls back to HOG when refused or when it fails",
    )
    p.add_argument(
        "--strict-models",
        action="store_true",
        help="exit with an error (status 2) when a --model or --detector is refused",
    )


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "analyze", help="faces, landmarks, features and head pose in an image or a video"
    )
    p.add_argument("input", help="an image file, a video file or a folder of images")
    _model_options(p)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--annotate", metavar="OUT.png", help="write the image with landmarks drawn")
    p.add_argument("--max-frames", type=int, default=0, help="videos: stop after N frames")
    p.set_defaults(handler=run_analyze)

    for name, helptext in (
        ("score", "the Score of a face photo against a pose on a character"),
        ("match", "preset poses ranked by how well a face photo matches them"),
    ):
        q = sub.add_parser(name, help=helptext)
        q.add_argument("--image", required=True, help="a photo of a face")
        q.add_argument(
            "--neutral",
            help="a photo of the same person with a calm face (it counts at the weight fitted "
            "on real photo pairs: docs/analysis.md)",
        )
        q.add_argument("--character", required=True, help="a character id or package folder")
        if name == "score":
            q.add_argument("--pose", required=True, help="a pose file (.json) or a preset name")
        q.add_argument(
            "--mirrored",
            action="store_true",
            help="pair sides as in a mirrored webcam preview (default: an unmirrored photo)",
        )
        _model_options(q)
        q.add_argument("--json", action="store_true", help="print JSON")
        q.set_defaults(handler=run_score if name == "score" else run_match)


# --- helpers ----------------------------------------------------------------------------------
def _models(args):
    """(tracker, classifier, reports): the user models of ``--model``/``--detector``, each
    refusal or guess printed once; ``--strict-models`` turns a refusal into an error."""
    import sys

    from analysis.faces import FaceTracker
    from analysis.onnx_models import load_user_models
    from game.cli import CommandError

    models = load_user_models([Path(p) for p in args.model], getattr(args, "detector", None))
    for r in models.reports:
        if r.message:
            print(f"warning: {r.message}", file=sys.stderr)
    if models.refused and getattr(args, "strict_models", False):
        raise CommandError(f"{len(models.refused)} model(s) refused (--strict-models)")
    tracker = FaceTracker(detector=models.detector, landmarker=models.landmarker)
    return tracker, models.classifier, [r.as_dict() for r in models.reports]


def _face_result(path, tracker, classifier=None, neutral=None, target=None, mirrored=False):
    from analysis.frames import load_image
    from analysis.pipeline import analyze_image

    image = load_image(path)
    return image, analyze_image(image, tracker, neutral, classifier, target, mirrored)


def _neutral(path, tracker):
    from analysis.features import Neutral
    from analysis.pipeline import Gate
    from game.cli import CommandError

    if not path:
        return Neutral.prior()
    _, result = _face_result(path, tracker)
    if result.gate is Gate.NO_FACE:
        raise CommandError(f"{path}: no face found in the neutral photo")
    return Neutral.from_raw(result.raw, "image", result.descriptor)


def _preset_names(content) -> list[str]:
    for attr in ("preset_names", "list_presets"):
        fn = getattr(content, attr, None)
        if callable(fn):
            return list(fn())
    names = getattr(content, "PRESETS", None)
    return list(names) if names else list(EMOTION_PRESETS)


def _character_and_presets(character_id: str):
    import sys

    import content
    from analysis.avatar import AvatarFeatures
    from game.cli import CommandError

    try:
        character = content.load_character(character_id)
    except (KeyError, LookupError, FileNotFoundError) as exc:
        raise CommandError(str(exc).strip("'\"")) from exc
    presets = {}
    for name in _preset_names(content):
        try:
            presets[name] = content.load_preset(name)
        except (OSError, ValueError, KeyError) as exc:
            print(f"warning: preset {name!r} unavailable ({exc})", file=sys.stderr)
    return character, presets, AvatarFeatures(character, presets)


def _load_pose(spec: str, presets):
    from engine.pose import load_pose
    from game.cli import CommandError

    if spec in presets:
        return presets[spec]
    path = Path(spec)
    if path.suffix == ".json" or path.exists():
        return load_pose(path)
    raise CommandError(f"{spec!r} is neither a pose file nor a preset ({', '.join(presets)})")


def _require_face(result, path):
    from analysis.pipeline import Gate
    from game.cli import CommandError

    if result.gate is Gate.NO_FACE:
        raise CommandError(f"{path}: no face found (a frontal face about 80 px wide or larger)")


# --- analyze ----------------------------------------------------------------------------------
def annotate(image, result):
    """The image (BGR) with the face box, landmarks and semantic points drawn."""
    import cv2

    out = image.copy()
    face = result.face
    if face is None:
        return out
    scale = max(1, int(round(face.width / 120)))
    x0, y0, x1, y1 = (int(round(v)) for v in face.box)
    cv2.rectangle(out, (x0, y0), (x1, y1), (80, 200, 80), scale)
    for x, y in face.landmarks:
        cv2.circle(out, (int(round(x)), int(round(y))), scale, (255, 255, 0), -1, cv2.LINE_AA)
    for x, y in face.points:
        cv2.circle(out, (int(round(x)), int(round(y))), 2 * scale, (0, 0, 255), 1, cv2.LINE_AA)
    if result.head_pose is not None:
        hp = result.head_pose
        text = f"yaw {hp.yaw:+.0f} pitch {hp.pitch:+.0f} roll {hp.roll:+.0f}  {result.gate.value}"
        cv2.putText(out, text, (x0, max(y0 - 6, 12)), cv2.FONT_HERSHEY_SIMPLEX,
                    0.4 * scale, (80, 200, 80), 1, cv2.LINE_AA)  # fmt: skip
    return out


def _print_result(result, label: str = "") -> None:
    from analysis.features import FEATURES

    print(f"{label}{result.gate.value}")
    if result.face is not None:
        b = result.face.box
        print(f"  face box ({b[0]:.0f}, {b[1]:.0f})-({b[2]:.0f}, {b[3]:.0f}), "
              f"{len(result.face.landmarks)} landmarks ({result.face.layout})")  # fmt: skip
    if result.head_pose is not None:
        hp = result.head_pose
        print(f"  head pose: yaw {hp.yaw:+.1f}  pitch {hp.pitch:+.1f}  roll {hp.roll:+.1f} degrees")
    if result.raw is not None:
        print(f"  {'feature':20s} {'raw':>8s} {'vs neutral':>11s}")
        rel = result.relative
        for i, name in enumerate(FEATURES):
            r = "" if rel is None else f"{rel[i]:+11.2f}"
            print(f"  {name:20s} {result.raw[i]:8.3f} {r}")
    if result.emotions:
        top = sorted(result.emotions.items(), key=lambda kv: -kv[1])
        print("  emotions: " + ", ".join(f"{k} {v:.2f}" for k, v in top))


def run_analyze(args: argparse.Namespace) -> int:

    from analysis.frames import is_image_path, load_image, open_source
    from analysis.pipeline import Analyzer, analyze_image

    tracker, classifier, reports = _models(args)
    path = Path(args.input)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file or folder")
    if path.is_file() and is_image_path(path):
        image = load_image(path)
        faces = tracker.detect_all(image)
        result = analyze_image(image, tracker, classifier=classifier)
        if args.json:
            boxes = [
                {"box": [round(float(v), 1) for v in f.box], "confidence": round(f.confidence, 3)}
                for f in faces
            ]
            info = {"input": str(path), "models": reports, "faces": len(faces), "all_faces": boxes}
            print(json.dumps({**info, **result.as_dict()}, indent=2))
        else:
            print(f"{path}: {len(faces)} face(s)")
            _print_result(result)
        if args.annotate:
            _write_image(args.annotate, annotate(image, result))
        return 0
    analyzer = Analyzer(tracker, classifier, mirrored=False)
    frames, last, last_frame = [], None, None
    with open_source(path) as source:
        fps = getattr(source, "fps", 0.0) or 30.0
        for i, frame in enumerate(source):
            if args.max_frames and i >= args.max_frames:
                break
            result = analyzer.process(frame, i / fps)
            frames.append(result)
            if result.face is not None:
                last, last_frame = result, frame
    seen = sum(r.face is not None for r in frames)
    if args.json:
        print(json.dumps({"input": str(path), "models": reports,
                          "frames": [r.as_dict() for r in frames]}))  # fmt: skip
    else:
        print(f"{path}: {len(frames)} frames, a face in {seen}, "
              f"{tracker.full_detections} full detections")  # fmt: skip
        for i, r in enumerate(frames):
            hp = r.head_pose
            pose = "" if hp is None else f" yaw {hp.yaw:+.0f} pitch {hp.pitch:+.0f}"
            print(f"  frame {i:4d}: {r.gate.value}{pose}")
        if last is not None:
            _print_result(last, "last face: ")
    if args.annotate and last is not None:
        _write_image(args.annotate, annotate(last_frame, last))
    return 0


def _write_image(out: str, image) -> None:
    """``--annotate``: encoded first, written atomically (a missing or read-only folder, a full
    disk: one line and a non-zero exit, never a silent nothing)."""
    import cv2

    from game.cli import CommandError
    from game.cli.render import check_out, write_atomic_with

    path = check_out(out, (".png", ".jpg", ".jpeg"))
    ok, data = cv2.imencode(path.suffix.lower(), image)
    if not ok:
        raise CommandError(f"--annotate {out}: the image could not be encoded")
    write_atomic_with(path, lambda tmp: tmp.write_bytes(data.tobytes()))


# --- score and match --------------------------------------------------------------------------
def run_score(args: argparse.Namespace) -> int:
    tracker, classifier, reports = _models(args)
    neutral = _neutral(args.neutral, tracker)
    _, presets, avatar = _character_and_presets(args.character)
    pose = _load_pose(args.pose, presets)
    target = avatar.target(pose, args.pose)
    _, result = _face_result(args.image, tracker, classifier, neutral, target, args.mirrored)
    _require_scorable(result, args.image)
    s = result.score
    if args.json:
        print(json.dumps({"image": args.image, "character": args.character, "pose": args.pose,
                          "neutral": neutral.source, "models": reports,
                          "target_emotion": target.emotion, **_emotions_json(result),
                          **s.as_dict()}, indent=2))  # fmt: skip
    else:
        print(f"{args.image} as {args.pose!r} on {args.character}: {s.overall:.0f}/100")
        if getattr(s, "weight", 0):
            print(f"  geometry {s.geometry:.0f}, classifier p({s.emotion}) {s.probability:.2f}, "
                  f"blend weight {s.weight:.2f}")  # fmt: skip
        print("  " + "  ".join(f"{a} {v:.0f}" for a, v in s.areas.items()))
        print(f"  hint: {s.hint.text if s.hint else 'a great match!'}")
        _print_emotions(result)
    return 0


def _emotions_json(result) -> dict:
    if not result.emotions:
        return {}
    return {"emotions": {k: round(v, 4) for k, v in result.emotions.items()}}


def _print_emotions(result) -> None:
    if result.emotions:
        top = sorted(result.emotions.items(), key=lambda kv: -kv[1])
        print("  classifier: " + ", ".join(f"{k} {v:.2f}" for k, v in top))


def _blended(score, target, classifier, emotions):
    """``score`` with the classifier blended in where the target shows an emotion."""
    if classifier is None or not emotions:
        return score
    from analysis.blend import DEFAULT_BLEND, blend

    weight = classifier.spec.blend if classifier.spec.blend is not None else DEFAULT_BLEND
    return blend(score, target.emotion, classifier.emotion_probabilities(emotions), weight)


def _require_scorable(result, path) -> None:
    """No face, or a face the gate refuses (turned head, unclear points): a clear error."""
    from analysis.pipeline import Gate
    from game.cli import CommandError

    _require_face(result, path)
    if result.gate is not Gate.OK or result.relative is None:
        raise CommandError(f"{path}: {result.gate.message.lower()} (the head is turned)")


def run_match(args: argparse.Namespace) -> int:
    from analysis.pipeline import _default_model
    from analysis.scoring import compare

    tracker, classifier, reports = _models(args)
    neutral = _neutral(args.neutral, tracker)
    _, presets, avatar = _character_and_presets(args.character)
    _, result = _face_result(args.image, tracker, classifier, neutral)
    _require_scorable(result, args.image)
    targets = {name: avatar.target(pose, name) for name, pose in presets.items()}
    model = _default_model()
    if model is not None:  # the fitted meter; a one-sided preset counts on either side
        rels = {name: t.relative for name, t in targets.items()}
        scores = dict(model.match(result.relative, rels, args.mirrored, result.posterior))
    else:
        scores = {
            n: compare(result.relative, t.relative, args.mirrored) for n, t in targets.items()
        }
    ranked = sorted(
        ((name, _blended(scores[name], t, classifier, result.emotions))
         for name, t in targets.items()),
        key=lambda item: -item[1].overall,
    )  # fmt: skip
    if args.json:
        print(json.dumps({"image": args.image, "character": args.character,
                          "neutral": neutral.source, "models": reports, **_emotions_json(result),
                          "ranking": [{"pose": n, **s.as_dict()} for n, s in ranked]}, indent=2))  # fmt: skip
    else:
        print(f"{args.image} on {args.character} (neutral: {neutral.source}):")
        for name, s in ranked:
            areas = "  ".join(f"{a} {v:3.0f}" for a, v in s.areas.items())
            extra = f"   (geometry {s.geometry:.0f})" if getattr(s, "weight", 0) else ""
            print(f"  {name:10s} {s.overall:5.1f}   {areas}{extra}")
        _print_emotions(result)
    return 0
