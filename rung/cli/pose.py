"""``rung pose``: solve a stance with the whole-body IK and print the ranked candidates."""

from __future__ import annotations

import argparse
import json
import math

from rung.cli.arguments import bounded_int
from rung.cli.scene_args import add_scene_arguments

#: Exit status when no candidate passed every acceptance check.
EXIT_NO_POSE = 1

#: Most candidates one call may ask for (each is a whole-body IK solve of 0.1-1 s).
MAX_CANDIDATES = 64


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "pose",
        help="solve a stance with the whole-body IK",
        description=(
            "Solve a stance (which limb holds which rung) with placo and print the ranked "
            "candidates, each re-checked with pinocchio, the scene's collision checker and the "
            "lp estimator. --out writes the best candidate as one JSON object that `rung check` "
            "reads as a stance file. Exit status 0 when a candidate was accepted, 1 when none "
            "was, 2 on bad input, 3 when the IK failed internally."
        ),
    )
    add_scene_arguments(parser)
    parser.add_argument(
        "--stance", required=True,
        help='e.g. "left_hand=6,right_hand=6,left_foot=2,right_foot=2" (rungs from 1; '
             "@ALONG shifts a limb along its rung [m]; ground; none)",
    )
    parser.add_argument(
        "--candidates", type=bounded_int(1, MAX_CANDIDATES, reason="each is one IK solve"),
        default=4, help=f"variations to try, 1-{MAX_CANDIDATES} (default 4)",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--out", metavar="FILE",
                        help="write the best candidate as one JSON object (for rung check); "
                             "missing folders are created")
    parser.set_defaults(func=run)


def _number(value: float, scale: float = 1.0, digits: int = 3) -> str:
    return f"{value * scale:.{digits}f}" if math.isfinite(value) else "inf"


def run(args: argparse.Namespace) -> int:
    from rich.console import Console

    from ik import StanceSolver
    from rung.cli.common import add_row, output_file, table
    from rung.cli.scene_args import load_scene_from_args

    out = output_file(args.out, option="--out", suffixes=(".json",)) if args.out else None
    scene = load_scene_from_args(args)
    stance = scene.parse_stance(args.stance)
    solver = StanceSolver(scene)
    solutions = solver.candidates(stance, args.candidates)
    best = solutions[0]
    if out is not None:
        out.write_text(json.dumps(best.to_dict(), indent=2) + "\n")
    status = 0 if best.success else EXIT_NO_POSE
    if args.json:
        print(json.dumps({
            "scene": scene.name,
            "stance": str(stance),
            "candidates": [solution.to_dict() for solution in solutions],
        }, indent=2))
        return status
    columns = ("rank", "ok", "strength ratio", "clearance [mm]", "pad error [mm]",
               "pad error [rad]", "joint margin [rad]", "torso [m]", "steps", "time [ms]",
               "reason")
    shown = table(
        f"rung pose {stance} on {scene.name}: {len(solutions)} candidates, best first",
        columns,
        right=[column for column in columns if column not in ("ok", "reason")],
    )
    for rank, solution in enumerate(solutions, start=1):
        position = max((e.position for e in solution.limb_errors), default=0.0)
        orientation = max((e.orientation for e in solution.limb_errors), default=0.0)
        torso = solution.posture.torso_distance
        add_row(
            shown,
            rank,
            "yes" if solution.success else "no",
            _number(solution.strength_ratio),
            _number(solution.clearance, 1e3, 1),
            _number(position, 1e3, 3),
            _number(orientation, 1.0, 4),
            _number(solution.joint_limit_margin),
            "-" if torso is None else f"{torso:.3f}",
            solution.iterations,
            _number(solution.solve_time, 1e3, 0),
            solution.reason or "accepted",
        )
    Console(width=200).print(shown)
    if out is not None:
        Console().print(f"best candidate written to {out} (try: rung check {out})", markup=False)
    return status
