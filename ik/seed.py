"""Where a solve starts: the robot file's seed posture placed behind the ladder, or the
caller's own configuration (a warm start).

The heuristic seed takes the robot file's ``[seed]`` table (joint name -> value; see
:mod:`scenes.robot_file`): its ``joints`` always, and per hand its ``holding`` values when the
hand holds a rung or its ``free`` values when it holds nothing; the candidate's
``wrist_twist`` sets the magnitude of the hand's ``twist_joint`` (keeping the sign the table
gives it). Joints the table does not name start at 0, fingers included. The pelvis stands
behind the ladder at the candidate's torso distance, facing it, at a height set by the
candidate's crouch between fractions of the leg length (:class:`ik.SeedOptions`).

A warm start (:func:`warm_start`) is the caller's configuration exactly, base and every joint,
except the finger joints of each holding hand that closes on a rung for this solve (a hand not
already on its hold in that configuration): those take their closed angles. Fingers of free
hands and of hands already on their holds keep the caller's values.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pinocchio as pin

from ik.errors import IKInputError
from ik.limbs import HANDS, is_foot, is_hand
from ik.options import IKOptions
from ik.targets import LadderFrame
from scenes import Scene, Stance
from scenes.robot_file import SeedPosture

#: Largest departure of a warm start's quaternion norm from 1 [-] (rounding, not a rotation).
_UNIT_NORM_TOLERANCE = 1e-6


def _yaw_rotation(forward: np.ndarray) -> np.ndarray:
    """Rotation whose x is ``forward`` made horizontal and z is up, shape (3, 3)."""
    up = np.array([0.0, 0.0, 1.0])
    x = forward - np.dot(forward, up) * up
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(up, x), up])


def check_seed_posture(scene: Scene) -> SeedPosture:
    """The robot file's seed posture, every joint it names checked against the robot.

    Raises:
        IKInputError: naming the robot file, the key and the valid joints.
    """
    robot = scene.robot
    posture = robot.description.config.seed
    tables = {"seed.joints": posture.joints}
    for hand in HANDS:
        arm = getattr(posture, hand)
        tables[f"seed.{hand}.holding"] = arm.holding
        tables[f"seed.{hand}.free"] = arm.free
    names = set(robot.joint_names)
    for key, pairs in tables.items():
        for joint, value in pairs:
            if joint not in names:
                raise IKInputError.for_field(
                    f"{key}.{joint}", value,
                    f"a key naming a joint the robot has: {', '.join(robot.joint_names)}",
                    source=str(robot.description.source),
                )
    return posture


def seed_joints(posture: SeedPosture, stance: Stance, wrist_twist: float) -> dict[str, float]:
    """Joint name -> seed value [rad or m] for ``stance`` with a candidate's ``wrist_twist``
    [rad] (the magnitude of each holding arm's twist joint)."""
    values = dict(posture.joints)
    for hand in HANDS:
        arm = getattr(posture, hand)
        if stance.hold_of(hand) is not None:
            holding = dict(arm.holding)
            if arm.twist_joint:
                holding[arm.twist_joint] = math.copysign(wrist_twist, holding[arm.twist_joint])
            values.update(holding)
        else:
            values.update(dict(arm.free))
    return values


def pelvis_height(pads: Mapping[str, np.ndarray], leg_length: float, crouch: float,
                  options: IKOptions) -> float:
    """Seed height of the base [m] from the pad targets (limb -> T_world_pad, (4, 4)), the
    leg length [m] and the candidate's crouch [-]."""
    seed = options.seed
    feet = [T[2, 3] for limb, T in pads.items() if is_foot(limb)]
    hands = [T[2, 3] for limb, T in pads.items() if is_hand(limb)]
    if not feet:
        return float(min(hands) - seed.hands_only * leg_length)
    foot_z = max(feet)
    low, high = foot_z + seed.low * leg_length, foot_z + seed.high * leg_length
    if not hands:
        return float(low + crouch * (high - low))
    below = (seed.below_hands + seed.below_hands_crouch * crouch) * leg_length
    return float(np.clip(min(hands) - below, low, high))


def heuristic_seed(
    scene: Scene, frame: LadderFrame, posture: SeedPosture, stance: Stance,
    pads: Mapping[str, np.ndarray], spec, leg_length: float, options: IKOptions,
) -> np.ndarray:
    """The heuristic start for candidate ``spec`` (a :class:`ik.CandidateSpec`), shape (nq,)."""
    origin = frame.origin - spec.torso_distance * frame.normal
    z = pelvis_height(pads, leg_length, spec.crouch, options)
    quaternion = pin.Quaternion(_yaw_rotation(frame.forward)).coeffs()  # x, y, z, w
    return scene.robot.configuration(
        seed_joints(posture, stance, spec.wrist_twist),
        base_position=np.array([origin[0], origin[1], z]),
        base_quaternion_xyzw=quaternion,
    )


def warm_start(scene: Scene, seed_q, fingers: Mapping[str, float]) -> np.ndarray:
    """The caller's configuration ``seed_q`` (shape (nq,)) as the start, with only the
    ``fingers`` given (joint -> angle [rad], the hands that close on a new hold) changed."""
    q = scene.robot.check_configuration(seed_q).copy()
    norm = float(np.linalg.norm(q[3:7]))
    if not abs(norm - 1.0) <= _UNIT_NORM_TOLERANCE:
        raise IKInputError.for_field(
            "seed_q[3:7]", q[3:7].tolist(),
            f"a unit quaternion (x, y, z, w), not of norm {norm:.6g}",
        )
    for joint, angle in fingers.items():
        q[scene.robot.joint_q_index(joint)] = angle
    return q
