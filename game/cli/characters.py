"""`buildaface characters`, `buildaface pose sketch|solve`, `buildaface import`.

    buildaface characters [--json]
    buildaface pose sketch --character boy --stroke "mouth_lower: 0.1,0.6 0.5,0.9 0.9,0.6" \
        [--stroke ...] [--d mouth_lower=1.5] --out pose.json
    buildaface pose solve --character boy --pose joy [--json]
    buildaface import face.obj --setup setup.json --out my_face/
"""

from __future__ import annotations

import argparse
import json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("characters", help="list the characters (shipped and imported)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(handler=run_characters)

    pose = sub.add_parser("pose", help="author or solve stroke poses")
    psub = pose.add_subparsers(dest="pose_command", metavar="ACTION")
    sk = psub.add_parser("sketch", help="strokes in canvas coordinates → a pose file")
    sk.add_argument("--character", default="boy", help="character id or package folder")
    sk.add_argument(
        "--stroke",
        action="append",
        default=[],
        metavar='"REGION: x,y x,y ..."',
        help="raw samples in canvas-normalized coordinates ([0,1]² in the region's canvas, y down)",
    )
    sk.add_argument(
        "--d",
        action="append",
        default=[],
        metavar="REGION=VALUE",
        help="d factor for a region (1 = the character's default)",
    )
    sk.add_argument("--name", default="", help="pose name stored in the file")
    sk.add_argument("--out", required=True, help="pose file to write (buildaface.pose/1)")
    sk.set_defaults(handler=run_sketch)
    so = psub.add_parser("solve", help="solve a pose on a character → joint positions")
    so.add_argument("--character", default="boy", help="character id or package folder")
    so.add_argument("--pose", required=True, help="a pose file or a preset name")
    so.add_argument("--json", action="store_true", help="print JSON")
    so.set_defaults(handler=run_solve)
    pose.set_defaults(handler=lambda args: _help(pose))

    imp = sub.add_parser("import", help="import a face mesh (glTF/GLB, OBJ) as a character")
    imp.add_argument("mesh", help="the mesh file")
    imp.add_argument("--setup", required=True, help="setup JSON: joints, regions, semantic points")
    imp.add_argument("--out", required=True, help="folder for the character package")
    imp.add_argument("--force", action="store_true", help="replace an existing package folder")
    imp.set_defaults(handler=run_import)


def _help(parser) -> int:
    parser.print_help()
    return 0


def run_characters(args: argparse.Namespace) -> int:
    import content

    rows = []
    for info in content.list_characters():
        row = info.as_dict()
        try:
            c = content.load_character(info.path)
        except Exception as exc:  # one broken user package never stops the listing
            row["error"] = f"{type(exc).__name__}: {exc}" if not str(exc) else str(exc)
        else:
            row["triangles"] = int(len(c.mesh.faces))
            row["joints"] = len(c.rig.joints)
            row["regions"] = [r.name for r in c.rig.regions]
        rows.append(row)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    for r in rows:
        if "error" in r:
            print(f"{r['id']:10s} {r['name']:12s} cannot be loaded: {r['error']}")
            continue
        print(
            f"{r['id']:10s} {r['name']:12s} {r['style']:28s} {r['triangles']:6d} triangles "
            f"{r['joints']:3d} joints {len(r['regions']):3d} regions"
        )
    return 0


def run_sketch(args: argparse.Namespace) -> int:
    import content
    from content.authoring import parse_d, parse_stroke, sketch_pose
    from engine.pose import save_pose
    from game.cli import CommandError

    if not args.stroke:
        raise CommandError('give at least one --stroke "REGION: x,y x,y ..."')
    character = content.load_character(args.character)
    strokes = [parse_stroke(s) for s in args.stroke]
    names = {r.name for r in character.rig.regions}
    for region, _ in strokes:
        if region not in names:
            raise CommandError(f"no region '{region}' (regions: {', '.join(sorted(names))})")
    d = dict(parse_d(x) for x in args.d)
    for region in d:
        if region not in names:
            raise CommandError(f"--d: no region '{region}'")
    pose = sketch_pose(character.rig, strokes, d, name=args.name)
    save_pose(args.out, pose)
    print(f"wrote {args.out}: {len(pose.curves)} curve(s) on {', '.join(pose.curves)}")
    return 0


def run_solve(args: argparse.Namespace) -> int:
    from pathlib import Path

    import content
    from engine.pose import load_pose
    from engine.solve import solve

    character = content.load_character(args.character)
    if args.pose in content.PRESETS and not Path(args.pose).exists():
        if character.extra.get("presets") is False:
            from game.cli import CommandError

            raise CommandError(character.extra.get("layout_note", "no presets for this layout"))
        pose = content.load_preset(args.pose)
    else:
        pose = load_pose(args.pose)
    joints = solve(character.rig, pose)
    out = {
        j.name: [round(float(c), 6) for c in joints[i]] for i, j in enumerate(character.rig.joints)
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for name, xyz in out.items():
            print(f"{name:16s} {xyz[0]: .4f} {xyz[1]: .4f} {xyz[2]: .4f}")
    return 0


def run_import(args: argparse.Namespace) -> int:
    from content.importer import import_mesh
    from game.cli import CommandError

    try:
        path, notes = import_mesh(args.mesh, args.setup, args.out, force=args.force)
    except FileExistsError as exc:
        raise CommandError(str(exc)) from None
    print(f"wrote character package {path}")
    for n in notes:
        print(f"note: {n}")
    return 0
