"""The built-in humanoid against its parameters, and robot-file loading."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import scenes
from scenes import HumanoidParameters, Robot, RobotFileError, Shape, UnknownFrameError
from scenes.humanoid import humanoid_urdf

PARAMS = HumanoidParameters()


def test_public_api_resolves():
    for name in scenes.__all__:
        assert getattr(scenes, name) is not None, name


def _urdf_links() -> dict[str, ET.Element]:
    root = ET.fromstring(humanoid_urdf())
    return {link.get("name"): link for link in root.iter("link")}


def _rpy_matrix(rpy) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw, written out independently of pinocchio."""
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _zero_pose_links() -> dict[str, np.ndarray]:
    """T_base_link of every link at zero joint values, by walking the URDF's joint origins."""
    root = ET.fromstring(humanoid_urdf())
    children = {}
    for joint in root.iter("joint"):
        origin = joint.find("origin")
        T = np.eye(4)
        T[:3, :3] = _rpy_matrix([float(v) for v in origin.get("rpy").split()])
        T[:3, 3] = [float(v) for v in origin.get("xyz").split()]
        children.setdefault(joint.find("parent").get("link"), []).append(
            (joint.find("child").get("link"), T)
        )
    poses = {"pelvis": np.eye(4)}
    stack = ["pelvis"]
    while stack:
        parent = stack.pop()
        for child, T in children.get(parent, []):
            poses[child] = poses[parent] @ T
            stack.append(child)
    return poses


def test_total_mass_matches_parameters_and_range(humanoid):
    links = _urdf_links()
    urdf_total = sum(float(link.find("inertial/mass").get("value")) for link in links.values())
    assert humanoid.mass == pytest.approx(PARAMS.total_mass(), abs=1e-9)
    assert urdf_total == pytest.approx(PARAMS.total_mass(), abs=1e-9)
    assert 48.0 <= humanoid.mass <= 55.0


def test_every_link_has_a_valid_inertial():
    for name, link in _urdf_links().items():
        inertial = link.find("inertial")
        assert inertial is not None, name
        assert float(inertial.find("mass").get("value")) > 0, name
        element = inertial.find("inertia")
        moments = sorted(float(element.get(k)) for k in ("ixx", "iyy", "izz"))
        assert moments[0] > 0, name
        assert moments[0] + moments[1] >= moments[2] * (1 - 1e-12), name  # triangle inequality


@pytest.mark.parametrize(
    ("link", "mass"),
    [
        ("torso", PARAMS.torso_mass),
        ("left_upper_leg", PARAMS.upper_leg_mass),
        ("right_lower_leg", PARAMS.lower_leg_mass),
        ("left_upper_arm", PARAMS.upper_arm_mass),
        ("right_lower_arm", PARAMS.lower_arm_mass),
    ],
)
def test_table_one_segment_masses(link, mass):
    assert float(_urdf_links()[link].find("inertial/mass").get("value")) == mass


def test_foot_segment_mass_includes_its_pad(humanoid):
    joint = humanoid.model.getJointId("left_ankle_roll")  # foot and sole pad lumped here
    assert humanoid.model.inertias[joint].mass == pytest.approx(PARAMS.foot_mass)


def test_segment_lengths(humanoid):
    data = humanoid.model.createData()
    pin.forwardKinematics(humanoid.model, data, humanoid.neutral())

    def joint_position(name):
        return data.oMi[humanoid.model.getJointId(name)].translation

    for side in ("left", "right"):
        assert np.linalg.norm(
            joint_position(f"{side}_hip_pitch") - joint_position(f"{side}_knee")
        ) == pytest.approx(0.350)
        assert np.linalg.norm(
            joint_position(f"{side}_knee") - joint_position(f"{side}_ankle_pitch")
        ) == pytest.approx(0.350)
        assert np.linalg.norm(
            joint_position(f"{side}_shoulder_pitch") - joint_position(f"{side}_elbow")
        ) == pytest.approx(0.250)
        assert np.linalg.norm(
            joint_position(f"{side}_elbow") - joint_position(f"{side}_wrist_yaw")
        ) == pytest.approx(0.250)
        height = joint_position(f"{side}_shoulder_pitch")[2] - joint_position("waist_yaw")[2]
        assert height == pytest.approx(0.290)


def test_foot_pad_is_the_table_one_footprint(humanoid):
    for side in ("left", "right"):
        limb = humanoid.limbs[f"{side}_foot"]
        np.testing.assert_allclose(limb.pad_size, [0.22, 0.11])
        index = [i for i in range(humanoid.collision_model.ngeoms)
                 if humanoid.geometry_link(i) == f"{side}_sole"]
        shape = Shape.from_coal(humanoid.collision_model.geometryObjects[index[0]].geometry)
        np.testing.assert_allclose(shape.size[:2], limb.pad_size)
        palm = humanoid.limbs[f"{side}_hand"]
        index = [i for i in range(humanoid.collision_model.ngeoms)
                 if humanoid.geometry_link(i) == f"{side}_palm"]
        shape = Shape.from_coal(humanoid.collision_model.geometryObjects[index[0]].geometry)
        np.testing.assert_allclose(shape.size[:2], palm.pad_size)


def test_center_of_mass_matches_a_hand_computation(humanoid):
    poses = _zero_pose_links()
    total, moment = 0.0, np.zeros(3)
    for name, link in _urdf_links().items():
        inertial = link.find("inertial")
        mass = float(inertial.find("mass").get("value"))
        local = np.array([float(v) for v in inertial.find("origin").get("xyz").split()])
        moment += mass * (poses[name][:3, :3] @ local + poses[name][:3, 3])
        total += mass
    expected = moment / total
    actual = pin.centerOfMass(humanoid.model, humanoid.model.createData(), humanoid.neutral())
    np.testing.assert_allclose(actual, expected, atol=1e-12)
    assert abs(actual[1]) < 1e-12  # left-right symmetric


def test_frames_for_soles_palms_and_phalanges(humanoid):
    data = humanoid.model.createData()
    pin.framesForwardKinematics(humanoid.model, data, humanoid.neutral())
    poses = _zero_pose_links()
    for side in ("left", "right"):
        names = [f"{side}_sole", f"{side}_palm"] + [
            f"{side}_finger{i}_{p}" for i in (1, 2, 3) for p in ("proximal", "distal")
        ]
        for name in names:
            np.testing.assert_allclose(
                data.oMf[humanoid.frame_id(name)].homogeneous, poses[name], atol=1e-12
            )
        # sole frame: at the bottom of the foot, +z up (inward normal)
        sole = data.oMf[humanoid.frame_id(f"{side}_sole")]
        assert sole.translation[2] == pytest.approx(-PARAMS.standing_height())
        np.testing.assert_allclose(sole.rotation[:, 2], [0, 0, 1], atol=1e-12)
        # palm frame: on the palm's +x face, +z inward (-x), x toward the fingertips (-z)
        palm = data.oMf[humanoid.frame_id(f"{side}_palm")]
        np.testing.assert_allclose(palm.rotation[:, 2], [-1, 0, 0], atol=1e-12)
        np.testing.assert_allclose(palm.rotation[:, 0], [0, 0, -1], atol=1e-12)


def test_unknown_frame_error_lists_close_names(humanoid):
    with pytest.raises(UnknownFrameError, match=r"no frame 'left_plam'.*left_palm"):
        humanoid.frame_id("left_plam")
    with pytest.raises(UnknownFrameError, match=r"no joint 'left_knees'.*left_knee"):
        humanoid.joint_q_index("left_knees")


def test_degrees_of_freedom_and_limits(humanoid):
    names = humanoid.joint_names
    assert len(names) == 7 * 2 + 6 * 2 + 1 + 2 * 3 * 2
    for side in ("left", "right"):
        assert len([n for n in names if n.startswith(f"{side}_")
                    and n.split("_", 1)[1].split("_")[0] in ("shoulder", "elbow", "wrist")]) == 7
        assert len([n for n in names if n.startswith(f"{side}_")
                    and n.split("_", 1)[1].split("_")[0] in ("hip", "knee", "ankle")]) == 6
    model = humanoid.model

    def limits(name):
        index = humanoid.joint_q_index(name)
        return model.lowerPositionLimit[index], model.upperPositionLimit[index]

    assert limits("left_knee") == pytest.approx((-0.766, 2.706))
    assert limits("right_hip_pitch") == pytest.approx((-1.855, 1.601))
    assert limits("left_ankle_pitch") == pytest.approx((-1.643, 2.252))
    assert limits("left_hip_roll") == pytest.approx((-0.373, 0.559))
    assert limits("right_hip_roll") == pytest.approx((-0.559, 0.373))  # mirrored
    assert limits("waist_yaw") == pytest.approx((-1.068, 1.068))
    assert limits("left_shoulder_roll") == pytest.approx((-0.618, 3.152))
    assert limits("left_elbow") == pytest.approx((-2.325, 0.683))
    for name in names:
        effort = model.effortLimit[model.idx_vs[model.getJointId(name)]]
        if "finger" in name:
            assert effort == pytest.approx(1.5)
        else:
            assert effort >= 30.0


def test_finger_model_gives_twelve_kgf_pull(humanoid):
    for side in ("left", "right"):
        hand = humanoid.limbs[f"{side}_hand"]
        assert len(hand.fingers) == 3 and all(len(f) == 2 for f in hand.fingers)
        # Eq 7 inverted: F_pull = n_f tau_f / L_f; the paper's 12 kgF at 1.5 N m
        assert hand.pull_capacity / 9.80665 == pytest.approx(12.0, rel=1e-3)
        assert hand.finger_force * 3 == pytest.approx(hand.pull_capacity)


def test_limb_segments_are_capsules(humanoid):
    kinds = {humanoid.geometry_link(i): type(g.geometry).__name__
             for i, g in enumerate(humanoid.collision_model.geometryObjects)}
    assert kinds["left_upper_leg"] == "Capsule"
    assert kinds["right_finger3_distal"] == "Capsule"
    assert "Cylinder" not in kinds.values()


@pytest.mark.parametrize("kind", ["box", "capsule", "cylinder", "sphere"])
def test_inertia_formulas_against_sampling(kind):
    shape = {
        "box": Shape.box(0.2, 0.1, 0.4),
        "capsule": Shape.capsule(0.05, 0.2),
        "cylinder": Shape.cylinder(0.05, 0.2),
        "sphere": Shape.sphere(0.07),
    }[kind]
    rng = np.random.default_rng(7)
    half = np.array(shape.size) / 2 if kind == "box" else np.array(
        [shape.radius, shape.radius, shape.half_extent_z()]
    )
    points = rng.uniform(-half, half, size=(400_000, 3))
    if kind != "box":
        r = shape.radius
        radial = np.hypot(points[:, 0], points[:, 1])
        if kind == "sphere":
            inside = np.linalg.norm(points, axis=1) <= r
        elif kind == "cylinder":
            inside = radial <= r
        else:
            z = np.clip(np.abs(points[:, 2]) - 0.5 * shape.length, 0, None)
            inside = np.hypot(radial, z) <= r
        volume_estimate = np.mean(inside) * np.prod(2 * half)
        points = points[inside]
        assert volume_estimate == pytest.approx(shape.volume(), rel=0.01)
    mass = 2.0
    sampled = mass * np.mean(
        [(points[:, 1] ** 2 + points[:, 2] ** 2), (points[:, 0] ** 2 + points[:, 2] ** 2),
         (points[:, 0] ** 2 + points[:, 1] ** 2)], axis=1
    )
    np.testing.assert_allclose(np.diag(shape.inertia(mass)), sampled, rtol=0.01)


def _write_robot_file(tmp_path, text: str, urdf: str | None = None):
    if urdf is not None:
        (tmp_path / "robot.urdf").write_text(urdf)
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


def _builtin_robot_text() -> str:
    from scenes.robot_file import BUILTIN_ROBOTS

    return BUILTIN_ROBOTS["humanoid"].read_text()


def test_user_urdf_loads_through_the_same_path(tmp_path, humanoid):
    text = _builtin_robot_text().replace('urdf = "builtin:humanoid"', 'urdf = "robot.urdf"')
    path = _write_robot_file(tmp_path, text, humanoid_urdf())
    robot = Robot.load(path)
    assert robot.joint_names == humanoid.joint_names
    assert robot.mass == pytest.approx(humanoid.mass)
    q = humanoid.random_configuration(np.random.default_rng(3))
    poses = []
    for model in (robot, humanoid):
        data = model.model.createData()
        pin.framesForwardKinematics(model.model, data, q)
        poses.append(data.oMf[model.frame_id("left_finger2_distal")].homogeneous)
    np.testing.assert_allclose(poses[0], poses[1], atol=1e-12)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t.replace("[limbs.right_foot]", "[limbs.right_fot]"),
         "unknown key limbs.right_fot"),
        (lambda t: t.replace('pad_frame = "left_sole"', 'pad_frame = "left_heel"'),
         "limbs.left_foot.pad_frame = 'left_heel'"),
        (lambda t: t.replace('contact_links = ["left_foot", "left_sole"]',
                             'contact_links = ["left_foot", "left_toe"]'),
         r"limbs.left_foot.contact_links = 'left_toe': expected a link of the URDF"),
        (lambda t: t.replace("finger_torque = 1.5", "finger_torque = -1.5", 1),
         "limbs.left_hand.finger_torque = -1.5: expected a torque > 0"),
        (lambda t: t.replace("pad_size = [0.22, 0.11]", "pad_size = [0.22]", 1),
         "limbs.left_foot.pad_size = \\[0.22\\]: expected a list of 2 numbers"),
        (lambda t: t.replace('urdf = "builtin:humanoid"', 'urdf = "builtin:quadruped"'),
         "robot.urdf = 'builtin:quadruped': expected a URDF path or builtin:humanoid"),
        (lambda t: t.replace('urdf = "builtin:humanoid"', 'urdf = "missing.urdf"'),
         r"robot.urdf = 'missing.urdf': expected a readable URDF file \(.*missing.urdf: No such "),
    ],
)
def test_robot_file_errors(tmp_path, edit, message):
    path = _write_robot_file(tmp_path, edit(_builtin_robot_text()))
    with pytest.raises(RobotFileError, match=message) as info:
        Robot.load(path)
    assert str(path) in str(info.value)


def test_urdf_link_without_inertial_is_rejected(tmp_path):
    root = ET.fromstring(humanoid_urdf())
    link = next(link for link in root.iter("link") if link.get("name") == "head")
    link.remove(link.find("inertial"))
    text = _builtin_robot_text().replace('urdf = "builtin:humanoid"', 'urdf = "robot.urdf"')
    path = _write_robot_file(tmp_path, text, ET.tostring(root, encoding="unicode"))
    with pytest.raises(RobotFileError, match="link 'head' has no inertial"):
        Robot.load(path)


def test_unknown_builtin_robot_name():
    with pytest.raises(RobotFileError, match="built-in robot: humanoid"):
        Robot.load("hubo9000")


def test_capsules_span_their_segments(humanoid):
    """A limb capsule's total extent (cylinder plus two caps) is its Table I segment length."""
    lengths = {"left_upper_leg": 0.35, "right_lower_leg": 0.35, "left_upper_arm": 0.25,
               "right_lower_arm": 0.25, "left_finger1_proximal": PARAMS.phalanx_lengths[0],
               "left_finger1_distal": PARAMS.phalanx_lengths[1]}
    for index, geometry in enumerate(humanoid.collision_model.geometryObjects):
        link = humanoid.geometry_link(index)
        if link in lengths:
            capsule = geometry.geometry
            assert 2 * (capsule.halfLength + capsule.radius) == pytest.approx(lengths[link])


def test_no_self_pair_is_dropped_for_touching_at_zero(caged_scene):
    """Only neighbours and the listed finger pairs are skipped: the zero pose is clear."""
    checker = caged_scene.collision
    n = checker.robot_geometry_count
    joints = [checker.geometry_model.geometryObjects[i].parentJoint for i in range(n)]
    ignored = {frozenset(p) for p in caged_scene.robot.self_collision_ignore}
    kept = set(checker.self_pairs)
    for i in range(n):
        for j in range(i + 1, n):
            if (i, j) in kept or joints[i] == joints[j]:
                continue
            names = frozenset((checker.owner[i], checker.owner[j]))
            parent_i = caged_scene.model.parents[joints[i]]
            parent_j = caged_scene.model.parents[joints[j]]
            # not kept: listed, or neighbours through links without geometry
            assert names in ignored or _chain_without_geometry(
                caged_scene.model, joints, joints[i], joints[j]) or parent_i == joints[j] \
                or parent_j == joints[i], names


def _chain_without_geometry(model, joints_with_geometry, a, b) -> bool:
    carrying = set(joints_with_geometry)
    for child, parent in ((a, b), (b, a)):
        joint = model.parents[child]
        while joint > 0 and joint not in carrying:
            joint = model.parents[joint]
        if joint == parent:
            return True
    return False


def test_written_urdf_round_trips_through_pinocchio_with_capsules(tmp_path, humanoid):
    from scenes import cylinders_to_capsules

    path = humanoid.write_urdf(tmp_path / "humanoid.urdf")
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    geometry = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.COLLISION)
    cylinders_to_capsules(geometry)
    ours = [(g.name, Shape.from_coal(g.geometry)) for g in humanoid.collision_model.geometryObjects]
    theirs = [(g.name, Shape.from_coal(g.geometry)) for g in geometry.geometryObjects]
    assert ours == theirs
    tagged = humanoid.write_urdf(tmp_path / "pybullet.urdf", capsule_tags=True).read_text()
    assert "<capsule" in tagged and "<cylinder" not in tagged


def test_chain_joints_walk_from_a_pad_to_the_base(humanoid):
    """Each pad's chain, nearest joint first, checked against the model's parent links: every
    joint's parent is the next one, and the last hangs from the floating base."""
    model = humanoid.model
    for limb in humanoid.limbs.values():
        chain = humanoid.chain_joints(limb.pad_frame)
        ids = [model.getJointId(name) for name in chain]
        assert ids[0] == model.frames[humanoid.frame_id(limb.pad_frame)].parentJoint
        assert [int(model.parents[j]) for j in ids] == ids[1:] + [1]
    left, right = (set(humanoid.chain_joints(humanoid.limbs[h].pad_frame))
                   for h in ("left_hand", "right_hand"))
    assert left & right == {"waist_yaw"}


def test_the_model_falls_at_the_project_gravity(humanoid):
    """Pinocchio's model (force control's gravity torques) uses the same gravity as PyBullet
    and the estimators, not pinocchio's default 9.81: the base row of the generalized gravity
    of the whole robot is its weight at 9.80665 m/s^2."""
    import pinocchio as pin

    model = humanoid.model
    np.testing.assert_allclose(model.gravity.linear, [0.0, 0.0, -9.80665])
    q = pin.neutral(model)
    force = pin.computeGeneralizedGravity(model, model.createData(), q)[:3]
    assert np.linalg.norm(force) == pytest.approx(humanoid.mass * 9.80665, rel=1e-9)
