"""``rung check FILE``: the verdict of one or every stability method on a stance file."""

from __future__ import annotations

import argparse
import json

#: With ``--method all`` the exit status follows this method: the exact estimator.
DECIDING_METHOD = "lp"


def _method_names() -> list[str]:
    from stability import METHODS

    return list(METHODS)


class _MethodChoices:
    """The method names for argparse's ``choices``, read from the registry only when a value
    is checked or help is shown (building the parser must not import stability)."""

    def __iter__(self):
        return iter(["all", *_method_names()])

    def __contains__(self, name) -> bool:
        return name in list(self)


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "check",
        help="check a stance file with the stability estimators",
        description=(
            "Read a stance (contacts, CoM, mass, force limits) from JSON and print each "
            "estimator's verdict. The schema is documented in stability/stance_file.py and "
            "the README. A method that does not apply to the stance (zmp on contacts that are "
            "not coplanar) or refuses it (minkowski over its vertex budget) says so in its "
            "row. Exit status: 0 stable, 1 unstable or no verdict (with --method all: lp's "
            "verdict decides), 2 bad input, 3 an internal failure."
        ),
    )
    parser.add_argument("file", help="stance JSON file")
    parser.add_argument(
        "--method",
        default="all",
        choices=_MethodChoices(),
        metavar="METHOD",
        help="estimator to run: all, lp, minkowski, hull, cone or zmp (default: all)",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rung.cli import EXIT_DONE, EXIT_NEGATIVE
    from rung.cli.common import add_row, table
    from stability import METHODS, NotApplicableError, StabilityError, TooManyVerticesError
    from stability.stance_file import load_stance_file

    stance = load_stance_file(args.file)
    names = list(METHODS) if args.method == "all" else [args.method]
    deciding = DECIDING_METHOD if args.method == "all" else args.method
    results = {}
    for name in names:
        try:
            results[name] = {**stance.evaluate(name).to_dict(), "status": "evaluated"}
        except NotApplicableError as error:
            results[name] = _no_verdict(name, "not applicable", error)
        except TooManyVerticesError as error:
            results[name] = _no_verdict(name, "refused", error)
        except StabilityError as error:
            # An internal failure: fatal for the deciding method, one row for the others.
            if name == deciding:
                raise
            results[name] = _no_verdict(name, "failed", error)
    stable = results[deciding]["stable"]
    status = EXIT_DONE if stable else EXIT_NEGATIVE
    if args.json:
        print(json.dumps({
            "file": args.file,
            "stable": stable,
            "decided_by": deciding,
            "verdicts": results,
        }, indent=2))
        return status
    from rich.console import Console

    shown = table(
        f"{args.file}: {len(stance.contacts)} contacts, {stance.mass:g} kg",
        ("method", "stable", "strength ratio", "time [ms]", "note"),
        right=("strength ratio", "time [ms]"),
    )
    for name, result in results.items():
        if result["status"] != "evaluated":
            add_row(shown, name, "-", "-", "-", f"{result['status']} (below)")
            continue
        ratio = result["strength_ratio"]
        note = METHODS[name].summary
        if not result["exact"]:
            note += " (ratio within 1e-5 of a certified lower bound)"
        add_row(
            shown,
            name,
            "yes" if result["stable"] else "no",
            ratio if isinstance(ratio, str) else f"{ratio:.4f}",
            f"{result['solve_time'] * 1e3:.3f}",
            note,
        )
    console = Console()
    console.print(shown)
    for name, result in results.items():
        if result["status"] != "evaluated":
            console.print(f"{name}: {result['status']}: {result['reason']}", markup=False)
    answer = {True: "stable", False: "unstable", None: "no verdict"}[stable]
    console.print(f"{deciding}: {answer}" + ("" if status == EXIT_DONE else " (exit status 1)"),
                  markup=False)
    return status


def _no_verdict(name: str, status: str, error: Exception) -> dict:
    return {"method": name, "stable": None, "status": status, "reason": str(error)}
