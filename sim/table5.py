"""The paper's size argument (section V, Eq 8, Table V), computed, checked and timed.

Eq 8 counts the points of a complete Minkowski-sum CWS over point contacts; Table V compares
sums over every rigid link with sums over end-effector hulls for DRC Hubo. Here both are
computed next to the correct bound ``(r + 1)^n - 1`` (Eq 8 undercounts: rung's own four-contact
ladder sum has more hull vertices than Eq 8's 191), Table V's first rows are checked by
building actual Minkowski sums, and every estimator is timed on one ladder stance, including
the explicit Minkowski sum the counts warn about.
"""

from __future__ import annotations

import time

import numpy as np

from sim.report import Progress, Report, markdown_table, no_progress
from stability import (
    ContactSet,
    cumulative_minkowski_counts,
    evaluate,
    minkowski_hull,
    minkowski_point_bound,
    minkowski_vertex_count,
)
from stability.examples import ladder_stance

#: The paper's Table V bodies: generators per body (feet 4 contacts x 4 edges, palms 2 x 4,
#: then twelve frictionless phalanges with one generator each).
TABLE_V_BODIES = [("leftFoot", 16), ("rightFoot", 16), ("leftPalm", 8), ("rightPalm", 8)] + [
    (f"Body_{side}F{finger}{phalanx}", 1)
    for side in "LR"
    for finger in (1, 2, 3)
    for phalanx in (2, 3)
]
TABLE_V_PAPER = [
    16,
    288,
    2600,
    23408,
    46817,
    93635,
    187271,
    374543,
    749087,
    1498175,
    2996351,
    5992703,
    11985407,
    23970815,
    47941631,
    95883263,
]


def enumerated_sum_points(generators: list[int], seed: int = 0) -> int:
    """Distinct non-zero points of ``sum_i {0, g_i1 .. g_ik}`` for random generic generators
    in 6D: the count Table V's column gives, obtained by building the sum."""
    rng = np.random.default_rng(seed)
    points = np.zeros((1, 6))
    for count in generators:
        own = np.vstack([np.zeros((1, 6)), rng.normal(size=(count, 6))])
        points = (points[:, None, :] + own[None, :, :]).reshape(-1, 6)
    distinct = np.unique(np.round(points, 9), axis=0)
    return len(distinct) - 1


def _time(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def run_table5(*, quick: bool = False, progress: Progress = no_progress) -> Report:
    """Compute, check and time; ``quick`` times fewer repeats."""
    eq8 = []
    for n in range(1, 7):
        eq8.append(
            {
                "contacts": n,
                "edges_4": minkowski_vertex_count(n, 4),
                "edges_4_bound": minkowski_point_bound(n, 4),
                "mu_0": minkowski_vertex_count(n, 1),
                "mu_0_bound": minkowski_point_bound(n, 1),
            }
        )
    progress(1, 3, "table5: Eq 8")
    counts = [k for _, k in TABLE_V_BODIES]
    links = cumulative_minkowski_counts(counts)
    effectors = cumulative_minkowski_counts(counts[:4])
    enumerated = [enumerated_sum_points(counts[: j + 1]) for j in range(3)]
    progress(2, 3, "table5: Table V")

    contacts = ladder_stance(1, mass=48.0, hand_limit=120.0)
    com = [-0.2, 0.0, 0.8]
    repeats = 3 if quick else 20
    timings = {}
    for method in ("lp", "cone", "hull", "minkowski"):
        count = 1 if method == "minkowski" else repeats
        verdict = evaluate(contacts, com, 48.0, method=method)
        timings[method] = {
            "seconds": _time(lambda m=method: evaluate(contacts, com, 48.0, method=m), count),
            "stable": verdict.stable,
            "strength_ratio": verdict.strength_ratio,
        }
    vertices = len(minkowski_hull(ContactSet.build(contacts)).vertices())
    progress(3, 3, "table5: timings")
    data = {
        "eq8": eq8,
        "table_v": {
            "bodies": [name for name, _ in TABLE_V_BODIES],
            "generators": counts,
            "sum_over_links": links,
            "sum_over_effectors": effectors,
            "paper": TABLE_V_PAPER,
            "enumerated_first_rows": enumerated,
        },
        "stance": {
            "contacts": len(contacts),
            "edges": 4,
            "minkowski_hull_vertices": vertices,
            "eq8_prediction": minkowski_vertex_count(len(contacts), 4),
            "correct_bound": minkowski_point_bound(len(contacts), 4),
        },
        "timings": timings,
    }
    return Report("table5", _markdown(data), data, {})


def _markdown(data: dict) -> str:
    eq8_rows = [
        [
            r["contacts"],
            r["edges_4"],
            r["edges_4_bound"],
            r["mu_0"],
            r["mu_0_bound"],
        ]
        for r in data["eq8"]
    ]
    table_v = data["table_v"]
    v_rows = []
    for j, name in enumerate(table_v["bodies"]):
        effector = table_v["sum_over_effectors"][j] if j < 4 else "-"
        enumerated = (
            table_v["enumerated_first_rows"][j]
            if j < len(table_v["enumerated_first_rows"])
            else "-"
        )
        v_rows.append(
            [
                name,
                table_v["generators"][j],
                table_v["sum_over_links"][j],
                effector,
                table_v["paper"][j],
                enumerated,
            ]
        )
    t_rows = [
        [
            m,
            f"{t['seconds'] * 1e3:.3f}",
            "yes" if t["stable"] else "no",
            f"{t['strength_ratio']:.4f}",
        ]
        for m, t in data["timings"].items()
    ]
    stance = data["stance"]
    return "\n".join(
        [
            "# Minkowski sum sizes (paper section V, Eq 8, Table V)",
            "",
            "## Eq 8: points of a complete Minkowski-sum CWS",
            "",
            markdown_table(
                [
                    "contacts",
                    "4 edges, Eq 8 (the paper's formula)",
                    "4 edges, correct bound (r+1)^n - 1",
                    "mu = 0, Eq 8",
                    "mu = 0, bound 2^n - 1",
                ],
                eq8_rows,
            ),
            "",
            "The paper: 191 points for 4 contacts with 4 edges, 15 with mu = 0. Eq 8 counts "
            "multisets of edges, but a contact adds at most one of its edges to a point of the "
            "sum of {0, edges}, which has up to (r+1)^n - 1 points; with mu = 0 the two agree.",
            "",
            "## Table V: sums over links vs over end-effectors",
            "",
            markdown_table(
                [
                    "body",
                    "generators",
                    "sum over links",
                    "sum over end-effectors",
                    "paper",
                    "enumerated sum",
                ],
                v_rows,
            ),
            "",
            "'enumerated sum' builds the Minkowski sum of random generic generators and counts its "
            "distinct non-zero points.",
            "",
            "## Every estimator on one ladder stance",
            "",
            f"Four contacts (one per limb) with 4-edge pyramids: the explicit Minkowski sum's "
            f"hull has {stance['minkowski_hull_vertices']} vertices, against Eq 8's "
            f"{stance['eq8_prediction']} points and the correct bound of "
            f"{stance['correct_bound']}.",
            "",
            markdown_table(["method", "median time [ms]", "stable", "strength ratio"], t_rows),
            "",
        ]
    )
