"""``rung bench ik``: solve time and success rate of the stance IK over a 6-rung climb.

The climb starts with the feet on rung 1 and the hands on rung 5 and moves one limb at a time
(left foot, right foot, left hand, right hand), one rung up each, for six rungs: each move is a
three-point stance (the moving limb free) and then the four-point stance it lands in. Every
stance is solved with collision avoidance on; times are medians over the repeats of the first
candidate, and a stance counts as solved when the best of four ranked candidates is accepted.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from ik import StanceSolution, StanceSolver
from scenes import OnRung, Scene, Stance

#: Timing repeats per stance are capped: one solve takes 0.1-1 s, not microseconds.
MAX_REPEATS = 3
CANDIDATES = 4
ORDER = ("left_foot", "right_foot", "left_hand", "right_hand")


def climb_stances(rungs: int = 6, *, feet: int = 1, hands: int = 5) -> list[Stance]:
    """The stances of a climb of ``rungs`` rungs from feet on ``feet`` and hands on
    ``hands``: for each limb move, the three-point stance without it, then the stance with
    it one rung higher."""
    holds = {"left_foot": feet, "right_foot": feet, "left_hand": hands, "right_hand": hands}
    stances = [Stance(**{limb: OnRung(index) for limb, index in holds.items()})]
    for _ in range(rungs):
        for limb in ORDER:
            swing = {name: OnRung(index) for name, index in holds.items() if name != limb}
            stances.append(Stance(**swing))
            holds[limb] += 1
            stances.append(Stance(**{name: OnRung(index) for name, index in holds.items()}))
    return stances


def _progress() -> Progress:
    """A progress bar on stderr (the table goes to stdout), gone when done."""
    return Progress(
        TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(), console=Console(stderr=True), transient=True,
    )


@dataclass(frozen=True)
class _Row:
    """One stance's measurements: the first candidate's median solve time [s], the first
    candidate and the best of :data:`CANDIDATES`."""

    stance: Stance
    median: float
    first: StanceSolution
    best: StanceSolution

    def cells(self) -> list[str]:
        ratio = self.best.strength_ratio
        return [
            str(self.stance).replace("left_", "L").replace("right_", "R"),
            str(len(self.stance.items())),
            "yes" if self.first.success else "no",
            f"{self.median * 1e3:.0f}",
            str(self.first.iterations),
            "yes" if self.best.success else "no",
            f"{ratio:.3f}" if ratio < float("inf") else "inf",
            f"{self.best.clearance * 1e3:.1f}",
            escape(self.best.reason[:60] or "accepted"),
        ]


def _solve(solver: StanceSolver, stance: Stance, repeats: int) -> _Row:
    times = []
    first = None
    for _ in range(repeats):
        start = time.perf_counter()
        first = solver.solve(stance)
        times.append(time.perf_counter() - start)
    best = solver.candidates(stance, CANDIDATES)[0]
    return _Row(stance, statistics.median(times), first, best)


def run(*, repeats: int) -> None:
    repeats = max(1, min(repeats, MAX_REPEATS))
    scene = Scene.load("ladder_caged")
    solver = StanceSolver(scene)
    stances = climb_stances()
    table = Table(title=f"ik: {len(stances)} stances of a 6-rung climb on {scene.name} "
                        f"(median of {repeats} solves; best of {CANDIDATES} candidates)")
    for column in ("stance", "points", "first ok", "median [ms]", "steps", "best ok",
                   "strength ratio", "clearance [mm]", "reason"):
        table.add_column(escape(column),
                         justify="left" if column in ("stance", "reason") else "right")
    first_times, first_ok, best_ok = [], 0, 0
    with _progress() as progress:
        task = progress.add_task("ik: stances", total=len(stances))
        for stance in stances:
            row = _solve(solver, stance, repeats)
            first_times.append(row.median)
            first_ok += row.first.success
            best_ok += row.best.success
            table.add_row(*row.cells())
            progress.advance(task)
    console = Console(width=160)
    console.print(table)
    n = len(stances)
    console.print(
        f"first candidate: {first_ok}/{n} accepted ({100 * first_ok / n:.0f} %), median solve "
        f"{statistics.median(first_times) * 1e3:.0f} ms (max {max(first_times) * 1e3:.0f} ms); "
        f"best of {CANDIDATES}: {best_ok}/{n} accepted ({100 * best_ok / n:.0f} %). "
        "Target: median <= 200 ms with collision avoidance."
    )
