"""``rung bench replay``: the replay's real-time factor, and planned climbs replayed in physics.

1. Real-time factor at 1 ms steps: the default caged ladder's climb from the ground to both
   feet on rung 1 (two foot moves, planned by ``planner.ClimbPlanner``) replayed in full,
   against the bare physics (its first pose held with ``stepSimulation`` alone for as many
   steps): simulated seconds per wall second, and the share of the replay's own work (servo
   targets, samples, online ``lp``).
   Beside it, how converged the engine's contact forces are at that budget: in that plan's
   first stance, held on the servos, one step from the same saved state at several iteration
   counts against :data:`REFERENCE_ITERATIONS` (:func:`sim.solver_convergence`).
2. Completion of planned climbs: ``--repeats N`` seeded variants of the default caged ladder
   (the first is the default itself; the others draw rung spacing 0.25-0.36 m, rung diameter
   25-45 mm, cage clearance 0.69-0.76 m and cage start 2.0-2.4 m), each planned with
   ``--seeds K`` OMPL seeds (1 .. K, or S .. S + K - 1 with ``--first-seed S``) from the
   ground to both feet on rung 4 with ``planner.ClimbPlanner``, each move at 0.8 and then
   0.9 of the friction where it can be (:data:`RESERVE`, as ``make demo`` plans), and
   replayed whole at the robot file's finger torque under force control. Each climb runs in
   a fresh process (OMPL takes one seed per process), ``--workers W`` at a time (default:
   every core). Tables: every climb, every move that failed in physics with its predicted
   strength ratio, its friction need and the measured ratio (so the gap between plan and
   physics is measured), completion per variant, and the moves that ran by the friction they
   need. At most :data:`MAX_VARIANTS` variants. With ``--starts K`` each plan is replayed K
   times, from its own start and then from draws of :data:`START_OFFSET`, and a table per
   plan says whether it completed from every start.
3. With ``--diagnose``: each variant's climb (planned in this process) replayed whole under
   each of :data:`CONFIGURATIONS` (force control, the default; force control with the
   least-friction load sharing; stiff position servos, the baseline), and then move by move
   (each move alone from its own start, so the moves after a failure are measured too) under
   :data:`CONTROLS`: about 25 minutes a variant.
"""

from __future__ import annotations

import itertools
import math
import time
from pathlib import Path

import numpy as np

#: Most climb variants (each is a planning run of tens of seconds and a replay of minutes).
MAX_VARIANTS = 20
#: Seed of the variants' draws.
SEED = 7
#: The climbs' goal: both feet on this rung.
GOAL_RUNG = 4
#: Upper ends of the friction-need bins the moves' completion is counted in [-] (a plan is
#: valid up to a need of 1; the last bin also holds moves that need more).
NEED_BINS = (0.5, 0.8, 1.0)
#: The planned climbs' friction reserve (``MoveOptions.friction_reserve``): shares of mu
#: each move is planned at first, as ``make demo`` plans.
RESERVE = (0.8, 0.9)
#: With ``--starts K``, replays 2 .. K of each plan start the base a seeded draw within this
#: distance of the plan's first pose on each axis [m] (``ReplaySettings.start_offset``): a
#: draw of the rounding in which replays on different processors part.
START_OFFSET = 1e-9
#: The replay configurations compared on whole climbs: the default first, then force control
#: with the previous load sharing, then stiff position servos (the baseline).
CONFIGURATIONS = {
    "force": {"control": "force"},
    "force, least friction": {"control": "force", "load_sharing": "least_friction"},
    "position": {"control": "position"},
}
#: The configurations whose real-time factor is measured and whose moves are also replayed
#: alone (each move alone is a replay of its own: the bench's longest part).
CONTROLS = ("force", "position")
#: Solver iterations compared, and the count taken as converged.
ITERATIONS = (25, 50, 100, 200)
REFERENCE_ITERATIONS = 1000
#: Held steps between two convergence samples, and the samples.
SAMPLE_STEPS = 200
SAMPLES = 5
#: Ranges of the variants: (override key, low, high) [m].
RANGES = (
    ("ladder.rung_spacing", 0.25, 0.36),
    ("ladder.rung_diameter", 0.025, 0.045),
    ("cage.clearance", 0.69, 0.76),
    ("cage.start_height", 2.0, 2.4),
)


def variants(count: int) -> list[tuple[str, ...]]:
    """``count`` override sets: the default ladder, then seeded draws within :data:`RANGES`."""
    rng = np.random.default_rng(SEED)
    result: list[tuple[str, ...]] = [()]
    while len(result) < count:
        result.append(tuple(f"{key}={rng.uniform(low, high):.3f}" for key, low, high in RANGES))
    return result[:count]


def _ratio(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return "inf" if math.isinf(value) else f"{value:.3f}"


def _bare_physics_rate(scene, q, steps: int, settings) -> float:
    """Simulated seconds per wall second of ``stepSimulation`` alone, the pose held."""
    from sim.physics import Simulation

    with Simulation(scene, q, settings=settings) as simulation:
        simulation.step(int(settings.pin_time / settings.time_step))
        simulation.release()
        start = time.perf_counter()
        simulation.step(steps)
        wall = time.perf_counter() - start
    return steps * settings.time_step / wall


def _convergence(scene, q, settings) -> dict[int, list[float]]:
    """Per iteration count, the samples of :func:`sim.solver_convergence.solver_convergence`
    in the pose ``q`` held on the servos after release."""
    from sim.physics import Simulation
    from sim.solver_convergence import solver_convergence

    samples: dict[int, list[float]] = {n: [] for n in ITERATIONS}
    with Simulation(scene, q, settings=settings) as simulation:
        simulation.step(int(settings.pin_time / settings.time_step))
        simulation.release()
        for _ in range(SAMPLES):
            simulation.step(SAMPLE_STEPS)
            found = solver_convergence(simulation, ITERATIONS,
                                       reference=REFERENCE_ITERATIONS)
            for count in ITERATIONS:
                samples[count].append(found[count])
    return samples


def run(*, repeats: int, seeds: int = 1, first_seed: int = 1, starts: int = 1,
        workers: int | None = None, diagnose: bool = False, plans: str | None = None) -> None:
    """``rung bench replay``: ``repeats`` caps the variants (at :data:`MAX_VARIANTS`), each
    planned with ``seeds`` OMPL seeds from ``first_seed`` on and each plan replayed from
    ``starts`` starts (the plan's, then draws of :data:`START_OFFSET`); the climbs run on
    ``workers`` processes (default: every core), their plans written to the folder ``plans``
    when given; ``diagnose`` adds every configuration and every move alone, serially."""
    from rich.console import Console

    from rung.bench.machine import describe
    from rung.cli.common import add_row, import_quietly, table

    import_quietly("pybullet")
    from planner import ClimbPlanner, build_plan, seed_ompl
    from scenes import Scene
    from sim.replay import ReplaySettings, replay

    console = Console(width=170)
    status = Console(stderr=True)
    # a replay is bit for bit the same only on processors with the same vector instructions
    console.print(f"machine: {describe()}", markup=False)
    settings_of = {name: ReplaySettings(**options) for name, options in CONFIGURATIONS.items()}
    physics = settings_of[CONTROLS[0]].physics

    seed_ompl(1)  # the planned climbs are those rung plan --seed 1 makes
    status.print("replay bench: planning the default ladder's climb to feet on rung 1")
    scene = Scene.load("ladder_caged")
    first = ClimbPlanner(scene).plan(1)
    if not first.success:
        console.print(f"real-time factor: the climb to rung 1 was not planned "
                      f"({first.failure_text()})", markup=False)
        return
    short = build_plan(scene, first, scene_name="ladder_caged", overrides=())
    rtf = table(
        f"real-time factor at {physics.time_step * 1e3:g} ms steps, {physics.solver_iterations} "
        "solver iterations (simulated s per wall s; the default climb to feet on rung 1)",
        ("plan", "control", "outcome", "steps", "simulated [s]", "wall [s]", "replay RTF",
         "bare physics RTF", "replay's own share"),
        right=("steps", "simulated [s]", "wall [s]", "replay RTF", "bare physics RTF",
               "replay's own share"),
    )
    to_scene = [0, 1, 2, 3, 4, 5, 6] + [7 + short.joint_names.index(name)
                                        for name in scene.robot.joint_names]
    for control in CONTROLS:
        status.print(f"replay bench: replaying it ({control} control)")
        result = replay(scene, short, settings=settings_of[control])
        steps = result.steps
        bare = _bare_physics_rate(scene, short.segments[0].waypoints[0].q[to_scene], steps,
                                  physics)
        own = 1.0 - result.real_time_factor / bare if bare > 0 else math.nan
        add_row(rtf, f"default ladder: {len(short.moves)} foot moves to rung 1", control,
                "completed" if result.completed else
                result.reason[:50], steps, f"{steps * physics.time_step:.2f}",
                f"{result.wall_time:.1f}", f"{result.real_time_factor:.2f}", f"{bare:.2f}",
                f"{100 * own:.0f} %")
    console.print(rtf)
    status.print("replay bench: solver convergence in the first stance")
    convergence = table(
        f"contact forces one step from the same state, against {REFERENCE_ITERATIONS} solver "
        f"iterations (the first stance held on the servos, {SAMPLES} samples "
        f"{SAMPLE_STEPS * physics.time_step:g} s apart): the largest limb's force difference "
        "over the weight",
        ("solver iterations", "median", "largest"), right=("median", "largest"))
    samples = _convergence(scene, short.segments[0].waypoints[0].q[to_scene], physics)
    for count in ITERATIONS:
        add_row(convergence, f"{count}" + (" (the replay's)" if count ==
                                          physics.solver_iterations else ""),
                f"{100 * float(np.median(samples[count])):.1f} %",
                f"{100 * max(samples[count]):.1f} %")
    console.print(convergence)

    drawn = variants(max(1, min(int(repeats), MAX_VARIANTS)))
    _completion(console, status, drawn, seeds=range(first_seed, first_seed + seeds),
                starts=starts, workers=workers, plans=plans)
    if diagnose:
        _diagnose(console, status, drawn, settings_of)


def _plan_variant(overrides: tuple[str, ...], goal: int):
    """The variant's scene and its climb to feet on rung ``goal``, planned as ``make demo``
    plans (:data:`RESERVE`): ``(scene, climb, None, planning time [s])``, or ``(scene, None,
    the error's text, time)`` when the planner raised (a row of the bench, not its end)."""
    from planner import ClimbOptions, ClimbPlanner, MoveOptions
    from scenes import Scene

    variant = Scene.load("ladder_caged", overrides=list(overrides))
    began = time.perf_counter()
    try:
        climb = ClimbPlanner(variant, ClimbOptions(
            move=MoveOptions(friction_reserve=RESERVE))).plan(goal)
    except Exception as failure:
        return variant, None, str(failure), time.perf_counter() - began
    return variant, climb, None, time.perf_counter() - began


def climb_in_physics(overrides: tuple[str, ...], label: str, seed: int,
                     goal: int = GOAL_RUNG, plans: str | None = None,
                     start: int = 0) -> dict:
    """Plan the climb of one variant to feet on rung ``goal`` with OMPL seeded ``seed`` and
    replay it whole under force control; the outcome as plain data. OMPL takes one seed per
    process, so this runs in a process of its own (:func:`sim.pool.run_tasks` with
    ``fresh_processes``). ``start`` 0 replays from the plan's first pose, ``k`` > 0 from the
    base moved by the draw of :data:`START_OFFSET` seeded ``k`` (the same plan: a seed gives
    one plan). With ``plans`` (a folder), start 0 writes the plan there as
    ``<label>_seed<seed>.json``, so that a failure can be replayed (``rung replay``)."""
    from rich.console import Console

    from rung.cli.common import import_quietly

    import_quietly("pybullet")
    from planner import build_plan, save_plan, seed_ompl
    from sim.replay import ReplaySettings, replay

    seed_ompl(seed)
    row = {"label": label, "seed": seed, "start": start, "planned": False}
    variant, climb, error, row["planning"] = _plan_variant(overrides, goal)
    if climb is not None and climb.success:
        plan = build_plan(variant, climb, scene_name="ladder_caged", overrides=overrides)
        if plans is not None and start == 0:
            row["plan_file"] = str(save_plan(plan, Path(plans) / f"{label}_seed{seed}.json"))
        settings = ReplaySettings(control="force", start_offset=START_OFFSET if start else 0.0,
                                  start_offset_seed=start)
        outcome = replay(variant, plan, settings=settings)
        row.update(
            planned=True, completed=outcome.completed, reason=outcome.reason,
            plan_duration=plan.duration, wall=outcome.wall_time,
            real_time_factor=outcome.real_time_factor,
            moves=[{"index": m.index, "limb": m.limb, "status": m.status,
                    "friction_need": m.friction_need, "predicted_ratio": m.predicted_ratio,
                    "measured_ratio": m.measured_ratio, "friction_used": m.friction_used,
                    "force_gap": m.force_gap, "force_gap_limb": m.force_gap_limb,
                    "force_gap_median": m.force_gap_median, **_failure_fields(m.failure)}
                   for m in outcome.moves])
        done = sum(m["status"] == "completed" for m in row["moves"])
        summary = f"{done}/{len(row['moves'])} moves, {outcome.reason[:80]}"
    else:
        row["reason"] = (f"planner error: {error}" if climb is None
                         else climb.failure_text() or "not planned")
        summary = f"not planned: {row['reason'][:80]}"
    Console(stderr=True).print(f"replay bench: {label} plan seed {seed}, {_start_text(start)}: "
                               f"{summary}", markup=False)
    return row


def _completion(console, status, overrides_list, *, seeds: range, workers: int | None,
                plans: str | None, starts: int = 1) -> None:
    """Completion of planned climbs: every variant planned with each of the OMPL ``seeds``
    and replayed whole under force control from ``starts`` starts, the climbs spread over
    ``workers`` processes (each plan written to the folder ``plans`` when given); tables per
    climb, per variant, per friction need, and every failed move."""
    from sim.pool import run_tasks

    tasks = [(overrides, "default" if not overrides else f"v{index}", seed, GOAL_RUNG, plans,
              start)
             for index, overrides in enumerate(overrides_list)
             for seed in seeds
             for start in range(starts)]

    def progress(done: int, total: int, label: str) -> None:
        status.print(f"{label}: {done}/{total}")

    status.print(f"replay bench: planning and replaying {len(tasks)} climbs "
                 f"({len(overrides_list)} variants x plan seeds {_seed_text(seeds)}"
                 f"{f' x {starts} starts' if starts > 1 else ''})")
    rows = run_tasks(climb_in_physics, tasks, workers=workers, progress=progress,
                     label="replay bench: climbs planned and replayed", fresh_processes=True)
    printed, summary = completion_tables(rows, len(overrides_list), seeds)
    for each in printed:
        console.print(each)
    console.print(summary, markup=False)


def _failure_fields(failure) -> dict:
    """A move's failure as plain data: its reason and, for a slip, where the pad slid
    furthest (all None when the move did not fail)."""
    if failure is None:
        return {"failure": None, "slid_move": None, "slid_distance": None}
    return {"failure": failure.reason, "slid_move": failure.slid_move,
            "slid_distance": failure.slid_distance}


def _slid_text(move: int | None, distance: float | None) -> str:
    """Where a slipped pad slid furthest: its move (from 1) and how far [mm]; "-" for the
    other failures."""
    if distance is None:
        return "-"
    where = "no move" if move is None else f"move {move + 1}"
    return f"{where} ({distance * 1000:.1f} mm)"


def _seed_text(seeds: range) -> str:
    return f"{seeds.start}" if len(seeds) == 1 else f"{seeds.start}-{seeds.stop - 1}"


def _start_text(start: int) -> str:
    """A replay's start: the plan's, or the draw seeded ``start``."""
    return "plan's start" if start == 0 else f"start draw {start}"


def completion_tables(rows: list[dict], variant_count: int, seeds: range):
    """The completion part's tables (per climb, failed moves, per variant, per friction need,
    and, when some plan was replayed from several starts, per plan) and its summary line,
    from the rows of :func:`climb_in_physics`."""
    from rung.cli.common import add_row, force_gap_text, table

    several = any(row.get("start", 0) for row in rows)
    start_column = ("start",) if several else ()

    def start_cell(row) -> tuple[str, ...]:
        return (_start_text(row.get("start", 0)),) if several else ()

    climbs = table(
        f"planned climbs from the ground to feet on rung {GOAL_RUNG} (each move at "
        f"{', '.join(f'{v:g}' for v in RESERVE)} mu first), replayed whole with force control "
        f"({variant_count} variants drawn with seed {SEED}, plan seeds {_seed_text(seeds)})",
        ("variant", "plan seed", *start_column, "planned", "moves", "plan [s]", "planning [s]",
         "completed", "moves completed", "largest friction need", "replay RTF", "outcome"),
        right=("plan seed", "moves", "plan [s]", "planning [s]", "moves completed",
               "largest friction need", "replay RTF"),
    )
    failures = table(
        "moves that failed in physics: predicted (plan) vs measured (engine)",
        ("variant", "plan seed", *start_column, "move", "limb", "predicted ratio",
         "measured ratio", "friction need", "friction used", "force gap [N] median / peak",
         "slid furthest in", "failure"),
        right=("plan seed", "move", "predicted ratio", "measured ratio", "friction need",
               "friction used", "force gap [N] median / peak"),
    )
    per_plan: dict[tuple[str, int], list[int]] = {}  # (label, seed) -> [completed, replays]
    bins = [f"need <= {NEED_BINS[0]:g}"] + [
        f"{low:g} < need <= {high:g}" for low, high in itertools.pairwise(NEED_BINS)]
    counts = [[0, 0] for _ in NEED_BINS]  # per bin: [completed, run]
    per_variant: dict[str, list[int]] = {}  # label -> [completed, planned, climbs]
    for row in rows:
        tally = per_variant.setdefault(row["label"], [0, 0, 0])
        tally[2] += 1
        if not row["planned"]:
            add_row(climbs, row["label"], row["seed"], *start_cell(row), "no", "-", "-",
                    f"{row['planning']:.0f}", "-", "-", "-", "-", row["reason"][:70])
            continue
        tally[1] += 1
        tally[0] += row["completed"]
        replays = per_plan.setdefault((row["label"], row["seed"]), [0, 0])
        replays[0] += row["completed"]
        replays[1] += 1
        moves = row["moves"]
        ran = [m for m in moves if m["status"] != "not_run"]
        for move in ran:
            where = next((k for k, high in enumerate(NEED_BINS)
                          if move["friction_need"] <= high), len(NEED_BINS) - 1)
            counts[where][0] += move["status"] == "completed"
            counts[where][1] += 1
            if move["status"] == "failed":
                add_row(failures, row["label"], row["seed"], *start_cell(row),
                        move["index"] + 1,
                        move["limb"] or "-", _ratio(move["predicted_ratio"]),
                        _ratio(move["measured_ratio"]), _ratio(move["friction_need"]),
                        _ratio(move["friction_used"]),
                        force_gap_text(move.get("force_gap_median"), move.get("force_gap"),
                                       move.get("force_gap_limb")),
                        _slid_text(move.get("slid_move"), move.get("slid_distance")),
                        (move["failure"] or "")[:90])
        done = sum(m["status"] == "completed" for m in moves)
        add_row(climbs, row["label"], row["seed"], *start_cell(row), "yes", len(moves),
                f"{row['plan_duration']:.1f}", f"{row['planning']:.0f}",
                "yes" if row["completed"] else "no", f"{done}/{len(moves)}",
                _ratio(max(m["friction_need"] for m in moves)),
                f"{row['real_time_factor']:.2f}", row["reason"][:100])
    counted = "replays (plan seeds x starts)" if several else "climbs (plan seeds)"
    variants_table = table(f"completion per variant: {counted} completed / planned",
                           ("variant", "completed / planned", "planned / climbs"),
                           right=("completed / planned", "planned / climbs"))
    for label, (done, planned, total) in per_variant.items():
        add_row(variants_table, label, f"{done}/{planned}", f"{planned}/{total}")
    need_table = table(
        "moves that ran (up to a climb's failure): completed / run, by the least share of the "
        "friction the plan needs", bins, right=tuple(bins))
    add_row(need_table, *(f"{done}/{run}" for done, run in counts))
    planned = sum(t[1] for t in per_variant.values())
    completed = sum(t[0] for t in per_variant.values())
    rate = f"{100 * completed / planned:.0f} %" if planned else "-"
    printed = [climbs, failures, variants_table, need_table]
    if not several:
        summary = (f"force control: completion in physics: {completed}/{planned} planned "
                   f"climbs ({rate}; target 90 %); {planned}/{len(rows)} climbs planned")
        return tuple(printed), summary
    plans_table = table(
        f"per plan: replays completed / replays, from the plan's start and draws of "
        f"{START_OFFSET:g} m (the rounding in which processors part)",
        ("variant", "plan seed", "completed / replays", "outcome"),
        right=("plan seed", "completed / replays"))
    always = never = 0
    for (label, seed), (done, total) in per_plan.items():
        always += done == total
        never += done == 0
        outcome = ("completed from every start" if done == total
                   else "failed from every start" if done == 0 else "depends on the start")
        add_row(plans_table, label, seed, f"{done}/{total}", outcome)
    printed.append(plans_table)
    summary = (f"force control: completion in physics: {completed}/{planned} replays of "
               f"planned climbs ({rate}; target 90 %); of {len(per_plan)} plans, {always} "
               f"completed from every start, {never} from none; {planned}/{len(rows)} climbs "
               f"planned")
    return tuple(printed), summary


def _diagnose(console, status, overrides_list, settings_of) -> None:
    """``--diagnose``: each variant's climb, planned in this process, replayed whole under
    every one of :data:`CONFIGURATIONS`, then every move alone from its own planned start
    under :data:`CONTROLS` (so the moves after a failure are measured too). OMPL was seeded
    with 1 before this process planned the real-time factor's climb, so these plans are not
    the completion part's (each of those has a fresh process)."""
    from planner import build_plan
    from rung.cli.common import add_row, table
    from sim.replay import move_plan, replay

    climbs = table(
        f"planned climbs from the ground to feet on rung {GOAL_RUNG} (each move at "
        f"{', '.join(f'{v:g}' for v in RESERVE)} mu first), replayed "
        f"({len(overrides_list)} variants, seed {SEED}, plan seed 1)",
        ("variant", "control", "planned", "moves", "plan [s]", "planning [s]", "completed",
         "moves completed", "worst predicted", "worst measured", "replay wall [s]", "outcome"),
        right=("moves", "plan [s]", "planning [s]", "moves completed", "worst predicted",
               "worst measured", "replay wall [s]"),
    )
    failures = table(
        "every move replayed alone from its own start (the climb's moves after a failure are "
        "measured too): moves that failed, predicted (plan) vs measured (engine)",
        ("variant", "control", "move", "limb", "predicted", "recomputed", "measured",
         "friction need", "friction used", "torque need", "failure"),
        right=("move", "predicted", "recomputed", "measured", "friction need",
               "friction used", "torque need"),
    )
    bins = [f"need <= {NEED_BINS[0]:g}"] + [
        f"{low:g} < need <= {high:g}" for low, high in itertools.pairwise(NEED_BINS)]
    margins = table(
        "moves alone: completed / replayed, by the least share of the friction the plan needs",
        ("variant", "control", *bins), right=tuple(bins),
    )
    planned = 0
    completed = dict.fromkeys(CONFIGURATIONS, 0)
    moves_total = dict.fromkeys(CONTROLS, 0)
    moves_done = dict.fromkeys(CONTROLS, 0)
    for index, overrides in enumerate(overrides_list):
        label = "default" if not overrides else f"v{index}"
        status.print(f"replay bench: planning {label} {' '.join(overrides)}")
        variant, climb, error, planning = _plan_variant(overrides, GOAL_RUNG)
        if climb is None:
            add_row(climbs, label, "-", "error", "-", "-", f"{planning:.1f}", "-", "-", "-",
                    "-", "-", error[:60])
            continue
        if not climb.success:
            add_row(climbs, label, "-", "no", len(climb.moves), "-", f"{planning:.1f}", "-",
                    "-", "-", "-", "-", (climb.failure_text() or "")[:60])
            continue
        planned += 1
        plan = build_plan(variant, climb, scene_name="ladder_caged", overrides=overrides)
        for control in CONFIGURATIONS:
            settings = settings_of[control]
            status.print(f"replay bench: replaying {label} ({plan.duration:.1f} s of plan, "
                         f"{control} control)")
            outcome = replay(variant, plan, settings=settings)
            completed[control] += outcome.completed
            done = sum(m.status == "completed" for m in outcome.moves)
            measured = [m.measured_ratio for m in outcome.moves
                        if not math.isnan(m.measured_ratio)]
            add_row(climbs, label, control, "yes", len(outcome.moves), f"{plan.duration:.1f}",
                    f"{planning:.1f}", "yes" if outcome.completed else "no",
                    f"{done}/{len(outcome.moves)}",
                    _ratio(max(m.predicted_ratio for m in outcome.moves)),
                    _ratio(max(measured) if measured else math.nan),
                    f"{outcome.wall_time:.0f}", outcome.reason[:70])
            if control not in CONTROLS:
                continue
            counts = [[0, 0] for _ in NEED_BINS]  # per bin: [completed, replayed]
            for index_move in range(len(outcome.moves)):
                status.print(f"replay bench: {label} move {index_move + 1} alone ({control})")
                alone = replay(variant, move_plan(plan, index_move), settings=settings)
                move = alone.moves[0]
                moves_total[control] += 1
                moves_done[control] += alone.completed
                where = next((k for k, high in enumerate(NEED_BINS)
                              if move.friction_need <= high), len(NEED_BINS) - 1)
                counts[where][0] += alone.completed
                counts[where][1] += 1
                if not alone.completed:
                    add_row(failures, label, control, index_move + 1, move.limb or "-",
                            _ratio(move.predicted_ratio),
                            _ratio(move.predicted_ratio_at_torque),
                            _ratio(move.measured_ratio), _ratio(move.friction_need),
                            _ratio(move.friction_used), _ratio(move.torque_need),
                            alone.reason[:100])
            add_row(margins, label, control, *(f"{done}/{total}" for done, total in counts))
    console.print(climbs)
    console.print(failures)
    console.print(margins)
    for control in CONFIGURATIONS:
        rate = f"{100 * completed[control] / planned:.0f} %" if planned else "-"
        alone = (f"; moves replayed alone: {moves_done[control]}/{moves_total[control]} "
                 "completed" if control in CONTROLS else "")
        console.print(f"{control} control: completion in physics: {completed[control]}/"
                      f"{planned} planned climbs ({rate}); {planned}/{len(overrides_list)} "
                      f"variants planned{alone}", markup=False)
