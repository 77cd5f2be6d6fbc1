"""``rung bench plan``: planning time per move (foot and hand), per climb, and success rate.

Climbs from the default start (feet on the ground) to feet on rung 4 and to feet on rung 7
(torso inside the cage) on seeded variants of the default caged ladder: rung spacing
0.25-0.36 m, rung diameter 25-45 mm, cage clearance 0.69-0.76 m, cage start 2.0-2.4 m (drawn
uniformly from one numpy generator seeded with :data:`SEED`). Each climb is planned in a fresh
process (OMPL seeds its generator once per process), its plan re-validated with
``planner.validate_plan`` and its largest torque need computed (``planner.torque``, every fifth
waypoint of each segment and its last); the planner's own torque checks are counted and timed.
Also measured on the default ladder: the hold constraint's
projection and the validity checker, CPU time per call (the machine is shared, so CPU time
is steadier than wall time).

Run ``rung bench plan`` (``--repeats N`` caps the variants at N, default all 20) or
``python -m rung.bench.plan --variants N --quick`` (``--quick``: rung 4 only).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

#: Variants of the default ladder, and the generator seed that draws them.
VARIANTS = 20
SEED = 2026
#: Goals: feet on these rungs.
GOALS = (4, 7)
#: Wall-time budget of one climb [s].
CLIMB_TIMEOUT = 900.0
#: Per-motion time limit [s] (``rung plan``'s default).
TIME_LIMIT = 10.0
#: Rounds of the per-call timings; the lowest is reported (as ``timeit`` does: the machine's
#: other load only ever adds time), with the median of the rounds beside it.
ROUNDS = 15


def variants(count: int = VARIANTS, seed: int = SEED) -> list[list[str]]:
    """``--set`` overrides of each variant."""
    rng = np.random.default_rng(seed)
    result = []
    for _ in range(count):
        result.append([
            f"ladder.rung_spacing={rng.uniform(0.25, 0.36):.3f}",
            f"ladder.rung_diameter={rng.uniform(0.025, 0.045):.4f}",
            f"cage.clearance={rng.uniform(0.69, 0.76):.3f}",
            f"cage.start_height={rng.uniform(2.0, 2.4):.2f}",
        ])
    return result


def _climb(overrides: list[str], goal: int, seed: int, out: str) -> dict:
    """Plan one climb in a fresh process; its summary as plain data."""
    code = (
        "import json, sys, time\n"
        "from planner import ClimbOptions, ClimbPlanner, MotionOptions, MoveOptions, "
        "build_plan, save_plan, seed_ompl, segment_torque_needs, validate_plan\n"
        "from scenes import Scene\n"
        "overrides, goal, seed, out, limit, budget = json.loads(sys.argv[1])\n"
        "seed_ompl(seed)\n"
        "scene = Scene.load('ladder_caged', overrides)\n"
        "options = ClimbOptions(max_evaluations=budget, move=MoveOptions(motion="
        "MotionOptions(time_limit=limit)))\n"
        "moves = []\n"
        "def progress(event, data):\n"
        "    if event == 'move':\n"
        "        moves.append({'limb': data.limb, 'success': data.success, "
        "'time': data.planning_time})\n"
        "began = time.perf_counter()\n"
        "planner = ClimbPlanner(scene, options, progress=progress)\n"
        "climb = planner.plan(goal)\n"
        "elapsed = time.perf_counter() - began\n"
        "stats = planner.moves.torque_stats\n"
        "plan = build_plan(scene, climb, scene_name='ladder_caged', overrides=overrides)\n"
        "save_plan(plan, out)\n"
        "report = validate_plan(plan, scene)\n"
        "torque = max((n.share for n in segment_torque_needs(plan, scene)), default=0.0)\n"
        "print(json.dumps({'success': climb.success, 'time': elapsed, 'moves': moves, "
        "'torque_checks': stats.checks, 'torque_exceeded': stats.exceeded, "
        "'torque_time': stats.seconds, 'torque_need': torque, "
        "'failure': climb.failure_text(), 'valid': report.valid, "
        "'waypoints': report.waypoints, 'violations': len(report.violations)}))\n"
    )
    from planner import ClimbOptions

    # the search's budget is the planner's default, as ``rung plan`` runs it
    argument = json.dumps([overrides, goal, seed, out, TIME_LIMIT,
                           ClimbOptions().max_evaluations])
    try:
        done = subprocess.run([sys.executable, "-c", code, argument], capture_output=True,
                              text=True, timeout=CLIMB_TIMEOUT, check=False)
    except subprocess.TimeoutExpired:
        return {"success": False, "time": CLIMB_TIMEOUT, "moves": [], "valid": False,
                "failure": f"timed out after {CLIMB_TIMEOUT:g} s", "waypoints": 0,
                "violations": 0}
    lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
    if done.returncode != 0 or not lines:
        tail = (done.stderr or done.stdout).strip().splitlines()[-1:] or ["no output"]
        return {"success": False, "time": 0.0, "moves": [], "valid": False,
                "failure": f"crashed: {tail[0]}", "waypoints": 0, "violations": 0}
    return json.loads(lines[-1])


def _plain_projection(kinematics, x: np.ndarray) -> bool:
    """The baseline projection: plain Gauss-Newton as OMPL's default ``Constraint.project``
    runs it (a residual and Jacobian pass every iteration, numpy's least-squares step), with
    the joints clamped to their limits after each step; moves ``x`` in place."""
    from planner.constraint import PROJECTION_ITERATIONS, PROJECTION_TOLERANCE

    for _ in range(PROJECTION_ITERATIONS):
        residual, jacobian = kinematics.evaluate(x)
        if np.max(np.abs(residual)) <= PROJECTION_TOLERANCE:
            return True
        x -= np.linalg.lstsq(jacobian, residual, rcond=None)[0]
        np.clip(x, kinematics.lower, kinematics.upper, out=x)
    return bool(np.max(np.abs(kinematics.residual(x))) <= PROJECTION_TOLERANCE)


def _per_call(cases: dict, rounds: int = ROUNDS) -> dict:
    """CPU time per call of each case ``name: (function, inputs)``, its function called on
    copies of its inputs, the cases interleaved round by round (so each sees the same
    machine): ``{name: (lowest, median)}`` of the rounds' means [us]."""
    means = {name: [] for name in cases}
    for _ in range(rounds):
        for name, (function, inputs) in cases.items():
            copies = [x.copy() for x in inputs]
            began = time.process_time()
            for x in copies:
                function(x)
            means[name].append(1e6 * (time.process_time() - began) / len(inputs))
    return {name: (min(values), statistics.median(values)) for name, values in means.items()}


def micro(repeats: int = 300, rounds: int = ROUNDS) -> dict:
    """CPU time per call [us] of the projection (and of the baseline projection) and of the
    validity check, on the default ladder's four-point pose with the left foot free (a foot
    swing's support): each the lowest and the median of ``rounds`` rounds over ``repeats``
    states."""
    from ik import StanceSolver
    from planner.constraint import HoldKinematics
    from planner.layout import StateLayout
    from planner.validity import ValidityChecker
    from scenes import Scene

    scene = Scene.load("ladder_caged")
    stance = scene.parse_stance("left_hand=6,right_hand=6,left_foot=2,right_foot=2")
    q = StanceSolver(scene).solve(stance).q
    support = stance.with_hold("left_foot", None)
    layout = StateLayout(scene, q)
    kinematics = HoldKinematics(scene, layout, [limb for limb, _ in support.items()], q)
    rng = np.random.default_rng(0)
    x0 = layout.from_configuration(q)
    # projections start near the manifold, as OMPL's do (a delta-sized step off it)
    starts = [x0 + rng.normal(scale=0.01, size=len(x0)) for _ in range(repeats)]
    projected, converged = [], 0
    for x in starts:
        x = x.copy()
        converged += kinematics.project(x)
        projected.append(layout.to_configuration(x))
    result = {"load_before": os.getloadavg()[0], "projection_converged": converged / repeats}
    cases = {"projection": (kinematics.project, starts),
             "plain_projection": (lambda x: _plain_projection(kinematics, x), starts)}
    for method in ("region", "lp"):
        checker = ValidityChecker(scene, support, reference=q, method=method)
        cases[f"validity_{method}"] = (checker.is_valid, projected)
    for name, (lowest, median) in _per_call(cases, rounds).items():
        result[f"{name}_us"], result[f"{name}_median_us"] = lowest, median
    began = time.process_time()
    ValidityChecker(scene, support, reference=q)
    result["checker_build_ms"] = 1e3 * (time.process_time() - began)
    result["load_after"] = os.getloadavg()[0]
    return result


def _torque_share(rows) -> str:
    """The planner's torque checks in ``rows``: their count per climb, how many found a posture
    over the limit, and their share of the planning time."""
    spent = sum(r.get("time", 0.0) for r in rows)
    checks = sum(r.get("torque_checks", 0) for r in rows)
    exceeded = sum(r.get("torque_exceeded", 0) for r in rows)
    if not rows or spent <= 0.0:
        return "-"
    return (f"{checks / len(rows):.0f} a climb, {exceeded} over, "
            f"{sum(r.get('torque_time', 0.0) for r in rows) / spent:.1%} of the time")


def _median(values) -> str:
    values = list(values)
    return f"{statistics.median(values):.2f}" if values else "-"


def bench(count: int = VARIANTS, goals=GOALS, seed: int = 1) -> None:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    from scenes import FEET, HANDS

    console = Console()
    err = Console(stderr=True)
    numbers = micro()
    table = Table(title=f"per call (CPU time, default ladder, foot-swing support; lowest and "
                        f"median of {ROUNDS} interleaved rounds over 300 states)")
    table.add_column("query")
    table.add_column(escape("lowest [us]"), justify="right")
    table.add_column(escape("median [us]"), justify="right")
    for label, key in (("projection onto 3 holds (18 rows)", "projection"),
                       ("baseline: plain Gauss-Newton, a full pass a step", "plain_projection"),
                       ("validity check, region", "validity_region"),
                       ("validity check, lp", "validity_lp")):
        table.add_row(label, f"{numbers[key + '_us']:.0f}", f"{numbers[key + '_median_us']:.0f}")
    table.add_row(escape("checker build: CoM region and collision pairs [ms]"),
                  f"{numbers['checker_build_ms']:.1f}", "")
    table.caption = (f"load average (1 min) {numbers['load_before']:.1f} before, "
                     f"{numbers['load_after']:.1f} after, on {os.cpu_count()} cores; "
                     f"{numbers['projection_converged']:.0%} of projections converged")
    console.print(table)
    rows = []
    folder = os.environ.get("TMPDIR", "/tmp")
    for goal in goals:
        for index, overrides in enumerate(variants(count)):
            err.print(f"rung {goal}, variant {index + 1}/{count}: {' '.join(overrides)}")
            out = os.path.join(folder, f"rung_bench_plan_{goal}_{index}.json")
            result = _climb(overrides, goal, seed, out)
            result["goal"], result["variant"] = goal, index
            rows.append(result)
            err.print(f"  {'planned' if result['success'] else 'failed'} in "
                      f"{result['time']:.1f} s; {result.get('failure') or ''}")
    summary = Table(title=f"climbs on {count} seeded variants of the default ladder")
    for column in ("goal", "success", "valid plans", "median climb [s]", "foot move [s]",
                   "hand move [s]", "failed moves", "torque checks", "largest torque need"):
        summary.add_column(escape(column), justify="right")
    for goal in goals:
        mine = [r for r in rows if r["goal"] == goal]
        planned = [r for r in mine if r["success"]]
        moves = [m for r in mine for m in r["moves"]]
        feet = [m["time"] for m in moves if m["success"] and m["limb"] in FEET]
        hands = [m["time"] for m in moves if m["success"] and m["limb"] in HANDS]
        summary.add_row(
            f"feet on rung {goal}", f"{len(planned)}/{len(mine)}",
            f"{sum(r['valid'] for r in planned)}/{len(planned)}",
            _median(r["time"] for r in planned), _median(feet), _median(hands),
            str(sum(not m["success"] for m in moves)), _torque_share(mine),
            max((f"{r['torque_need']:.2f}" for r in planned), default="-"))
    console.print(summary)
    failures = [r for r in rows if not r["success"]]
    for r in failures:
        console.print(f"rung {r['goal']} variant {r['variant'] + 1}: {r['failure']}")


def run(*, repeats: int) -> None:
    """``rung bench plan``: ``repeats`` caps the number of variants (default all 20)."""
    bench(count=min(repeats, VARIANTS))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rung.bench.plan",
                                     description="rung's planner benchmark")
    parser.add_argument("--variants", type=int, default=VARIANTS,
                        help=f"variants of the default ladder, 1-{VARIANTS}")
    parser.add_argument("--quick", action="store_true", help="rung 4 only")
    args = parser.parse_args(argv)
    if not 1 <= args.variants <= VARIANTS:
        parser.error(f"--variants {args.variants}: expected 1..{VARIANTS}")
    bench(count=args.variants, goals=(4,) if args.quick else GOALS)
    return 0


if __name__ == "__main__":
    sys.exit(main())
