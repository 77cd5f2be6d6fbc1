"""The ``rung`` command line: one subcommand per module in this package.

Each subcommand module exposes ``add_parser(subparsers)``, which registers its parser and sets
``func`` to a callable taking the parsed namespace and returning an exit status. Library code
logs; only this package prints, draws progress bars and chooses exit codes.
"""

from __future__ import annotations

import argparse
import ctypes
import importlib
import logging
import os
import sys

from rung import __version__
from rung.errors import RungError

#: Subcommand modules, in the order ``rung --help`` lists them.
COMMANDS = ("check", "scene", "pose", "hold", "reproduce", "bench", "view")

#: Exit status for bad input (malformed files, unknown names, impossible values).
EXIT_BAD_INPUT = 2


def _import_quietly(module: str) -> None:
    """Import ``module`` with file descriptor 2 silenced: pybullet's C code prints its build
    time to stderr on import, noise in every command's output."""
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # no real stderr (embedded interpreters): import as is
        importlib.import_module(module)
        return
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 2)
            importlib.import_module(module)
            ctypes.CDLL(None).fflush(None)
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rung",
        description="Plan and check ladder climbs for humanoid robots.",
    )
    parser.add_argument("--version", action="version", version=f"rung {__version__}")
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="log more (-v info, -vv debug)"
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        module = importlib.import_module(f"rung.cli.{name}")
        module.add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    _import_quietly("pybullet")
    parser = build_parser()
    args = parser.parse_args(argv)
    level = {0: logging.WARNING, 1: logging.INFO}.get(args.verbose, logging.DEBUG)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    try:
        return int(args.func(args))
    except RungError as error:
        print(f"rung {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
