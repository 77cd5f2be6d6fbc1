"""The paper's four-point ladder experiment (section V, Tables III and IV), in PyBullet.

A four-point ladder pose within Table III's bounds comes from the stance IK. Bisection finds
the least finger torque at which PyBullet holds it (to 5 %, 20 % with ``--quick``), and the
limits are taken at that torque, so the robot barely holds, as in the paper (within 10 %).
At those limits the paper's convex hull (``hull``) had to have its foot and finger limits
scaled up before it predicted support (by factors of 6 to 9); a faithful force-limited
estimator (``lp``) should give a strength ratio of about 1.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from scenes import GRAVITY, Scene
from sim.engine_contacts import effector_limits as engine_limits
from sim.engine_contacts import to_contacts
from sim.errors import SimError
from sim.hold import external_wrench, hold_pose
from sim.limits import scale_limits
from sim.physics import Simulation
from sim.predict import strength_ratio
from sim.report import Progress, Report, markdown_table, no_progress
from sim.search import bisect
from sim.settings import SimSettings

logger = logging.getLogger(__name__)

STANCE = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"
#: Force on the pelvis, as a fraction of m g (backwards and up). This humanoid's hands hook
#: over the rungs, so under gravity alone its four-point pose holds with almost no grip (the
#: palms pull by their normal force); this load, like leaning out on a rope, makes the grip
#: matter as it did for the paper's robot.
LOAD = (-0.4, 0.0, 0.5)
#: The paper's Table IV rows: (foot scale, finger scale); None = foot limits unscaled.
TABLE_IV_ROWS = [
    (None, 1.0),
    (None, 2.0),
    (None, 3.0),
    (None, 4.0),
    (None, 5.0),
    (8.0, 6.0),
    (6.0, 7.0),
    (4.0, 8.0),
    (3.0, 9.0),
]
TABLE_IV_PAPER = [False, False, False, False, False, False, True, True, True]


def four_point_poses(scene: Scene, candidates: int) -> list:
    """The accepted IK candidates of the four-point stance, best first."""
    from ik import StanceSolver

    stance = scene.parse_stance(STANCE)
    solutions = StanceSolver(scene).candidates(stance, candidates)
    accepted = [s for s in solutions if s.success]
    if not accepted:
        reason = solutions[0].reason if solutions else "the IK returned no candidate"
        raise SimError(f"no accepted IK candidate for {STANCE}: {reason}")
    return accepted


def run_table4(
    scene: Scene,
    *,
    quick: bool = False,
    progress: Progress = no_progress,
    load: tuple[float, float, float] = LOAD,
) -> Report:
    """Run the experiment; ``load`` is the force on the pelvis as a fraction of m g."""
    settings = SimSettings(hold_time=1.0 if quick else 2.0)
    tolerance = 0.2 if quick else 0.05  # relative bracket on the torque
    nominal = scene.robot.limbs["left_hand"].finger_torque
    force = np.asarray(load, dtype=float) * scene.robot.mass * GRAVITY
    # The best-ranked candidate that PyBullet holds under the load at the robot file's torque
    # (the search below starts from there).
    rejected = []
    for candidate in four_point_poses(scene, 1 if quick else 4):
        check = hold_pose(
            scene,
            candidate.q,
            candidate.stance,
            settings=settings,
            evaluate_online=False,
            external_force=force,
        )
        if check.held:
            solution = candidate
            break
        rejected.append(check.reason)
    else:
        raise SimError(
            f"no accepted {STANCE} candidate holds under a load of {list(load)} m g at the "
            f"robot file's finger torque ({nominal} N m): {'; '.join(rejected)}"
        )
    stance = solution.stance
    q = solution.q
    unloaded = hold_pose(
        scene, q, stance, settings=settings, finger_torque=0.02 * nominal, evaluate_online=False
    )
    trials = []
    # PyBullet trials: both ends, then one per halving of the bracket; then the estimators.
    expected = 2 + math.ceil(math.log2(math.log(50.0) / math.log(1.0 + tolerance))) + 1

    def holds(weakening: float) -> bool:
        torque = nominal * math.exp(-weakening)
        result = hold_pose(
            scene,
            q,
            stance,
            settings=settings,
            finger_torque=torque,
            evaluate_online=False,
            external_force=force,
        )
        trials.append({"finger_torque": torque, "held": result.held, "reason": result.reason})
        progress(len(trials), expected, f"table4: PyBullet at {torque:.3f} N m")
        return result.held

    # Holding falls off as the torque drops below the robot file's (far above it, the squeeze
    # itself throws the hands off the rung at release), so bisect on log(nominal / torque)
    # from 0 (the robot file's torque) to log(50) (2 % of it).
    strong, weak = bisect(holds, 0.0, math.log(50.0), math.log(1.0 + tolerance))
    if strong is None:
        raise SimError(
            f"the four-point pose does not hold at the robot file's finger torque "
            f"({nominal} N m): {trials[-1]['reason']}"
        )
    least = nominal * math.exp(-strong)  # holds here
    barely = None if weak is None else nominal * math.exp(-weak)  # slips here
    grip = least / nominal

    contacts, limits = scale_limits(
        scene.contacts(q, stance), scene.effector_limits(stance), finger=grip
    )
    with Simulation(
        scene,
        q,
        settings=settings,
        finger_torque=least,
        closing_limbs=("left_hand", "right_hand"),
        external_force=force,
    ) as simulation:
        simulation.step(int(settings.pin_time / settings.time_step))
        engine = to_contacts(scene, simulation.contacts())
    engine_scaled, engine_caps = scale_limits(engine, engine_limits(scene, engine), finger=grip)
    com, mass = solution.com, solution.mass
    wrench = external_wrench(force, q[:3], com)
    physical = {
        source: {
            m: strength_ratio(c, lim, com, mass, m, wrench)
            for m in ("lp", "hull", "minkowski", "cone")
        }
        for source, (c, lim) in {
            "scene": (contacts, limits),
            "engine": (engine_scaled, engine_caps),
        }.items()
    }
    rows = []
    for (foot, finger), paper in zip(TABLE_IV_ROWS, TABLE_IV_PAPER, strict=True):
        scaled, scaled_limits = scale_limits(
            contacts, limits, finger=finger, foot=1.0 if foot is None else foot
        )
        rows.append(
            {
                "foot_scale": foot,
                "finger_scale": finger,
                "hull": strength_ratio(scaled, scaled_limits, com, mass, "hull", wrench) <= 1.0,
                "lp": strength_ratio(scaled, scaled_limits, com, mass, "lp", wrench) <= 1.0,
                "paper_hull": paper,
            }
        )

    def hull_supports(finger: float) -> bool:
        scaled, scaled_limits = scale_limits(contacts, limits, finger=finger)
        return strength_ratio(scaled, scaled_limits, com, mass, "hull", wrench) <= 1.0

    first_finger = bisect(lambda f: not hull_supports(f), 1.0, 10.0, 1e-3)[1]
    progress(expected, expected, "table4: estimators")
    data = {
        "stance": STANCE,
        "load": list(load),
        "candidates_rejected": rejected,
        "unloaded_at_2_percent": {"held": unloaded.held, "reason": unloaded.reason},
        "posture": solution.posture.to_dict(),
        "com": solution.com.tolist(),
        "nominal_finger_torque": nominal,
        "least_finger_torque": least,
        "slips_at": barely,
        "margin": None if barely is None else 1.0 - barely / least,
        "trials": trials,
        "strength_ratio_at_physical_limits": physical,
        "table_iv": rows,
        "hull_first_finger_scale": first_finger,
        "settings": settings.to_dict(),
    }
    return Report("table4", _markdown(data), data, {})


def _markdown(data: dict) -> str:
    posture = data["posture"]

    def fmt(value):
        if value is None:
            return "-"
        if isinstance(value, float):
            return "inf" if math.isinf(value) else ("n/a" if math.isnan(value) else f"{value:.3f}")
        return str(value)

    ratio_rows = [
        [source] + [fmt(r[m]) for m in ("lp", "minkowski", "hull", "cone")]
        for source, r in data["strength_ratio_at_physical_limits"].items()
    ]
    iv_rows = [
        [
            "-" if r["foot_scale"] is None else r["foot_scale"],
            r["finger_scale"],
            r["paper_hull"],
            r["hull"],
            r["lp"],
        ]
        for r in data["table_iv"]
    ]
    slips = data["slips_at"]
    grasps = ", ".join(f"{k} {v:.3f} m" for k, v in posture["grasp_heights"].items())
    yaws = ", ".join(f"{k} {v:.0f} deg" for k, v in posture["palm_yaws"].items())
    return "\n".join(
        [
            "# Four-point ladder stance (paper section V, Tables III and IV)",
            "",
            f"Stance {data['stance']}; torso {fmt(posture['torso_distance'])} m behind the ladder, "
            f"grasp heights {grasps}, feet {fmt(posture['foot_spacing'])} m apart, "
            f"palm yaw {yaws}.",
            "",
            (
                f"{len(data['candidates_rejected'])} better-ranked IK candidate(s) fell under the "
                "load even at the robot file's torque and were skipped. "
                if data["candidates_rejected"]
                else ""
            )
            + "Under gravity alone, at 2 % of the finger torque, PyBullet says: "
            f"{data['unloaded_at_2_percent']['reason']}. "
            f"With a load of {data['load']} m g on the pelvis (x backwards, z up), "
            f"PyBullet holds the pose with {data['least_finger_torque']:.3f} N m per finger joint"
            + (
                ""
                if slips is None
                else f" and loses it at {slips:.3f} N m ({100 * data['margin']:.0f} % less)"
            )
            + f" (the robot file's torque: {data['nominal_finger_torque']} N m). All limits below "
            "use the holding torque, so the robot barely holds, as in the paper.",
            "",
            "## Strength ratio at the physical limits",
            "",
            markdown_table(["contacts from", "lp", "minkowski", "hull", "cone"], ratio_rows),
            "",
            "A faithful force-limited estimator gives about 1 here; the paper's hull needs its "
            "limits scaled by its ratio before it predicts support.",
            "",
            "## Table IV: scaling the limits for the hull",
            "",
            markdown_table(["foot scale", "finger scale", "paper (hull)", "hull", "lp"], iv_rows),
            "",
            _hull_sentence(data["hull_first_finger_scale"]),
            "",
        ]
    )


def _hull_sentence(scale: float | None) -> str:
    """What the hull needed, against the paper's 6-9."""
    if scale is None:
        return (
            "Even with finger limits scaled by 10 (feet unscaled) the hull does not "
            "predict support (the paper: 6-9, with feet scaled too)."
        )
    if scale <= 1.0 + 1e-3:
        return (
            "The hull predicts support already at the physical limits: here a palm "
            "contact alone can apply the pull, so its linear combination does not bind "
            "(the paper's hull needed its finger limits scaled by 6-9)."
        )
    return (
        f"With feet unscaled, the hull first predicts support at a finger scale of "
        f"{scale:.3f} (the paper: 6-9, with feet scaled too)."
    )
