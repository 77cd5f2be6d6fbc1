"""``rung bench NAME``: benchmark scripts that print a table of measured times."""

from __future__ import annotations

import argparse
import importlib

from rung.cli.arguments import bounded_int

#: Benchmark name -> module with ``run(*, repeats: int) -> None``.
BENCHMARKS = {
    "stability": "rung.bench.stability",
    "scene": "rung.bench.scene",
    "ik": "rung.bench.ik",
    "plan": "rung.bench.plan",
    "replay": "rung.bench.replay",
}

#: Most queries per measurement (200 is the default; a million already takes minutes).
MAX_REPEATS = 1_000_000


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "bench",
        help="run a benchmark and print its table",
        description="Run a benchmark script and print a table of median times "
        "(progress on stderr).",
    )
    parser.add_argument("name", help=f"one of: {', '.join(BENCHMARKS)}")
    parser.add_argument(
        "--repeats", type=bounded_int(1, MAX_REPEATS), default=200,
        help="queries per measurement (default 200)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rung.cli.common import CommandLineError

    if args.name not in BENCHMARKS:
        raise CommandLineError(
            f"unknown benchmark {args.name!r}; valid names: {', '.join(BENCHMARKS)}"
        )
    module = importlib.import_module(BENCHMARKS[args.name])
    module.run(repeats=args.repeats)
    return 0
