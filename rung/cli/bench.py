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
#: Most plan seeds per variant of ``rung bench replay`` (each is a climb planned and replayed:
#: minutes).
MAX_SEEDS = 20
#: Largest first plan seed of ``rung bench replay`` (OMPL takes any positive seed; this keeps
#: the plan files' names short).
MAX_FIRST_SEED = 1_000_000
#: Most starts per plan of ``rung bench replay`` (each is a replay of minutes).
MAX_STARTS = 10
#: The start offset of its draws [m]: rung.bench.replay.START_OFFSET, not imported while the
#: parser is built (it would load numpy); a test keeps the two equal.
START_OFFSET = 1e-9
#: Options only ``rung bench replay`` takes (when not given, its ``run`` has the defaults).
REPLAY_OPTIONS = ("seeds", "first_seed", "starts", "workers", "diagnose", "plans")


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
        help="queries per measurement (default 200); replay: the variants (at most 20)",
    )
    parser.add_argument(
        "--seeds", type=bounded_int(1, MAX_SEEDS), default=None,
        help="replay only: plan seeds per variant, each climb planned and replayed "
        "(default 1)",
    )
    parser.add_argument(
        "--first-seed", type=bounded_int(1, MAX_FIRST_SEED), default=None,
        help="replay only: the first plan seed (default 1); the seeds are FIRST .. "
        "FIRST + SEEDS - 1, so a later run can add seeds to an earlier one's",
    )
    parser.add_argument(
        "--starts", type=bounded_int(1, MAX_STARTS), default=None,
        help="replay only: replays of each plan (default 1): from the plan's first pose, then "
        f"from the base moved by seeded draws within {START_OFFSET:g} m (replays part in their "
        "last bits between processors; this shows whether a plan's outcome depends on them)",
    )
    parser.add_argument(
        "--workers", type=bounded_int(1, 256), default=None,
        help="replay only: processes for the climbs (default: every core)",
    )
    parser.add_argument(
        "--diagnose", action="store_true", default=None,
        help="replay only: also replay each variant under every control, and every move "
        "alone (about 25 minutes a variant)",
    )
    parser.add_argument(
        "--plans", metavar="DIR", default=None,
        help="replay only: write each planned climb to DIR/<variant>_seed<K>.json, to replay "
        "a failure again (rung replay --gui); missing folders are created",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rung.cli.common import CommandLineError, output_folder

    if args.name not in BENCHMARKS:
        raise CommandLineError(
            f"unknown benchmark {args.name!r}; valid names: {', '.join(BENCHMARKS)}"
        )
    given = {name: getattr(args, name) for name in REPLAY_OPTIONS
             if getattr(args, name) is not None}
    if args.name != "replay" and given:
        option = "--" + next(iter(given)).replace("_", "-")
        raise CommandLineError(f"{option} applies to the replay benchmark only, not to "
                               f"{args.name!r}")
    if "plans" in given:
        given["plans"] = str(output_folder(given["plans"], option="--plans"))
    module = importlib.import_module(BENCHMARKS[args.name])
    module.run(repeats=args.repeats, **given)
    return 0
