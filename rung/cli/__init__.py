"""The ``rung`` command line: one subcommand per module in this package.

Each subcommand module exposes ``add_parser(subparsers)``, which registers its parser and sets
``func`` to a callable taking the parsed namespace and returning an exit status. Building the
parser must stay fast (``rung --help``): a subcommand module imports only the standard library
and this package's light modules (``arguments``, ``scene_args``) at the top, and the heavy
stack (stability, scenes, ik, planner, sim, web, rich, matplotlib) inside its ``run``
function. Library code logs; only this package prints, draws progress bars and chooses exit
codes:

- 0: done (stable, held, planned, written);
- 1: a negative answer (unstable, fell, no pose or plan found);
- 2: bad input (any layer's :class:`stability.InputError`, or a bad option);
- 3: an internal failure (a solver, qhull, the IK or the simulator failed on valid input).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
import traceback
from collections.abc import Callable

from rung import __version__

#: Subcommand modules, in the order ``rung --help`` lists them; append new ones.
COMMANDS = ("check", "scene", "pose", "hold", "reproduce", "bench", "view", "replay", "plan",
            "validate")

EXIT_DONE = 0
#: Exit status of a negative answer (unstable, fell, not found).
EXIT_NEGATIVE = 1
#: Exit status for bad input (malformed files, unknown names, impossible values).
EXIT_BAD_INPUT = 2
#: Exit status of an internal failure (solver, qhull, IK or simulation failed).
EXIT_FAILURE = 3

#: Top-level packages whose errors are rung's own (anything else is a bug or a dependency's).
LAYERS = ("stability", "scenes", "ik", "planner", "sim", "web", "rung")


class CommandParser(argparse.ArgumentParser):
    """An argument parser whose ``describe`` callable, when given, computes the description
    only when help is shown (a description listing registry entries then needs no import of
    the registry's package to build the parser)."""

    def __init__(self, *args, describe: Callable[[], str] | None = None, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._describe = describe

    def format_help(self) -> str:
        if self._describe is not None:
            self.description = self._describe()
            self._describe = None
        return super().format_help()


def build_parser() -> argparse.ArgumentParser:
    parser = CommandParser(
        prog="rung",
        description="Plan and check ladder climbs for humanoid robots. Exit status: 0 done, "
        "1 a negative answer (unstable, fell, not found), 2 bad input, 3 an internal failure.",
    )
    parser.add_argument("--version", action="version", version=f"rung {__version__}")
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="log more (-v info, -vv debug)"
    )
    subparsers = parser.add_subparsers(
        dest="command", metavar="COMMAND", required=True, parser_class=CommandParser
    )
    for name in COMMANDS:
        module = importlib.import_module(f"rung.cli.{name}")
        module.add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    level = {0: logging.WARNING, 1: logging.INFO}.get(args.verbose, logging.DEBUG)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    from stability.errors import InputError

    try:
        return int(args.func(args))
    except InputError as error:
        print(f"rung {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"rung {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader stopped (rung check ... | head): not a failure
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_DONE
    except Exception as error:  # every other failure is reported, never a bare traceback
        own = _is_rung_error(error)
        kind = "failed" if own else f"internal error ({type(error).__name__})"
        print(f"rung {args.command}: {kind}: {error}", file=sys.stderr)
        if args.verbose:
            traceback.print_exc(file=sys.stderr)
        else:
            print("(run with -v for the traceback)", file=sys.stderr)
        return EXIT_FAILURE


def _is_rung_error(error: BaseException) -> bool:
    """Whether ``error``'s class (or a base) was defined in one of rung's packages."""
    return any(
        cls.__module__.split(".")[0] in LAYERS for cls in type(error).__mro__
    )


if __name__ == "__main__":
    sys.exit(main())
