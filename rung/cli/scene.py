"""``rung scene show FILE``: robot mass, DOF, link lengths, ladder and cage dimensions, holds."""

from __future__ import annotations

import argparse
import json

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from scenes import add_scene_arguments, load_scene_from_args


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
    summary = load_scene_from_args(args).summary()
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    console = Console()
    robot = summary["robot"]
    console.print(f"[bold]scene[/bold] {summary['scene']}  ({summary['source']})")
    table = Table(title=f"robot {robot['name']}")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row(escape("mass [kg]"), f"{robot['mass_kg']:.2f}")
    table.add_row("degrees of freedom", str(robot["dof"]))
    table.add_row(
        "links / collision shapes", f"{robot['links']} / {robot['collision_geometries']}"
    )
    table.add_row(escape("standing base height [m]"), f"{robot['standing_base_height_m']:.3f}")
    for name, length in robot["link_lengths_m"].items():
        table.add_row(escape(f"{name} [m]"), f"{length:.3f}")
    for limb, value in summary["effector_limits_N"].items():
        table.add_row(escape(f"{limb} force cap [N]"), f"{value:.1f}")
    console.print(table)

    config = summary["config"]
    for section in ("ladder", "cage", "wall", "ground", "friction", "limits", "contacts"):
        values = config.get(section, {})
        table = Table(title=section)
        table.add_column("key")
        table.add_column("value", justify="right")
        for key, value in values.items():
            table.add_row(key, str(value))
        console.print(table)

    table = Table(title="holds")
    for column in ("name", "centre [m]", "radius [m]", "mu"):
        table.add_column(escape(column), justify="right")
    for hold in summary["holds"]:
        centre = " ".join(f"{v:.3f}" for v in hold.get("centre", [0.0, 0.0, hold.get("height")]))
        table.add_row(hold["name"], centre, f"{hold.get('radius', 0.0):.3f}", f"{hold['mu']:.2f}")
    console.print(table)
    counts = ", ".join(f"{n} {kind}" for kind, n in summary["world_objects"].items())
    console.print(
        f"world: {counts}; pairs checked: {summary['self_collision_pairs']} self, "
        f"{summary['world_collision_pairs']} robot-world"
    )
    return 0
