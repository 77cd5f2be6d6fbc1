"""``rung hold``: hold a pose in PyBullet and report whether the robot stays put."""

from __future__ import annotations

import argparse
import json
import math

from rung.cli.arguments import bounded_float
from rung.cli.scene_args import add_scene_arguments

#: Exit status when the pose fell.
EXIT_FELL = 1

#: Longest hold [s]: PyBullet runs 200-800 steps of 1 ms per second here, so a minute of
#: simulated time already takes minutes.
MAX_SECONDS = 60.0

#: Largest finger torque [N m]: the humanoid's fingers are rated 1.5 N m; a hundred times that
#: is beyond any hand's finger actuator.
MAX_FINGER_TORQUE = 150.0


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "hold",
        help="simulate holding a pose in PyBullet",
        description=(
            "Start pinned in the pose, close the holding hands' fingers, release the base and "
            "report held (base within 5 cm after the hold time, no hold lost, no pad slipped 2 cm) "
            "or fell, when and "
            "why, with the online lp strength ratio of the engine's contacts. Exit status 0 "
            "held, 1 fell, 2 bad input, 3 a simulation failure."
        ),
    )
    add_scene_arguments(parser)
    parser.add_argument("--pose", required=True, help="pose JSON (as written by rung pose)")
    parser.add_argument("--stance", default=None, help="override the pose file's stance")
    parser.add_argument(
        "--seconds",
        type=bounded_float(0.0, MAX_SECONDS, unit="s", reason="simulated time runs slower "
                           "than real time"),
        default=2.0,
        help=f"hold time [s], at most {MAX_SECONDS:g} (default 2)",
    )
    parser.add_argument(
        "--finger-torque",
        type=bounded_float(0.0, MAX_FINGER_TORQUE, unit="N m"),
        default=None,
        help="finger joint torque limit [N m], > 0 (default: the robot file's)",
    )
    parser.add_argument("--gui", action="store_true",
                        help="watch in a PyBullet window (needs a display)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument(
        "--plot", default=None, metavar="OUT.png",
        help="plot drift and strength ratio over time (any matplotlib format: .png, .pdf, "
             ".svg, ...; missing folders are created)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rung.cli.common import import_quietly, output_file, plot_formats, require_display
    from rung.cli.scene_args import load_scene_from_args

    plot = None
    if args.plot:
        plot = output_file(args.plot, option="--plot", suffixes=plot_formats())
    if args.gui:
        require_display("--gui")
    import_quietly("pybullet")
    from sim.hold import hold_pose
    from sim.pose_file import load_pose
    from sim.settings import SimSettings

    scene = load_scene_from_args(args)
    pose = load_pose(scene, args.pose, stance=args.stance)
    settings = SimSettings(hold_time=args.seconds)
    result = hold_pose(
        scene,
        pose.q,
        pose.stance,
        settings=settings,
        gui=args.gui,
        finger_torque=args.finger_torque,
    )
    if plot is not None:
        _plot(result, plot)
    status = 0 if result.held else EXIT_FELL
    if args.json:
        print(json.dumps(result.to_dict(), indent=2, default=str))
        return status
    ratios = [s.strength_ratio for s in result.samples if math.isfinite(s.strength_ratio)]
    print(result.reason)
    print(
        f"settings: {settings.time_step * 1e3:g} ms steps, {settings.solver_iterations} solver "
        f"iterations, effective friction (read back from PyBullet) "
        + (", ".join(f"{mu:g} ({kind})" for kind, mu in result.friction.items()) or "none")
        + f", finger torque {result.finger_torque:g} N m"
    )
    if ratios:
        print(
            f"online lp strength ratio: min {min(ratios):.3f}, max {max(ratios):.3f}, "
            f"last {ratios[-1]:.3f}"
        )
    return status


def _plot(result, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    times = [s.time for s in result.samples]
    figure, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    top.plot(times, [s.drift * 100 for s in result.samples])
    top.axhline(result.settings.drift_limit * 100, color="tab:red", linestyle="--")
    top.set_ylabel("base drift [cm]")
    bottom.plot(times, [s.strength_ratio for s in result.samples])
    bottom.axhline(1.0, color="tab:red", linestyle="--")
    bottom.set_ylabel("lp strength ratio")
    bottom.set_xlabel("time [s]")
    for axis in (top, bottom):
        axis.axvline(result.settings.pin_time, color="0.5", linestyle=":", label="base released")
    top.legend(fontsize=8)
    top.set_title(result.reason[:90])
    figure.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(figure)
