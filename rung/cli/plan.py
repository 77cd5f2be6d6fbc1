"""``rung plan``: plan a climb (contact sequence and constrained motions) into plan.json."""

from __future__ import annotations

import argparse
import logging
import math

from rung.cli.arguments import bounded_float, bounded_int
from rung.cli.scene_args import add_scene_arguments

#: Exit status when no full plan was found (a partial plan is still written).
EXIT_NOT_PLANNED = 1
#: ``planner.moves.FOOT_PITCH`` as the help prints it, and ``ik.options.MAX_FOOT_PITCH`` as
#: the option's bound (not imported: the parser is built without the planner's and the IK's
#: modules; a test keeps them equal) [rad].
FOOT_PITCH_HELP = 0.2
FOOT_PITCH_BOUND = 0.5


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "plan",
        help="plan a climb into a rung.plan/1 file",
        description=(
            "Plan a climb: a contact sequence over stances (weighted A* over the gait's "
            "single-limb moves) and, for each move, OMPL constrained motions that keep the "
            "holds exact, every waypoint checked for joint limits, collisions, holds and "
            "force-limited static stability, and each move's three-point postures for the "
            "joints' torques. Writes plan.json (\"rung.plan/1\"). Exit 0 "
            "with a full plan; 1 when a move could not be made (the plan so far is written "
            "and the failing move named); 2 on bad input; 3 on an internal failure."
        ),
    )
    add_scene_arguments(parser)
    goal = parser.add_mutually_exclusive_group(required=True)
    goal.add_argument("--to-rung", type=int, metavar="K", help="goal: both feet on rung K")
    goal.add_argument("--to", metavar="STANCE",
                      help='goal stance, e.g. "left_hand=8,right_hand=8,left_foot=4,'
                           'right_foot=4"')
    parser.add_argument("--from", dest="start", metavar="STANCE",
                        help="start stance (default: feet on the ground, hands on the rungs "
                             "they reach)")
    parser.add_argument("--seed", type=int, default=1,
                        help="random seed of the motion planner (default 1); a seed gives "
                             "the same plan")
    parser.add_argument("--planner", default="RRTConnect",
                        help="OMPL planner name (default RRTConnect; an unknown name lists "
                             "the valid ones)")
    parser.add_argument("--time-limit", type=bounded_float(0.0, 600.0, unit="s"), default=10.0,
                        metavar="T", help="seconds per motion plan, in (0, 600] (default 10)")
    parser.add_argument("--friction-scale", type=bounded_float(0.0, 1.0, unit=""),
                        default=1.0, metavar="F",
                        help="share of each contact's friction coefficient the plan may "
                             "rely on, in (0, 1] (default 1): every state must be stable "
                             "with mu times F, a reserve against a controller that does "
                             "not realise lp's force distribution; the plan's ratios stay "
                             "those at the scene's mu")
    parser.add_argument("--friction-reserve", type=bounded_float(0.0, 1.0, unit=""),
                        nargs="+", default=None, metavar="R",
                        help="plan each move first with every state stable at R times each "
                             "mu (several R: tried in increasing order), and only a move that "
                             "cannot be planned so with the --friction-scale share (default: "
                             "no such attempts)")
    parser.add_argument("--foot-pitch", type=bounded_float(-FOOT_PITCH_BOUND, FOOT_PITCH_BOUND,
                                                           unit="rad", include_low=True),
                        default=None, metavar="RAD",
                        help=f"angle a sole on a rung is turned about the rung's axis, heel "
                             f"down, in [-{FOOT_PITCH_BOUND:g}, {FOOT_PITCH_BOUND:g}] rad "
                             f"(default {FOOT_PITCH_HELP:g}: the rung "
                             f"then carries part of the feet's backward push; 0 stands flat)")
    torque = parser.add_mutually_exclusive_group()
    torque.add_argument("--torque-share", type=bounded_float(0.0, 10.0, unit=""), default=1.0,
                        metavar="S",
                        help="largest share of any joint's torque limit with which each "
                             "move's three-point postures must hold statically, in (0, 10] "
                             "(default 1: within the limits)")
    torque.add_argument("--no-torque-check", action="store_true",
                        help="do not check the joints' torques")
    parser.add_argument("--max-moves", type=bounded_int(1, 1000), default=80, metavar="N",
                        help="moves the search may plan before it gives up (default 80)")
    parser.add_argument("--out", required=True, metavar="FILE",
                        help="plan file to write (.json); missing folders are created")
    parser.set_defaults(func=run)


def _number(value, scale: float = 1.0, digits: int = 3) -> str:
    if value is None:
        return "-"
    return f"{value * scale:.{digits}f}" if math.isfinite(value) else "inf"


def run(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from planner import (
        ClimbOptions,
        ClimbPlanner,
        MotionOptions,
        MoveOptions,
        PlannerInputError,
        build_plan,
        get_planner,
        save_plan,
        seed_ompl,
        segment_friction_needs,
        segment_torque_needs,
    )
    from rung.cli.common import add_row, output_file, table
    from rung.cli.scene_args import load_scene_from_args

    out = output_file(args.out, option="--out", suffixes=(".json",))
    get_planner(args.planner)  # an unknown name is bad input before anything is loaded
    scene = load_scene_from_args(args)
    if args.to_rung is not None:
        if not 1 <= args.to_rung <= len(scene.rungs):
            raise PlannerInputError("--to-rung", args.to_rung,
                                    f"a rung 1..{len(scene.rungs)} of this ladder")
        goal = args.to_rung
    else:
        goal = scene.parse_stance(args.to)
    start = scene.parse_stance(args.start) if args.start else None
    seed_ompl(args.seed)
    reserve_shares = None
    if args.friction_reserve is not None:
        reserve_shares = tuple(sorted(set(args.friction_reserve)))
    options = ClimbOptions(
        max_evaluations=args.max_moves,
        move=MoveOptions(friction_reserve=reserve_shares,
                         **({} if args.foot_pitch is None else {"foot_pitch": args.foot_pitch}),
                         torque_share=None if args.no_torque_check else args.torque_share,
                         motion=MotionOptions(planner=args.planner,
                                              time_limit=args.time_limit,
                                              friction_scale=args.friction_scale)),
    )
    if not args.verbose:
        # each goal IK is warm-started from a pose whose moving limb still touches its old
        # hold, on purpose: the IK's warning about that start is noise here
        logging.getLogger("ik.solver").setLevel(logging.ERROR)
    err = Console(stderr=True)
    progress = Progress(TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
                        console=err, transient=False)
    tasks: dict = {}
    state = {"count": 0}

    def report(event: str, data) -> None:
        if event == "start":
            err.print(f"start: {data}")
            return
        if event == "begin":
            state["count"] += 1
            limb, _, target = data
            tasks["current"] = progress.add_task(
                f"move {state['count']:2d}: {limb} -> {target.hold_of(limb)}", total=1)
            return
        if event == "move":
            task = tasks.pop("current", None)
            status = "ok" if data.success else f"failed ({data.failure.kind})"
            if task is not None:
                progress.update(task, completed=1,
                                description=f"move {state['count']:2d}: {data.limb} -> "
                                            f"{data.target.hold_of(data.limb)} {status} "
                                            f"{data.planning_time:.1f} s")

    with progress:
        planner = ClimbPlanner(scene, options, progress=report)
        climb = planner.plan(goal, start=start)
    plan = build_plan(scene, climb, scene_name=args.scene, overrides=args.overrides)
    save_plan(plan, out)
    console = Console()
    console = Console(width=max(console.width, 100))  # the summary is wide; never squeeze
    reserve = ("" if args.friction_scale == 1.0
               else f", every state stable at {args.friction_scale:g} mu")
    tried = [share for share in reserve_shares or () if share < args.friction_scale]
    if tried:
        reserve += f", each move tried first at {', '.join(f'{v:g}' for v in tried)} mu"
    summary = table(f"plan: {len(plan.moves)} moves, {plan.duration:.1f} s of motion, "
                    f"{climb.planning_time:.1f} s planning ({climb.evaluations} moves tried)"
                    f"{reserve}",
                    ["move", "limb", "to", "status", "plan [s]", "max ratio", "friction need",
                     "torque need", "min clear [mm]"],
                    right=("move", "plan [s]", "max ratio", "friction need", "torque need",
                           "min clear [mm]"))
    stances = climb.stances
    needs = segment_friction_needs(plan)
    torques = [need.share for need in segment_torque_needs(plan, scene)]
    for index, move in enumerate(plan.moves):
        target = (str(stances[move.to_stance].hold_of(move.limb))
                  if move.to_stance is not None else "-")
        span = (slice(move.segments[0], move.segments[1] + 1) if move.segments is not None
                else None)
        need = max(needs[span]) if span is not None else None
        torque_need = max(torques[span]) if span is not None else None
        add_row(summary, str(index + 1), move.limb, target, move.status,
                _number(move.planning_time, digits=1), _number(move.max_strength_ratio),
                _number(need), _number(torque_need), _number(move.min_clearance, 1000.0, 1))
    console.print(summary)
    console.print("friction need: the least share of each mu with which the move's supports "
                  "hold at every waypoint (1: all of it); torque need: the least share of "
                  "the joints' torque limits with which they hold statically, every fifth "
                  "waypoint of a segment and its last", markup=False)
    console.print(f"wrote {out}")
    if not climb.success:
        err.print(f"rung plan: not planned: {climb.failure_text()}")
        return EXIT_NOT_PLANNED
    return 0
