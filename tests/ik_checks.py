"""Independent re-checks of stance IK results: pinocchio FK and hold geometry for the pads,
the scene's collision checker, an LP on the contact forces themselves (scipy, not the
pyramid-edge weights stability/ uses), the feasible CoM polygon, and the Table III measures."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import linprog

from ik import StanceBounds
from scenes import FEET, HANDS, Effector, OnRung, Scene
from stability import com_region, evaluate

GRAVITY = 9.80665




def pad_frame(scene: Scene, q: np.ndarray, limb: str) -> np.ndarray:
    model = scene.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    frame = model.getFrameId(scene.robot.limbs[limb].pad_frame)
    return data.oMf[frame].homogeneous


def check_pads(scene: Scene, stance, q: np.ndarray) -> None:
    """Every holding pad lies on its hold, from pinocchio FK and the hold's geometry alone."""
    for limb, hold in stance.items():
        T = pad_frame(scene, q, limb)
        normal, origin = T[:3, 2], T[:3, 3]
        hx, hy = 0.5 * scene.robot.limbs[limb].pad_size
        if not isinstance(hold, OnRung):
            assert abs(origin[2]) <= 1e-3
            assert math.acos(min(1.0, normal[2])) <= 0.01
            continue
        rung = scene.rung(hold.index)
        # the rung axis is parallel to the pad face and one radius beneath it
        assert abs(float(np.dot(normal, rung.axis))) <= math.sin(0.01)
        depth = float(np.dot(origin - rung.centre, normal))
        assert depth == pytest.approx(rung.radius, abs=1e-3)
        # the rung's contact line crosses the pad rectangle, within the rails
        local = T[:3, :3].T @ (rung.centre - origin)
        direction = T[:3, :3].T @ rung.axis
        if abs(direction[1]) > 0.9:  # line along the pad's y: check its x offset
            assert abs(local[0] - direction[0] / direction[1] * local[1]) <= hx
        else:
            assert abs(local[1] - direction[1] / direction[0] * local[0]) <= hy
        along = float(np.dot(origin - rung.centre, rung.axis))
        assert abs(along) <= rung.half_length
        if limb in FEET:
            assert math.acos(min(1.0, normal[2])) <= 0.01  # sole flat


def force_lp_feasible(contacts, com, mass, limits) -> bool:
    """Static equilibrium with friction pyramids and force caps, by scipy's LP on the
    contact forces themselves (not the pyramid-edge weights stability/ uses)."""
    n = len(contacts)
    A_eq = np.zeros((6, 3 * n))
    for k, contact in enumerate(contacts):
        A_eq[:3, 3 * k:3 * k + 3] = np.eye(3)
        r = contact.position - com
        A_eq[3:, 3 * k:3 * k + 3] = np.array(
            [[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]]
        )
    b_eq = np.r_[0.0, 0.0, mass * GRAVITY, 0.0, 0.0, 0.0]
    rows, bounds = [], []
    for k, contact in enumerate(contacts):
        normal = contact.normal
        t1 = np.cross(normal, [1.0, 0.0, 0.0])
        if np.linalg.norm(t1) < 0.5:
            t1 = np.cross(normal, [0.0, 1.0, 0.0])
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(normal, t1)
        for tangent in (t1, -t1, t2, -t2):
            row = np.zeros(3 * n)
            row[3 * k:3 * k + 3] = tangent - contact.mu * normal
            rows.append(row)
            bounds.append(0.0)
        row = np.zeros(3 * n)
        row[3 * k:3 * k + 3] = -normal
        rows.append(row)
        bounds.append(0.0)
        row = np.zeros(3 * n)
        row[3 * k:3 * k + 3] = normal
        rows.append(row)
        bounds.append(contact.max_force)
    for effector, cap in limits.items():
        row = np.zeros(3 * n)
        for k, contact in enumerate(contacts):
            if contact.effector == effector:
                row[3 * k:3 * k + 3] = contact.normal
        rows.append(row)
        bounds.append(cap)
    result = linprog(np.zeros(3 * n), A_ub=np.array(rows), b_ub=np.array(bounds),
                     A_eq=A_eq, b_eq=b_eq, bounds=[(None, None)] * (3 * n), method="highs")
    return result.status == 0


def check_accepted(scene: Scene, solution) -> None:
    q = solution.q
    stance = solution.stance
    assert solution.success, solution.reason
    assert solution.failure is None and solution.reason == ""
    # joint names follow the scene's model; limits hold
    assert solution.joint_names == scene.robot.joint_names
    lower, upper = scene.model.lowerPositionLimit[7:], scene.model.upperPositionLimit[7:]
    assert np.all(q[7:] >= lower - 1e-9) and np.all(q[7:] <= upper + 1e-9)
    assert np.linalg.norm(q[3:7]) == pytest.approx(1.0, abs=1e-9)
    # pads on their holds (pinocchio FK + hold geometry) and the reported errors
    check_pads(scene, stance, q)
    for error in solution.limb_errors:
        assert error.position <= 1e-3 and error.orientation <= 0.01
    assert {e.limb for e in solution.limb_errors} == {limb for limb, _ in stance.items()}
    # clearance by the scene's checker, outside the stance's whitelisted pairs
    assert scene.is_collision_free(q, stance=stance, margin=0.01)
    assert not scene.collisions(q, stance=stance, margin=0.01)
    assert solution.clearance >= 0.01
    # CoM and contacts recomputed; stable by our LP and by an independent scipy LP
    com = scene.center_of_mass(q)
    np.testing.assert_allclose(solution.com, com, atol=1e-9)
    contacts = scene.contacts(q, stance)
    assert len(contacts) == len(solution.contacts)
    assert {Effector.parse(c.effector).limb for c in contacts} == {
        limb for limb, _ in stance.items()}
    limits = scene.effector_limits(stance)
    verdict = evaluate(contacts, com, scene.robot.mass, method="lp", effector_limits=limits,
                       gravity=(0.0, 0.0, -GRAVITY))
    assert verdict.stable
    assert verdict.strength_ratio == pytest.approx(solution.verdict.strength_ratio, rel=1e-6)
    assert force_lp_feasible(contacts, com, scene.robot.mass, limits)
    # and inside the feasible CoM polygon built by iterative projection
    region = com_region(contacts, scene.robot.mass, effector_limits=limits,
                        gravity=(0.0, 0.0, -GRAVITY), tolerance=1e-3)
    assert region.contains(com)[0]


def check_table_iii(scene: Scene, solution) -> None:
    """Table III measures from FK: torso distance, grasp height, foot spacing, palm yaw."""
    bounds = StanceBounds()
    model, data = scene.model, scene.model.createData()
    pin.framesForwardKinematics(model, data, solution.q)
    torso = data.oMf[model.getFrameId("torso")].translation
    # the ladder plane through the rung axes, from the first and last rung alone
    first, last = scene.rungs[0], scene.rungs[-1]
    normal = np.cross(last.centre - first.centre, first.axis)
    normal /= np.linalg.norm(normal)
    distance = abs(float(np.dot(torso - first.centre, normal)))
    assert bounds.torso_distance[0] <= distance <= bounds.torso_distance[1]
    assert solution.posture.torso_distance == pytest.approx(distance, abs=1e-9)
    for limb, hold in solution.stance.items():
        if limb not in HANDS:
            continue
        wrist = data.oMf[model.getFrameId(limb)].translation  # the hand link = wrist frame
        height = wrist[2] - scene.rung(hold.index).centre[2]
        assert bounds.grasp_height[0] - 1e-6 <= height <= bounds.grasp_height[1]
        normal = data.oMf[model.getFrameId(scene.robot.limbs[limb].pad_frame)].rotation[:, 2]
        axis = scene.rung(hold.index).axis
        assert math.degrees(math.acos(abs(float(np.dot(normal, axis))))) >= bounds.palm_yaw_min
    if solution.stance.left_foot and solution.stance.right_foot:
        left = data.oMf[model.getFrameId("left_sole")].translation
        right = data.oMf[model.getFrameId("right_sole")].translation
        axis = scene.rungs[0].axis if scene.rungs else np.array([0.0, 1.0, 0.0])
        spacing = abs(float(np.dot(left - right, axis)))
        assert spacing == pytest.approx(bounds.foot_spacing, abs=1e-3)
