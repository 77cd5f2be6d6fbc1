"""``rung reproduce NAME``: the paper's experiments, rerun in PyBullet, as reports."""

from __future__ import annotations

import argparse

from rung.cli.arguments import bounded_int
from rung.cli.scene_args import add_scene_arguments


def _describe() -> str:
    """The description with every experiment's summary (computed when help is shown)."""
    from sim.experiments import EXPERIMENTS

    return (
        "Rerun an experiment of Ellenberg and Oh in PyBullet and write report.md, the data "
        "as JSON and PNG plots into --out/NAME. Experiments: "
        + "; ".join(f"{e.name}: {e.summary}" for e in EXPERIMENTS.values())
        + ". Exit status 0 written, 2 bad input, 3 an experiment failed."
    )


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "reproduce",
        help="rerun one of the paper's experiments (or all) and write its report",
        describe=_describe,
    )
    parser.add_argument("name", help="an experiment (tilt, table4, table5, accuracy) or all")
    parser.add_argument("--quick", action="store_true", help="a small, fast version")
    parser.add_argument("--out", default="out",
                        help="output folder, created if missing (default: out)")
    parser.add_argument(
        "--workers", type=bounded_int(1, 1024), default=None,
        help="PyBullet processes (default: all cores)",
    )
    add_scene_arguments(parser, default=None, default_help="the experiment's own")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from rung.cli.common import import_quietly, output_folder

    import_quietly("pybullet")
    from scenes import Scene
    from sim.experiments import EXPERIMENTS, get_experiment

    names = list(EXPERIMENTS) if args.name == "all" else [get_experiment(args.name).name]
    out = output_folder(args.out, option="--out")
    for name in names:
        output_folder(out / name, option="--out")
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
            written += report.write(out / name)
            progress.update(task, description=f"{name}: done")
            progress.advance(overall)
    for path in written:
        print(path)
    return 0
