"""The registry of reproduced experiments (``rung reproduce NAME``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from scenes import Scene
from sim.errors import SimInputError
from sim.report import Progress, Report


@dataclass(frozen=True)
class Experiment:
    """One reproduced experiment.

    Attributes:
        name: Registry key.
        summary: One line for ``--help``.
        default_scene: Scene preset it runs on (None: it needs no scene).
        run: ``(scene or None, quick, progress, workers) -> Report``; ``workers`` is the
            process count of its PyBullet trials (None: every core).
    """

    name: str
    summary: str
    default_scene: str | None
    run: Callable[[Scene | None, bool, Progress, int | None], Report]


def _tilt(scene, quick, progress, workers=None):
    from sim.tilt import run_tilt

    return run_tilt(scene, quick=quick, progress=progress, workers=workers)


def _table5(scene, quick, progress, workers=None):
    from sim.table5 import run_table5

    return run_table5(quick=quick, progress=progress)


def _table4(scene, quick, progress, workers=None):
    from sim.table4 import run_table4

    return run_table4(scene, quick=quick, progress=progress, workers=workers)


def _accuracy(scene, quick, progress, workers=None):
    from sim.accuracy import run_accuracy

    return run_accuracy(scene, quick=quick, progress=progress, workers=workers)


EXPERIMENTS: dict[str, Experiment] = {
    experiment.name: experiment
    for experiment in (
        Experiment(
            "tilt",
            "forward tilt on flat ground: PyBullet fall vs predictions (Sec IV)",
            "flat_ground",
            _tilt,
        ),
        Experiment(
            "table4",
            "four-point ladder pose: least finger torque, hull scaling (Table IV)",
            "ladder_caged",
            _table4,
        ),
        Experiment(
            "table5", "Minkowski sum sizes (Eq 8, Table V) and estimator timings", None, _table5
        ),
        Experiment(
            "accuracy",
            "confusion matrices of every estimator against PyBullet",
            "ladder_caged",
            _accuracy,
        ),
    )
}


def get_experiment(name: str) -> Experiment:
    """The experiment called ``name``; an unknown name lists the valid ones."""
    if name not in EXPERIMENTS:
        raise SimInputError(f"unknown experiment {name!r}; valid: {', '.join(EXPERIMENTS)}, all")
    return EXPERIMENTS[name]
