"""``rung bench stability``: median time per query of every estimator on ladder stances.

Stances come from :func:`stability.examples.ladder_stance` with 1, 2 and 5 contacts per limb
(4, 8 and 20 contacts). Queries are seeded random CoMs in front of the ladder. The same run
times ``scipy.optimize.linprog`` (HiGHS) on the identical LP as the baseline, the batch call
for one stance and many loads, the prepared solve along a smooth CoM path (successive loads,
as a planner's, where each solve starts from the last one's working set), and the CoM
region's build time and batch ``contains`` throughput; it ends with the targets and whether
this run met them. Prepared solves of scattered loads are timed with and without the
problem's warm starts (its library of earlier working sets), with daqp's iterations per solve,
a measure of the work that does not depend on the machine's speed; each round is a new problem
and new CoMs. Each time is the median over the queries, measured in
:data:`ROUNDS` rounds, the lowest round reported (as ``timeit`` does: the machine's other
load only ever adds time), the baseline included. Progress goes to stderr.
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from rung.bench.machine import describe
from stability import (
    STANDARD_GRAVITY,
    Contact,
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
#: The slow methods get fewer queries and one round; their times are seconds, not
#: microseconds.
SLOW_QUERIES = {"hull": 20, "minkowski": 3}
#: Rounds of every measurement; the lowest round's median is reported.
ROUNDS = 3
#: Issue 8's targets [s]: (what, contacts, column, limit); the 4-contact prepared one is
#: the target before issue 8.
TARGETS = (
    ("one-shot evaluate(method='lp')", 4, "one_shot", 60e-6),
    ("one-shot evaluate(method='lp')", 20, "one_shot", 200e-6),
    ("one-shot, new contacts every call", 4, "one_shot_new", 60e-6),
    ("one-shot, new contacts every call", 20, "one_shot_new", 200e-6),
    ("prepared ForceLimitedProblem.solve", 4, "prepared", 20e-6),
    ("prepared ForceLimitedProblem.solve", 20, "prepared", 60e-6),
    ("CoM region build", 20, "region_build", 30e-3),
)
#: Throughput target of ``CoMRegion.contains`` [CoMs/s].
CONTAINS_TARGET = 1e6


def _coms(count: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [
            rng.uniform(-0.45, 0.0, count),
            rng.uniform(-0.1, 0.1, count),
            rng.uniform(0.5, 1.0, count),
        ]
    )


def _path(count: int) -> np.ndarray:
    """CoMs along a smooth path through the same box as :func:`_coms` [m]: successive loads."""
    t = np.linspace(0.0, 1.0, count)
    return np.column_stack([-0.45 * t, 0.1 * np.sin(6.0 * t), 0.5 + 0.5 * t])


def _median_time(function, inputs, rounds: int = ROUNDS) -> float:
    """The lowest of ``rounds`` medians of ``function`` over ``inputs`` [s]."""
    medians = []
    for _ in range(rounds):
        times = []
        for item in inputs:
            start = time.perf_counter()
            function(item)
            times.append(time.perf_counter() - start)
        medians.append(statistics.median(times))
    return min(medians)


def _prepared_time(contact_set: ContactSet, repeats: int, warm_starts: int | None = None):
    """Prepared solves of scattered loads: ``(time [s], daqp iterations per solve, working
    sets kept)``, the lowest of :data:`ROUNDS` medians and the mean over all rounds. Each
    round is a new problem and new seeded CoMs, so a round's warm starts come only from its
    own earlier loads, never from the same load seen in an earlier round."""
    medians, iterations = [], 0
    for round_ in range(ROUNDS):
        problem = ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY,
                                      warm_starts=warm_starts)
        wrenches = [-disturbance_wrench(c, MASS, reference=contact_set.reference)
                    for c in _coms(repeats, seed=100 + round_)]
        medians.append(_median_time(problem.solve, wrenches, rounds=1))
        iterations += problem.iterations
    return min(medians), iterations / (ROUNDS * repeats), problem.warm_starts


def _reference_time() -> float:
    """Wall time of a fixed pure-Python loop [s]: the machine's speed at the moment, to read
    the table's times against (a shared host's speed changes by up to 2x)."""
    start = time.perf_counter()
    total = 0.0
    for k in range(1_000_000):
        total += k * 0.5
    return time.perf_counter() - start


def _moved(contacts: list[Contact], dy: float) -> list[Contact]:
    """``contacts`` moved by ``dy`` [m] along the rungs (world y)."""
    return [Contact(c.position + np.array([0.0, dy, 0.0]), c.normal, c.mu, c.max_force,
                    c.effector) for c in contacts]


def _format(seconds: float | None) -> str:
    if seconds is None:
        return "refused"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.1f} us"
    if seconds < 1.0:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.2f} s"


def run(*, repeats: int) -> None:
    console = Console(width=140)
    progress = Console(stderr=True)
    table = Table(title=f"stability: median time per query ({repeats} seeded CoMs, {MASS:g} kg)")
    columns = [
        "contacts",
        "lp (evaluate)",
        "lp (evaluate, new contacts)",
        "lp (prepared)",
        "lp (prepared, path)",
        "lp (batch, mean per load)",
        "linprog baseline",
        "speed-up (prepared)",
        "HiGHS answers",
        "cone",
        "hull",
        "minkowski",
    ]
    for column in columns:
        table.add_column(escape(column), justify="right")
    region_table = Table(title="CoM region (Bretl-Lall iterative projection, tolerance 1 mm)")
    for column in ("contacts", "LPs", "vertices", "build", "contains [CoMs/s]"):
        region_table.add_column(escape(column), justify="right")

    warm_table = Table(title="prepared solves of scattered loads: warm starts from earlier "
                             "working sets")
    for column in ("contacts", "working sets kept", "time", "daqp iterations",
                   "time without", "daqp iterations without"):
        warm_table.add_column(column, justify="right")
    measured: dict[tuple[int, str], float] = {}
    rates = {}
    load_before = os.getloadavg()[0]
    speed_before = _reference_time()
    for per_limb in CONTACTS_PER_LIMB:
        contacts = ladder_stance(per_limb, mass=MASS, hand_limit=HAND_LIMIT)
        n = len(contacts)
        progress.log(f"{n} contacts: lp, prepared, batch and linprog")
        coms = _coms(repeats)
        contact_set = ContactSet.build(contacts)
        problem = ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY)
        wrenches = np.array(
            [-disturbance_wrench(c, MASS, reference=contact_set.reference) for c in coms]
        )
        one_shot = _median_time(lambda c, s=contacts: evaluate(s, c, MASS), coms)
        # Each query's contacts moved along the rungs by its own few micrometres: no set-up
        # can be reused (built before the timing).
        moved = [(_moved(contacts, 1e-6 * (k + 1)), c) for k, c in enumerate(coms)]
        one_shot_new = _median_time(lambda pair: evaluate(pair[0], pair[1], MASS), moved)
        prepared, iterations, kept = _prepared_time(contact_set, repeats)
        cold, cold_iterations, _ = _prepared_time(contact_set, repeats, warm_starts=0)
        warm_table.add_row(str(n), str(kept),
                           _format(prepared), f"{iterations:.1f}", _format(cold),
                           f"{cold_iterations:.1f}")
        path_wrenches = np.array(
            [-disturbance_wrench(c, MASS, reference=contact_set.reference)
             for c in _path(repeats)]
        )
        # One pass, in order: each solve starts from the last one's working set.
        along = _median_time(
            ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY).solve,
            path_wrenches, rounds=1,
        )
        batch_start = time.perf_counter()
        answers = ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY).solve_many(
            wrenches
        )
        batch = (time.perf_counter() - batch_start) / len(wrenches)
        exact_share = sum(a.exact for a in answers) / len(answers)
        baseline = _median_time(problem.solve_exact, wrenches[: max(repeats // 4, 1)])
        progress.log(f"{n} contacts: cone, hull, minkowski")
        cone = _median_time(lambda c, s=contacts: evaluate(s, c, MASS, method="cone"), coms)
        slow = {}
        for method, count in SLOW_QUERIES.items():
            try:
                slow[method] = _median_time(
                    lambda c, s=contacts, m=method: evaluate(s, c, MASS, method=m), coms[:count],
                    rounds=1,
                )
            except TooManyVerticesError:
                slow[method] = None
        table.add_row(
            str(n),
            _format(one_shot),
            _format(one_shot_new),
            _format(prepared),
            _format(along),
            _format(batch),
            _format(baseline),
            f"{baseline / prepared:.0f}x",
            f"{100 * exact_share:.1f} %",
            _format(cone),
            _format(slow["hull"]),
            _format(slow["minkowski"]),
        )
        progress.log(f"{n} contacts: CoM region")
        region = com_region(contacts, MASS)
        batch_coms = _coms(1_000_000, seed=1)
        start = time.perf_counter()
        region.contains(batch_coms)
        rate = len(batch_coms) / (time.perf_counter() - start)
        region_table.add_row(
            str(n),
            str(region.lp_count),
            "empty" if region.empty else str(len(region.polygon.vertices)),
            _format(region.build_time),
            f"{rate:.2e}",
        )
        measured.update({(n, "one_shot"): one_shot, (n, "one_shot_new"): one_shot_new,
                         (n, "prepared"): prepared,
                         (n, "region_build"): region.build_time})
        rates[n] = rate

    targets = Table(title="targets (issue 8), this run")
    for column in ("target", "contacts", "limit", "measured", "met"):
        targets.add_column(column, justify="right")
    for what, n, key, limit in TARGETS:
        value = measured[(n, key)]
        targets.add_row(escape(what), str(n), "<= " + _format(limit), _format(value),
                        "yes" if value <= limit else "NO")
    for n, rate in rates.items():
        targets.add_row("CoMRegion.contains", str(n), f">= {CONTAINS_TARGET:.0e}/s",
                        f"{rate:.2e}/s", "yes" if rate >= CONTAINS_TARGET else "NO")
    console.print(table)
    console.print(warm_table)
    console.print(region_table)
    console.print(targets)
    console.print(
        "'evaluate' calls the one-shot API with the stance's contacts and a new CoM each time "
        "(its set-up is reused from the last call, as for a planner's states of one stance); "
        "'new contacts' moves every query's contacts by a few micrometres, so nothing is "
        "reused; 'prepared' reuses one ForceLimitedProblem per stance, as a planner does, over "
        "the random CoMs (each round a new problem and new CoMs; 'without': warm_starts=0, "
        "daqp's own start from the last solve only); 'prepared, path' solves loads along a "
        "smooth CoM path in order, each solve starting from the last one's working set; "
        "'batch' is ForceLimitedProblem.solve_many over all the CoMs, set-up included, divided "
        "by their number; 'HiGHS answers' is the share of lp answers decided by the exact LP "
        "(ratios near 1, or bounds the check did not accept). Each time is the lowest of "
        f"{ROUNDS} rounds' medians (the path: one round). Load average of the machine "
        f"(1 min): {load_before:.1f} at the start, {os.getloadavg()[0]:.1f} at the end, on "
        f"{os.cpu_count()} cores; timings vary by up to 2x with load. Machine speed: a fixed "
        f"Python loop took {speed_before * 1e3:.0f} ms at the start and "
        f"{_reference_time() * 1e3:.0f} ms at the end (lower is faster). Processor: "
        f"{describe()}."
    )
