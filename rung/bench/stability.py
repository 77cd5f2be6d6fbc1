"""``rung bench stability``: median time per query of every estimator on ladder stances.

Stances come from :func:`stability.examples.ladder_stance` with 1, 2 and 5 contacts per limb
(4, 8 and 20 contacts). Queries are seeded random CoMs in front of the ladder. The same run
times ``scipy.optimize.linprog`` (HiGHS) on the identical LP as the baseline, and the CoM
region's build time and batch ``contains`` throughput.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from stability import (
    ContactSet,
    ForceLimitedProblem,
    TooManyVerticesError,
    com_region,
    disturbance_wrench,
    evaluate,
)
from stability.examples import ladder_stance

MASS = 48.0  # [kg]
HAND_LIMIT = 120.0  # [N] per hand contact
CONTACTS_PER_LIMB = (1, 2, 5)
#: The slow methods get fewer queries; their times are seconds, not microseconds.
SLOW_QUERIES = {"hull": 20, "minkowski": 3}


def _coms(count: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [
            rng.uniform(-0.45, 0.0, count),
            rng.uniform(-0.1, 0.1, count),
            rng.uniform(0.5, 1.0, count),
        ]
    )


def _median_time(function, inputs) -> float:
    times = []
    for item in inputs:
        start = time.perf_counter()
        function(item)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _format(seconds: float | None) -> str:
    if seconds is None:
        return "refused"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.1f} us"
    if seconds < 1.0:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.2f} s"


def run(*, repeats: int) -> None:
    console = Console(width=132)
    table = Table(title=f"stability: median time per query ({repeats} seeded CoMs, {MASS:g} kg)")
    columns = [
        "contacts",
        "lp (evaluate)",
        "lp (prepared)",
        "linprog baseline",
        "speed-up",
        "cone",
        "hull",
        "minkowski",
    ]
    for column in columns:
        table.add_column(column, justify="right")
    region_table = Table(title="CoM region (Bretl-Lall iterative projection, tolerance 1 mm)")
    for column in ("contacts", "LPs", "vertices", "build", "contains [CoMs/s]"):
        region_table.add_column(column, justify="right")

    for per_limb in CONTACTS_PER_LIMB:
        contacts = ladder_stance(per_limb, mass=MASS, hand_limit=HAND_LIMIT)
        coms = _coms(repeats)
        contact_set = ContactSet.build(contacts)
        problem = ForceLimitedProblem(contact_set)
        wrenches = [-disturbance_wrench(c, MASS, reference=contact_set.reference) for c in coms]
        one_shot = _median_time(lambda c, s=contacts: evaluate(s, c, MASS), coms)
        prepared = _median_time(problem.solve, wrenches)
        baseline = _median_time(problem.solve_exact, wrenches[: max(repeats // 4, 1)])
        cone = _median_time(lambda c, s=contacts: evaluate(s, c, MASS, method="cone"), coms)
        slow = {}
        for method, count in SLOW_QUERIES.items():
            try:
                slow[method] = _median_time(
                    lambda c, s=contacts, m=method: evaluate(s, c, MASS, method=m), coms[:count]
                )
            except TooManyVerticesError:
                slow[method] = None
        table.add_row(
            str(len(contacts)),
            _format(one_shot),
            _format(prepared),
            _format(baseline),
            f"{baseline / prepared:.0f}x",
            _format(cone),
            _format(slow["hull"]),
            _format(slow["minkowski"]),
        )
        region = com_region(contacts, MASS)
        batch = _coms(1_000_000, seed=1)
        start = time.perf_counter()
        region.contains(batch)
        rate = len(batch) / (time.perf_counter() - start)
        region_table.add_row(
            str(len(contacts)),
            str(region.lp_count),
            "empty" if region.empty else str(len(region.polygon.vertices)),
            _format(region.build_time),
            f"{rate:.2e}",
        )
    console.print(table)
    console.print(region_table)
    console.print(
        "targets on this machine: lp <= 20 us at 4 contacts and <= 60 us at 20 contacts, "
        ">= 50x faster than linprog; CoM region build <= 30 ms, contains >= 1e6 CoMs/s. "
        "'prepared' reuses one ForceLimitedProblem per stance, as a planner does."
    )
