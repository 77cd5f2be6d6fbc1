"""The reach loop of one candidate, as explicit phases on one placo KinematicsSolver.

1. **reach**: each holding limb's pad task (soft; feet weigh more than hands, so an
   unreachable hold shows up at a hand) pulls toward its target, moved at most
   ``target_step_position`` / ``target_step_orientation`` per step; joint and velocity limits
   (``dt``), a soft collision constraint against the world and the robot itself, a posture
   task toward the start's joints and a torso task toward the candidate's distance from the
   ladder shape the rest. A reach whose worst pad error stops improving gives up.
2. **hard holds**: once every pad is within ``hard_switch_*`` the pad tasks become hard and
   the pads converge onto their targets. An infeasible step (hard pads against limits)
   makes them soft again at ``relaxed_factor`` times their weight (at most
   ``max_relaxations`` times).
3. **balance**: with the pads converged, a CoM task (horizontal axes only) pulls toward the
   aim the caller gives (the Chebyshev centre of a feasible CoM region); the torso tasks
   lighten so the CoM leads. It ends when the pose is still or after
   ``balance_iterations`` steps.
4. **settle**: if the pads ended soft, the CoM task is removed and the pose settles for
   ``settle_iterations`` steps.

Every constant comes from :class:`ik.IKOptions`. A placo error ends the loop: the result
keeps the last configuration placo accepted and the classified error.
"""

from __future__ import annotations

import enum
import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import placo

from ik.limbs import is_foot
from ik.options import IKOptions
from ik.placo_errors import PlacoSolveError, call_placo
from ik.placo_robot import PlacoRobot
from ik.targets import LadderFrame
from scenes import Stance

logger = logging.getLogger(__name__)

#: Guards divisions by a distance or angle that may be zero [m], [rad].
_TINY = 1e-12


class Phase(enum.Enum):
    """A phase of the reach loop (see the module docstring)."""

    REACH = "reach"
    HARD_HOLDS = "hard_holds"
    BALANCE = "balance"
    SETTLE = "settle"


@dataclass(frozen=True)
class PadError:
    """A pad's distance from its final target: ``limb``, ``position`` [m], ``orientation``
    [rad]."""

    limb: str
    position: float
    orientation: float


@dataclass(frozen=True, eq=False)
class IKStep:
    """One placo step, as given to ``on_step``.

    Attributes:
        phase: The phase the step was taken in.
        iteration: Step number, from 1, over all phases (steps placo took).
        q: Configuration after the step, shape (nq,) [m, -, rad] (a read-only copy).
        pad_errors: Each holding pad's error from its final target.
        com: Centre of mass after the step, shape (3,) [m].
    """

    phase: Phase
    iteration: int
    q: np.ndarray
    pad_errors: tuple[PadError, ...]
    com: np.ndarray

    def __post_init__(self) -> None:
        for name in ("q", "com"):
            array = np.array(getattr(self, name), dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @property
    def worst_position(self) -> float:
        """Largest pad position error [m] (0 without pads)."""
        return max((e.position for e in self.pad_errors), default=0.0)


@dataclass(frozen=True, eq=False)
class CoMAim:
    """Where the balance phase pulls the CoM: ``point``, shape (3,) [m] (only its
    horizontal part counts), and ``radius`` [m], its distance from the region's edge."""

    point: np.ndarray
    radius: float


@dataclass(frozen=True)
class PhaseRecord:
    """Steps taken in one phase."""

    phase: Phase
    steps: int


@dataclass(frozen=True, eq=False)
class ReachResult:
    """What the loop ended with.

    Attributes:
        q: Final configuration, shape (nq,) (the last one placo accepted), quaternion unit.
        iterations: Steps placo took over all phases (a step it failed or that was undone
            after an infeasible hard step does not count; those count against
            ``max_iterations``).
        phases: Steps per phase, in the order the phases ran.
        aim: The CoM aim of the balance phase (None if it did not run).
        pads_hard: Whether the pad tasks were hard at the end.
        relaxations: Infeasible hard steps that softened the pads.
        stalled: Whether the reach gave up because it stopped improving.
        error: The placo error that ended the loop, or None.
    """

    q: np.ndarray
    iterations: int
    phases: tuple[PhaseRecord, ...]
    aim: CoMAim | None
    pads_hard: bool
    relaxations: int
    stalled: bool
    error: PlacoSolveError | None = None


def rotation_angle(R: np.ndarray) -> float:
    """Angle of a rotation matrix, shape (3, 3) [rad]."""
    return float(np.linalg.norm(pin.log3(R)))


def step_toward(current: np.ndarray, target: np.ndarray, max_distance: float,
                max_angle: float) -> np.ndarray:
    """A pose at most ``max_distance`` [m] and ``max_angle`` [rad] from ``current`` toward
    ``target`` (both (4, 4)), along the straight line and the geodesic, shape (4, 4)."""
    offset = target[:3, 3] - current[:3, 3]
    distance = float(np.linalg.norm(offset))
    rotation = pin.log3(current[:3, :3].T @ target[:3, :3])
    angle = float(np.linalg.norm(rotation))
    fraction = min(1.0, max_distance / max(distance, _TINY), max_angle / max(angle, _TINY))
    if fraction >= 1.0:
        return target
    result = np.eye(4)
    result[:3, 3] = current[:3, 3] + fraction * offset
    result[:3, :3] = current[:3, :3] @ pin.exp3(fraction * rotation)
    return result


def upright_rotation(forward: np.ndarray) -> np.ndarray:
    """Rotation whose x is ``forward`` made horizontal and z is up, shape (3, 3)."""
    up = np.array([0.0, 0.0, 1.0])
    x = forward - np.dot(forward, up) * up
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(up, x), up])


class PlacoProblem:
    """placo's tasks for one candidate: pads, torso, posture, collisions, and the CoM.

    Args:
        placo_robot: The scene's placo robot (its state is set to ``q``).
        stance: The stance (its whitelisted collision pairs are culled away).
        pads: Holding limb -> final T_world_pad target, shape (4, 4).
        q: Start configuration, shape (nq,).
        frame: The ladder frame.
        torso_distance: Torso task's distance behind the ladder plane [m].
        finger_joints: Joints placo keeps fixed (the fingers).
        options: The IK options.
    """

    def __init__(self, placo_robot: PlacoRobot, stance: Stance, pads: Mapping[str, np.ndarray],
                 q: np.ndarray, frame: LadderFrame, torso_distance: float,
                 finger_joints: tuple[str, ...], options: IKOptions) -> None:
        self.placo_robot = placo_robot
        self.stance = stance
        self.pads = dict(pads)
        self.torso_distance = torso_distance
        self.options = options
        weights = options.weights
        scene = placo_robot.scene
        robot = placo_robot.robot
        self.robot = robot
        robot.state.q = np.array(q, dtype=float)
        robot.state.qd = np.zeros(scene.model.nv)
        robot.update_kinematics()
        solver = placo.KinematicsSolver(robot)
        solver.dt = options.dt
        solver.mask_fbase(False)
        solver.enable_joint_limits(True)
        solver.enable_velocity_limits(True)
        for joint in finger_joints:
            solver.mask_dof(joint)
        self.solver = solver
        self.pad_tasks = {}
        for limb, T in self.pads.items():
            frame_name = scene.robot.limbs[limb].pad_frame
            task = solver.add_frame_task(frame_name, T)
            self.pad_tasks[limb] = (frame_name, task)
        self.soften_pads(1.0)
        torso_target = frame.origin - torso_distance * frame.normal
        self.torso = solver.add_position_task(options.torso_frame, torso_target)
        self.torso.configure("torso_distance", "soft", weights.torso)
        self.torso.mask.set_axises("x", "custom")
        custom = np.eye(3)
        custom[0] = frame.normal
        custom[1] = frame.axis
        custom[2] = np.cross(custom[0], custom[1])
        self.torso.mask.R_custom_world = custom
        self.upright = solver.add_orientation_task(options.torso_frame,
                                                   upright_rotation(frame.forward))
        self.upright.configure("torso_orientation", "soft", weights.torso_orientation)
        posture = solver.add_joints_task()
        posture.set_joints({name: float(q[7 + k])
                            for k, name in enumerate(placo_robot.joint_names)
                            if name not in finger_joints})
        posture.configure("posture", "soft", weights.posture)
        collisions = solver.add_avoid_self_collisions_constraint()
        collisions.configure("collisions", "soft", options.collision_weight)
        collisions.self_collisions_margin = options.collision_margin
        collisions.self_collisions_trigger = (options.collision_margin
                                              + options.reach.collision_trigger)
        self.com_task = None
        self.com_aim: CoMAim | None = None

    @property
    def q(self) -> np.ndarray:
        """The current configuration, a copy, shape (nq,)."""
        return np.array(self.robot.state.q, dtype=float)

    def set_q(self, q: np.ndarray) -> None:
        self.robot.state.q = np.array(q, dtype=float)

    def soften_pads(self, factor: float) -> None:
        """Pad tasks soft, at ``factor`` times their reach weight."""
        weights = self.options.weights
        for limb, (_, task) in self.pad_tasks.items():
            weight = factor * (weights.foot if is_foot(limb) else weights.hand)
            task.configure(f"{limb}_pad", "soft", weight, weight)

    def harden_pads(self) -> None:
        for limb, (_, task) in self.pad_tasks.items():
            task.configure(f"{limb}_pad", "hard", 1.0, 1.0)

    def add_com(self, aim: CoMAim) -> None:
        """The CoM task toward ``aim``; the torso tasks lighten so the CoM leads."""
        weights = self.options.weights
        self.com_aim = aim
        self.com_task = self.solver.add_com_task(aim.point)
        self.com_task.configure("com", "soft", weights.com)
        self.com_task.mask.set_axises("xy")
        self.torso.configure("torso_distance", "soft", weights.torso_balance)
        self.upright.configure("torso_orientation", "soft", weights.torso_balance)

    def remove_com(self) -> None:
        if self.com_task is not None:
            self.solver.remove_task(self.com_task)
            self.com_task = None

    def move_targets(self) -> None:
        """Move every pad target (and the CoM's) at most one step toward its goal."""
        reach = self.options.reach
        robot = self.robot
        robot.update_kinematics()
        for limb, (frame_name, task) in self.pad_tasks.items():
            task.T_world_frame = step_toward(robot.get_T_world_frame(frame_name),
                                             self.pads[limb], reach.target_step_position,
                                             reach.target_step_orientation)
        if self.com_task is not None:
            com = robot.com_world()
            offset = self.com_aim.point - com
            offset[2] = 0.0
            length = float(np.linalg.norm(offset))
            fraction = min(1.0, reach.target_step_position / max(length, _TINY))
            self.com_task.target_world = com + offset * fraction

    def solve_step(self, phase: Phase, iteration: int) -> None:
        """One placo step; a placo error is raised as :class:`ik.placo_errors.PlacoSolveError`."""
        call_placo(lambda: self.solver.solve(True), stance=str(self.stance),
                   phase=phase.value, step=iteration)
        self.robot.update_kinematics()

    def pad_errors(self) -> tuple[PadError, ...]:
        """Each pad's error from its final target."""
        result = []
        for limb, (frame_name, _) in self.pad_tasks.items():
            T = self.robot.get_T_world_frame(frame_name)
            target = self.pads[limb]
            result.append(PadError(limb, float(np.linalg.norm(T[:3, 3] - target[:3, 3])),
                                   rotation_angle(T[:3, :3].T @ target[:3, :3])))
        return tuple(result)

    def com(self) -> np.ndarray:
        return np.array(self.robot.com_world(), dtype=float)


def run_phases(
    problem: PlacoProblem,
    aim_at: Callable[[np.ndarray], CoMAim | None],
    options: IKOptions,
    on_step: Callable[[IKStep], None] | None = None,
) -> ReachResult:
    """Run the phases of the module docstring on ``problem``.

    Args:
        problem: The candidate's placo tasks, at its start configuration.
        aim_at: Given the configuration once the pads have converged (shape (nq,)), where the
            CoM should go; None ends the loop there (no balance phase).
        options: The IK options (``max_iterations`` and ``reach``).
        on_step: Called after every accepted placo step.
    """
    reach = options.reach
    phase = Phase.REACH
    steps: dict[Phase, int] = {}
    hard, relaxed, stalled = False, 0, False
    best_reach, since_best = np.inf, 0
    still, balance_steps = 0, 0
    iterations = 0
    error: PlacoSolveError | None = None

    def record(taken_in: Phase, errors: tuple[PadError, ...]) -> None:
        nonlocal iterations
        iterations += 1
        steps[taken_in] = steps.get(taken_in, 0) + 1
        if on_step is not None:
            on_step(IKStep(taken_in, iterations, problem.q, errors, problem.com()))

    for attempt in range(1, options.max_iterations + 1):
        if attempt % reach.cull_every == 1 or reach.cull_every == 1:
            problem.placo_robot.cull_pairs(problem.q, problem.stance, reach.cull_reach)
        problem.move_targets()
        previous = problem.q
        taken_in = phase
        try:
            problem.solve_step(taken_in, iterations + 1)
        except PlacoSolveError as failure:
            if not (hard and failure.failure.recoverable):
                error = failure
                problem.set_q(previous)
                break
            # hard pads against joint or velocity limits: soft again for a while
            logger.debug("%s; pads soft again", failure)
            problem.soften_pads(options.weights.relaxed_factor)
            hard, relaxed = False, relaxed + 1
            problem.set_q(previous)
            continue
        errors = problem.pad_errors()
        worst_p = max((e.position for e in errors), default=0.0)
        worst_o = max((e.orientation for e in errors), default=0.0)
        if (not hard and relaxed < reach.max_relaxations
                and worst_p < reach.hard_switch_position
                and worst_o < reach.hard_switch_orientation):
            problem.harden_pads()
            hard = True
            if phase is Phase.REACH:
                phase = Phase.HARD_HOLDS
        converged = worst_p < reach.converged_fraction * options.position_tolerance
        balancing = problem.com_task is not None
        if not balancing and not converged:
            if worst_p < best_reach - reach.stall_distance:
                best_reach, since_best = worst_p, 0
            else:
                since_best += 1
                if since_best >= reach.stall_steps:
                    stalled = True
                    record(taken_in, errors)
                    break
        step = float(np.max(np.abs(problem.q - previous)))
        still = still + 1 if step < reach.still_step else 0
        record(taken_in, errors)
        if (hard or relaxed) and not balancing and converged:
            aim = aim_at(problem.q)
            if aim is None:
                break
            problem.add_com(aim)
            phase, still = Phase.BALANCE, 0
            continue
        if balancing:
            balance_steps += 1
            if still >= reach.still_steps or balance_steps >= reach.balance_iterations:
                break
    if error is None and problem.com_task is not None and not hard:
        # the pads went soft on the way: let them settle without the CoM's pull
        problem.remove_com()
        for _ in range(reach.settle_iterations):
            previous = problem.q
            try:
                problem.solve_step(Phase.SETTLE, iterations + 1)
            except PlacoSolveError as failure:
                error = failure
                problem.set_q(previous)
                break
            record(Phase.SETTLE, problem.pad_errors())
    q = problem.q
    q[3:7] /= np.linalg.norm(q[3:7])
    order = [p for p in Phase if p in steps]
    return ReachResult(
        q=q,
        iterations=iterations,
        phases=tuple(PhaseRecord(p, steps[p]) for p in order),
        aim=problem.com_aim,
        pads_hard=hard,
        relaxations=relaxed,
        stalled=stalled,
        error=error,
    )
