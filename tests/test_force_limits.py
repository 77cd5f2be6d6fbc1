"""Force limits: typed effectors and their caps, checked against the paper's numbers computed
here from the robot file and the URDF (not through ForceLimits)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from types import SimpleNamespace

import numpy as np
import pytest
import tomllib

from scenes import (
    FINGERS_SUFFIX,
    LIMBS,
    Effector,
    EffectorError,
    ForceLimits,
    LimitsConfig,
    Part,
    Scene,
    SceneConfigError,
    StanceError,
)
from scenes.robot_file import BUILTIN_ROBOTS
from stability import Contact

G = 9.80665  # standard gravity [m/s^2], written out: the paper's kgF


@pytest.fixture(scope="module")
def robot_file() -> dict:
    with open(BUILTIN_ROBOTS["humanoid"], "rb") as file:
        return tomllib.load(file)


@pytest.fixture(scope="module")
def weight(caged_scene) -> float:
    """m g from the URDF's inertials, summed here (not pinocchio's total mass)."""
    root = ET.fromstring(caged_scene.robot.description.urdf_text)
    mass = sum(float(link.find("inertial/mass").get("value")) for link in root.iter("link"))
    return mass * G


def test_caps_follow_the_papers_numbers(caged_scene, robot_file, weight):
    limits = caged_scene.force_limits
    assert limits.weight == pytest.approx(weight, rel=1e-12)
    for hand in ("left_hand", "right_hand"):
        spec = robot_file["limbs"][hand]
        n_f, tau_f, length = len(spec["fingers"]), spec["finger_torque"], \
            spec["finger_effective_length"]
        assert (n_f, tau_f) == (3, 1.5)
        # Eq 7: n_f tau_f / L_f, the paper's 12 kgF grip per hand at 1.5 N m
        assert limits.effector_cap(Effector(hand, Part.FINGERS)) == pytest.approx(
            n_f * tau_f / length, rel=1e-12)
        assert limits.effector_cap(f"{hand}_fingers") == pytest.approx(12.0 * G, rel=1e-3)
        assert limits.point_cap(Effector(hand, Part.FINGERS)) == pytest.approx(tau_f / length)
        # the palm: 0.5 m g per point and in total
        assert limits.effector_cap(hand) == pytest.approx(0.5 * weight, rel=1e-12)
        assert limits.point_cap(hand) == pytest.approx(0.5 * weight, rel=1e-12)
    for foot in ("left_foot", "right_foot"):
        assert limits.effector_cap(foot) == pytest.approx(2.0 * weight, rel=1e-12)
        assert limits.point_cap(Effector(foot, Part.SOLE)) == pytest.approx(2.0 * weight)
    # a body contact: points capped like a foot point, the total uncapped
    assert limits.point_cap("body:left_lower_leg") == pytest.approx(2.0 * weight)
    assert limits.effector_cap("body:left_lower_leg") is None
    assert limits.finger_torque == 1.5


def test_stance_limits_are_plain_names_and_numbers(caged_scene, weight):
    stance = caged_scene.parse_stance("left_hand=6,right_foot=2")
    limits = caged_scene.effector_limits(stance)
    assert limits == {
        "left_hand": pytest.approx(0.5 * weight),
        "left_hand_fingers": pytest.approx(3 * 1.5 / 0.03824),
        "right_foot": pytest.approx(2.0 * weight),
    }
    assert all(type(name) is str and type(cap) is float for name, cap in limits.items())
    assert caged_scene.force_limits.effector_limits(["left_hand", "right_foot"]) == limits


def test_the_scene_delegates_to_its_force_limits(caged_scene):
    limits = caged_scene.force_limits
    assert caged_scene.force_limits is limits  # built once
    for limb in LIMBS:
        assert caged_scene.limb_effectors(limb) == tuple(
            e.name for e in limits.limb_effectors(limb))
        for link in caged_scene.robot.limbs[limb].contact_links:
            assert caged_scene.point_force_limit(limb, link) == limits.point_cap(
                limits.link_effector(link))
    with pytest.raises(StanceError, match="a body contact has no cap"):
        caged_scene.effector_force_limit("body:torso")


def test_links_belong_to_their_effectors(caged_scene):
    limits = caged_scene.force_limits
    assert limits.link_effector("left_finger2_distal") == Effector("left_hand", Part.FINGERS)
    assert limits.link_effector("left_palm") == Effector("left_hand", Part.PALM)
    assert limits.link_effector("right_sole") == Effector("right_foot", Part.SOLE)
    assert limits.link_effector("left_lower_leg") == Effector.body("left_lower_leg")
    # with the limb given, any non-phalanx link counts for the limb's own part
    assert limits.link_effector("torso", "left_hand") == Effector("left_hand", Part.PALM)
    assert limits.link_effector("right_finger1_proximal", "right_hand").part is Part.FINGERS


def test_hand_max_force_replaces_eq_7(weight):
    scene = Scene.load("flat_ground", ["limits.hand_max_force=250.0",
                                       "limits.palm_weight_factor=0.25"])
    limits = scene.force_limits
    assert limits.effector_cap("right_hand_fingers") == 250.0
    assert limits.effector_cap("right_hand") == pytest.approx(0.25 * weight)
    # a phalanx keeps tau_f / L_f
    assert limits.point_cap("right_hand_fingers") == pytest.approx(1.5 / 0.03824)


def _old_scale(contacts, caps, finger, foot):
    """The string-suffix rule sim/limits.py applied, written out independently."""

    def factor(name):
        if name.endswith(FINGERS_SUFFIX):
            return finger
        return foot if name in ("left_foot", "right_foot") else 1.0

    return ([c.max_force * factor(c.effector) for c in contacts],
            {name: cap * factor(name) for name, cap in caps.items()})


@pytest.mark.parametrize(("finger", "foot"), [(0.5, 1.0), (0.02, 1.0), (1.3, 0.7)])
def test_scaling_matches_the_finger_torque_rule(caged_scene, finger, foot):
    limits = caged_scene.force_limits
    rng = np.random.default_rng(3)
    names = ["left_hand", "left_hand_fingers", "right_hand_fingers", "left_foot",
             "right_foot", "body:left_lower_leg"]
    contacts = [
        Contact(rng.normal(size=3), [0.0, 0.0, 1.0], 0.5, limits.point_cap(name), name)
        for name in names
    ]
    caps = limits.contact_limits(contacts)
    assert "body:left_lower_leg" not in caps and len(caps) == 5
    scaled = limits.scaled(finger=finger, foot=foot)
    expected_points, expected_caps = _old_scale(contacts, caps, finger, foot)
    np.testing.assert_allclose([c.max_force for c in scaled.recap(contacts)], expected_points,
                               rtol=1e-12)
    assert scaled.contact_limits(contacts) == pytest.approx(expected_caps, rel=1e-12)
    assert limits.effector_cap("left_hand_fingers") == pytest.approx(3 * 1.5 / 0.03824)


def test_with_finger_torque_is_eq_7_at_that_torque(caged_scene):
    torque = 0.75
    limits = caged_scene.force_limits.with_finger_torque(torque)
    assert limits.finger_torque == torque
    assert limits.effector_cap("left_hand_fingers") == pytest.approx(3 * torque / 0.03824)
    assert limits.effector_cap("left_hand_fingers") == pytest.approx(6.0 * G, rel=1e-3)
    assert limits.point_cap("right_hand_fingers") == pytest.approx(torque / 0.03824)
    nominal = caged_scene.force_limits
    assert limits.effector_cap("left_hand") == nominal.effector_cap("left_hand")
    assert limits.effector_cap("left_foot") == nominal.effector_cap("left_foot")
    assert limits.with_finger_torque(1.5) == nominal  # back to the robot file's torque
    assert nominal.finger_torque == 1.5  # the scene's limits are unchanged
    with pytest.raises(SceneConfigError, match=r"finger torque = -1\.0: expected a number > 0"):
        nominal.with_finger_torque(-1.0)
    with pytest.raises(SceneConfigError, match=r"finger scale = 0: expected a number > 0"):
        nominal.scaled(finger=0)


ROUND_TRIPS = [
    ("left_hand", Effector("left_hand", Part.PALM)),
    ("right_hand", Effector("right_hand", Part.PALM)),
    ("left_hand_fingers", Effector("left_hand", Part.FINGERS)),
    ("right_hand_fingers", Effector("right_hand", Part.FINGERS)),
    ("left_foot", Effector("left_foot", Part.SOLE)),
    ("right_foot", Effector("right_foot", Part.SOLE)),
    ("body:left_lower_leg", Effector(None, Part.BODY, "left_lower_leg")),
    ("body:a:b", Effector.body("a:b")),
]


@pytest.mark.parametrize(("name", "effector"), ROUND_TRIPS)
def test_effector_names_round_trip(name, effector):
    assert Effector.parse(name) == effector
    assert effector.name == name == str(effector)
    assert Effector.parse(effector.name) == effector


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("left_paw", r"effector = 'left_paw': expected a limb \(left_hand, .*\(no limb is "
                     r"named 'left_paw'\)"),
        ("left_paw_fingers", r"effector = 'left_paw_fingers': .*\(no limb is named 'left_paw'\)"),
        ("left_foot_fingers", r"effector = 'left_foot_fingers': .*\(left_foot has no fingers\)"),
        ("LEFT_HAND", r"no limb is named 'LEFT_HAND'"),
        ("", r"effector = '': .*no limb is named ''"),
        ("body:", r"effector = 'body:': expected body:<link> with a link name"),
        (3, r"effector = 3: expected a string naming a limb"),
    ],
)
def test_bad_effector_names(name, message):
    with pytest.raises(EffectorError, match=message) as caught:
        Effector.parse(name)
    assert isinstance(caught.value, StanceError)
    assert caught.value.field == "effector" and caught.value.value == name
    assert "body:<link>" in caught.value.expected or "link" in caught.value.expected


def test_bad_effectors():
    with pytest.raises(EffectorError, match=r"Effector.limb = 'left_foot': expected one of "
                                            r"left_hand, right_hand \(the limbs with a PALM"):
        Effector("left_foot", Part.PALM)
    with pytest.raises(EffectorError, match=r"Effector.limb = 'left_hand': expected one of "
                                            r"left_foot, right_foot"):
        Effector("left_hand", Part.SOLE)
    with pytest.raises(EffectorError, match=r"Effector.link = None: expected a link name"):
        Effector(None, Part.BODY)
    with pytest.raises(EffectorError, match=r"Effector.limb = 'left_hand': expected None"):
        Effector("left_hand", Part.BODY, "left_palm")
    with pytest.raises(EffectorError, match=r"Effector.link = 'left_palm': expected None \(only "
                                            r"BODY effectors name a link\)"):
        Effector("left_hand", Part.PALM, "left_palm")
    with pytest.raises(EffectorError, match=r"Effector.part = 'palm': expected a scenes.Part: "
                                            r"one of PALM"):
        Effector("left_hand", "palm")
    with pytest.raises(EffectorError, match="limb = 'tail': expected one of left_hand"):
        Effector.of_limb("tail")


def test_a_hand_without_fingers_needs_hand_max_force(caged_scene):
    robot = caged_scene.robot
    limbs = dict(robot.limbs)
    hand = limbs["left_hand"]
    limbs["left_hand"] = type(hand)(
        name=hand.name, pad_frame=hand.pad_frame, pad_size=hand.pad_size,
        contact_links=("left_hand", "left_palm"), fingers=(), finger_links=(),
        finger_torque=0.0, finger_effective_length=0.0,
    )
    fingerless = SimpleNamespace(mass=robot.mass, limbs=limbs)
    with pytest.raises(SceneConfigError, match=r"limits\.hand_max_force = None: expected a hand "
                                                r"force cap \[N\] \(left_hand has no fingers"):
        ForceLimits.build(LimitsConfig(), fingerless, gravity=G)
    limits = ForceLimits.build(LimitsConfig(hand_max_force=100.0), fingerless, gravity=G)
    assert limits.effector_cap("left_hand_fingers") == 100.0
    assert limits.with_finger_torque(0.75).effector_cap("left_hand_fingers") == 100.0
    # the right hand's cap (hand_max_force) scales with its torque, as sim scales the grip
    assert limits.with_finger_torque(0.75).effector_cap("right_hand_fingers") == pytest.approx(
        100.0 * 0.75 / 1.5)
    assert limits.finger_torque == 1.5  # the right hand's; the left has none
    assert limits.link_effector("left_finger1_distal", "left_hand").part is Part.PALM


def test_force_limits_pickle(caged_scene):
    """Process pools send limits to their workers."""
    import pickle

    limits = caged_scene.force_limits.with_finger_torque(0.5)
    assert pickle.loads(pickle.dumps(limits)) == limits
    assert pickle.loads(pickle.dumps(Effector.parse("body:torso"))) == Effector.body("torso")
