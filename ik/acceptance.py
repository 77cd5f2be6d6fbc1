"""Acceptance of a candidate, independent of placo: measure the pose, then judge it.

:func:`measure` recomputes everything from ``q`` with pinocchio and the scene (pad errors,
joint margins, clearance, contacts, the ``lp`` verdict, the Table III measures, the CoM
against a balance region); :func:`judge` is a pure function of those measurements and the
options, returning the first failure as data (:mod:`ik.failures`) or None.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ik.failures import (
    Blocked,
    BoundViolation,
    Failure,
    NoContact,
    OutsideJointLimits,
    OutsidePosture,
    PadMiss,
    PairClearance,
    Unbalanced,
    Unreachable,
    Unstable,
)
from ik.limbs import is_hand
from ik.options import IKOptions, StanceBounds
from ik.phases import rotation_angle
from ik.solution import LimbError, Posture
from ik.targets import LadderFrame
from scenes import GRAVITY, ContactExtractionError, OnRung, Scene, Stance
from stability import CoMRegion, Contact, Verdict, com_region, evaluate

#: The scene's gravity vector [m/s^2] (scenes uses standard gravity, 9.80665).
SCENE_GRAVITY = (0.0, 0.0, -GRAVITY)


@dataclass(frozen=True, eq=False)
class Measurements:
    """Everything acceptance looks at, measured at ``q``.

    Attributes:
        q: The configuration, shape (nq,).
        limb_errors: Each holding pad's error from its target.
        joint_names: Names of q[7:].
        joint_margins: Each joint's least distance from its limits, shape (n,) [rad or m]
            (negative outside).
        lower, upper: Joint limits, shape (n,).
        body_margin: Least margin over the non-finger joints [rad or m].
        close_pairs: Non-whitelisted pairs within the clearance probe, closest first.
        clearance: The least of their distances, or the probe distance [m].
        com: Centre of mass, shape (3,) [m].
        contacts: Contacts extracted at ``q`` (empty if extraction failed).
        effector_limits: Effector -> cap on its total normal force [N], for the effectors
            that touch (``scene.contact_limits``).
        verdict: ``lp`` verdict at ``com`` (None without contacts).
        contact_problem: Why extraction failed ("" when it did not).
        posture: Table III measures.
        region_outside: When unstable, the CoM's distance outside the stance's feasible CoM
            region [m] (None when that region is empty or the pose is stable).
        balance_outside: With a balance region, the CoM's signed distance outside it [m]
            (negative inside; None without one, or when it is empty).
        balance_inside: With a balance region, whether it contains the CoM (None without).
    """

    q: np.ndarray
    limb_errors: tuple[LimbError, ...]
    joint_names: tuple[str, ...]
    joint_margins: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    body_margin: float
    close_pairs: tuple[PairClearance, ...]
    clearance: float
    com: np.ndarray
    contacts: tuple[Contact, ...]
    effector_limits: dict[str, float]
    verdict: Verdict | None
    contact_problem: str
    posture: Posture
    region_outside: float | None = None
    balance_outside: float | None = None
    balance_inside: bool | None = None


def pad_errors(scene: Scene, stance: Stance, q: np.ndarray,
               pads: Mapping[str, np.ndarray]) -> tuple[LimbError, ...]:
    """Each holding limb's pad error from its target (limb -> T_world_pad, (4, 4)), by
    pinocchio FK at ``q``."""
    result = []
    for limb, T in pads.items():
        actual = scene.frame_pose(q, scene.robot.limbs[limb].pad_frame)
        result.append(LimbError(
            limb, str(stance.hold_of(limb)),
            float(np.linalg.norm(actual[:3, 3] - T[:3, 3])),
            rotation_angle(actual[:3, :3].T @ T[:3, :3]),
        ))
    return tuple(result)


def measure_posture(scene: Scene, frame: LadderFrame, hand_joint: Mapping[str, int],
                    stance: Stance, q: np.ndarray, torso_frame: str) -> Posture:
    """Table III measures of ``q``: torso distance, grasp heights, foot spacing, palm yaws."""
    model = scene.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    torso = data.oMf[scene.frame_id(torso_frame)].translation
    distance = frame.distance_behind(torso) if scene.rungs else None
    heights, yaws = {}, {}
    for limb, hold in stance.items():
        if not (is_hand(limb) and isinstance(hold, OnRung)):
            continue
        rung = scene.rung(hold.index)
        heights[limb] = float(data.oMi[hand_joint[limb]].translation[2] - rung.centre[2])
        normal = data.oMf[scene.frame_id(scene.robot.limbs[limb].pad_frame)].rotation[:, 2]
        yaws[limb] = math.degrees(math.acos(min(1.0, abs(float(np.dot(normal, rung.axis))))))
    spacing = None
    if stance.left_foot is not None and stance.right_foot is not None:
        left = data.oMf[scene.frame_id(scene.robot.limbs["left_foot"].pad_frame)]
        right = data.oMf[scene.frame_id(scene.robot.limbs["right_foot"].pad_frame)]
        spacing = abs(float(np.dot(left.translation - right.translation, frame.axis)))
    return Posture(distance, heights, spacing, yaws)


def bound_violations(posture: Posture, bounds: StanceBounds,
                     slack: float) -> tuple[BoundViolation, ...]:
    """The Table III bounds ``posture`` breaks by more than ``slack``."""
    problems = []
    low, high = bounds.torso_distance
    distance = posture.torso_distance
    if distance is not None and not low - slack <= distance <= high + slack:
        problems.append(BoundViolation("torso_distance", None, distance, low, high))
    low, high = bounds.grasp_height
    for limb, height in posture.grasp_heights.items():
        if not low - slack <= height <= high + slack:
            problems.append(BoundViolation("grasp_height", limb, height, low, high))
    for limb, yaw in posture.palm_yaws.items():
        if yaw < bounds.palm_yaw_min - slack:
            problems.append(BoundViolation("palm_yaw", limb, yaw, bounds.palm_yaw_min, None))
    return tuple(problems)


def region_distance(region: CoMRegion, com: np.ndarray) -> float | None:
    """Signed distance of ``com`` outside ``region``'s polygon [m] (negative inside; None
    when the region is empty)."""
    if region.empty:
        return None
    return float(region.polygon.signed_distance(region.frame.project(com))[0])


def measure(
    scene: Scene, stance: Stance, q: np.ndarray, pads: Mapping[str, np.ndarray],
    posture: Posture, options: IKOptions, *, balance: CoMRegion | None = None,
    body_joints: np.ndarray | None = None,
) -> Measurements:
    """Measure ``q`` for acceptance (see :class:`Measurements`).

    Args:
        scene: The scene.
        stance: The stance solved.
        q: The configuration, shape (nq,).
        pads: Limb -> T_world_pad target, shape (4, 4).
        posture: Table III measures of ``q`` (:func:`measure_posture`).
        options: Tolerances.
        balance: The region the CoM must also lie in, or None.
        body_joints: Which of q[7:] count for ``body_margin``, bool shape (n,) (all if None).
    """
    model = scene.model
    joints = q[7:]
    lower, upper = model.lowerPositionLimit[7:].copy(), model.upperPositionLimit[7:].copy()
    margins = np.minimum(joints - lower, upper - joints)
    body = margins if body_joints is None else margins[body_joints]
    close = scene.collisions(q, stance=stance, margin=options.clearance_probe)
    pairs = tuple(PairClearance(c.first, c.second, float(c.distance)) for c in close)
    clearance = pairs[0].distance if pairs else options.clearance_probe
    com = scene.center_of_mass(q)
    mass = scene.robot.mass
    limits = scene.effector_limits(stance)
    contacts, verdict, problem = (), None, ""
    try:
        contacts = tuple(scene.contacts(q, stance))
        # the caps of the effectors that touch: a palm off its rung while its fingers still
        # hook it has no contact to cap
        limits = scene.contact_limits(contacts)
        verdict = evaluate(contacts, com, mass, method="lp", effector_limits=limits,
                           gravity=SCENE_GRAVITY)
    except ContactExtractionError as error:
        problem = str(error)
    region_outside = None
    if verdict is not None and not verdict.stable:
        region = com_region(contacts, mass, effector_limits=limits, gravity=SCENE_GRAVITY,
                            tolerance=options.region_tolerance)
        region_outside = region_distance(region, com)
    balance_outside = balance_inside = None
    if balance is not None:
        balance_outside = region_distance(balance, com)
        balance_inside = bool(balance.contains(com)[0])
    return Measurements(
        q=np.array(q, dtype=float),
        limb_errors=pad_errors(scene, stance, q, pads),
        joint_names=scene.robot.joint_names,
        joint_margins=margins,
        lower=lower,
        upper=upper,
        body_margin=float(np.min(body)) if body.size else math.inf,
        close_pairs=pairs,
        clearance=float(clearance),
        com=com,
        contacts=contacts,
        effector_limits=dict(limits),
        verdict=verdict,
        contact_problem=problem,
        posture=posture,
        region_outside=region_outside,
        balance_outside=balance_outside,
        balance_inside=balance_inside,
    )


def judge(m: Measurements, options: IKOptions, *, balance_required: bool = False) -> Failure | None:
    """The first acceptance check ``m`` fails, as data, or None when it passes them all.

    In order: pads within ``position_tolerance`` / ``orientation_tolerance``; clearance at
    least ``acceptance_clearance``; joints within their limits (``bound_slack``); the Table
    III bounds; contacts for every holding limb; stable under ``lp``; and, when
    ``balance_required``, the CoM inside the balance region.
    """
    misses = sorted(
        (PadMiss(e.limb, e.hold, e.position, e.orientation) for e in m.limb_errors
         if e.position > options.position_tolerance
         or e.orientation > options.orientation_tolerance),
        key=lambda miss: -miss.position,
    )
    blocking = tuple(p for p in m.close_pairs if p.distance < options.acceptance_clearance)
    if misses:
        return Unreachable(tuple(misses), blocking[0] if blocking else None)
    if blocking:
        return Blocked(blocking[:3], options.acceptance_clearance)
    if m.joint_margins.size and float(np.min(m.joint_margins)) < -options.bound_slack:
        k = int(np.argmin(m.joint_margins))
        return OutsideJointLimits(m.joint_names[k], float(m.q[7 + k]), float(m.lower[k]),
                                  float(m.upper[k]))
    violations = bound_violations(m.posture, options.bounds, options.bound_slack)
    if violations:
        return OutsidePosture(violations)
    if m.verdict is None:
        return NoContact(m.contact_problem)
    if not m.verdict.stable:
        near_distance = options.near_collision_factor * options.collision_margin
        near = [p for p in m.close_pairs if p.distance < near_distance]
        return Unstable(m.verdict.strength_ratio, m.region_outside, near[0] if near else None)
    if balance_required and not m.balance_inside:
        return Unbalanced(m.balance_outside)
    return None
