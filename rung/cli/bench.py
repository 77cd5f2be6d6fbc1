"""``rung bench NAME``: benchmark scripts that print a table of measured times."""

from __future__ import annotations

import argparse
import importlib

from rung.errors import RungError

#: Benchmark name -> module with ``run(*, repeats: int) -> None``.
BENCHMARKS = {
    "stability": "rung.bench.stability",
    "scene": "rung.bench.scene",
    "ik": "rung.bench.ik",
}


class UnknownBenchmarkError(RungError):
    """The benchmark name is not one of :data:`BENCHMARKS`."""


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "bench",
        help="run a benchmark and print its table",
        description="Run a benchmark script and print a table of median times.",
    )
    parser.add_argument("name", help=f"one of: {', '.join(BENCHMARKS)}")
    parser.add_argument(
        "--repeats", type=int, default=200, help="queries per measurement (default 200)"
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.name not in BENCHMARKS:
        raise UnknownBenchmarkError(
            f"unknown benchmark {args.name!r}; valid names: {', '.join(BENCHMARKS)}"
        )
    if args.repeats < 1:
        raise UnknownBenchmarkError(f"--repeats must be >= 1, got {args.repeats}")
    module = importlib.import_module(BENCHMARKS[args.name])
    module.run(repeats=args.repeats)
    return 0
