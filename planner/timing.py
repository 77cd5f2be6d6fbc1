"""Time parameterisation of checked waypoints within joint velocity and acceleration limits.

toppra (time-optimal path parameterisation by reachability analysis) computes, along a path,
the fastest speed profile that respects per-joint velocity and acceleration bounds; it is a
maintained library built for exactly this (ruckig, the other candidate, plans point-to-point
jerk-limited motions between states and would not follow the checked path). Each segment
starts and ends at rest (a hand's fingers open or close between segments, and a hold is
loaded only once the limb has stopped).

The path toppra sees is a clamped cubic spline through the segment's dense waypoints (at most
0.02 rad apart), parameterised by cumulative distance; only the waypoints' times are kept, so
the plan still holds exactly the checked configurations. The base (not actuated) is bounded
like a joint: its position [m] and rotation vector [rad] by :class:`TimingOptions`.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planner.errors import PlannerError, PlannerInputError
from planner.layout import StateLayout
from scenes import Scene

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class TimingOptions:
    """Limits of the time parameterisation.

    Attributes:
        velocity_scale: Fraction of each joint's URDF velocity limit used [-]: climbing is
            slow and the replay's torque-limited servos must track it.
        acceleration: Joint acceleration bound [rad/s^2] (URDFs carry none).
        base_velocity: Bound on each base position coordinate's rate [m/s].
        base_angular_velocity: Bound on each base rotation-vector coordinate's rate [rad/s].
        base_acceleration: Bound on the base coordinates' second derivatives [m/s^2 or
            rad/s^2].
    """

    velocity_scale: float = 0.25
    acceleration: float = 2.0
    base_velocity: float = 0.2
    base_angular_velocity: float = 0.5
    base_acceleration: float = 0.5

    def __post_init__(self) -> None:
        for name in ("velocity_scale", "acceleration", "base_velocity",
                     "base_angular_velocity", "base_acceleration"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(value) and value > 0
            ):
                raise PlannerInputError(name, value, "a number > 0")
        if self.velocity_scale > 1.0:
            raise PlannerInputError("velocity_scale", self.velocity_scale, "a fraction in (0, 1]")


def segment_times(
    scene: Scene, path: Sequence[np.ndarray], options: TimingOptions | None = None
) -> np.ndarray:
    """Times [s] of a segment's waypoints from its start (0 first), shape (n,).

    Args:
        scene: The scene (its robot's velocity limits).
        path: The configurations, shape (nq,) each.
        options: Limits.

    Raises:
        PlannerError: toppra found no feasible parameterisation.
    """
    import toppra
    import toppra.algorithm as algorithm
    import toppra.constraint as constraint

    options = options or TimingOptions()
    path = [scene.robot.check_configuration(q) for q in path]
    if len(path) < 2:
        return np.zeros(len(path))
    layout = StateLayout(scene, path[0], scene.robot.joint_names)
    x = np.array([layout.from_configuration(q) for q in path])
    steps = np.max(np.abs(np.diff(x, axis=0)), axis=1)
    keep = np.concatenate([[True], steps > 1e-12])  # repeated waypoints take no time
    if not np.all(keep):
        times = np.zeros(len(path))
        times[keep] = segment_times(scene, [q for q, k in zip(path, keep, strict=True) if k],
                                    options)
        for i in range(1, len(path)):
            if not keep[i]:
                times[i] = times[i - 1]
        return times
    s = np.concatenate([[0.0], np.cumsum(steps)])
    s /= s[-1]
    velocity = np.concatenate([
        np.full(3, options.base_velocity),
        np.full(3, options.base_angular_velocity),
        options.velocity_scale * scene.model.velocityLimit[layout.v_index],
    ])
    acceleration = np.concatenate([np.full(6, options.base_acceleration),
                                   np.full(len(layout.v_index), options.acceleration)])
    spline = toppra.SplineInterpolator(s, x, bc_type="clamped")
    limits = [
        constraint.JointVelocityConstraint(np.vstack([-velocity, velocity]).T),
        constraint.JointAccelerationConstraint(np.vstack([-acceleration, acceleration]).T),
    ]
    instance = algorithm.TOPPRA(limits, spline, gridpoints=s, solver_wrapper="seidel")
    _, rate, _ = instance.compute_parameterization(0.0, 0.0)  # at rest at both ends
    if rate is None or not np.all(np.isfinite(rate)):
        raise PlannerError("toppra found no time parameterisation of the segment within the "
                           "velocity and acceleration limits")
    times = np.zeros(len(s))
    for i in range(1, len(s)):
        mean = rate[i - 1] + rate[i]
        if mean <= 1e-12:
            raise PlannerError(f"toppra stopped the segment at waypoint {i}")
        times[i] = times[i - 1] + 2.0 * (s[i] - s[i - 1]) / mean
    return times
