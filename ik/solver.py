"""Whole-body stance IK: placo with the floating base free, then checks independent of placo.

One candidate runs in two phases on one placo KinematicsSolver:

1. Reach: each holding limb's pad frame task (soft, high weight; feet weigh more than hands,
   so an unreachable hold shows up at the hand) pulls toward its target, with joint and
   velocity limits (``solver.dt``), a soft collision constraint against the world and the
   robot itself, a posture task, and a torso task toward the candidate's distance from the
   ladder. Once every pad is within 1 cm, the pad tasks become hard.
2. Balance: the contacts at that pose give the stance's force-limited feasible CoM polygon
   (:func:`stability.com_region`); a CoM task aims at its Chebyshev centre until the pose
   settles.

The result is then re-checked with pinocchio and the scene's own collision checker: pad
errors, clearance, joint limits, contact extraction and the ``lp`` verdict.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
import placo

from ik.bounds import IKOptions
from ik.com_target import chebyshev_centre
from ik.errors import IKInputError, IKSolverError
from ik.fingers import FingerCloser
from ik.placo_robot import PlacoRobot
from ik.solution import CandidateSpec, LimbError, Posture, StanceSolution
from ik.targets import (
    SIDE,
    GraspShape,
    LadderFrame,
    foot_target,
    grasp_angle,
    hand_pad_pose,
    lateral,
    rung_point,
)
from scenes import GRAVITY, ContactExtractionError, OnRung, Scene, Stance
from stability import com_region, evaluate

logger = logging.getLogger(__name__)

#: The scene's gravity vector [m/s^2] (scenes uses standard gravity, 9.80665).
SCENE_GRAVITY = (0.0, 0.0, -GRAVITY)

#: Pairs farther apart than this are not reported by the clearance probe [m].
CLEARANCE_PROBE = 0.2
#: Pad errors below which the pad tasks turn hard [m], [rad].
HARD_SWITCH = (0.01, 0.1)
#: Largest move of a pad task's target per step [m], [rad]: placo does not limit the
#: floating base's velocity, so far targets would throw the body through obstacles.
TARGET_STEP = (0.03, 0.06)
#: The reach gives up when the worst pad error has not dropped by STALL[0] [m] in
#: STALL[1] steps.
STALL = (1e-3, 60)
#: Most steps of the balance phase (the CoM task) after the pads have converged.
BALANCE_ITERATIONS = 40
#: Steps between two culls of placo's collision pairs.
CULL_EVERY = 5
#: Reach the culled bounding boxes are inflated by [m].
CULL_REACH = 0.25
#: Weights of the soft tasks.
WEIGHTS = {"foot": 1000.0, "hand": 300.0, "com": 10.0, "torso": 1.0, "torso_orientation": 1.0,
           "torso_balance": 0.05, "posture": 0.05}


def default_candidates(count: int, options: IKOptions) -> list[CandidateSpec]:
    """``count`` candidate variations: torso distances and grasp heights inside the Table III
    ranges, hand positions along the rungs, and different seeds (crouch, wrist twist)."""
    if not isinstance(count, int) or count < 1:
        raise IKInputError(f"candidate count = {count!r}: expected an integer >= 1")
    low, high = options.bounds.torso_distance
    g_low, g_high = options.bounds.grasp_height
    torso = [0.40, 0.35, 0.45, 0.30, 0.50]
    grasp = [0.25, 0.1, 0.35, 0.2, 0.3]
    crouch = [0.2, 0.3, 0.1, 0.25, 0.15]
    twist = [2.0, 1.6, 1.2, 1.8, 1.4]
    offset = [0.0, 0.02, -0.02, 0.03, -0.03]
    result = []
    for k in range(count):
        t = torso[k % 5] + 0.02 * (k // 5)
        result.append(CandidateSpec(
            index=k,
            torso_distance=float(np.clip(t, low, high)),
            grasp_height=float(g_low + grasp[k % 5] * (g_high - g_low)),
            crouch=crouch[k % 5],
            wrist_twist=twist[k % 5],
            hand_offset=offset[k % 5],
        ))
    return result


def score(solution_values: dict) -> float:
    """Ranking score of a candidate (higher is better) from its ``strength_ratio`` [-],
    ``clearance`` [m] and ``joint_limit_margin`` [rad]:
    ``(1 - ratio) + 2 min(clearance, 0.05) + 0.5 min(margin, 0.2)``, minus 10 on failure."""
    ratio = solution_values["strength_ratio"]
    value = (1.0 - min(ratio, 10.0)) + 2.0 * min(solution_values["clearance"], 0.05)
    value += 0.5 * min(solution_values["joint_limit_margin"], 0.2)
    if not solution_values["success"]:
        value -= 10.0
    return float(value)


def _rotation_angle(R: np.ndarray) -> float:
    return float(np.linalg.norm(pin.log3(R)))


def _step_toward(current: np.ndarray, target: np.ndarray) -> np.ndarray:
    """A pose at most :data:`TARGET_STEP` from ``current`` toward ``target``, (4, 4)."""
    offset = target[:3, 3] - current[:3, 3]
    distance = float(np.linalg.norm(offset))
    rotation = pin.log3(current[:3, :3].T @ target[:3, :3])
    angle = float(np.linalg.norm(rotation))
    fraction = min(1.0, TARGET_STEP[0] / max(distance, 1e-12), TARGET_STEP[1] / max(angle, 1e-12))
    if fraction >= 1.0:
        return target
    result = np.eye(4)
    result[:3, 3] = current[:3, 3] + fraction * offset
    result[:3, :3] = current[:3, :3] @ pin.exp3(fraction * rotation)
    return result


def _yaw_rotation(forward: np.ndarray) -> np.ndarray:
    up = np.array([0.0, 0.0, 1.0])
    x = forward - np.dot(forward, up) * up
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(up, x), up])


class StanceSolver:
    """Solves stances in one scene; owns a placo robot built for it (not thread-safe).

    Args:
        scene: The scene (its robot, world, holds and limits).
        options: Bounds and tuning.
    """

    def __init__(self, scene: Scene, options: IKOptions | None = None) -> None:
        self.scene = scene
        self.options = options or IKOptions()
        if not isinstance(self.options, IKOptions):
            raise IKInputError(f"options must be an IKOptions, got {self.options!r}")
        scene.frame_id(self.options.torso_frame)  # raises UnknownFrameError
        self.placo = PlacoRobot(scene)
        self.frame = LadderFrame.of(scene)
        model = scene.model
        self.model = model
        self.data = model.createData()
        robot = scene.robot
        q0 = robot.neutral()
        pin.forwardKinematics(model, self.data, q0)
        pin.updateFramePlacements(model, self.data)
        self.hand_joint: dict[str, int] = {}
        self.T_pad_hand: dict[str, np.ndarray] = {}
        self.closers: dict[str, FingerCloser] = {}
        for name, limb in robot.limbs.items():
            if not name.endswith("hand"):
                continue
            pad = scene.frame_id(limb.pad_frame)
            joint = int(model.frames[pad].parentJoint)
            self.hand_joint[name] = joint
            self.T_pad_hand[name] = (
                self.data.oMf[pad].inverse() * self.data.oMi[joint]
            ).homogeneous
            if limb.is_hand:
                self.closers[name] = FingerCloser(scene, name)
        self.finger_joints = tuple(
            joint for limb in robot.limbs.values() for finger in limb.fingers for joint in finger
        )
        self.leg_length = float(-min(
            self.data.oMf[scene.frame_id(robot.limbs[f].pad_frame)].translation[2]
            for f in ("left_foot", "right_foot")
        ))
        self.lower = model.lowerPositionLimit[7:].copy()
        self.upper = model.upperPositionLimit[7:].copy()
        #: joints whose distance from their limits is scored (fingers are set by closing)
        self.body_joints = np.array(
            [name not in self.finger_joints for name in robot.joint_names], dtype=bool
        )

    # -- targets -----------------------------------------------------------------------------

    def targets(self, stance: Stance, spec: CandidateSpec) -> dict[str, np.ndarray]:
        """Limb -> T_world_pad target, shape (4, 4), for the holding limbs."""
        result = {}
        for limb, hold in stance.items():
            if limb.endswith("foot"):
                result[limb] = foot_target(self.scene, limb, hold, self.frame, self.options)
                continue
            if not isinstance(hold, OnRung):
                raise IKInputError(
                    f"stance {stance}: {limb} = {hold}: hands can only hold rungs"
                )
            rung = self.scene.rung(hold.index)
            along = lateral(limb, hold, self.options, spec.hand_offset)
            point = rung_point(rung, along, self.frame, limb)
            angle = grasp_angle(rung, self.frame, self.T_pad_hand[limb], self.options.palm_line,
                                spec.grasp_height)
            result[limb] = hand_pad_pose(point, rung, self.frame,
                                         GraspShape(angle, self.options.palm_line))
        return result

    def seed(self, stance: Stance, targets: dict[str, np.ndarray], spec: CandidateSpec):
        """A heuristic start: the pelvis behind the ladder at the candidate's torso distance,
        legs crouched, holding arms raised with twisted wrists, free arms low, shape (nq,).
        Joint names are the built-in humanoid's; a robot without them starts from zero."""
        robot = self.scene.robot
        frame = self.frame
        rotation = _yaw_rotation(frame.forward)
        feet = [T[2, 3] for limb, T in targets.items() if limb.endswith("foot")]
        hands = [T[2, 3] for limb, T in targets.items() if limb.endswith("hand")]
        L = self.leg_length
        if feet:
            foot_z = max(feet)
            low, high = foot_z + 0.5 * L, foot_z + 0.95 * L
            z = low + spec.crouch * (high - low)
            if hands:
                z = float(np.clip(min(hands) - (0.4 + 0.4 * spec.crouch) * L, low, high))
        else:
            z = min(hands) - 0.8 * L
        origin = frame.origin - spec.torso_distance * frame.normal
        position = np.array([origin[0], origin[1], z])
        quaternion = pin.Quaternion(rotation).coeffs()  # x, y, z, w
        values: dict[str, float] = {}
        for side in ("left", "right"):
            sign = SIDE[f"{side}_hand"]
            values.update({f"{side}_hip_pitch": -0.7, f"{side}_knee": 1.4,
                           f"{side}_ankle_pitch": -0.7})
            if stance.hold_of(f"{side}_hand") is not None:
                values.update({
                    f"{side}_shoulder_pitch": -2.4,
                    f"{side}_elbow": -0.6,
                    f"{side}_wrist_yaw": sign * spec.wrist_twist,
                    f"{side}_wrist_pitch": 0.6,
                })
            else:
                values.update({f"{side}_shoulder_pitch": -0.2, f"{side}_elbow": -1.8})
        values = {name: v for name, v in values.items() if name in robot.joint_names}
        return robot.configuration(values, base_position=position,
                                   base_quaternion_xyzw=quaternion)

    # -- solve -------------------------------------------------------------------------------

    def solve(
        self,
        stance: Stance,
        seed_q: np.ndarray | None = None,
        spec: CandidateSpec | None = None,
    ) -> StanceSolution:
        """Solve one candidate of ``stance``; failures come back with a reason.

        Args:
            stance: Which limb holds what (checked against the scene).
            seed_q: Start configuration, shape (nq,); the heuristic seed if None. The IK is
                local: the seed should be collision-free.
            spec: The candidate's variation; the first default candidate if None.
        """
        start = time.perf_counter()
        self.scene.check_stance(stance)
        if not stance.items():
            raise IKInputError(f"stance {stance!s}: no limb holds anything")
        spec = spec or default_candidates(1, self.options)[0]
        targets = self.targets(stance, spec)
        fingers: dict[str, float] = {}
        for limb, T in targets.items():
            if limb in self.closers:
                hold = stance.hold_of(limb)
                fingers.update(self.closers[limb].close(
                    T @ self.T_pad_hand[limb], self.scene.rung(hold.index),
                    self.options.finger_gap))
        if seed_q is None:
            q = self.seed(stance, targets, spec)
        else:
            q = self.scene.robot.check_configuration(seed_q).copy()
        for joint in self.finger_joints:
            q[self.scene.robot.joint_q_index(joint)] = fingers.get(joint, 0.0)
        if not self.scene.is_collision_free(q, stance=stance):
            # placo's collision constraint is local: it cannot pull a body back out
            logger.warning("stance %s: the %s start is in collision; the result may stay so",
                           stance, "given" if seed_q is not None else "heuristic")
        try:
            q, iterations, com_target, radius = self._run_placo(stance, targets, q, spec)
        except RuntimeError as error:
            raise IKSolverError(f"placo failed on stance {stance}: {error}") from error
        return self._check(stance, targets, q, spec, iterations, com_target, radius,
                           time.perf_counter() - start)

    def _run_placo(self, stance, targets, q, spec):
        options = self.options
        robot = self.placo.robot
        robot.state.q = q.copy()
        robot.state.qd = np.zeros(self.model.nv)
        robot.update_kinematics()
        solver = placo.KinematicsSolver(robot)
        solver.dt = options.dt
        solver.mask_fbase(False)
        solver.enable_joint_limits(True)
        solver.enable_velocity_limits(True)
        for joint in self.finger_joints:
            solver.mask_dof(joint)
        pad_tasks = {}
        for limb, T in targets.items():
            frame = self.scene.robot.limbs[limb].pad_frame
            task = solver.add_frame_task(frame, T)
            weight = WEIGHTS["foot" if limb.endswith("foot") else "hand"]
            task.configure(f"{limb}_pad", "soft", weight, weight)
            pad_tasks[limb] = (frame, task)
        torso_target = self.frame.origin - spec.torso_distance * self.frame.normal
        torso = solver.add_position_task(options.torso_frame, torso_target)
        torso.configure("torso_distance", "soft", WEIGHTS["torso"])
        torso.mask.set_axises("x", "custom")
        custom = np.eye(3)
        custom[0] = self.frame.normal
        custom[1] = self.frame.axis
        custom[2] = np.cross(custom[0], custom[1])
        torso.mask.R_custom_world = custom
        upright = solver.add_orientation_task(options.torso_frame,
                                              _yaw_rotation(self.frame.forward))
        upright.configure("torso_orientation", "soft", WEIGHTS["torso_orientation"])
        posture = solver.add_joints_task()
        posture.set_joints({name: float(q[7 + k])
                            for k, name in enumerate(self.placo.joint_names)
                            if name not in self.finger_joints})
        posture.configure("posture", "soft", WEIGHTS["posture"])
        collisions = solver.add_avoid_self_collisions_constraint()
        collisions.configure("collisions", "soft", options.collision_weight)
        collisions.self_collisions_margin = options.collision_margin
        collisions.self_collisions_trigger = options.collision_margin + 0.05

        hard, relaxed = False, 0
        com_task = None
        com_target, radius = None, 0.0
        settled = balance = stalled = 0
        best_reach = np.inf
        iterations = 0
        for iterations in range(1, options.max_iterations + 1):
            if iterations % CULL_EVERY == 1:
                self.placo.cull_pairs(robot.state.q, stance, CULL_REACH)
            robot.update_kinematics()
            for limb, (frame, task) in pad_tasks.items():
                task.T_world_frame = _step_toward(robot.get_T_world_frame(frame), targets[limb])
            if com_task is not None:
                com = robot.com_world()
                offset = com_target - com
                offset[2] = 0.0
                length = float(np.linalg.norm(offset))
                com_task.target_world = com + offset * min(1.0, TARGET_STEP[0] / max(length, 1e-12))
            previous = robot.state.q.copy()
            try:
                solver.solve(True)
            except RuntimeError as error:
                if not hard or "Infeasible" not in str(error):
                    raise
                # hard pads against joint or velocity limits: relax them for a while
                logger.debug("stance %s step %d: %s; pads soft again", stance, iterations, error)
                for limb, (_, task) in pad_tasks.items():
                    weight = 10 * WEIGHTS["foot" if limb.endswith("foot") else "hand"]
                    task.configure(f"{limb}_pad", "soft", weight, weight)
                hard, relaxed = False, relaxed + 1
                robot.state.q = previous
                continue
            robot.update_kinematics()
            worst_p, worst_o = 0.0, 0.0
            for limb, (frame, _) in pad_tasks.items():
                T = robot.get_T_world_frame(frame)
                worst_p = max(worst_p, float(np.linalg.norm(T[:3, 3] - targets[limb][:3, 3])))
                worst_o = max(worst_o, _rotation_angle(T[:3, :3].T @ targets[limb][:3, :3]))
            if (not hard and relaxed < 3 and worst_p < HARD_SWITCH[0]
                    and worst_o < HARD_SWITCH[1]):
                for limb, (_, task) in pad_tasks.items():
                    task.configure(f"{limb}_pad", "hard", 1.0, 1.0)
                hard = True
            converged = worst_p < 0.1 * options.position_tolerance
            if com_task is None and not converged:
                # give up on a reach that has stopped improving
                if worst_p < best_reach - STALL[0]:
                    best_reach, stalled = worst_p, 0
                else:
                    stalled += 1
                    if stalled >= STALL[1]:
                        break
            if (hard or relaxed) and com_task is None and converged:
                com_target, radius = self._com_target(stance, robot.state.q)
                if com_target is not None:
                    com_task = solver.add_com_task(com_target)
                    com_task.configure("com", "soft", WEIGHTS["com"])
                    com_task.mask.set_axises("xy")
                    # let the CoM lead: the torso keeps only a light pull to its distance
                    torso.configure("torso_distance", "soft", WEIGHTS["torso_balance"])
                    upright.configure("torso_orientation", "soft", WEIGHTS["torso_balance"])
                else:
                    break
            step = float(np.max(np.abs(robot.state.q - previous)))
            settled = settled + 1 if step < 2e-4 else 0
            if com_task is not None:
                balance += 1
                if settled >= 3 or balance >= BALANCE_ITERATIONS:
                    break
        if com_task is not None and not hard:
            # the pads went soft on the way: let them settle without the CoM's pull
            solver.remove_task(com_task)
            for _ in range(BALANCE_ITERATIONS):
                robot.update_kinematics()
                solver.solve(True)
                iterations += 1
        q = np.array(robot.state.q, dtype=float)
        q[3:7] /= np.linalg.norm(q[3:7])
        return q, iterations, com_target, radius

    def _com_target(self, stance: Stance, q: np.ndarray):
        """The Chebyshev centre of the feasible CoM polygon at ``q``'s contacts (lifted to
        the current CoM height), and its distance to the edge; (None, 0) if there is none."""
        q = np.array(q, dtype=float)
        q[3:7] /= np.linalg.norm(q[3:7])
        try:
            contacts = self.scene.contacts(q, stance)
        except ContactExtractionError as error:
            logger.info("no CoM target: %s", error)
            return None, 0.0
        region = com_region(contacts, self.scene.robot.mass,
                            effector_limits=self.scene.effector_limits(stance),
                            gravity=SCENE_GRAVITY, tolerance=self.options.region_tolerance)
        if region.empty:
            logger.info("stance %s holds no CoM at these contacts", stance)
            return None, 0.0
        centre = chebyshev_centre(region.polygon)
        target = region.frame.lift(centre.point[None, :])[0]
        return target, centre.radius

    # -- checks ------------------------------------------------------------------------------

    def _posture(self, stance: Stance, q: np.ndarray) -> Posture:
        scene = self.scene
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        torso = self.data.oMf[scene.frame_id(self.options.torso_frame)].translation
        distance = self.frame.distance_behind(torso) if scene.rungs else None
        heights, yaws = {}, {}
        for limb, hold in stance.items():
            if not (limb.endswith("hand") and isinstance(hold, OnRung)):
                continue
            rung = scene.rung(hold.index)
            heights[limb] = float(self.data.oMi[self.hand_joint[limb]].translation[2]
                                  - rung.centre[2])
            normal = self.data.oMf[scene.frame_id(scene.robot.limbs[limb].pad_frame)].rotation[:, 2]
            yaws[limb] = math.degrees(math.acos(min(1.0, abs(float(np.dot(normal, rung.axis))))))
        spacing = None
        if stance.left_foot is not None and stance.right_foot is not None:
            left = self.data.oMf[scene.frame_id(scene.robot.limbs["left_foot"].pad_frame)]
            right = self.data.oMf[scene.frame_id(scene.robot.limbs["right_foot"].pad_frame)]
            spacing = abs(float(np.dot(left.translation - right.translation, self.frame.axis)))
        return Posture(distance, heights, spacing, yaws)

    def _outside_bounds(self, posture: Posture) -> list[str]:
        """Which Table III bounds ``posture`` breaks, in words (empty when none)."""
        bounds = self.options.bounds
        problems = []
        low, high = bounds.torso_distance
        distance = posture.torso_distance
        if distance is not None and not low - 1e-6 <= distance <= high + 1e-6:
            problems.append(f"torso {distance:.3f} m from the ladder plane, expected "
                            f"{low}-{high} m")
        low, high = bounds.grasp_height
        for limb, height in posture.grasp_heights.items():
            if not low - 1e-6 <= height <= high + 1e-6:
                problems.append(f"{limb} grasp point {height:.3f} m above its rung, expected "
                                f"{low}-{high} m")
        for limb, yaw in posture.palm_yaws.items():
            if yaw < bounds.palm_yaw_min - 1e-6:
                problems.append(f"{limb} palm yaw {yaw:.1f} deg from the rung axis, expected "
                                f">= {bounds.palm_yaw_min} deg")
        return problems

    def _check(self, stance, targets, q, spec, iterations, com_target, radius, elapsed):
        scene, options = self.scene, self.options
        limb_errors = []
        for limb, T in targets.items():
            actual = scene.frame_pose(q, scene.robot.limbs[limb].pad_frame)
            limb_errors.append(LimbError(
                limb, str(stance.hold_of(limb)),
                float(np.linalg.norm(actual[:3, 3] - T[:3, 3])),
                _rotation_angle(actual[:3, :3].T @ T[:3, :3]),
            ))
        joints = q[7:]
        margins = np.minimum(joints - self.lower, self.upper - joints)
        violation = float(np.min(margins))
        margin = float(np.min(margins[self.body_joints]))
        close = scene.collisions(q, stance=stance, margin=CLEARANCE_PROBE)
        clearance = close[0].distance if close else CLEARANCE_PROBE
        closest = (close[0].first, close[0].second) if close else None
        com = scene.center_of_mass(q)
        mass = scene.robot.mass
        limits = scene.effector_limits(stance)
        contacts, verdict, contact_problem = (), None, ""
        try:
            contacts = tuple(scene.contacts(q, stance))
            verdict = evaluate(contacts, com, mass, method="lp", effector_limits=limits,
                               gravity=SCENE_GRAVITY)
        except ContactExtractionError as error:
            contact_problem = str(error)
        posture = self._posture(stance, q)
        outside = self._outside_bounds(posture)
        failure, reason = None, ""
        unreached = [e for e in limb_errors if e.position > options.position_tolerance
                     or e.orientation > options.orientation_tolerance]
        blocking = [c for c in close if c.distance < options.acceptance_clearance]
        if unreached:
            failure = "unreachable"
            parts = [
                f"{e.limb} could not reach {_describe_hold(e.hold)}: {e.position * 1e3:.1f} mm "
                f"short, {e.orientation:.3f} rad off"
                for e in sorted(unreached, key=lambda e: -e.position)
            ]
            reason = "; ".join(parts)
            if blocking:
                reason += (f" (closest collision: {blocking[0].first} / {blocking[0].second} at "
                           f"{blocking[0].distance * 1e3:.1f} mm)")
        elif blocking:
            failure = "collision"
            reason = "; ".join(
                f"{c.first} / {c.second} at {c.distance * 1e3:.2f} mm clearance (need "
                f"{options.acceptance_clearance * 1e3:.0f} mm)" for c in blocking[:3]
            )
        elif violation < -1e-6:
            failure = "joint_limits"
            k = int(np.argmin(margins))
            reason = (f"joint {self.placo.joint_names[k]} = {joints[k]:.4f} rad is outside "
                      f"[{self.lower[k]:.3f}, {self.upper[k]:.3f}]")
        elif outside:
            failure = "posture"
            reason = "outside the Table III bounds: " + "; ".join(outside)
        elif verdict is None:
            failure = "no_contact"
            reason = contact_problem
        elif not verdict.stable:
            failure = "unstable"
            ratio = verdict.strength_ratio
            shown = f"{ratio:.3f}" if math.isfinite(ratio) else "inf"
            reason = (f"reachable but unstable: lp strength ratio {shown} > 1 (every force "
                      f"limit would have to grow by that factor)")
            region = com_region(contacts, mass, effector_limits=limits, gravity=SCENE_GRAVITY,
                                tolerance=options.region_tolerance)
            if region.empty:
                reason += "; the stance's feasible CoM region is empty at these contacts"
            else:
                outside = float(region.polygon.signed_distance(region.frame.project(com))[0])
                reason += (f"; the CoM is {outside * 1e3:.0f} mm outside the feasible CoM "
                           "region")
                near = [c for c in close if c.distance < 2.0 * options.collision_margin]
                if near:
                    reason += (f"; the collision constraint holds {near[0].first} / "
                               f"{near[0].second} at {near[0].distance * 1e3:.0f} mm")
        values = {"strength_ratio": verdict.strength_ratio if verdict else math.inf,
                  "clearance": clearance, "joint_limit_margin": margin,
                  "success": failure is None}
        return StanceSolution(
            stance=stance,
            success=failure is None,
            failure=failure,
            reason=reason,
            q=q,
            joint_names=self.placo.joint_names,
            com=com,
            mass=mass,
            contacts=contacts,
            effector_limits=limits,
            verdict=verdict,
            com_target=com_target,
            com_region_radius=radius,
            clearance=float(clearance),
            closest_pair=closest,
            limb_errors=tuple(limb_errors),
            joint_limit_margin=margin,
            posture=posture,
            score=score(values),
            candidate=spec,
            iterations=iterations,
            solve_time=elapsed,
        )

    def candidates(
        self, stance: Stance, count: int = 4, seed_q: np.ndarray | None = None,
        specs: Sequence[CandidateSpec] | None = None,
    ) -> list[StanceSolution]:
        """Solve ``count`` candidates (or ``specs``) and return them best first."""
        specs = list(specs) if specs is not None else default_candidates(count, self.options)
        solutions = [self.solve(stance, seed_q, spec) for spec in specs]
        return sorted(solutions, key=lambda s: -s.score)


def _describe_hold(hold: str) -> str:
    return "the ground" if hold == "ground" else f"rung {hold}"


def solve_stance(
    scene: Scene,
    stance: Stance | str,
    seed_q: np.ndarray | None = None,
    *,
    candidates: int = 1,
    options: IKOptions | None = None,
    solver: StanceSolver | None = None,
) -> StanceSolution:
    """Solve a stance: the best of ``candidates`` ranked candidates.

    Args:
        scene: The scene.
        stance: A :class:`scenes.Stance` or a stance string
            (``left_hand=6,right_hand=6,left_foot=2,right_foot=2``).
        seed_q: Start configuration, shape (nq,), or None for the heuristic seed.
        candidates: How many variations to try [-].
        options: Bounds and tuning (ignored when ``solver`` is given).
        solver: A :class:`StanceSolver` to reuse (it caches placo's model).
    """
    solver = solver or StanceSolver(scene, options)
    if isinstance(stance, str):
        stance = scene.parse_stance(stance)
    return solver.candidates(stance, candidates, seed_q)[0]
