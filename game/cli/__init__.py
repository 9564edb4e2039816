"""The `buildaface` command line.

Each command group lives in its own module with a ``register(subparsers)`` function; the heavy
imports (moderngl, dlib, pygame) happen inside the handlers so ``buildaface --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys

from game import __version__

# Modules that add subcommands. Each defines register(subparsers) -> None.
COMMAND_MODULES = (
    "game.cli.bench",
    "game.cli.characters",
    "game.cli.render",
    "game.cli.analyze",
    "game.cli.play",
)


class CommandError(Exception):
    """A user-facing failure: printed as one line, exit status 2."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="buildaface",
        description="Build a Face: sketch strokes, a cartoon face takes the expression.",
    )
    parser.add_argument("--version", action="version", version=f"buildaface {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log more")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
            continue
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    if not getattr(args, "handler", None):
        parser.print_help()
        return 0
    try:
        return int(args.handler(args) or 0)
    except (CommandError, ValueError, FileNotFoundError) as exc:
        print(f"buildaface {args.command}: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader went away (`buildaface analyze IMG --json | head`): stop quietly; stdout
        # goes to /dev/null so the interpreter's final flush does not raise again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except OSError as exc:  # a folder, a full disk, a read-only place: one line, no traceback
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"buildaface {args.command}: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except RecursionError:
        print(f"buildaface {args.command}: an input is nested too deeply", file=sys.stderr)
        return 2
    except RuntimeError as exc:  # analysis._deps.MissingDependency: what to install or fix
        if type(exc).__name__ != "MissingDependency":
            raise
        print(f"buildaface {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
