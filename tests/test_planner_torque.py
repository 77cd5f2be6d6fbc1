"""Torque need (planner.torque): the LP's distribution against an independent balance of
forces and moments, its joint torques against a per-limb wrench computation on the pads'
frame Jacobians, its optimum against another distribution's torques and against scaled
limits, and its refusals."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from ik import StanceSolver
from planner.errors import PlannerError
from planner.torque import TorqueModel, torque_need
from stability import Contact
from stability.distribution import distribute_forces

START = "left_hand=4,right_hand=4,left_foot=ground,right_foot=ground"
THREE = "left_hand=4,right_hand=4,right_foot=ground"


@pytest.fixture(scope="module")
def model(caged_scene):
    return TorqueModel(caged_scene)


@pytest.fixture(scope="module", params=[START, THREE])
def posture(caged_scene, request):
    stance = caged_scene.parse_stance(request.param)
    solution = StanceSolver(caged_scene).solve(stance)
    assert solution.success, solution.reason
    contacts = caged_scene.contacts(solution.q, stance)
    return solution.q, contacts, caged_scene.effector_limits(stance)


def _limb_torques(scene, q, contacts, forces) -> dict[str, float]:
    """g(q) - sum_limbs J_pad^T W_limb on the body joints, each limb's contact forces summed
    into one wrench at its pad frame (a different route from the LP's per-point Jacobians)."""
    model = scene.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    tau = pin.computeGeneralizedGravity(model, data, q).copy()
    limb_of = {e: limb for limb in scene.robot.limbs for e in scene.limb_effectors(limb)}
    for limb in {limb_of[c.effector] for c in contacts}:
        frame = scene.frame_id(scene.robot.limbs[limb].pad_frame)
        origin = data.oMf[frame].translation
        force, moment = np.zeros(3), np.zeros(3)
        for contact, f in zip(contacts, forces, strict=True):
            if limb_of[contact.effector] == limb:
                force += f
                moment += np.cross(np.asarray(contact.position) - origin, f)
        J = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
        tau -= J[:3].T @ force + J[3:].T @ moment
    return {name: tau[model.joints[model.getJointId(name)].idx_v]
            for name in scene.robot.joint_names}


def test_the_distribution_balances_gravity(caged_scene, model, posture):
    q, contacts, limits = posture
    need = torque_need(model, q, contacts, limits)
    assert 0.0 < need.share < 1.0
    weight = np.array([0.0, 0.0, -caged_scene.robot.mass * 9.80665])
    com = caged_scene.center_of_mass(q)
    positions = np.array([c.position for c in contacts])
    np.testing.assert_allclose(need.forces.sum(axis=0), -weight, atol=1e-6)
    moments = np.cross(positions - com, need.forces).sum(axis=0)
    np.testing.assert_allclose(moments, np.zeros(3), atol=1e-6)
    # every force inside its pyramid: friction within mu of its normal component
    for contact, force in zip(contacts, need.forces, strict=True):
        normal = float(np.dot(force, contact.normal))
        tangential = np.linalg.norm(force - normal * np.asarray(contact.normal))
        assert normal >= -1e-9 and tangential <= contact.mu * normal + 1e-6


def test_its_torques_are_the_limbs_wrenches_through_the_pads(caged_scene, model, posture):
    q, contacts, limits = posture
    need = torque_need(model, q, contacts, limits)
    expected = _limb_torques(caged_scene, q, contacts, need.forces)
    for name, torque in need.torques.items():
        assert torque == pytest.approx(expected[name], abs=1e-6), name
    shares = {n: abs(t) / model.limits[model.joints.index(n)] for n, t in need.torques.items()}
    assert need.joint == max(shares, key=shares.get)
    assert need.share == pytest.approx(max(shares.values()))


def test_no_other_distribution_needs_less(caged_scene, model, posture):
    """The least-norm distribution (stability.distribution) is another way to hold the
    posture: its largest torque share is at least the LP's."""
    q, contacts, limits = posture
    need = torque_need(model, q, contacts, limits)
    other = distribute_forces(contacts, caged_scene.center_of_mass(q), caged_scene.robot.mass,
                              effector_limits=limits, allow_unused_limits=True)
    assert other is not None
    torques = _limb_torques(caged_scene, q, other.contacts, other.forces)
    share = max(abs(torques[n]) / model.limits[i] for i, n in enumerate(model.joints))
    assert need.share <= share + 1e-9


def test_halving_every_limit_doubles_the_need(caged_scene, posture):
    q, contacts, limits = posture
    full = torque_need(TorqueModel(caged_scene), q, contacts, limits)
    weak = TorqueModel(caged_scene)
    weak.limits = weak.limits * 0.5
    assert torque_need(weak, q, contacts, limits).share == pytest.approx(2.0 * full.share,
                                                                         rel=1e-6)


def test_a_support_that_cannot_balance_needs_inf(caged_scene, model, posture):
    q, contacts, _ = posture
    hands = [c for c in contacts if "hand" in c.effector]
    capped = {"left_hand": 1.0, "right_hand": 1.0, "left_hand_fingers": 1.0,
              "right_hand_fingers": 1.0}
    need = torque_need(model, q, hands, capped)
    assert math.isinf(need.share) and need.forces is None and need.joint is None


def test_a_contact_of_no_limb_is_refused(model, posture):
    q, contacts, limits = posture
    stray = Contact(position=contacts[0].position, normal=contacts[0].normal, mu=0.4,
                    max_force=100.0, effector="torso")
    with pytest.raises(PlannerError, match="torso"):
        torque_need(model, q, [*contacts, stray], limits)


def test_a_simplex_without_a_verdict_falls_back_to_the_interior_point_method(
        model, posture, monkeypatch):
    """HiGHS's simplex can stop with "model status unknown" (status 4) near infeasibility;
    the interior-point method then gives the answer, the same as the simplex's when it has
    one."""
    from types import SimpleNamespace

    from planner import torque

    q, contacts, limits = posture
    expected = torque_need(model, q, contacts, limits).share
    real = torque.linprog
    methods = []

    def first_without_verdict(*args, method, **kwargs):
        methods.append(method)
        if len(methods) == 1:
            return SimpleNamespace(status=4, message="model status unknown", x=None)
        return real(*args, method=method, **kwargs)

    monkeypatch.setattr(torque, "linprog", first_without_verdict)
    assert torque_need(model, q, contacts, limits).share == pytest.approx(expected, rel=1e-5)
    assert methods == ["highs", "highs-ipm"]
