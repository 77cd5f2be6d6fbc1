"""A FIXTURE, not a planner: a short hand-built ``rung.plan/1`` plan for the replay tests, so
they check the replay on a plan whose every step is known, independently of the planner.

One foot move on a ladder: from a four-point IK stance the foot lifts 5 cm off its rung,
swings back, up and forward over the next rung and is placed on it. The other three pads stay
on their holds: every waypoint is a damped least-squares projection (pinocchio Jacobians, the
floating base free, the fingers fixed) of the previous one toward the next point of the
foot's path, with the three holding pads' 6-D errors as hard rows. Every waypoint is then
checked the way a plan's are: holds within 1 mm, joint limits, collisions (only the moving
foot's hold whitelisted in its lift and place) and ``lp`` stability of the three-point
support; a fixture that fails a check raises instead of returning.

Times follow one declared rule (:func:`_piece_times`): each straight piece of the foot's path
starts and ends at rest with a smooth (cubic) profile whose peak speed is the slowest quantity
at the speeds of :data:`SPEEDS`.
"""

from __future__ import annotations

import itertools
import logging
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from scenes import GRAVITY, OnRung, Scene, Stance
from sim.errors import SimError
from stability import evaluate

logger = logging.getLogger(__name__)

#: Speeds of the fixture's time rule: joint [rad/s], base [m/s], moving pad [m/s].
SPEEDS = (0.5, 0.1, 0.1)
#: Shortest step between waypoints [s].
MIN_STEP = 0.02
#: Largest move of the foot's target between two waypoints [m].
PATH_STEP = 0.01
#: How far the foot lifts off its rung and is lowered onto the next [m].
LIFT = 0.05
#: How far the foot swings away from the ladder plane between the rungs [m].
BACK = 0.12
#: Weight of the null-space pull toward the blended start/goal posture per iteration [-].
POSTURE_GAIN = 0.3
#: Iterations of that pull per waypoint.
POSTURE_ITERATIONS = 5
#: Holding pads must stay within this of their start [m] (the planner's hold tolerance).
HOLD_TOLERANCE = 1e-3


@dataclass(frozen=True)
class FixtureMove:
    """Which fixture move to build: ``limb`` (a foot) from rung ``from_rung`` to
    ``to_rung``, the hands on ``hands`` and the other foot on ``from_rung``."""

    limb: str = "left_foot"
    from_rung: int = 1
    to_rung: int = 2
    hands: int = 5

    def __post_init__(self) -> None:
        if self.limb not in ("left_foot", "right_foot"):
            raise SimError(f"FixtureMove.limb = {self.limb!r}: expected left_foot or right_foot")


def _stance(holds: dict[str, int | None]) -> Stance:
    return Stance(**{limb: None if i is None else OnRung(i) for limb, i in holds.items()})


def _plan_stance(holds: dict[str, int | None]):
    from planner.plan_file import PlanHold, PlanStance

    return PlanStance({limb: None if i is None else PlanHold(i) for limb, i in holds.items()})


class _Projector:
    """Damped least squares on the body joints and the base, holding pads as hard rows."""

    def __init__(self, scene: Scene, holding: list[str], moving: str) -> None:
        self.scene = scene
        self.model = scene.model
        self.data = self.model.createData()
        robot = scene.robot
        self.holding = [scene.frame_id(robot.limbs[limb].pad_frame) for limb in holding]
        self.moving = scene.frame_id(robot.limbs[moving].pad_frame)
        fingers = {j for limb in robot.limbs.values() for f in limb.fingers for j in f}
        columns = list(range(6))
        for name in robot.joint_names:
            if name not in fingers:
                columns.append(6 + robot.joint_q_index(name) - 7)
        self.columns = np.array(columns)
        self.lower = self.model.lowerPositionLimit.copy()
        self.upper = self.model.upperPositionLimit.copy()

    def _error(self, q, frame, target) -> np.ndarray:
        current = self.data.oMf[frame]
        error = pin.log6(current.actInv(pin.SE3(target)))
        return error.vector

    def project(self, q: np.ndarray, holds: list[np.ndarray], target: np.ndarray,
                posture: np.ndarray | None = None) -> np.ndarray:
        q = q.copy()
        for iteration in range(50):
            pin.forwardKinematics(self.model, self.data, q)
            pin.updateFramePlacements(self.model, self.data)
            pin.computeJointJacobians(self.model, self.data, q)
            rows, errors = [], []
            for frame, T in zip(self.holding, holds, strict=True):
                rows.append(pin.getFrameJacobian(self.model, self.data, frame, pin.LOCAL))
                errors.append(self._error(q, frame, T))
            J_hold = np.vstack(rows)[:, self.columns]
            e_hold = np.concatenate(errors)
            J_move = pin.getFrameJacobian(self.model, self.data, self.moving, pin.LOCAL)[
                :, self.columns
            ]
            e_move = self._error(q, self.moving, target)
            if (np.max(np.abs(e_hold)) < 1e-7 and np.max(np.abs(e_move)) < 1e-6
                    and (posture is None or iteration >= POSTURE_ITERATIONS)):
                break
            # hard rows first (Gauss-Newton on the holds), the moving pad in their null space
            J_pinv = np.linalg.pinv(J_hold, rcond=1e-6)
            step = J_pinv @ e_hold
            N = np.eye(len(self.columns)) - J_pinv @ J_hold
            A = J_move @ N
            damping = 1e-4
            A_pinv = A.T @ np.linalg.inv(A @ A.T + damping * np.eye(6))
            step += N @ A_pinv @ (e_move - J_move @ step)
            if posture is not None:
                # the rest of the freedom pulls toward the posture (base and body joints)
                N_all = N @ (np.eye(len(self.columns)) - A_pinv @ A)
                pull = pin.difference(self.model, q, posture)[self.columns]
                step += POSTURE_GAIN * N_all @ pull
            velocity = np.zeros(self.model.nv)
            velocity[self.columns] = step
            q = pin.integrate(self.model, q, velocity)
            q[7:] = np.clip(q[7:], self.lower[7:], self.upper[7:])
        return q


def _piece_times(qs: list[np.ndarray], pads: list[np.ndarray]) -> list[float]:
    """Times of one straight piece of the path, from 0 [s]: the piece starts and ends at
    rest and follows s(tau) = 3 tau^2 - 2 tau^3 (continuous velocity, no impulse at its
    corners), its peak speed the slowest of :data:`SPEEDS` (each step at least
    :data:`MIN_STEP` at constant speed)."""
    joint_speed, base_speed, pad_speed = SPEEDS
    constant = [0.0]
    for k in range(1, len(qs)):
        a, b = qs[k - 1], qs[k]
        constant.append(constant[-1] + max(
            float(np.max(np.abs(b[7:] - a[7:]))) / joint_speed,
            float(np.linalg.norm(b[:3] - a[:3])) / base_speed,
            float(np.linalg.norm(pads[k] - pads[k - 1])) / pad_speed,
            MIN_STEP,
        ))
    total = constant[-1]
    duration = 1.5 * total  # the profile's peak speed is 1.5 times its mean
    tau = np.linspace(0.0, 1.0, 2001)
    progress = 3 * tau**2 - 2 * tau**3
    return [float(duration * np.interp(c / total, progress, tau)) for c in constant]


def foot_move_plan(move: FixtureMove | None = None, *, scene_name: str = "ladder_caged",
                   overrides: tuple[str, ...] = (), start_q: np.ndarray | None = None):
    """The fixture plan of one foot move (see the module docstring) in the scene
    ``scene_name`` with ``overrides`` (``--set`` strings); returns a ``planner.Plan``."""
    from ik import IKOptions, LadderFrame, StanceSolver, foot_target
    from planner.plan_file import Plan, PlanMove, Segment, Waypoint
    from scenes.validation import to_table

    scene = Scene.load(scene_name, overrides=list(overrides))
    move = FixtureMove() if move is None else move
    other = "right_foot" if move.limb == "left_foot" else "left_foot"
    start = {"left_hand": move.hands, "right_hand": move.hands, move.limb: move.from_rung,
             other: move.from_rung}
    end = {**start, move.limb: move.to_rung}
    support = {**start, move.limb: None}
    start_stance, support_stance = _stance(start), _stance(support)
    if start_q is None:
        solver = StanceSolver(scene)
        solution = solver.candidates(start_stance, 4)[0]
        if not solution.success:
            raise SimError(f"fixture: no IK for {start_stance}: {solution.reason}")
        start_q = solution.q
    q = scene.robot.check_configuration(start_q).copy()
    goal = StanceSolver(scene).solve(_stance(end), seed_q=q)
    if not goal.success:
        raise SimError(f"fixture: no IK for {_stance(end)}: {goal.reason}")
    goal_q = goal.q
    holding = [limb for limb, _ in support_stance.items()]
    projector = _Projector(scene, holding, move.limb)
    holds = [scene.frame_pose(q, scene.robot.limbs[limb].pad_frame) for limb in holding]
    frame = LadderFrame.of(scene)
    T_start = scene.frame_pose(q, scene.robot.limbs[move.limb].pad_frame)
    T_goal = foot_target(scene, move.limb, OnRung(move.to_rung), frame, IKOptions())
    up = np.array([0.0, 0.0, 1.0])
    back = -frame.normal * BACK
    corners = {
        "lift": [T_start[:3, 3], T_start[:3, 3] + LIFT * up],
        "swing": [T_start[:3, 3] + LIFT * up, T_start[:3, 3] + LIFT * up + back,
                  T_goal[:3, 3] + LIFT * up + back, T_goal[:3, 3] + LIFT * up],
        "place": [T_goal[:3, 3] + LIFT * up, T_goal[:3, 3]],
    }
    whitelist = {"lift": move.from_rung, "swing": None, "place": move.to_rung}
    mass = scene.robot.mass
    limits = scene.effector_limits(support_stance)
    segments = []
    clock = 0.0
    total = sum(np.linalg.norm(b - a) for points in corners.values()
                for a, b in itertools.pairwise(points))
    progress = 0.0
    for kind, points in corners.items():
        qs, pads = [q.copy()], [points[0]]
        times = [clock]
        rotation = T_start[:3, :3] if kind == "lift" else T_goal[:3, :3]
        for a, b in itertools.pairwise(points):
            first = len(qs) - 1
            count = max(1, int(np.ceil(np.linalg.norm(b - a) / PATH_STEP)))
            for k in range(1, count + 1):
                target = np.eye(4)
                target[:3, :3] = rotation
                target[:3, 3] = a + (b - a) * k / count
                fraction = progress / total
                progress += np.linalg.norm(b - a) / count
                posture = pin.interpolate(scene.model, start_q, goal_q, fraction)
                qs.append(projector.project(qs[-1], holds, target, posture))
                pads.append(target[:3, 3])
            piece = _piece_times(qs[first:], pads[first:])
            offset = times[-1]
            times.extend(offset + t for t in piece[1:])
        q = qs[-1]
        clock = times[-1]
        checked = support_stance
        if whitelist[kind] is not None:
            checked = support_stance.with_hold(move.limb, OnRung(whitelist[kind]))
        waypoints = []
        for k, (q_k, t_k) in enumerate(zip(qs, times, strict=True)):
            contacts = scene.contacts(q_k, support_stance)
            com = scene.center_of_mass(q_k)
            verdict = evaluate(contacts, com, mass, method="lp", effector_limits=limits,
                               gravity=(0.0, 0.0, -GRAVITY), allow_unused_limits=True)
            close = scene.collisions(q_k, stance=checked, margin=0.2)
            clearance = close[0].distance if close else 0.2
            pair = f": {close[0].first} - {close[0].second}" if close else ""
            _check(scene, q_k, holds, holding, verdict.strength_ratio, clearance, pair, kind, k)
            waypoints.append(Waypoint(t=t_k, q=q_k, com=com,
                                      strength_ratio=verdict.strength_ratio,
                                      clearance=clearance, contacts=tuple(contacts)))
        segments.append(Segment(kind=kind, moving_limb=move.limb, stance=0,
                                support=_plan_stance(support),
                                whitelist=_plan_stance({move.limb: whitelist[kind]}),
                                effector_limits=limits, waypoints=tuple(waypoints)))
    ratios = [w.strength_ratio for s in segments for w in s.waypoints]
    clearances = [w.clearance for s in segments for w in s.waypoints]
    plan_move = PlanMove(limb=move.limb, from_stance=0, to_stance=1,
                         segments=(0, len(segments) - 1), planning_time=0.0,
                         max_strength_ratio=max(ratios), min_clearance=min(clearances))
    return Plan(
        scene=scene_name,
        overrides=tuple(overrides),
        parameters=to_table(scene.config),
        mass=mass,
        joint_names=scene.robot.joint_names,
        stances=(_plan_stance(start), _plan_stance(end)),
        segments=tuple(segments),
        moves=(plan_move,),
    )


def _check(scene, q, holds, holding, ratio, clearance, pair, kind, index) -> None:
    where = f"fixture {kind} waypoint {index}"
    for limb, T in zip(holding, holds, strict=True):
        actual = scene.frame_pose(q, scene.robot.limbs[limb].pad_frame)
        error = float(np.linalg.norm(actual[:3, 3] - T[:3, 3]))
        if error > HOLD_TOLERANCE:
            raise SimError(f"{where}: {limb} is {error * 1e3:.2f} mm off its hold")
    model = scene.model
    if np.any(q[7:] < model.lowerPositionLimit[7:] - 1e-9) or np.any(
        q[7:] > model.upperPositionLimit[7:] + 1e-9
    ):
        raise SimError(f"{where}: a joint is past its limits")
    if not ratio <= 1.0:
        raise SimError(f"{where}: lp strength ratio {ratio:.3f} > 1 (unstable)")
    if clearance < 0.0:
        raise SimError(f"{where}: in collision ({clearance * 1e3:.1f} mm{pair})")
