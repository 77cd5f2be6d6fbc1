"""planner.ValidityChecker: each check rejects its kind of state with a typed reason, checked
against an independent computation, and a valid IK pose passes."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from ik import StanceSolver
from planner import PlannerInputError
from planner.validity import (
    CollisionReason,
    HoldReason,
    JointLimitReason,
    StabilityReason,
    ValidityChecker,
    ompl_validity_checker,
)
from stability import Contact, evaluate

FOUR = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"
THREE = "left_hand=6,right_hand=6,right_foot=2"


@pytest.fixture(scope="module")
def pose(caged_scene):
    solution = StanceSolver(caged_scene).solve(caged_scene.parse_stance(FOUR))
    assert solution.success, solution.reason
    return solution.q


@pytest.fixture(scope="module")
def three_point(caged_scene, pose):
    return ValidityChecker(caged_scene, caged_scene.parse_stance(THREE), reference=pose)


def test_accepts_the_ik_pose(caged_scene, pose):
    for method in ("region", "lp"):
        checker = ValidityChecker(caged_scene, caged_scene.parse_stance(FOUR), reference=pose,
                                  method=method)
        assert checker.is_valid(pose)
        assert checker.explain(pose) is None
    metrics = checker.metrics(pose)
    # independent: the one-shot estimator on the scene's own contacts
    stance = caged_scene.parse_stance(FOUR)
    verdict = evaluate(caged_scene.contacts(pose, stance), caged_scene.center_of_mass(pose),
                       caged_scene.robot.mass,
                       effector_limits=caged_scene.effector_limits(stance))
    assert metrics.strength_ratio == pytest.approx(verdict.strength_ratio, rel=1e-4)
    assert metrics.clearance > 0
    assert caged_scene.is_collision_free(pose, stance=stance, margin=0.99 * metrics.clearance)


def test_rejects_a_colliding_state(caged_scene, pose, three_point):
    q = pose.copy()
    q[caged_scene.robot.joint_q_index("left_knee")] -= 0.3  # shin into the rung above
    assert not three_point.is_valid(q)
    reason = three_point.explain(q)
    assert isinstance(reason, CollisionReason)
    assert reason.first == "left_lower_leg" and reason.second == "rung_3"
    assert reason.distance == pytest.approx(caged_scene.distance(q, reason.first,
                                                                 reason.second))
    assert reason.distance < 0
    assert "left_lower_leg / rung_3" in reason.describe()


def test_rejects_an_unstable_state(caged_scene, pose):
    stance = caged_scene.parse_stance("right_foot=2")  # the body leans on the ladder
    for method in ("region", "lp"):
        checker = ValidityChecker(caged_scene, stance, reference=pose, method=method)
        assert not checker.is_valid(pose)
        reason = checker.explain(pose)
        assert isinstance(reason, StabilityReason)
        verdict = evaluate(caged_scene.contacts(pose, stance), caged_scene.center_of_mass(pose),
                           caged_scene.robot.mass,
                           effector_limits=caged_scene.effector_limits(stance))
        assert not verdict.stable
        assert reason.strength_ratio == verdict.strength_ratio
        assert reason.com_distance > 0.1
    # a finite ratio above 1: the two hands alone, the body lower than the hands
    hands = caged_scene.parse_stance("left_hand=6,right_hand=6")
    checker = ValidityChecker(caged_scene, hands, reference=pose, method="lp")
    reason = checker.explain(pose)
    verdict = evaluate(caged_scene.contacts(pose, hands), caged_scene.center_of_mass(pose),
                       caged_scene.robot.mass, effector_limits=caged_scene.effector_limits(hands))
    if verdict.stable:
        assert reason is None or not isinstance(reason, StabilityReason)
    else:
        assert isinstance(reason, StabilityReason)
        assert reason.strength_ratio == pytest.approx(verdict.strength_ratio, rel=1e-4)


def test_rejects_a_state_off_its_holds(caged_scene, pose, three_point):
    q = pose.copy()
    q[0] -= 0.004  # the whole body 4 mm back: every hold moves with it
    assert not three_point.is_valid(q)
    reason = three_point.explain(q)
    assert isinstance(reason, HoldReason)
    assert reason.position_error == pytest.approx(0.004, abs=1e-9)
    q = pose.copy()
    q[caged_scene.robot.joint_q_index("right_wrist_roll")] += 0.02
    reason = three_point.explain(q)
    assert isinstance(reason, HoldReason) and reason.limb == "right_hand"
    T_ref = caged_scene.frame_pose(pose, "right_palm")
    T = caged_scene.frame_pose(q, "right_palm")
    angle = np.linalg.norm(pin.log3(T_ref[:3, :3].T @ T[:3, :3]))
    assert reason.orientation_error == pytest.approx(angle, abs=1e-7)
    # within the tolerance: still valid
    q = pose.copy()
    q[0] -= 0.0005
    assert three_point.explain(q) is None or not isinstance(three_point.explain(q), HoldReason)


def test_rejects_a_state_past_a_joint_limit(caged_scene, pose, three_point):
    name = "left_elbow"
    index = caged_scene.robot.joint_q_index(name)
    upper = caged_scene.model.upperPositionLimit[index]
    q = pose.copy()
    q[index] = upper + 0.01
    assert not three_point.is_valid(q)
    reason = three_point.explain(q)
    assert reason == JointLimitReason(name, upper + 0.01,
                                      float(caged_scene.model.lowerPositionLimit[index]),
                                      float(upper))


def test_margin_tightens_the_collision_check(caged_scene, pose):
    stance = caged_scene.parse_stance(FOUR)
    clearance = ValidityChecker(caged_scene, stance, reference=pose).clearance(pose)
    tight = ValidityChecker(caged_scene, stance, reference=pose, margin=clearance + 0.002)
    reason = tight.explain(pose)
    assert isinstance(reason, CollisionReason)
    assert reason.distance == pytest.approx(clearance)


def test_friction_scale_checks_stability_with_less_friction(caged_scene, pose):
    """A scaled checker judges stability with every mu times the scale (checked against the
    one-shot estimator on scaled contacts) and still reports the scene's own ratio."""
    stance = caged_scene.parse_stance(THREE)
    contacts = caged_scene.contacts(pose, stance)
    limits = caged_scene.effector_limits(stance)
    com = caged_scene.center_of_mass(pose)
    full = evaluate(contacts, com, caged_scene.robot.mass, effector_limits=limits)
    # the largest scale at which the pose is unstable: scales below it must reject it
    scaled = {}
    for scale in (1.0, 0.5, 0.25):
        weaker = [Contact(c.position, c.normal, c.mu * scale, c.max_force, c.effector)
                  for c in contacts]
        scaled[scale] = evaluate(weaker, com, caged_scene.robot.mass,
                                 effector_limits=limits).strength_ratio
    assert scaled[1.0] == pytest.approx(full.strength_ratio)
    assert scaled[0.25] > 1.0 >= scaled[1.0], scaled  # the case the test needs
    for scale, ratio in scaled.items():
        for method in ("region", "lp"):
            checker = ValidityChecker(caged_scene, stance, reference=pose, method=method,
                                      friction_scale=scale)
            assert checker.strength_ratio(com) == pytest.approx(ratio, rel=1e-4)
            assert checker.metrics(pose).strength_ratio == pytest.approx(
                full.strength_ratio, rel=1e-4)
            assert checker.contacts[0].mu == contacts[0].mu
            reason = checker.explain(pose)
            if ratio > 1.0 + 1e-6:
                assert isinstance(reason, StabilityReason)
                assert reason.friction_scale == scale
                assert f"at {scale:g} mu" in reason.describe()
            elif ratio < 1.0 - 1e-6:
                assert not isinstance(reason, StabilityReason)


def test_bad_arguments(caged_scene, pose):
    stance = caged_scene.parse_stance(FOUR)
    with pytest.raises(PlannerInputError, match="method = 'hull': expected one of region, lp"):
        ValidityChecker(caged_scene, stance, reference=pose, method="hull")
    with pytest.raises(PlannerInputError, match=r"margin = -0\.01"):
        ValidityChecker(caged_scene, stance, reference=pose, margin=-0.01)
    with pytest.raises(PlannerInputError, match="stance"):
        ValidityChecker(caged_scene, FOUR, reference=pose)
    for scale in (0.0, 1.5, float("nan"), True):
        with pytest.raises(PlannerInputError, match="friction_scale"):
            ValidityChecker(caged_scene, stance, reference=pose, friction_scale=scale)
    with pytest.raises(PlannerInputError, match="checker"):
        ompl_validity_checker(object(), lambda s: s)


def test_adapter_never_raises_into_ompl(caged_scene, pose, three_point):
    adapter = ompl_validity_checker(three_point, lambda state: np.asarray(state))
    assert adapter(pose) is three_point.is_valid(pose)
    assert adapter([math.nan]) is False  # a conversion error is an invalid state


def test_ompl_example_runs():
    """examples/ompl_validity_checker.py plans someone else's OMPL problem with the checker,
    and every state of its dense path passes an independent margin-0 re-check (OMPL checks
    motions at points about 0.1 rad apart, so about one plan in forty (3 of about 125 here)
    has a state the re-check rejects; the example then plans again, up to three times)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "ompl_validity_checker.py"
    spec = importlib.util.spec_from_file_location("ompl_validity_checker_example", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    summary = module.main(time_limit=10.0)
    assert summary["states"] >= 100
    assert summary["invalid"] == []
    assert summary["min_clearance"] >= 0.0
