"""sim.limits: the Table IV scaling of force limits, against caps written out by name."""

import dataclasses

import numpy as np
import pytest

from scenes import EffectorError, ForceLimits, GripLimits, SceneConfigError
from sim.limits import grip_scale, nominal_finger_torque, scale_limits, scaled_contacts
from stability import Contact

FINGERS = ("left_hand_fingers", "right_hand_fingers")
SOLES = ("left_foot", "right_foot")
NAMES = ("left_hand", "left_hand_fingers", "right_hand_fingers", "left_foot", "right_foot",
         "body:left_lower_leg")


def _contacts(limits, caps=None):
    rng = np.random.default_rng(5)
    return [
        Contact(rng.normal(size=3), [0.0, 0.0, 1.0], 0.4,
                limits.point_cap(name) if caps is None else caps[name], name)
        for name in NAMES
    ]


def _factor(name, finger, foot):
    return finger if name in FINGERS else foot if name in SOLES else 1.0


@pytest.mark.parametrize(("finger", "foot"), [(1.0, 1.0), (0.02, 1.0), (0.4, 1.0), (2.5, 0.6)])
def test_scaled_contacts_scale_the_grip_and_the_feet(caged_scene, finger, foot):
    limits = caged_scene.force_limits
    contacts = _contacts(limits)
    scaled, caps = scaled_contacts(limits, contacts, finger=finger, foot=foot)
    expected = [c.max_force * _factor(c.effector, finger, foot) for c in contacts]
    np.testing.assert_allclose([c.max_force for c in scaled], expected, rtol=1e-12)
    assert [c.effector for c in scaled] == list(NAMES)
    nominal = caged_scene.contact_limits(contacts)
    assert "body:left_lower_leg" not in caps
    assert caps == pytest.approx({n: v * _factor(n, finger, foot) for n, v in nominal.items()},
                                 rel=1e-12)
    # scale_limits multiplies a plan's own caps by the same factors
    plan_caps = {name: 10.0 + i for i, name in enumerate(NAMES)}
    plan = _contacts(limits, plan_caps)
    by_plan, plan_limits = scale_limits(plan, {"left_hand": 50.0, "left_foot": 80.0,
                                               "right_hand_fingers": 30.0},
                                        finger=finger, foot=foot)
    np.testing.assert_allclose([c.max_force for c in by_plan],
                               [plan_caps[n] * _factor(n, finger, foot) for n in NAMES],
                               rtol=1e-12)
    assert plan_limits == pytest.approx({"left_hand": 50.0, "left_foot": 80.0 * foot,
                                         "right_hand_fingers": 30.0 * finger}, rel=1e-12)
    if finger == foot == 1.0:
        assert caps == nominal


def test_scale_limits_refuses_an_unknown_effector():
    with pytest.raises(EffectorError, match="left_hnd"):
        scale_limits([], {"left_hnd": 50.0}, finger=0.5)


def test_grip_scale_is_the_torque_over_the_robot_files(caged_scene):
    limits = caged_scene.force_limits
    assert nominal_finger_torque(limits) == 1.5  # the humanoid's robot file
    assert grip_scale(limits, None) == 1.0
    assert grip_scale(limits, 0.6) == pytest.approx(0.4)
    assert grip_scale(limits.with_finger_torque(0.75), 0.6) == pytest.approx(0.8)


def test_grip_scale_without_fingers_or_with_two_torques(caged_scene):
    limits = caged_scene.force_limits
    bare = GripLimits(fingers=0, finger_torque=0.0, effective_length=0.0, phalanx=0.0,
                      grip=200.0, phalanges=frozenset())
    fingerless = dataclasses.replace(limits, hands=dict.fromkeys(limits.hands, bare))
    assert isinstance(fingerless, ForceLimits)
    assert nominal_finger_torque(fingerless) == 0.0
    assert grip_scale(fingerless, 0.6) == 1.0
    uneven = dataclasses.replace(
        limits, hands={**limits.hands, "right_hand": limits.hands["right_hand"].scaled(2.0)}
    )
    with pytest.raises(SceneConfigError, match="finger torques"):
        grip_scale(uneven, 0.6)
