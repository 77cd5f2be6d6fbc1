"""``rung scene show FILE``: robot mass, DOF, link lengths, ladder and cage dimensions, holds."""

from __future__ import annotations

import argparse
import json

from rung.cli.scene_args import add_scene_arguments


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "scene",
        help="inspect scenes (robot, ladder, cage, holds)",
        description="Inspect a scene file or preset. Exit status 0, or 2 on bad input.",
    )
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    show = actions.add_parser(
        "show",
        help="print a scene's robot, ladder, cage and holds",
        description="Print a scene's robot (mass, DOF, link lengths), ladder, cage and holds.",
    )
    add_scene_arguments(show, positional=True)
    show.add_argument("--json", action="store_true", help="print JSON instead of tables")
    show.set_defaults(func=run_show)


def run_show(args: argparse.Namespace) -> int:
    from rich.console import Console

    from rung.cli.common import add_row, table
    from rung.cli.scene_args import load_scene_from_args
    from rung.cli.scene_summary import scene_summary

    summary = scene_summary(load_scene_from_args(args))
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    console = Console()
    robot = summary["robot"]
    console.print(f"scene {summary['scene']}  ({summary['source']})", markup=False)
    shown = table(f"robot {robot['name']}", ("quantity", "value"), right=("value",))
    add_row(shown, "mass [kg]", f"{robot['mass_kg']:.2f}")
    add_row(shown, "degrees of freedom", robot["dof"])
    add_row(shown, "links / collision shapes",
            f"{robot['links']} / {robot['collision_geometries']}")
    add_row(shown, "standing base height [m]", f"{robot['standing_base_height_m']:.3f}")
    for name, length in robot["link_lengths_m"].items():
        add_row(shown, f"{name} [m]", f"{length:.3f}")
    for limb, value in summary["effector_limits_N"].items():
        add_row(shown, f"{limb} force cap [N]", f"{value:.1f}")
    console.print(shown)

    config = summary["config"]
    for section in ("ladder", "cage", "wall", "ground", "friction", "limits", "contacts"):
        shown = table(section, ("key", "value"), right=("value",))
        for key, value in config.get(section, {}).items():
            add_row(shown, key, value)
        console.print(shown)

    columns = ("name", "centre [m]", "radius [m]", "mu")
    shown = table("holds", columns, right=columns)
    for hold in summary["holds"]:
        centre = " ".join(f"{v:.3f}" for v in hold.get("centre", [0.0, 0.0, hold.get("height")]))
        add_row(shown, hold["name"], centre, f"{hold.get('radius', 0.0):.3f}", f"{hold['mu']:.2f}")
    console.print(shown)
    counts = ", ".join(f"{n} {kind}" for kind, n in summary["world_objects"].items())
    console.print(
        f"world: {counts}; pairs checked: {summary['self_collision_pairs']} self, "
        f"{summary['world_collision_pairs']} robot-world",
        markup=False,
    )
    return 0
