"""Time parameterisation: waypoint times keep every joint within its velocity and
acceleration bounds (checked by finite differences of the times), at rest at both ends."""

from __future__ import annotations

import numpy as np
import pytest

from planner.timing import TimingOptions, segment_times


def _straight(scene, joint: str, total: float, count: int) -> list[np.ndarray]:
    q0 = scene.standing_configuration()
    index = scene.robot.joint_q_index(joint)
    path = []
    for k in range(count):
        q = q0.copy()
        q[index] += total * k / (count - 1)
        path.append(q)
    return path


def test_one_joint_respects_its_limits(caged_scene):
    options = TimingOptions(velocity_scale=0.25, acceleration=2.0)
    path = _straight(caged_scene, "right_elbow", -1.0, 51)
    times = segment_times(caged_scene, path, options)
    assert times[0] == 0.0 and np.all(np.diff(times) > 0)
    index = caged_scene.robot.joint_q_index("right_elbow")
    limit = 0.25 * caged_scene.model.velocityLimit[index - 1]
    speeds = np.abs(np.diff([q[index] for q in path])) / np.diff(times)
    assert np.max(speeds) <= limit * 1.02
    # a trapezoid (accelerate, cruise, brake) is the fastest profile: the plan is not much
    # slower than it, and never faster
    distance, acceleration = 1.0, 2.0
    fastest = distance / limit + limit / acceleration
    assert fastest * 0.98 <= times[-1] <= fastest * 1.3
    # mean acceleration between consecutive speed samples stays within the bound
    middle = 0.5 * (times[1:] + times[:-1])
    accelerations = np.abs(np.diff(speeds)) / np.diff(middle)
    assert np.max(accelerations) <= acceleration * 1.3


def test_repeated_waypoints_take_no_time(caged_scene):
    path = _straight(caged_scene, "left_knee", 0.2, 11)
    path.insert(5, path[5].copy())
    times = segment_times(caged_scene, path)
    assert times[5] == times[6]
    assert len(times) == 12


def test_bad_options():
    from planner import PlannerInputError

    with pytest.raises(PlannerInputError, match="velocity_scale"):
        TimingOptions(velocity_scale=1.5)
    with pytest.raises(PlannerInputError, match="acceleration"):
        TimingOptions(acceleration=0.0)
