"""``rung validate``: re-check a rung.plan/1 file waypoint by waypoint."""

from __future__ import annotations

import argparse

from rung.cli.arguments import bounded_int
from rung.cli.scene_args import add_scene_arguments

#: Exit status when some waypoint is invalid.
EXIT_INVALID = 1


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "validate",
        help="re-check every waypoint of a plan file",
        description=(
            "Re-check a \"rung.plan/1\" plan (rung's or another planner's) waypoint by "
            "waypoint from q alone: joint limits, each holding pad against its pose where "
            "that hold began (1 mm, 0.01 rad), contacts extracted again, lp stability solved "
            "again and collisions queried again. The scene is the plan's own (its name and "
            "overrides) unless --scene or --set is given. Exit 0 when every waypoint is "
            "valid, 1 when one is not, 2 on bad input (a plan that does not parse names "
            "the field)."
        ),
    )
    parser.add_argument("plan", help="the plan file (.json)")
    add_scene_arguments(parser, default=None, default_help="the plan's own")
    parser.add_argument("--show", type=bounded_int(1, 1000), default=10, metavar="N",
                        help="violations to print (default 10)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rich.console import Console

    from planner import load_plan, validate_plan
    from rung.cli.common import add_row, table
    from scenes import Scene

    plan = load_plan(args.plan)
    if args.scene is None:
        overrides = list(plan.overrides) + list(args.overrides)
        scene = Scene.load(plan.scene, overrides=overrides)
    else:
        scene = Scene.load(args.scene, overrides=args.overrides)
    report = validate_plan(plan, scene)
    console = Console()
    if report.violations:
        shown = table(f"first {min(args.show, len(report.violations))} of "
                      f"{len(report.violations)} violations",
                      ["segment", "waypoint", "t [s]", "check", "what"],
                      right=("segment", "waypoint", "t [s]"))
        for violation in report.violations[: args.show]:
            kind = plan.segments[violation.segment].kind
            add_row(shown, f"{violation.segment} ({kind})", violation.waypoint,
                    f"{violation.t:.2f}", violation.check, violation.message)
        console.print(shown)
    bad = len({(v.segment, v.waypoint) for v in report.violations})
    console.print(
        f"{args.plan}: {report.waypoints} waypoints in {len(plan.segments)} segments, "
        f"{bad} invalid; max lp strength ratio {report.max_strength_ratio:.3f}, min clearance "
        f"{1000 * report.min_clearance:.1f} mm, max hold drift "
        f"{1000 * report.max_hold_error:.3f} mm"
        + ("" if plan.complete else " (a partial plan)")
    )
    return 0 if report.valid else EXIT_INVALID
