"""Contact extraction and stances, each checked against an independent computation."""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import ConvexHull

from scenes import (
    ContactExtractionError,
    HumanoidParameters,
    OnGround,
    OnRung,
    Rung,
    Scene,
    Stance,
    StanceError,
)
from scenes.contacts import pad_rung_contacts

PARAMS = HumanoidParameters()
FEET = Stance(left_foot=OnGround(), right_foot=OnGround())


def _expected_support_polygon(x, y, yaw) -> np.ndarray:
    """The two foot rectangles from the humanoid's parameters, rotated and moved: (8, 2)."""
    corners = []
    for side in (1.0, -1.0):
        cx, cy = PARAMS.foot_forward, side * 0.5 * PARAMS.hip_width
        for dx in (-0.5, 0.5):
            for dy in (-0.5, 0.5):
                corners.append((cx + dx * PARAMS.foot_length, cy + dy * PARAMS.foot_width))
    c, s = math.cos(yaw), math.sin(yaw)
    rotation = np.array([[c, -s], [s, c]])
    return np.array(corners) @ rotation.T + np.array([x, y])


def _hull(points: np.ndarray) -> ConvexHull:
    return ConvexHull(points)


@pytest.mark.parametrize(("x", "y", "yaw"), [(0.0, 0.0, 0.0), (0.3, -0.2, 35.0)])
def test_flat_ground_pad_corners_give_the_support_polygon(x, y, yaw):
    scene = Scene.load("flat_ground", [f"robot.start_xy=[{x}, {y}]", f"robot.start_yaw={yaw}"])
    q = scene.standing_configuration()
    contacts = scene.contacts(q, FEET)
    assert len(contacts) == 8
    points = np.array([c.position for c in contacts])
    np.testing.assert_allclose(points[:, 2], 0.0, atol=1e-12)
    for contact in contacts:
        np.testing.assert_allclose(contact.normal, [0, 0, 1])
        assert contact.mu == 0.4
    expected = _expected_support_polygon(x, y, math.radians(yaw))
    actual_hull, expected_hull = _hull(points[:, :2]), _hull(expected)
    assert actual_hull.volume == pytest.approx(expected_hull.volume, rel=1e-9)  # area in 2D
    assert actual_hull.volume == pytest.approx(
        (PARAMS.foot_length) * (PARAMS.hip_width + PARAMS.foot_width), rel=1e-9
    )
    actual_vertices = {tuple(np.round(points[i, :2], 9)) for i in actual_hull.vertices}
    expected_vertices = {tuple(np.round(expected[i], 9)) for i in expected_hull.vertices}
    assert actual_vertices == expected_vertices
    # every foot corner is a contact, each foot's contacts are its pad corners
    np.testing.assert_allclose(
        np.sort(points[:, :2], axis=0), np.sort(expected, axis=0), atol=1e-9
    )


def test_effector_limits_follow_the_paper(flat_scene, caged_scene):
    weight = flat_scene.robot.mass * 9.80665
    limits = caged_scene.effector_limits(
        caged_scene.parse_stance("left_hand=6,right_hand=6,left_foot=2,right_foot=2"))
    assert limits["left_foot"] == pytest.approx(2.0 * weight)
    assert limits["right_foot"] == pytest.approx(2.0 * weight)
    # Eq 7: n_f tau_f / L_f with 1.5 N m per finger: the paper's 12 kgF grip; the palm
    # pushes with the arm, up to the paper's 0.5 m g
    assert limits["left_hand_fingers"] == pytest.approx(12.0 * 9.80665, rel=1e-3)
    assert limits["right_hand_fingers"] == limits["left_hand_fingers"]
    assert limits["left_hand"] == pytest.approx(0.5 * weight)
    assert limits["right_hand"] == limits["left_hand"]
    assert flat_scene.effector_limits(FEET) == {"left_foot": limits["left_foot"],
                                                "right_foot": limits["right_foot"]}
    custom = Scene.load("flat_ground", ["limits.hand_max_force=250.0",
                                        "limits.foot_weight_factor=1.5"])
    custom_limits = custom.effector_limits(Stance(left_hand=OnGround(), left_foot=OnGround()))
    assert custom_limits == {"left_hand": pytest.approx(0.5 * weight),
                             "left_hand_fingers": 250.0,
                             "left_foot": pytest.approx(1.5 * weight)}


def test_a_lifted_foot_is_not_a_contact(flat_scene):
    q = flat_scene.standing_configuration()
    q[flat_scene.robot.joint_q_index("right_hip_pitch")] = -0.5
    q[flat_scene.robot.joint_q_index("right_knee")] = 1.0
    assert len(flat_scene.contacts(q, Stance(left_foot=OnGround()))) == 4
    with pytest.raises(ContactExtractionError, match="right_foot is assigned to ground"):
        flat_scene.contacts(q, FEET)


def test_feet_on_a_rung_touch_along_the_pad_width(caged_scene, stand_on_rung):
    q = stand_on_rung(caged_scene, 3)
    stance = Stance(left_foot=OnRung(3), right_foot=OnRung(3))
    contacts = caged_scene.contacts(q, stance)
    rung = caged_scene.rung(3)
    assert len(contacts) == 4
    for contact in contacts:
        # on the rung's top line, pushing straight up
        np.testing.assert_allclose(contact.position[[0, 2]],
                                   [rung.centre[0], rung.centre[2] + rung.radius], atol=1e-12)
        np.testing.assert_allclose(contact.normal, [0, 0, 1], atol=1e-12)
    ys = sorted(c.position[1] for c in contacts)
    half_width, hip = 0.5 * PARAMS.foot_width, 0.5 * PARAMS.hip_width
    np.testing.assert_allclose(ys, [-hip - half_width, -hip + half_width,
                                    hip - half_width, hip + half_width], atol=1e-12)
    assert {c.effector for c in contacts} == {"left_foot", "right_foot"}


def _hook_grasp(scene: Scene, index: int, *, along=0.1, curl=(1.2, 0.6), offset=0.03):
    """Left palm flat on the rung's near side, fingers toward the sky, rung ``offset`` [m]
    from the pad centre toward the fingers; the floating base placed to match."""
    rung = scene.rung(index)
    q = scene.robot.configuration({"left_shoulder_pitch": -2.6})
    for finger in (1, 2, 3):
        q[scene.robot.joint_q_index(f"left_finger{finger}_proximal_joint")] = curl[0]
        q[scene.robot.joint_q_index(f"left_finger{finger}_distal_joint")] = curl[1]
    T_base_palm = scene.frame_pose(q, "left_palm")
    rotation = np.column_stack([[0, 0, 1], [0, 1, 0], [-1, 0, 0]]).astype(float)
    target = np.eye(4)
    target[:3, :3] = rotation
    target[:3, 3] = rung.centre + np.array([-rung.radius, along, 0.0]) - offset * rotation[:, 0]
    T_world_base = target @ np.linalg.inv(T_base_palm)
    q[:3] = T_world_base[:3, 3]
    q[3:7] = pin.Quaternion(T_world_base[:3, :3]).coeffs()
    return q


def test_hand_on_a_rung_palm_line_and_phalanges(open_scene):
    q = _hook_grasp(open_scene, 6)
    rung = open_scene.rung(6)
    stance = Stance(left_hand=OnRung(6, 0.1))
    contacts = open_scene.contacts(q, stance)
    hand = open_scene.robot.limbs["left_hand"]
    palm = [c for c in contacts if c.max_force != hand.finger_force]
    fingers = [c for c in contacts if c.max_force == hand.finger_force]
    assert len(palm) == 2 and len(fingers) == 6
    # palm: the rung's near line, clipped to the pad's width, pushing toward the robot (-x)
    for contact in palm:
        np.testing.assert_allclose(contact.position[[0, 2]],
                                   [rung.centre[0] - rung.radius, rung.centre[2]], atol=1e-9)
        np.testing.assert_allclose(contact.normal, [-1, 0, 0], atol=1e-9)
        assert contact.max_force == pytest.approx(0.5 * open_scene.robot.mass * 9.80665)
    np.testing.assert_allclose(sorted(c.position[1] for c in palm),
                               [0.1 - 0.5 * hand.pad_size[1], 0.1 + 0.5 * hand.pad_size[1]],
                               atol=1e-9)
    # phalanges: on the rung surface, radial normals, at coal's nearest points
    links = [link for finger in hand.finger_links for link in finger]
    geometry_model = open_scene.collision.geometry_model
    geometry_data = pin.GeometryData(geometry_model)
    pin.updateGeometryPlacements(open_scene.model, open_scene.model.createData(),
                                 geometry_model, geometry_data, q)
    rung_index = open_scene.collision.geometries_of("rung_6")[0]
    for contact in fingers:
        assert rung.surface_distance(contact.position) == pytest.approx(0.0, abs=1e-12)
        assert np.dot(contact.normal, rung.axis) == pytest.approx(0.0, abs=1e-12)
        np.testing.assert_allclose(contact.normal, rung.radial(contact.position), atol=1e-12)
    nearest = []
    for link in links:
        index = open_scene.collision.geometries_of(link)[0]
        result = coal.DistanceResult()
        coal.distance(
            geometry_model.geometryObjects[index].geometry,
            coal.Transform3s(geometry_data.oMg[index].rotation,
                             geometry_data.oMg[index].translation),
            geometry_model.geometryObjects[rung_index].geometry,
            coal.Transform3s(geometry_data.oMg[rung_index].rotation,
                             geometry_data.oMg[rung_index].translation),
            coal.DistanceRequest(), result,
        )
        assert result.min_distance <= open_scene.config.contacts.tolerance
        nearest.append(result.getNearestPoint2())
    for contact in fingers:
        gaps = [np.linalg.norm(contact.position - point) for point in nearest]
        assert min(gaps) < 2e-3  # coal's witness points agree with the rung-surface points
    assert {c.effector for c in contacts} == {"left_hand", "left_hand_fingers"}
    assert {c.effector for c in fingers} == {"left_hand_fingers"}


def test_hand_away_from_its_rung_is_an_error(open_scene):
    q = _hook_grasp(open_scene, 6)
    with pytest.raises(ContactExtractionError, match=r"left_hand is assigned to 7 .*rung_7"):
        open_scene.contacts(q, Stance(left_hand=OnRung(7)))


def test_pad_rung_contacts_clip_to_the_pad_and_tolerance():
    rung = Rung(index=1, name="rung_1", centre=(0, 0, 1), axis=(0, 1, 0), radius=0.02,
                half_length=0.3, mu=0.5)
    pad = np.eye(4)
    pad[:3, 3] = (0.0, 0.05, 1.02)  # a sole pad resting on the rung, 5 cm to the left
    contacts = pad_rung_contacts(pad, np.array([0.2, 0.1]), rung, tolerance=0.01,
                                 max_force=10.0, effector="left_foot")
    np.testing.assert_allclose([c.position for c in contacts],
                               [[0, 0.0, 1.02], [0, 0.1, 1.02]], atol=1e-12)
    pad[:3, 3] = (0.0, 0.3, 1.02)  # half over the rail: clipped at the clear length
    contacts = pad_rung_contacts(pad, np.array([0.2, 0.1]), rung, tolerance=0.01,
                                 max_force=10.0, effector="left_foot")
    np.testing.assert_allclose([c.position[1] for c in contacts], [0.25, 0.3], atol=1e-12)
    # tilted about x by 0.2 rad: only the part within 1 cm of the face is kept
    angle = 0.2
    pad[:3, :3] = [[1, 0, 0], [0, math.cos(angle), -math.sin(angle)],
                   [0, math.sin(angle), math.cos(angle)]]
    pad[:3, 3] = (0.0, 0.0, 1.02)
    contacts = pad_rung_contacts(pad, np.array([0.2, 0.4]), rung, tolerance=0.01,
                                 max_force=10.0, effector="left_foot")
    for contact in contacts:
        local = pad[:3, :3].T @ (contact.position - pad[:3, 3])
        assert -local[2] <= 0.01 + 1e-12
        assert abs(local[1]) <= 0.2 + 1e-12
    assert len(contacts) == 2
    pad[:3, 3] = (0.0, 0.0, 1.05)  # lifted 3 cm: nothing
    assert pad_rung_contacts(pad, np.array([0.2, 0.1]), rung, tolerance=0.01,
                             max_force=10.0, effector="left_foot") == []


def test_stance_parsing(caged_scene, flat_scene):
    stance = caged_scene.parse_stance("left_hand=6,right_hand=6@-0.1,left_foot=2,right_foot=2")
    assert stance == Stance(OnRung(6), OnRung(6, -0.1), OnRung(2), OnRung(2))
    assert str(stance) == "left_hand=6,right_hand=6@-0.1,left_foot=2,right_foot=2"
    assert caged_scene.parse_stance(str(stance)) == stance
    assert Stance.parse("left_foot=ground, right_foot=none") == Stance(left_foot=OnGround())
    assert stance.with_hold("left_hand", None).left_hand is None
    assert stance.rung_indices() == [6, 6, 2, 2]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("left_hnd=6", r"unknown limb 'left_hnd'; valid limbs: left_hand, right_hand"),
        ("left_hand=13", r"rung 13 out of range; valid rungs: 1\.\.12"),
        ("left_hand=0", r"rung 0 out of range"),
        ("left_hand=6,left_hand=7", r"names left_hand twice"),
        ("left_hand", r"expected LIMB=HOLD"),
        ("left_hand=six", r"expected a rung number"),
        ("", r"is empty"),
        ("left_hand=6@0.7",
         r"rung 6 along = 0\.7: expected a shift along the rung within \+-0\.600 m"),
    ],
)
def test_bad_stances(caged_scene, text, message):
    with pytest.raises(StanceError, match=message):
        caged_scene.parse_stance(text)


def test_rungs_on_flat_ground_are_out_of_range(flat_scene):
    with pytest.raises(StanceError, match=r"rung 1 out of range; valid rungs: none"):
        flat_scene.parse_stance("left_foot=1")


def test_point_and_limb_force_limits(caged_scene):
    weight = caged_scene.robot.mass * 9.80665
    hand = caged_scene.robot.limbs["right_hand"]
    assert caged_scene.point_force_limit("right_hand", "right_finger2_distal") == pytest.approx(
        1.5 / hand.finger_effective_length)
    assert caged_scene.point_force_limit("right_hand", "right_palm") == pytest.approx(
        0.5 * weight)
    assert caged_scene.point_force_limit("left_foot", "left_sole") == pytest.approx(2 * weight)
    assert caged_scene.effector_force_limit("right_hand_fingers") == pytest.approx(
        3 * 1.5 / 0.03824)
    assert caged_scene.effector_force_limit("right_hand") == pytest.approx(0.5 * weight)
    assert caged_scene.effector_force_limit("left_foot") == pytest.approx(2 * weight)
    assert caged_scene.limb_effectors("left_hand") == ("left_hand", "left_hand_fingers")
    assert caged_scene.limb_effectors("left_foot") == ("left_foot",)
    with pytest.raises(StanceError, match="no limb is named 'left_paw'"):
        caged_scene.effector_force_limit("left_paw")
    with pytest.raises(StanceError, match="left_foot has no fingers"):
        caged_scene.effector_force_limit("left_foot_fingers")
