"""Holding ladder poses from the stance IK in PyBullet, and the quick ladder experiments."""

import pytest

from ik import StanceSolver
from scenes import GRAVITY
from sim.hold import hold_pose
from sim.settings import SimSettings

FOUR_POINT = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"


@pytest.fixture(scope="module")
def ladder_pose(caged_scene):
    stance = caged_scene.parse_stance(FOUR_POINT)
    solution = StanceSolver(caged_scene).candidates(stance, 1)[0]
    assert solution.success, solution.reason
    return solution


@pytest.mark.slow
def test_four_point_pose_holds_with_the_scenes_finger_torque(caged_scene, ladder_pose):
    result = hold_pose(
        caged_scene, ladder_pose.q, ladder_pose.stance, settings=SimSettings(hold_time=1.0)
    )
    assert result.held, result.reason
    assert result.final_drift < 0.01 and not result.lost_holds and not result.slipped
    # the engine runs at the scene's friction, and no contact point exceeds it
    assert result.friction == {"ground": 0.4, "rungs": 0.4}
    assert result.max_friction_ratio <= 0.4 + 1e-6
    last = result.samples[-1]
    assert set(last.touching) == {"left_hand", "right_hand", "left_foot", "right_foot"}
    # the engine's contacts, evaluated online, support the robot too
    assert last.strength_ratio < 1.0
    # after release the feet and hands carry the weight
    weight = caged_scene.robot.mass * GRAVITY
    assert sum(last.normal_force.values()) > 0.8 * weight
