"""Posture bounds of a ladder stance (the paper's Table III) and the IK's tuning options."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ik.errors import IKInputError


def _check(condition: bool, name: str, value, expected: str) -> None:
    if not condition:
        raise IKInputError(f"{name} = {value!r}: expected {expected}")


def _finite(*values: float) -> bool:
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


@dataclass(frozen=True)
class StanceBounds:
    """Table III of Ellenberg & Oh, the bounds on a ladder pose.

    Attributes:
        torso_distance: Range of the torso frame's distance from the ladder plane (the plane of
            the rung axes) [m].
        grasp_height: Range of the grasp point's height above its rung's axis [m]; the grasp
            point is the hand frame (the wrist axes' intersection).
        foot_spacing: Distance between the two feet along the rungs [m] (a target: feet with
            no ``@along`` offset are placed this far apart).
        palm_yaw_min: Least angle between a holding palm's normal and the rung axis (+Y for an
            untilted ladder) [deg].
    """

    torso_distance: tuple[float, float] = (0.25, 0.65)
    grasp_height: tuple[float, float] = (0.09, 0.11)
    foot_spacing: float = 0.24
    palm_yaw_min: float = 60.0

    def __post_init__(self) -> None:
        for name in ("torso_distance", "grasp_height"):
            low, high = getattr(self, name)
            _check(_finite(low, high) and 0.0 <= low <= high, f"StanceBounds.{name}",
                   (low, high), "two finite numbers 0 <= min <= max [m]")
        _check(_finite(self.foot_spacing) and self.foot_spacing > 0,
               "StanceBounds.foot_spacing", self.foot_spacing, "a number > 0 [m]")
        _check(_finite(self.palm_yaw_min) and 0.0 <= self.palm_yaw_min <= 90.0,
               "StanceBounds.palm_yaw_min", self.palm_yaw_min, "an angle in [0, 90] [deg]")


@dataclass(frozen=True)
class IKOptions:
    """Tuning of :func:`ik.solve_stance`.

    Attributes:
        bounds: Table III posture bounds.
        hand_spacing: Distance between the two hands along their rungs when no ``@along``
            offset is given [m].
        palm_line: Where the rung's contact line sits on the palm pad, from the pad centre
            toward the fingertips [m] (inside half the pad length).
        ground_foot_distance: Horizontal distance from the ladder plane back to a sole centre
            standing on the ground [m].
        foot_rung_offset: Distance from a sole's centre forward to the rung axis it stands
            on [m] (the rung under the ball of the foot).
        torso_frame: Frame whose distance from the ladder plane Table III bounds.
        dt: placo step [s]; with the URDF velocity limits it bounds each step.
        max_iterations: Solver steps per candidate.
        collision_margin: Distance the soft collision constraint keeps [m].
        collision_weight: Weight of the soft collision constraint.
        acceptance_clearance: Least clearance of an accepted pose, outside the whitelisted
            contact pairs [m].
        position_tolerance: Largest accepted contact position error [m].
        orientation_tolerance: Largest accepted contact orientation error [rad].
        finger_gap: Gap the closing fingers stop at, short of the rung [m].
        region_tolerance: Tolerance of the feasible CoM polygon [m].
    """

    bounds: StanceBounds = StanceBounds()
    hand_spacing: float = 0.40
    palm_line: float = 0.035
    ground_foot_distance: float = 0.30
    foot_rung_offset: float = 0.05
    torso_frame: str = "torso"
    dt: float = 0.05
    max_iterations: int = 400
    collision_margin: float = 0.02
    collision_weight: float = 100.0
    acceptance_clearance: float = 0.01
    position_tolerance: float = 1e-3
    orientation_tolerance: float = 0.01
    finger_gap: float = 1e-3
    region_tolerance: float = 5e-3

    def __post_init__(self) -> None:
        if not isinstance(self.bounds, StanceBounds):
            raise IKInputError(f"IKOptions.bounds must be a StanceBounds, got {self.bounds!r}")
        for name in ("hand_spacing", "ground_foot_distance", "dt", "collision_weight",
                     "position_tolerance", "orientation_tolerance", "finger_gap",
                     "region_tolerance"):
            value = getattr(self, name)
            _check(_finite(value) and value > 0, f"IKOptions.{name}", value, "a number > 0")
        for name in ("palm_line", "foot_rung_offset"):
            value = getattr(self, name)
            _check(_finite(value), f"IKOptions.{name}", value, "a finite number [m]")
        for name in ("collision_margin", "acceptance_clearance"):
            value = getattr(self, name)
            _check(_finite(value) and value >= 0, f"IKOptions.{name}", value, "a number >= 0 [m]")
        _check(isinstance(self.max_iterations, int) and self.max_iterations >= 1,
               "IKOptions.max_iterations", self.max_iterations, "an integer >= 1")
        _check(bool(self.torso_frame), "IKOptions.torso_frame", self.torso_frame, "a frame name")
