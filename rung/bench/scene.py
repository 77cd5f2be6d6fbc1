"""``rung bench scene``: median time of collision checks and contact extraction on the presets.

Poses: the robot standing on the ground, standing on rung 3 of the caged ladder (both
collision-free with their stance's whitelist, so the check cannot stop early), and seeded
random configurations inside the cage (mostly colliding). The full check is robot-vs-world
(65 objects) plus robot-vs-self through pinocchio's broadphase; the target is <= 0.3 ms.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from scenes import OnGround, OnRung, Scene, Stance

TARGET = 0.3e-3  # [s] full collision check


def _median_time(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _on_rung(scene: Scene, index: int) -> np.ndarray:
    rung = scene.rung(index)
    q = scene.standing_configuration()
    sole = scene.frame_pose(q, "left_sole")
    q[0] += rung.centre[0] - 0.10 - sole[0, 3]
    q[2] += rung.centre[2] + rung.radius - sole[2, 3]
    return q


def _format(seconds: float) -> str:
    return f"{seconds * 1e6:.1f} us" if seconds < 1e-3 else f"{seconds * 1e3:.2f} ms"


#: Queries measured (the progress bar's total).
QUERIES = 9


def run(*, repeats: int) -> None:
    console = Console()
    progress = Progress(
        TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(), console=Console(stderr=True), transient=True,
    )
    with progress:
        task = progress.add_task("scene: loading two scenes", total=QUERIES)
        rows, load_time = _measure(repeats, progress, task)
    table = Table(title=f"rung bench scene (median of {repeats} calls)")
    table.add_column("query")
    table.add_column("median", justify="right")
    table.add_column("detail")
    for label, seconds, detail in rows:
        table.add_row(escape(label), _format(seconds), escape(detail))
    console.print(table)
    worst = max(seconds for label, seconds, _ in rows if label.startswith("full check"))
    verdict = "meets" if worst <= TARGET else "misses"
    console.print(
        f"slowest full check {_format(worst)}: {verdict} the {_format(TARGET)} target; "
        f"loading two scenes took {load_time:.2f} s"
    )


def _measure(repeats: int, progress: Progress, task) -> tuple[list, float]:
    """(label, median time [s], detail) of every query, and the scenes' load time [s]."""
    start = time.perf_counter()
    scene = Scene.load("ladder_caged")
    flat = Scene.load("flat_ground")
    load_time = time.perf_counter() - start
    feet_ground = Stance(left_foot=OnGround(), right_foot=OnGround())
    feet_rung = Stance(left_foot=OnRung(3), right_foot=OnRung(3))
    standing = scene.standing_configuration()
    on_rung = _on_rung(scene, 3)
    rng = np.random.default_rng(0)
    random_qs = [
        scene.robot.random_configuration(rng, base_position=(rng.uniform(-0.2, 0.3), 0.0,
                                                             rng.uniform(2.6, 3.4)))
        for _ in range(max(repeats, 1))
    ]
    random_iter = iter(random_qs * 4)
    free_fraction = np.mean([scene.is_collision_free(q) for q in random_qs])

    rows = []

    def add(label, function, detail=""):
        progress.update(task, description=f"scene: {label}")
        function()  # warm the whitelist and margin caches
        rows.append((label, _median_time(function, repeats), detail))
        progress.advance(task)

    checker = scene.collision
    pairs = f"{len(checker.world_pairs)} world + {len(checker.self_pairs)} self pairs"
    add("full check, standing on ground (free)",
        lambda: scene.is_collision_free(standing, stance=feet_ground), pairs)
    add("full check, feet on rung 3 (free)",
        lambda: scene.is_collision_free(on_rung, stance=feet_rung), pairs)
    add("full check, feet on rung 3, margin 1 cm",
        lambda: scene.is_collision_free(on_rung, stance=feet_rung, margin=0.01), pairs)
    four_point = Stance(OnRung(7), OnRung(7), OnRung(3), OnRung(3))
    switch = iter([feet_rung, four_point] * (repeats + 1))
    add("full check, stance switched every call",
        lambda: scene.is_collision_free(on_rung, stance=next(switch)),
        "one prepared whitelist per stance")
    add("full check, random poses in the cage",
        lambda: scene.is_collision_free(next(random_iter)),
        f"{free_fraction:.0%} collision-free")
    add("collision report, random poses in the cage",
        lambda: scene.collisions(next(random_iter)), "bounding boxes, then coal on overlaps")
    q_flat = flat.standing_configuration()
    add("contacts, two feet on flat ground", lambda: flat.contacts(q_flat, feet_ground),
        f"{len(flat.contacts(q_flat, feet_ground))} contacts")
    add("contacts, two feet on rung 3", lambda: scene.contacts(on_rung, feet_rung),
        f"{len(scene.contacts(on_rung, feet_rung))} contacts")
    add("effector limits", lambda: scene.effector_limits(feet_rung), "")

    return rows, load_time
