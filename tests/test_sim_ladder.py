"""Holding ladder poses from the stance IK in PyBullet, and the quick ladder experiments."""

import numpy as np
import pytest

from ik import StanceSolver
from scenes import GRAVITY
from sim.hold import hold_pose
from sim.settings import SimSettings
from sim.table4 import LOAD, run_table4

FOUR_POINT = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"


@pytest.fixture(scope="module")
def ladder_pose(caged_scene):
    stance = caged_scene.parse_stance(FOUR_POINT)
    solution = StanceSolver(caged_scene).candidates(stance, 1)[0]
    assert solution.success, solution.reason
    return solution


def test_four_point_pose_holds_with_the_scenes_finger_torque(caged_scene, ladder_pose):
    result = hold_pose(
        caged_scene, ladder_pose.q, ladder_pose.stance, settings=SimSettings(hold_time=1.0)
    )
    assert result.held, result.reason
    assert result.final_drift < 0.01 and not result.lost_holds
    last = result.samples[-1]
    assert set(last.touching) == {"left_hand", "right_hand", "left_foot", "right_foot"}
    # the engine's contacts, evaluated online, support the robot too
    assert last.strength_ratio < 1.0
    # after release the feet and hands carry the weight
    weight = caged_scene.robot.mass * GRAVITY
    assert sum(last.normal_force.values()) > 0.8 * weight


def test_weak_fingers_lose_the_hold_under_a_load(caged_scene, ladder_pose):
    force = np.asarray(LOAD) * caged_scene.robot.mass * GRAVITY
    settings = SimSettings(hold_time=1.0)
    strong = hold_pose(
        caged_scene, ladder_pose.q, ladder_pose.stance, settings=settings, external_force=force
    )
    assert strong.held, strong.reason
    weak = hold_pose(
        caged_scene,
        ladder_pose.q,
        ladder_pose.stance,
        settings=settings,
        external_force=force,
        finger_torque=0.05,
    )
    assert not weak.held
    assert weak.reason.startswith("fell:")
    assert weak.lost_holds or weak.slipped
    assert any(hand in weak.slipped for hand in ("left_hand", "right_hand"))


def test_table4_quick_is_consistent(caged_scene):
    report = run_table4(caged_scene, quick=True)
    data = report.data
    assert data["slips_at"] is not None and data["slips_at"] < data["least_finger_torque"]
    assert data["least_finger_torque"] <= data["nominal_finger_torque"]
    held = [t["finger_torque"] for t in data["trials"] if t["held"]]
    slipped = [t["finger_torque"] for t in data["trials"] if not t["held"]]
    assert min(held) == pytest.approx(data["least_finger_torque"])
    assert max(slipped) == pytest.approx(data["slips_at"])
    for source in ("scene", "engine"):
        ratios = data["strength_ratio_at_physical_limits"][source]
        # the sets nest: hull within lp within cone
        assert ratios["hull"] >= ratios["lp"] * (1 - 1e-6)
        assert ratios["cone"] == 0.0
    assert "Table IV" in report.markdown
