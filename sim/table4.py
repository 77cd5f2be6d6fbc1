"""The paper's four-point ladder experiment (section V, Tables III and IV) as a threshold
comparison in PyBullet.

For several four-point poses from the stance IK (every accepted candidate, none selected by
what PyBullet does with it) and a declared sweep of pelvis loads (gravity only included), two
least finger torques are found and compared:

- physical: the least finger torque at which PyBullet holds the pose, bracketed by bisection
  on log torque (the report says to how many per cent);
- predicted, per estimator: the least finger torque at which its strength ratio is 1, with
  every finger contact's cap and the hands' finger totals scaled with the torque (Eq 7), by
  bisection on the estimator's verdict (its ratio falls monotonically as the caps grow).

predicted / physical near 1 is a faithful estimator; the paper's hull needed its finger limits
scaled 6-9x (Table IV), i.e. predicted / physical of 6-9. Every constant is in
:class:`Table4Config`, printed with its reason in the report.
"""

from __future__ import annotations

import dataclasses
import itertools
import logging
import math
from dataclasses import dataclass

import numpy as np

from scenes import GRAVITY, Effector, ForceLimits, Part, Scene
from sim.engine_contacts import to_contacts
from sim.errors import SimError, SimInputError
from sim.hold import external_wrench, hold_pose
from sim.limits import nominal_finger_torque, scaled_contacts
from sim.physics import Simulation
from sim.pool import run_tasks
from sim.predict import strength_ratio
from sim.report import Progress, Report, markdown_table, no_progress, physics_section
from sim.search import bisect
from sim.settings import SimSettings

logger = logging.getLogger(__name__)

METHODS = ("lp", "minkowski", "hull", "cone")


@dataclass(frozen=True)
class Table4Config:
    """Every constant of the experiment.

    Attributes:
        stance: The four-point stance (limb=rung).
        candidates: IK candidates asked for; every accepted one is a pose of the study.
        loads: Pelvis forces as fractions of m g, (x, y, z), x away from the ladder
            negative; (0, 0, 0) is gravity only.
        torque_grid: PyBullet's torque sweep, multiples of the robot file's finger torque,
            ascending from 0 [-]; the threshold is refined by bisection below the first
            that holds.
        tolerance: PyBullet bisection stops when high / low - 1 is below this [-].
        prediction_range: Estimator search interval, multiples of the robot file's torque.
        prediction_tolerance: Estimator bisection's relative bracket [-].
        hold_time: PyBullet hold after release per trial [s].
        grid_x: Load grid (x, in m g) over which the report shows ``lp``'s least finger
            torque for the first pose: where the fingers matter at all.
        grid_z: Load grid (z, in m g), the same.
    """

    stance: str = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"
    candidates: int = 2
    loads: tuple[tuple[float, float, float], ...] = (
        (0.0, 0.0, 0.0),
        (-0.4, 0.0, 0.5),
        (-0.4, 0.0, 0.8),
        (-0.6, 0.0, 0.8),
        (0.4, 0.0, 0.0),
        (0.4, 0.0, 0.2),
    )
    torque_grid: tuple[float, ...] = (0.0, 0.01, 0.03, 0.1, 0.3, 0.6, 1.0, 2.0, 4.0)
    tolerance: float = 0.1
    prediction_range: tuple[float, float] = (1e-4, 1e3)
    prediction_tolerance: float = 1e-3
    hold_time: float = 1.5
    grid_x: tuple[float, ...] = (-0.8, -0.6, -0.4, -0.2, 0.0, 0.2, 0.4)
    grid_z: tuple[float, ...] = (-0.4, -0.2, 0.0, 0.2, 0.4, 0.6, 0.8)

    def __post_init__(self) -> None:
        if (
            isinstance(self.candidates, bool)
            or not isinstance(self.candidates, int)
            or (self.candidates < 1)
        ):
            raise SimInputError.for_field("Table4Config.candidates", self.candidates,
                                          "an integer >= 1")
        if not self.loads or any(len(load) != 3 for load in self.loads):
            raise SimInputError.for_field("Table4Config.loads", self.loads, "(x, y, z) triples")
        grid = self.torque_grid
        if len(grid) < 2 or grid[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(grid)):
            raise SimInputError.for_field("Table4Config.torque_grid", self.torque_grid,
                                          "torques ascending from 0 [N m]")
        for name in ("prediction_range",):
            low, high = getattr(self, name)
            if not 0 < low < high:
                raise SimInputError.for_field(f"Table4Config.{name}", getattr(self, name),
                                              "(low, high) with 0 < low < high")
        for name in ("tolerance", "prediction_tolerance", "hold_time"):
            if not getattr(self, name) > 0:
                raise SimInputError.for_field(f"Table4Config.{name}", getattr(self, name),
                                              "a number > 0")

    @classmethod
    def quick(cls) -> Table4Config:
        return cls(
            candidates=1,
            loads=((0.0, 0.0, 0.0), (-0.6, 0.0, 0.8)),
            torque_grid=(0.0, 0.03, 0.3, 1.0),
            tolerance=0.3,
            hold_time=1.0,
            grid_x=(-0.6, 0.0, 0.4),
            grid_z=(0.0, 0.8),
        )

    def describe(self) -> list[tuple[str, str, str]]:
        """(name, value, reason) rows for the report."""
        loads = "; ".join("(" + ", ".join(f"{v:g}" for v in load) + ")" for load in self.loads)
        return [
            ("stance", self.stance, "section V's four-point pose, within Table III's bounds"),
            ("candidates", str(self.candidates), "every accepted IK candidate is a pose"),
            (
                "loads [m g]",
                loads,
                "gravity only, then loads where lp needs finger force (the grid below): "
                "lifts with a pull away from the ladder (-x), pushes towards it (+x)",
            ),
            (
                "torque_grid",
                ", ".join(f"{v:g}" for v in self.torque_grid) + " x",
                "PyBullet sweep from limp to 4x the robot file's torque (not monotone: see rows)",
            ),
            ("tolerance", f"{100 * self.tolerance:g} %", "PyBullet bracket (log bisection)"),
            ("hold_time", f"{self.hold_time:g} s", "PyBullet hold per trial"),
            (
                "prediction_range",
                f"{self.prediction_range[0]:g}-{self.prediction_range[1]:g} x",
                "estimator search; 0 is tested first",
            ),
            (
                "prediction_tolerance",
                f"{100 * self.prediction_tolerance:g} %",
                "estimator bracket",
            ),
        ]


def four_point_poses(scene: Scene, config: Table4Config) -> list:
    """Every accepted IK candidate of the stance, in the IK's order."""
    from ik import StanceSolver

    stance = scene.parse_stance(config.stance)
    solutions = StanceSolver(scene).candidates(stance, config.candidates)
    accepted = [s for s in solutions if s.success]
    if not accepted:
        reason = solutions[0].reason if solutions else "the IK returned no candidate"
        raise SimError(f"no accepted IK candidate for {config.stance}: {reason}")
    return accepted


def least_predicted_grip(
    contacts, limits: ForceLimits, com, mass, method, wrench, config
) -> dict:
    """The least finger scale (of the robot file's torque) at which ``method`` predicts
    support, with ``contacts`` capped by ``limits`` scaled (:func:`sim.limits.scaled_contacts`):
    {"low", "high"} brackets it ("low" None: already at 0; "high" None: not even at the range's
    end, "inf"); NaN bounds when the method refused."""
    without_fingers = [c for c in contacts if Effector.parse(c.effector).part is not Part.FINGERS]

    def ratio(grip: float) -> float:
        if grip == 0.0:  # a zero cap is no contact: the finger contacts are left out
            if not without_fingers:
                return math.inf
            kept, caps = scaled_contacts(limits, without_fingers)
        else:
            kept, caps = scaled_contacts(limits, contacts, finger=grip)
        return strength_ratio(kept, caps, com, mass, method, wrench)

    at_zero = ratio(0.0)
    if math.isnan(at_zero):
        return {"low": math.nan, "high": math.nan}
    if at_zero <= 1.0:
        return {"low": None, "high": 0.0}
    low, high = config.prediction_range
    refused = []

    def unsupported(log_grip: float) -> bool:
        value = ratio(math.exp(log_grip))
        if math.isnan(value):
            refused.append(log_grip)
        return value > 1.0

    weak, strong = bisect(
        unsupported, math.log(low), math.log(high), math.log(1.0 + config.prediction_tolerance)
    )
    if refused:  # the method refused somewhere in the search: no threshold from it
        return {"low": math.nan, "high": math.nan}
    if weak is None:  # supported already at the range's low end
        return {"low": 0.0, "high": low}
    if strong is None:
        return {"low": high, "high": None}
    return {"low": math.exp(weak), "high": math.exp(strong)}


def study_pose_load(scene_config, q, stance_text, com, mass, load, config, settings) -> dict:
    """One (pose, load): PyBullet's least holding torque and every estimator's (a pool task)."""
    scene = Scene(scene_config)
    stance = scene.parse_stance(stance_text)
    q = np.asarray(q)
    nominal = nominal_finger_torque(scene.force_limits)
    force = np.asarray(load, dtype=float) * scene.robot.mass * GRAVITY
    trials = []

    def holds(grip: float) -> bool:
        result = hold_pose(
            scene,
            q,
            stance,
            settings=settings,
            finger_torque=grip * nominal,
            evaluate_online=False,
            external_force=force,
        )
        trials.append(
            {
                "grip": grip,
                "held": result.held,
                "reason": result.reason,
                "saturated": [j for j, u in result.torque_usage.items() if u >= 0.99],
            }
        )
        return result.held

    # The physical threshold: the declared torque grid first (holding need not be monotone in
    # the torque: a strong squeeze can push a hand off its rung), then log bisection between
    # the first grid torque that holds and the one below it.
    grid = [(grip, holds(grip)) for grip in config.torque_grid]
    first = next((i for i, (_, held) in enumerate(grid) if held), None)
    if first is None:
        physical = {"low": config.torque_grid[-1], "high": None}
    elif first == 0:
        physical = {"low": None, "high": config.torque_grid[0]}
    else:
        below, above = grid[first - 1][0], grid[first][0]
        if below == 0.0:
            physical = {"low": 0.0, "high": above}
        else:
            weak, strong = bisect(
                lambda log_grip: not holds(math.exp(log_grip)),
                math.log(below),
                math.log(above),
                math.log(1.0 + config.tolerance),
            )
            # the ends are known from the grid (fails at below, holds at above)
            physical = {
                "low": below if weak is None else math.exp(weak),
                "high": above if strong is None else math.exp(strong),
            }
    contradicting = [
        t
        for t in trials
        if physical["high"] is not None and t["grip"] > physical["high"] and not t["held"]
    ]
    com = np.asarray(com)
    wrench = external_wrench(force, q[:3], com)
    contacts = scene.contacts(q, stance)
    limits = scene.force_limits
    predicted = {
        method: least_predicted_grip(contacts, limits, com, mass, method, wrench, config)
        for method in METHODS
    }
    # The same for the contact points PyBullet reports once the pinned pose has settled (at
    # the holding torque, or the robot file's when none was found).
    grip = physical["high"] if physical["high"] else 1.0
    with Simulation(
        scene,
        q,
        settings=settings,
        finger_torque=grip * nominal,
        closing_limbs=tuple(limb for limb, _ in stance.items() if scene.robot.limbs[limb].is_hand),
        external_force=force,
    ) as simulation:
        simulation.step(round(settings.pin_time / settings.time_step))
        engine = to_contacts(scene, simulation.contacts())
        engine_com = simulation.center_of_mass()
        friction = simulation.friction
    engine_wrench = external_wrench(force, q[:3], engine_com)
    predicted["lp (engine contacts)"] = least_predicted_grip(
        engine, scene.force_limits, engine_com, mass, "lp", engine_wrench, config
    )
    return {
        "load": list(load),
        "physical": physical,
        "predicted": predicted,
        "trials": trials,
        "monotone": not contradicting,
        "engine_points": len(engine),
        "friction": friction,
    }


def run_table4(
    scene: Scene,
    *,
    quick: bool = False,
    progress: Progress = no_progress,
    workers: int | None = None,
    config: Table4Config | None = None,
) -> Report:
    """Run the experiment on a ladder scene and return its report."""
    if config is None:
        config = Table4Config.quick() if quick else Table4Config()
    settings = SimSettings(hold_time=config.hold_time)
    poses = four_point_poses(scene, config)
    tasks, keys = [], []
    for number, solution in enumerate(poses):
        for load in config.loads:
            tasks.append(
                (
                    scene.config,
                    np.asarray(solution.q),
                    config.stance,
                    np.asarray(solution.com),
                    solution.mass,
                    load,
                    config,
                    settings,
                )
            )
            keys.append(number)
    results = run_tasks(
        study_pose_load,
        tasks,
        workers=workers,
        progress=progress,
        label="table4: PyBullet bisection per pose and load",
    )
    rows = []
    for number, result in zip(keys, results, strict=True):
        result["pose"] = number
        rows.append(result)
    nominal = nominal_finger_torque(scene.force_limits)
    first = poses[0]
    grid = []
    for x in config.grid_x:
        for z in config.grid_z:
            force = np.array([x, 0.0, z]) * scene.robot.mass * GRAVITY
            com = np.asarray(first.com)
            bracket = least_predicted_grip(
                scene.contacts(first.q, first.stance),
                scene.force_limits,
                com,
                first.mass,
                "lp",
                external_wrench(force, first.q[:3], com),
                config,
            )
            grid.append({"x": x, "z": z, "lp": bracket})
    data = {
        "config": dataclasses.asdict(config),
        "settings": settings.to_dict(),
        "friction": rows[0]["friction"],
        "nominal_finger_torque": nominal,
        "poses": [
            {"posture": s.posture.to_dict(), "com": np.asarray(s.com).tolist()} for s in poses
        ],
        "rows": rows,
        "ratios": [ratio_row(row) for row in rows],
        "lp_grid": grid,
    }
    section = physics_section(settings, data["friction"], config.describe())
    return Report("table4", _markdown(data, section), data, {"table4.png": figure(data)})


def _middle(bracket: dict) -> float | None:
    """Geometric middle of a bracket; 0 when it is at 0; None when open above or refused."""
    low, high = bracket["low"], bracket["high"]
    if high is None or (isinstance(high, float) and math.isnan(high)):
        return None
    if low is None or high == 0.0:
        return 0.0
    if low == 0.0:
        return high / 2  # somewhere in (0, high]
    return math.sqrt(low * high)


def ratio_row(row: dict) -> dict:
    """predicted / physical per method: {"value", "low", "high"} (None where undefined:
    a threshold at 0 or open)."""
    physical = row["physical"]
    out = {}
    for method, bracket in row["predicted"].items():
        p_low, p_high = bracket["low"], bracket["high"]
        q_low, q_high = physical["low"], physical["high"]
        if any(
            v is None or v == 0.0 or (isinstance(v, float) and math.isnan(v))
            for v in (p_low, p_high, q_low, q_high)
        ):
            out[method] = {"value": None, "low": None, "high": None}
            continue
        out[method] = {
            "value": _middle(bracket) / _middle(physical),
            "low": p_low / q_high,
            "high": p_high / q_low,
        }
    return out


def _bracket_text(bracket: dict, nominal: float) -> str:
    low, high = bracket["low"], bracket["high"]
    if isinstance(high, float) and math.isnan(high):
        return "refused"
    if high == 0.0:
        return "0 (no grip needed)"
    if high is None:
        return f"> {low * nominal:.3g} (not in range)"
    if low == 0.0:
        return f"<= {high * nominal:.3g}"
    return f"{math.sqrt(low * high) * nominal:.3g} (bracketed to {100 * (high / low - 1):.1f} %)"


def _markdown(data: dict, settings_section: str) -> str:
    nominal = data["nominal_finger_torque"]
    methods = list(data["rows"][0]["predicted"])
    header = ["pose", "load [m g]", "PyBullet least torque [N m]"] + [f"{m} [N m]" for m in methods]
    table = []
    ratio_table = []
    for row, ratios in zip(data["rows"], data["ratios"], strict=True):
        load = ", ".join(f"{v:g}" for v in row["load"])
        table.append(
            [row["pose"], load, _bracket_text(row["physical"], nominal)]
            + [_bracket_text(row["predicted"][m], nominal) for m in methods]
        )
        ratio_table.append(
            [row["pose"], load]
            + [
                "-"
                if ratios[m]["value"] is None
                else f"{ratios[m]['value']:.2f} ({ratios[m]['low']:.2f}-{ratios[m]['high']:.2f})"
                for m in methods
            ]
        )
    posture_lines = []
    for number, pose in enumerate(data["poses"]):
        posture = pose["posture"]
        grasps = ", ".join(f"{k} {v:.3f} m" for k, v in posture["grasp_heights"].items())
        yaws = ", ".join(f"{k} {v:.0f} deg" for k, v in posture["palm_yaws"].items())
        posture_lines.append(
            f"- pose {number}: torso {posture['torso_distance']:.3f} m from the ladder, grasp "
            f"heights {grasps}, feet {posture['foot_spacing']:.3f} m apart, palm yaw {yaws}."
        )
    return "\n".join(
        [
            "# Four-point ladder stance: least finger torque, PyBullet against the estimators",
            "",
            "(Paper section V, Tables III and IV.) Per pose and pelvis load, the least finger "
            "joint torque at which PyBullet holds the pose, against the least torque at which "
            "each estimator predicts support (strength ratio 1, finger caps scaled with the "
            f"torque as in Eq 7). The robot file's torque is {nominal:g} N m. The paper's hull "
            "needed its finger limits scaled 6-9x (predicted / physical of 6-9).",
            "",
            *posture_lines,
            "",
            *_findings(data, methods),
            "",
            "## Least finger torque",
            "",
            markdown_table(header, table),
            "",
            "## PyBullet on the torque grid (held / slipped / fell)",
            "",
            _grid_outcomes(data),
            "",
            "## predicted / physical (range from the brackets)",
            "",
            markdown_table(["pose", "load [m g]"] + methods, ratio_table),
            "",
            "`lp (engine contacts)` is `lp` on the contact points PyBullet reports after the "
            "pinned settling, instead of the scene's nominal contacts.",
            "",
            "## Where the fingers matter: lp's least finger torque [N m] over a load grid "
            "(pose 0; rows x, columns z, in m g)",
            "",
            _grid_table(data),
            "",
            "![table4](table4.png)",
            "",
            settings_section,
        ]
    )


def figure(data: dict):
    """Predicted against physical least finger torque, one point per (pose, load) and
    estimator; thresholds at 0 drawn on the floor line, open ones on the ceiling line."""
    import matplotlib.pyplot as plt

    nominal = data["nominal_finger_torque"]
    floor = data["config"]["torque_grid"][1] * nominal / 2
    ceiling = max(data["config"]["torque_grid"][-1], 10.0) * nominal * 2

    def shown(bracket):
        middle = _middle(bracket)
        if middle is None:
            return None if math.isnan(bracket["low"] or 0.0) else ceiling
        return max(middle * nominal, floor)

    fig, axis = plt.subplots(figsize=(6, 5))
    markers = dict(zip(data["rows"][0]["predicted"], "os^vD", strict=False))
    for method, marker in markers.items():
        points = [(shown(row["physical"]), shown(row["predicted"][method])) for row in data["rows"]]
        points = [p for p in points if None not in p]
        if points:
            x, y = zip(*points, strict=True)
            axis.scatter(x, y, marker=marker, label=method, alpha=0.7)
    axis.plot([floor, ceiling], [floor, ceiling], color="0.5", linestyle="--", label="equal")
    axis.axhline(floor, color="0.8", linewidth=0.8)
    axis.axhline(ceiling, color="0.8", linewidth=0.8)
    axis.set_xscale("log")
    axis.set_yscale("log")
    axis.set_xlabel("PyBullet least holding finger torque [N m] (floor: 0, ceiling: none)")
    axis.set_ylabel("estimator's least finger torque [N m]")
    axis.set_title("Least finger torque per pose and load")
    axis.legend(fontsize=8)
    return fig


def _grid_outcomes(data: dict) -> str:
    nominal = data["nominal_finger_torque"]
    grid = data["config"]["torque_grid"]
    rows = []
    for row in data["rows"]:
        seen = {t["grip"]: t for t in row["trials"]}
        cells = []
        for grip in grid:
            trial = seen.get(grip)
            cells.append("-" if trial is None else trial["reason"].split(":", 1)[0])
        rows.append([row["pose"], ", ".join(f"{v:g}" for v in row["load"])] + cells)
    return markdown_table(["pose", "load [m g]"] + [f"{g * nominal:.3g} N m" for g in grid], rows)


def _grid_table(data: dict) -> str:
    nominal = data["nominal_finger_torque"]
    xs = sorted({g["x"] for g in data["lp_grid"]})
    zs = sorted({g["z"] for g in data["lp_grid"]})
    cells = {(g["x"], g["z"]): g["lp"] for g in data["lp_grid"]}

    def cell(bracket):
        middle = _middle(bracket)
        return "none in range" if middle is None else f"{middle * nominal:.3g}"

    rows = [[f"x = {x:g}"] + [cell(cells[(x, z)]) for z in zs] for x in xs]
    return markdown_table(["load"] + [f"z = {z:g}" for z in zs], rows)


def _findings(data: dict, methods: list[str]) -> list[str]:
    """Sentences computed from the rows."""
    lines = []
    rows = data["rows"]
    no_grip = [r for r in rows if r["physical"]["high"] == 0.0]
    if no_grip:
        loads = sorted({tuple(r["load"]) for r in no_grip})
        lines.append(
            f"- PyBullet holds {len(no_grip)} of {len(rows)} (pose, load) pairs with limp "
            f"fingers (0 N m), at loads {', '.join(str(list(v)) for v in loads)} m g."
        )
    broken = [r for r in rows if not r["monotone"]]
    lines.append(
        f"- Holding was monotone in the torque in {len(rows) - len(broken)} of {len(rows)} "
        "pairs (over the torque grid)"
        + (
            "; not in: "
            + ", ".join(f"pose {r['pose']} load {r['load']}" for r in broken)
            + " (their brackets are the bisection's, not a clean threshold)."
            if broken
            else "."
        )
    )
    unheld = [r for r in rows if r["physical"]["high"] is None]
    if unheld:
        lines.append(
            f"- {len(unheld)} pair(s) hold at no torque of the grid (up to "
            f"{data['config']['torque_grid'][-1]:g} x the robot file's torque)."
        )
    for method in methods:
        values = [r[method]["value"] for r in data["ratios"] if r[method]["value"] is not None]
        zero_pred = sum(1 for r in rows if r["predicted"][method]["high"] == 0.0)
        both_zero = sum(
            1
            for r in rows
            if r["predicted"][method]["high"] == 0.0 and r["physical"]["high"] == 0.0
        )
        needs_more = [
            _middle(r["predicted"][method]) * data["nominal_finger_torque"]
            for r in rows
            if r["physical"]["high"] == 0.0 and _middle(r["predicted"][method]) not in (None, 0.0)
        ]
        never = sum(
            1
            for r in rows
            if r["predicted"][method]["high"] is None and r["physical"]["high"] is not None
        )
        refused = sum(
            1
            for r in rows
            if isinstance(r["predicted"][method]["high"], float)
            and math.isnan(r["predicted"][method]["high"])
        )
        parts = []
        if values:
            parts.append(
                f"predicted / physical {min(values):.2f}-{max(values):.2f} "
                f"(median {float(np.median(values)):.2f}) over {len(values)} pair(s) with both "
                "thresholds above 0"
            )
        if zero_pred:
            parts.append(
                f"predicts support with no grip in {zero_pred} pair(s), {both_zero} of them "
                "where PyBullet also holds with limp fingers"
            )
        if needs_more:
            parts.append(
                f"asks for {min(needs_more):.3g}-{max(needs_more):.3g} N m in "
                f"{len(needs_more)} pair(s) PyBullet holds with limp fingers"
            )
        if never:
            parts.append(f"never predicts support (within its range) in {never} pair(s) that hold")
        if refused:
            parts.append(f"refused {refused} pair(s)")
        if parts:
            lines.append(f"- `{method}`: " + "; ".join(parts) + ".")
    return lines
