"""``rung check FILE``: the verdict of one or every stability method on a stance file."""

from __future__ import annotations

import argparse
import json

from rich.console import Console
from rich.table import Table

from stability import METHODS, StabilityError
from stability.stance_file import load_stance_file


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "check",
        help="check a stance file with the stability estimators",
        description=(
            "Read a stance (contacts, CoM, mass, force limits) from JSON and print each "
            "estimator's verdict. The schema is documented in stability/stance_file.py and "
            "the README. Exit status 0 when evaluated, 2 on bad input."
        ),
    )
    parser.add_argument("file", help="stance JSON file")
    parser.add_argument(
        "--method",
        default="all",
        choices=["all", *METHODS],
        help="estimator to run (default: all)",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    stance = load_stance_file(args.file)
    names = list(METHODS) if args.method == "all" else [args.method]
    results = {}
    for name in names:
        try:
            results[name] = stance.evaluate(name).to_dict()
        except StabilityError as error:
            # With every method, one method's refusal (NotApplicableError, a Minkowski sum
            # over budget) or failure is reported in its row, not fatal; the file's fields
            # were validated when it was read.
            if args.method != "all":
                raise
            results[name] = {"method": name, "error": str(error)}
    if args.json:
        print(json.dumps({"file": args.file, "verdicts": results}, indent=2))
        return 0
    table = Table(title=f"{args.file}: {len(stance.contacts)} contacts, {stance.mass:g} kg")
    for column in ("method", "stable", "strength ratio", "time [ms]", "note"):
        table.add_column(column, justify="right" if column.startswith(("str", "time")) else "left")
    for name, result in results.items():
        if "error" in result:
            table.add_row(name, "-", "-", "-", result["error"])
            continue
        ratio = result["strength_ratio"]
        shown = ratio if isinstance(ratio, str) else f"{ratio:.4f}"
        note = METHODS[name].summary
        if not result["exact"]:
            note += " (ratio certified to 5e-6)"
        table.add_row(
            name,
            "yes" if result["stable"] else "no",
            shown,
            f"{result['solve_time'] * 1e3:.3f}",
            note,
        )
    Console().print(table)
    return 0

