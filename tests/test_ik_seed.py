"""The seed posture read from the robot file: the built-in humanoid's values, a robot file of
one's own, its validation, and where the heuristic seed puts the pelvis."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ik import IKInputError, StanceSolver, default_candidates
from ik.seed import check_seed_posture, seed_joints
from scenes import RobotFileError, Scene
from scenes.robot_file import BUILTIN_ROBOTS, SeedPosture

FOUR_POINT = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"

#: The seed the IK hard-coded before robot files carried one (legs crouched; a holding arm
#: raised, its wrist twisted by the candidate's wrist_twist, left +, right -; a free arm low).
LEGS = {f"{side}_{joint}": value for side in ("left", "right")
        for joint, value in (("hip_pitch", -0.7), ("knee", 1.4), ("ankle_pitch", -0.7))}


def _holding(side: str, twist: float) -> dict[str, float]:
    sign = 1.0 if side == "left" else -1.0
    return {f"{side}_shoulder_pitch": -2.4, f"{side}_elbow": -0.6,
            f"{side}_wrist_yaw": sign * twist, f"{side}_wrist_pitch": 0.6}


def _free(side: str) -> dict[str, float]:
    return {f"{side}_shoulder_pitch": -0.2, f"{side}_elbow": -1.8}


def _robot_file(tmp_path: Path, text: str) -> Path:
    """The humanoid's robot file with its [seed] tables replaced by ``text``."""
    original = BUILTIN_ROBOTS["humanoid"].read_text()
    body = original[:original.index("[seed]")]
    path = tmp_path / "robot.toml"
    path.write_text(body + text)
    return path


def test_humanoid_seed_is_the_former_hard_coded_one(caged_scene):
    posture = check_seed_posture(caged_scene)
    both = caged_scene.parse_stance(FOUR_POINT)
    assert seed_joints(posture, both, 1.6) == {**LEGS, **_holding("left", 1.6),
                                                **_holding("right", 1.6)}
    left_free = caged_scene.parse_stance("right_hand=6,left_foot=2,right_foot=2")
    assert seed_joints(posture, left_free, 2.0) == {**LEGS, **_free("left"),
                                                     **_holding("right", 2.0)}


def test_heuristic_seed_stands_behind_the_ladder_facing_it(caged_scene):
    solver = StanceSolver(caged_scene)
    stance = caged_scene.parse_stance(FOUR_POINT)
    for spec in default_candidates(3, solver.options):
        q = solver.seed(stance, solver.targets(stance, spec), spec)
        rung = caged_scene.rung(1)
        # the default ladder is vertical with rungs along y: "behind" is -x from the rungs
        assert rung.centre[0] - q[0] == pytest.approx(spec.torso_distance, abs=1e-9)
        base = caged_scene.frame_pose(q, caged_scene.robot.model.frames[1].name)
        assert abs(float(np.dot(base[:3, 0], rung.axis))) < 1e-9  # facing the ladder
        assert base[2, 2] == pytest.approx(1.0)  # upright
        values = caged_scene.robot.joint_values(q)
        assert values["left_wrist_yaw"] == pytest.approx(spec.wrist_twist)
        assert values["right_wrist_yaw"] == pytest.approx(-spec.wrist_twist)
        assert values["left_knee"] == 1.4
        assert values["left_finger1_proximal_joint"] > 0.0  # closed on the rung


def test_a_robot_file_of_ones_own_seeds_the_ik(tmp_path):
    path = _robot_file(tmp_path, """[seed]
joints = { left_knee = 1.0, right_knee = 1.1 }
[seed.left_hand]
holding = { left_shoulder_pitch = -2.0, left_wrist_yaw = -1.5 }
twist_joint = "left_wrist_yaw"
""")
    scene = Scene.load("ladder_caged", overrides=[f"robot.file={path}"])
    posture = check_seed_posture(scene)
    stance = scene.parse_stance(FOUR_POINT)
    assert seed_joints(posture, stance, 1.2) == {
        "left_knee": 1.0, "right_knee": 1.1, "left_shoulder_pitch": -2.0,
        "left_wrist_yaw": -1.2}  # the table's sign, the candidate's magnitude
    solution = StanceSolver(scene).solve(stance)
    assert solution.success, solution.reason


def test_a_robot_file_without_seed_starts_from_zero(tmp_path, caged_scene):
    path = _robot_file(tmp_path, "")
    scene = Scene.load("ladder_caged", overrides=[f"robot.file={path}"])
    assert scene.robot.description.config.seed == SeedPosture()
    solver = StanceSolver(scene)
    stance = scene.parse_stance(FOUR_POINT)
    spec = default_candidates(1, solver.options)[0]
    targets = solver.targets(stance, spec)
    q = solver.seed(stance, targets, spec)
    moved = {solver.scene.robot.joint_q_index(j) for j in targets.fingers}
    others = [k for k in range(7, len(q)) if k not in moved]
    assert not np.any(q[others])


@pytest.mark.parametrize("text, message", [
    ("[seed]\nlegs = { left_knee = 1.0 }\n", r"seed\.legs = .*expected one of the keys joints"),
    ("[seed]\njoints = { left_knee = \"bent\" }\n",
     r"seed\.joints\.left_knee = 'bent': expected a finite number"),
    ("[seed.left_hand]\nholding = { left_elbow = -0.6 }\ntwist_joint = \"left_wrist_yaw\"\n",
     r"seed\.left_hand\.twist_joint = 'left_wrist_yaw': expected a joint named in this hand's "
     r"holding table"),
    ("[seed.right_hand]\nraised = { right_elbow = 1.0 }\n",
     r"seed\.right_hand\.raised = .*expected one of the keys holding, free, twist_joint"),
])
def test_bad_seed_tables_name_the_key(tmp_path, text, message):
    path = _robot_file(tmp_path, text)
    with pytest.raises(RobotFileError, match=message):
        Scene.load("ladder_caged", overrides=[f"robot.file={path}"])


def test_a_seed_joint_the_robot_lacks_is_named(tmp_path):
    path = _robot_file(tmp_path, "[seed]\njoints = { left_kneee = 1.0 }\n")
    scene = Scene.load("ladder_caged", overrides=[f"robot.file={path}"])
    with pytest.raises(IKInputError, match=r"robot\.toml: seed\.joints\.left_kneee = 1\.0: "
                                           r"expected a key naming a joint the robot has"):
        StanceSolver(scene)
