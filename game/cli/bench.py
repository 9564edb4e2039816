"""`buildaface bench`: run the benchmarks in bench/ and print one JSON object of figures."""

from __future__ import annotations

import argparse
import json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="run the benchmarks and print named figures")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--only",
        default="",
        help="comma-separated groups (engine,render,analysis,user_models,game,become,storage)",
    )
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from bench import run_all

    groups = [g for g in args.only.split(",") if g] or None
    figures = run_all(groups)
    if args.json:
        print(json.dumps(figures, indent=2, sort_keys=True))
    else:
        for key in sorted(figures):
            print(f"{key:32s} {figures[key]}")
    # every figure is printed, but a group that failed (its "<group>.error") fails the command
    return 1 if any(key.endswith(".error") for key in figures) else 0
