"""``rung replay plan.json``: replay a planned climb in PyBullet, with a verdict per move."""

from __future__ import annotations

import argparse
import json
import math
import sys

from rung.cli.arguments import bounded_float, bounded_int
from rung.cli.scene_args import add_scene_arguments

#: Exit status when the plan did not complete in physics.
EXIT_NOT_COMPLETED = 1

#: Largest finger torque [N m]: the humanoid's fingers are rated 1.5 N m; a hundred times that
#: is beyond any hand's finger actuator.
MAX_FINGER_TORQUE = 150.0
#: Largest --start-offset [m]: sim.replay_verdicts.MAX_START_OFFSET, not imported while the
#: parser is built (the sim stack is heavy); a test keeps the two equal.
MAX_START_OFFSET = 1e-6
#: What ``--foot-servo-share off`` parses to: the feet keep their full servos.
OFF = "off"


def _share_or_off(text: str):
    """An argparse ``type``: ``off`` or a share of the torque limit in (0, 1]."""
    if text.strip().lower() == OFF:
        return OFF
    try:
        return bounded_float(0.0, 1.0, unit="of the torque limit")(text)
    except argparse.ArgumentTypeError as error:
        raise argparse.ArgumentTypeError(f"{error} or 'off'") from None


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "replay",
        help="replay a planned climb (rung.plan/1) in PyBullet",
        description=(
            "Load the plan's scene, start pinned in its first waypoint, release the base and "
            "track the waypoints: by default the hips, waist and shoulders torque-controlled to "
            "command the plan's contact forces, the other joints on their torque-limited servos "
            "(fingers open before a hand leaves its hold and close when it arrives). Every sample "
            "evaluates the engine's contacts with lp and measures tracking errors, holds and "
            "slips; each segment and move gets a verdict, with the plan's predicted strength "
            "ratio beside the measured one. Exit status 0 when the whole plan completed, 1 when "
            "it did not (fell, slipped, lost a hold, tracking error), 2 bad input, 3 a simulation "
            "failure."
        ),
    )
    parser.add_argument("plan", help="plan file (rung.plan/1, as written by rung plan)")
    add_scene_arguments(parser, default=None, default_help="the plan's own scene; a given "
                        "scene must match the plan's parameters")
    parser.add_argument(
        "--finger-torque",
        type=bounded_float(0.0, MAX_FINGER_TORQUE, unit="N m"),
        default=None,
        help="finger joint torque limit [N m], > 0 (default: the robot file's)",
    )
    parser.add_argument(
        "--move", type=int, default=None, metavar="NUMBER",
        help="replay only this move (1 = the first, as rung plan numbers them), from its own "
             "start",
    )
    parser.add_argument(
        "--control", choices=("force", "position"), default="force",
        help="how the body joints are driven: torque control of the hips and shoulders "
             "commanding the plan's contact forces (default), or stiff position servos on "
             "every joint (the engine's solver then shares the load)",
    )
    parser.add_argument(
        "--load-sharing", choices=("widest_floor", "least_friction"), default="widest_floor",
        help="force control: how the commanded contact loads are shared between the holds: "
             "the widest normal-force margin in newtons on every palm and sole (default), or "
             "no contact above the stance's friction need",
    )
    parser.add_argument(
        "--support-servo-share", type=bounded_float(0.0, 1.0, unit="of the torque limit"),
        default=None, metavar="SHARE",
        help="force control: the light joints' servos (the wrists, and the ankles unless "
             "--foot-servo-share says otherwise) of the supporting limbs run at this share of "
             "their torque limit, with the commanded contact wrench as a feedforward torque "
             "(default: full servos, no feedforward)",
    )
    parser.add_argument(
        "--foot-servo-share", type=_share_or_off, default=None, metavar="SHARE",
        help="force control: the same for the supporting feet alone, whose ankle torque sets "
             "a sole's friction on its rung (default and 'off': full servos, no feedforward)",
    )
    parser.add_argument(
        "--control-saturation", type=bounded_float(
            0.0, 1.0, unit="rad", reason="a PD that saturates beyond a radian tracks nothing"),
        default=None,
        metavar="RAD",
        help="force control: the tracking error at which a joint's PD alone reaches its "
             "torque limit (default 0.05; larger is softer)",
    )
    parser.add_argument(
        "--start-offset", type=bounded_float(0.0, MAX_START_OFFSET, unit="m", include_low=True),
        default=0.0, metavar="M",
        help="start with the base moved by a seeded draw within M metres on each axis, at most "
             f"{MAX_START_OFFSET:g} (default 0: the plan's pose exactly); replays are bit for "
             "bit the same only on processors with the same vector instructions, and a few "
             "nanometres with several --start-offset-seed values show how much one draw of "
             "rounding decides",
    )
    parser.add_argument("--start-offset-seed", type=bounded_int(0, 2**31 - 1), default=0,
                        metavar="N", help="seed of the start offset's draw (default 0)")
    parser.add_argument("--gui", action="store_true",
                        help="watch in a PyBullet window, paced to real time (needs a display)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument(
        "--plot", default=None, metavar="OUT.png",
        help="plot predicted vs measured strength ratio and tracking error over time (any "
             "matplotlib format; missing folders are created)",
    )
    parser.add_argument(
        "--video", default=None, metavar="OUT.mp4",
        help="write an MP4 rendered by PyBullet's software renderer (no GPU, no window)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rung.cli.common import import_quietly, output_file, plot_formats, require_display

    plot = output_file(args.plot, option="--plot", suffixes=plot_formats()) if args.plot \
        else None
    video = output_file(args.video, option="--video", suffixes=(".mp4",)) if args.video \
        else None
    if args.gui:
        require_display("--gui")
    if args.overrides and args.scene is None:
        from rung.cli.common import CommandLineError

        raise CommandLineError("--set needs --scene (without it the plan's own scene, with "
                               "its own overrides, is used)")
    from planner.plan_file import load_plan

    plan = load_plan(args.plan)
    import_quietly("pybullet")
    from sim.replay import move_plan, replay, scene_of_plan

    if args.move is not None:
        from rung.cli.common import CommandLineError
        from sim.replay import plan_moves

        count = len(plan_moves(plan))
        if not 1 <= args.move <= count:
            raise CommandLineError(f"--move = {args.move}: expected a move number 1..{count} "
                                   "(as rung plan numbers them)")
        plan = move_plan(plan, args.move - 1)

    if args.scene is None:
        scene = scene_of_plan(plan)
    else:
        from rung.cli.scene_args import load_scene_from_args

        scene = load_scene_from_args(args)
    result = _replay_with_progress(replay, scene, plan, args, video)
    if plot is not None:
        write_plot(result, plot)
    if args.json:
        print(json.dumps(result.to_dict(), indent=1))
    else:
        print_summary(result, plan)
    return 0 if result.completed else EXIT_NOT_COMPLETED


def _replay_with_progress(replay, scene, plan, args, video):
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(file=sys.stderr)
    columns = (TextColumn("replay"), BarColumn(), TextColumn("{task.completed:.1f}/"
               "{task.total:.1f} s simulated"), TimeElapsedColumn())
    with Progress(*columns, console=console, transient=True,
                  disable=not console.is_terminal) as progress:
        task = progress.add_task("replay", total=1.0)

        def report(done: float, total: float) -> None:
            progress.update(task, completed=done, total=total)

        from sim.replay import ReplaySettings

        chosen = {} if args.foot_servo_share is None else {
            "foot_servo_share": None if args.foot_servo_share == OFF else args.foot_servo_share}
        if args.control_saturation is not None:
            chosen["control_saturation"] = args.control_saturation
        settings = ReplaySettings(control=args.control, load_sharing=args.load_sharing,
                                  support_servo_share=args.support_servo_share,
                                  start_offset=args.start_offset,
                                  start_offset_seed=args.start_offset_seed, **chosen)
        return replay(scene, plan, settings=settings,
                      finger_torque=args.finger_torque, gui=args.gui, progress=report,
                      video=video)


def _ratio(value: float) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return "inf" if math.isinf(value) else f"{value:.3f}"


def _torque(value: float, joint: str | None) -> str:
    text = _ratio(value)
    return text if joint is None else f"{text} {joint}"


def print_summary(result, plan) -> None:
    from rich.console import Console

    from rung.cli.common import add_row, force_gap_text, table

    console = Console()
    console = Console(width=max(console.width, 170))  # the tables are wide; never squeeze
    console.print(result.reason, markup=False)
    grip_note = "" if result.grip == 1.0 else f" (grip x{result.grip:.3g})"
    moves = table(
        f"moves: predicted (plan) vs measured (engine) lp strength ratio and friction, finger "
        f"torque {result.finger_torque:g} N m{grip_note}",
        ("move", "limb", "segments", "status", "predicted", "predicted at torque",
         "measured", "friction need", "friction used", "torque need",
         "force gap [N] median / peak", "failure"),
        right=("move", "predicted", "predicted at torque", "measured", "friction need",
               "friction used", "torque need", "force gap [N] median / peak"),
    )
    for move in result.moves:
        failure = "" if move.failure is None else move.failure.reason
        add_row(moves, move.index + 1, move.limb or "-",
                f"{move.segments[0] + 1}-{move.segments[1] + 1}",
                move.status, _ratio(move.predicted_ratio),
                _ratio(move.predicted_ratio_at_torque), _ratio(move.measured_ratio),
                _ratio(move.friction_need), _ratio(move.friction_used),
                _torque(move.torque_need, move.torque_joint),
                force_gap_text(move.force_gap_median, move.force_gap,
                               move.force_gap_limb), failure)
    console.print(moves)
    console.print("friction need: the least share of each mu the plan's supports need "
                  "(1: all of it); friction used: the largest |friction| / (mu normal) of a "
                  "supporting limb in the engine (1: sliding); torque need: the least share "
                  "of the body joints' torque limits with which the plan's supports hold the "
                  "posture statically, and its joint (above 1: the joints cannot); force gap: "
                  "|engine - commanded| contact force of the supporting limb furthest from "
                  "its command, the median over the samples and the peak (touch-downs "
                  "included) with its limb (force control; '-' under position servos)",
                  markup=False)
    segments = table(
        "segments",
        ("segment", "kind", "limb", "move", "status", "start [s]", "end [s]", "predicted",
         "at torque", "measured max", "measured median", "friction need", "friction used",
         "torque need", "force gap [N] median / peak", "joint error [rad]", "worst joint",
         "base error [mm]"),
        right=("segment", "move", "start [s]", "end [s]", "predicted", "at torque",
               "measured max", "measured median", "friction need", "friction used",
               "torque need", "force gap [N] median / peak", "joint error [rad]",
               "base error [mm]"),
    )
    for s in result.segments:
        add_row(segments, s.index + 1, s.kind, s.moving_limb or "-",
                "-" if s.move is None else s.move + 1, s.status,
                "-" if s.start is None else f"{s.start:.2f}",
                "-" if s.end is None else f"{s.end:.2f}", _ratio(s.predicted_ratio),
                _ratio(s.predicted_ratio_at_torque), _ratio(s.measured_ratio),
                _ratio(s.measured_ratio_median), _ratio(s.friction_need),
                _ratio(s.friction_used), _torque(s.torque_need, s.torque_joint),
                force_gap_text(s.force_gap_median, s.force_gap, s.force_gap_limb),
                f"{s.max_joint_error:.4f}",
                s.worst_joint or "-", f"{s.max_base_error * 1e3:.1f}")
    console.print(segments)
    settings = table("settings and thresholds", ("setting", "value", "reason"))
    for name, value, reason in result.settings.describe():
        add_row(settings, name, value, reason)
    console.print(settings)
    friction = ", ".join(f"{kind} {mu:g}" for kind, mu in result.friction.items())
    console.print(
        f"engine friction read back: {friction or 'n/a'}; plan {plan.duration:.2f} s, "
        f"simulated {result.simulated_time:.2f} s after release in {result.wall_time:.1f} s "
        f"wall (real-time factor {result.real_time_factor:.2f})"
        + ("" if result.gain_share is None else
           f"; least share of the joint PD gains force control used: {result.gain_share:.2f}"),
        markup=False,
    )


def write_plot(result, path) -> None:
    """Predicted vs measured strength ratio, and tracking errors, over the replay's time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    samples = result.samples
    times = [s.time for s in samples]
    figure, (top, middle, bottom) = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
    measured = [s.strength_ratio if math.isfinite(s.strength_ratio) else float("nan")
                for s in samples]
    top.plot(times, measured, label="measured (engine contacts, lp)", color="tab:blue")
    for segment in result.segments:
        if segment.start is None:
            continue
        end = segment.end if segment.end is not None else segment.start
        top.hlines(segment.predicted_ratio, segment.start, end, color="tab:orange",
                   label="predicted (plan)" if segment.index == 0 else None)
        if result.grip != 1.0:
            top.hlines(segment.predicted_ratio_at_torque, segment.start, end,
                       color="tab:green", linestyle="--",
                       label="predicted at this finger torque" if segment.index == 0 else None)
        for axis in (top, middle, bottom):
            axis.axvline(segment.start, color="0.85", linewidth=0.8)
    top.axhline(1.0, color="tab:red", linestyle=":", linewidth=1)
    top.set_ylabel("lp strength ratio")
    top.legend(fontsize=7, loc="upper left")
    middle.plot(times, [s.joint_error for s in samples], label="worst body joint")
    middle.plot(times, [s.base_angle_error for s in samples], label="base orientation")
    middle.axhline(result.settings.joint_error_limit, color="tab:red", linestyle=":")
    middle.set_ylabel("tracking error [rad]")
    middle.legend(fontsize=7, loc="upper left")
    bottom.plot(times, [s.base_error * 100 for s in samples], label="base position")
    pads = sorted({limb for s in samples for limb in s.pad_errors})
    for limb in pads:
        bottom.plot(times, [s.pad_errors.get(limb, float("nan")) * 100 for s in samples],
                    label=f"{limb} pad", linewidth=0.8)
    bottom.axhline(result.settings.physics.drift_limit * 100, color="tab:red", linestyle=":")
    bottom.set_ylabel("error [cm]")
    bottom.set_xlabel("replay time since release [s]")
    bottom.legend(fontsize=7, loc="upper left", ncol=3)
    if result.failure is not None:
        for axis in (top, middle, bottom):
            axis.axvline(result.failure.time, color="tab:red", linewidth=1)
    top.set_title(result.reason[:100], fontsize=9)
    figure.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(figure)
