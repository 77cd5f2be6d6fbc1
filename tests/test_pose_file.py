"""sim.pose_file: every malformed pose file is a named PoseFileError, never a traceback, and
no joint outside its limits is simulated."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sim.errors import PoseFileError
from sim.pose_file import load_pose, parse_pose

STANCE = "left_foot=ground,right_foot=ground"


@pytest.fixture(scope="module")
def standing(flat_scene):
    q = flat_scene.standing_configuration()
    return {"stance": STANCE, "base": q[:7].tolist(), "joints": flat_scene.robot.joint_values(q)}


def test_a_valid_pose_reads_back_its_configuration(flat_scene, standing, tmp_path):
    path = tmp_path / "pose.json"
    path.write_text(json.dumps(standing))
    pose = load_pose(flat_scene, path)
    np.testing.assert_allclose(pose.q, flat_scene.standing_configuration(), atol=1e-12)
    robot = flat_scene.robot
    by_q = {"stance": STANCE, "q": pose.q.tolist(), "joint_names": list(robot.joint_names)}
    np.testing.assert_allclose(parse_pose(flat_scene, by_q).q, pose.q, atol=1e-12)


def _bad(standing, **changes):
    data = json.loads(json.dumps(standing))
    for key, value in changes.items():
        if key.startswith("joint:"):
            data["joints"][key[6:]] = value
        elif value is None:
            data.pop(key)
        else:
            data[key] = value
    return data


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"joint:left_knee": "bent"}, "joints.left_knee = 'bent': expected a number"),
        ({"joint:left_knee": [0.3]}, "joints.left_knee = [0.3]: expected a number"),
        ({"joint:left_knee": True}, "joints.left_knee = True: expected a number"),
        ({"joint:left_knee": 100.0},
         "joints.left_knee = 100.0: expected a value within the joint's limits [-0.766, 2.706]"),
        ({"joint:left_knee": 1e308},
         "joints.left_knee = 1e+308: expected a number of magnitude <= 10000"),
        ({"joint:left_kne": 0.3},
         "robot 'rung_humanoid' has no joint 'left_kne'; close names: left_knee, "),
        ({"joints": [0.3]}, "joints = [0.3]: expected an object of joint name -> value [rad]"),
        ({"base": 3.0}, "base = 3.0: expected an array of shape (7,)"),
        ({"base": [0, 0, "up", 0, 0, 0, 1]},
         "base = [0, 0, 'up', 0, 0, 0, 1]: expected an array of shape (7,)"),
        ({"base": [0, 0, 1, 0, 0, 0, 0]},
         "base = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]: expected [x, y, z, qx, qy, qz, qw] with a "
         "non-zero quaternion"),
        ({"base": [1e308, 0, 1, 0, 0, 0, 1]},
         "base = [1e+308, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]: expected numbers within +-10000 m"),
        ({"joints": None}, "a pose needs 'joints' (with 'base') or 'q'"),
        ({"joints": None, "q": 0.5}, "q = 0.5: expected a list of 46 numbers"),
        ({"joints": None, "q": [0.0] * 5}, "q = [0.0, 0.0, 0.0, 0.0, 0.0]: expected a list of 46 "
         "numbers (the robot's nq)"),
        ({"joints": None, "q": ["a"] * 46}, "q[0] = 'a': expected a number"),
        ({"stance": 3}, "stance = 3: expected a stance string such as"),
        ({"stance": "left_paw=ground"},
         "stance item 'left_paw=ground': unknown limb 'left_paw'; valid limbs: left_hand, "),
    ],
)
def test_malformed_poses_are_named(flat_scene, standing, changes, message):
    with pytest.raises(PoseFileError) as info:
        parse_pose(flat_scene, _bad(standing, **changes), source="pose.json")
    assert str(info.value).startswith(f"pose.json: {message}"), str(info.value)


def test_joint_limits_checked_for_q_too(flat_scene, standing):
    robot = flat_scene.robot
    q = flat_scene.standing_configuration()
    index = robot.joint_q_index("left_knee")
    upper = float(robot.model.upperPositionLimit[index])
    q[index] = upper + 1e-7  # JSON rounding of an IK answer on its limit is accepted
    parse_pose(flat_scene, {"stance": STANCE, "q": q.tolist()})
    q[index] = upper + 0.01
    with pytest.raises(PoseFileError) as info:
        parse_pose(flat_scene, {"stance": STANCE, "q": q.tolist()})
    assert str(info.value) == (
        f"<pose>: joints.left_knee = {float(q[index])!r}: expected a value within the joint's "
        "limits [-0.766, 2.706]"
    )


def test_a_pose_file_that_is_not_an_object(flat_scene, tmp_path):
    path = tmp_path / "pose.json"
    path.write_text("[1, 2, 3]")
    with pytest.raises(PoseFileError) as info:
        load_pose(flat_scene, path)
    assert str(info.value) == f"{path}: a pose file holds one object, got a list"
