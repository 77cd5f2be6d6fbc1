"""``rung reproduce NAME``: the paper's experiments, rerun in PyBullet, as reports."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from scenes import Scene, add_scene_arguments
from sim.experiments import EXPERIMENTS, get_experiment


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "reproduce",
        help="rerun one of the paper's experiments (or all) and write its report",
        description=(
            "Rerun an experiment of Ellenberg and Oh in PyBullet and write report.md, the data "
            "as JSON and PNG plots into --out/NAME. Experiments: "
            + "; ".join(f"{e.name}: {e.summary}" for e in EXPERIMENTS.values())
        ),
    )
    parser.add_argument("name", help=f"one of: {', '.join(EXPERIMENTS)}, all")
    parser.add_argument("--quick", action="store_true", help="a small, fast version")
    parser.add_argument("--out", default="out", help="output folder (default: out)")
    parser.add_argument(
        "--workers", type=int, default=None, help="PyBullet processes (default: all cores)"
    )
    add_scene_arguments(parser, default=None, default_help="the experiment's own")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    names = list(EXPERIMENTS) if args.name == "all" else [get_experiment(args.name).name]
    console = Console(stderr=True)
    written = []
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(),
    )
    with Progress(*columns, console=console, transient=False) as progress:
        overall = progress.add_task("experiments", total=len(names))
        for name in names:
            experiment = EXPERIMENTS[name]
            scene_name = args.scene or experiment.default_scene
            scene = (
                Scene.load(scene_name, overrides=args.overrides) if scene_name is not None else None
            )
            task = progress.add_task(name, total=None)

            def report_progress(done, total, label, task=task):
                progress.update(task, completed=done, total=total, description=label)

            report = experiment.run(scene, args.quick, report_progress, args.workers)
            written += report.write(Path(args.out) / name)
            progress.update(task, description=f"{name}: done")
            progress.advance(overall)
    for path in written:
        print(path)
    return 0
