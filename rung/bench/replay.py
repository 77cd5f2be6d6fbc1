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
   25-45 mm, cage clearance 0.69-0.76 m and cage start 2.0-2.4 m), each planned from the ground
   to both feet on rung 4 with ``planner.ClimbPlanner``, each move at 0.8 and then 0.9 of the
   friction where it can be (:data:`RESERVE`, as ``make demo`` plans), and replayed at the
   robot file's finger torque, whole, under each of :data:`CONFIGURATIONS` (force control,
   the default; force control with the least-friction load sharing; stiff position servos,
   the baseline), and then move by move (each move alone from its own start, so the moves
   after a failure are measured too) under :data:`CONTROLS`. Every move that fails in physics
   is listed with its predicted strength ratio (the plan's, and recomputed from the plan's
   contacts), its friction need and the measured ratio, so the gap between plan and physics
   is measured. At most :data:`MAX_VARIANTS` variants.
"""

from __future__ import annotations

import itertools
import math
import time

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


def run(*, repeats: int) -> None:
    from rich.console import Console

    from rung.cli.common import add_row, import_quietly, table

    import_quietly("pybullet")
    from planner import ClimbOptions, ClimbPlanner, MoveOptions, build_plan, seed_ompl
    from scenes import Scene
    from sim.replay import ReplaySettings, move_plan, replay

    console = Console(width=170)
    status = Console(stderr=True)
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

    count = max(1, min(int(repeats), MAX_VARIANTS))

    climbs = table(
        f"planned climbs from the ground to feet on rung {GOAL_RUNG} (each move at "
        f"{', '.join(f'{v:g}' for v in RESERVE)} mu first), replayed ({count} variants, "
        f"seed {SEED})",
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
    for index, overrides in enumerate(variants(count)):
        label = "default" if not overrides else f"v{index}"
        status.print(f"replay bench: planning {label} {' '.join(overrides)}")
        variant = Scene.load("ladder_caged", overrides=list(overrides))
        began = time.perf_counter()
        try:
            climb = ClimbPlanner(variant, ClimbOptions(
                move=MoveOptions(friction_reserve=RESERVE))).plan(GOAL_RUNG)
        except Exception as error:  # a planner failure is a row, not the end of the bench
            add_row(climbs, label, "-", "error", "-", "-",
                    f"{time.perf_counter() - began:.1f}", "-", "-", "-", "-", "-",
                    str(error)[:60])
            continue
        planning = time.perf_counter() - began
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
                      f"{planned} planned climbs ({rate}); {planned}/{count} variants "
                      f"planned{alone}", markup=False)
