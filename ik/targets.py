"""Where each holding limb's pad must be: T_world_pad targets for feet and hands.

Conventions (those of :mod:`scenes`): a pad frame sits on the pad's contact face with +z along
its inward normal (the direction the hold pushes) and +x toward the toes or fingertips.

* A foot on the ground: the sole flat, x along the ladder's forward direction, ``ground_foot
  distance`` behind the ladder plane.
* A foot on a rung: the sole flat on the rung's top line, the rung axis ``foot_rung_offset``
  ahead of the sole centre.
* A hand on a rung (a hook grasp): the palm pad tangent to the rung with the rung's contact
  line ``palm_line`` from the pad centre toward the fingertips, turned about the rung axis by
  the angle at which the hand frame (the grasp point) is ``grasp_height`` above the rung axis,
  fingers pointing down behind the rung and curling under it.

Lateral positions: a limb's slot is +-``hand_spacing``/2 (hands) or +-``foot_spacing``/2
(feet) about the rung centre, left positive; a stance's ``@ALONG`` is added to the slot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ik.bounds import IKOptions
from ik.errors import IKInputError
from scenes import OnGround, OnRung, Rung, Scene

SIDE = {"left_hand": 1.0, "right_hand": -1.0, "left_foot": 1.0, "right_foot": -1.0}


@dataclass(frozen=True, eq=False)
class LadderFrame:
    """Directions of the ladder: ``axis`` along the rungs (left), ``forward`` horizontal from
    the climber toward the ladder, ``normal`` of the ladder plane (toward the ladder), all
    unit (3,); ``origin`` a point of the ladder plane [m]."""

    origin: np.ndarray
    axis: np.ndarray
    forward: np.ndarray
    normal: np.ndarray

    @classmethod
    def of(cls, scene: Scene) -> LadderFrame:
        """The ladder frame of ``scene``; a scene without rungs gets the robot's start
        heading as ``forward`` and the start position as ``origin``."""
        up = np.array([0.0, 0.0, 1.0])
        if not scene.rungs:
            yaw = math.radians(scene.config.robot.start_yaw)
            forward = np.array([math.cos(yaw), math.sin(yaw), 0.0])
            axis = np.cross(up, forward)
            origin = np.array([*scene.config.robot.start_xy, 0.0])
            return cls(origin, axis, forward, forward)
        first, last = scene.rungs[0], scene.rungs[-1]
        axis = first.axis
        forward = np.cross(axis, up)
        forward /= np.linalg.norm(forward)
        start = np.array([*scene.config.robot.start_xy, 0.0])
        if np.dot(first.centre - start, forward) < 0:
            forward, axis = -forward, -axis
        rail = last.centre - first.centre
        if np.linalg.norm(rail) < 1e-9:
            rail = up
        normal = np.cross(rail, axis)
        normal /= np.linalg.norm(normal)
        if np.dot(normal, forward) < 0:
            normal = -normal
        return cls(first.centre.copy(), axis, forward, normal)

    def distance_behind(self, point: np.ndarray) -> float:
        """Distance of ``point`` behind the ladder plane (on the climber's side) [m]."""
        return float(np.dot(self.origin - np.asarray(point), self.normal))


@dataclass(frozen=True)
class GraspShape:
    """How a hand sits on a rung.

    Attributes:
        angle: Angle of the pad normal from the rung's upward radial [rad]; negative values
            turn it toward the ladder's ``forward`` (the palm behind the rung, a hook).
        palm_line: Position of the rung's contact line on the pad, from its centre toward the
            fingertips [m].
    """

    angle: float
    palm_line: float


def _pose(x: np.ndarray, y: np.ndarray, z: np.ndarray, origin: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, origin
    return T


def lateral(limb: str, hold: OnRung, options: IKOptions, hand_offset: float = 0.0) -> float:
    """Position along the rung of a limb's pad centre, from the rung centre [m]: the limb's
    slot, moved outward by ``hand_offset`` [m] for a hand, plus the stance's ``@ALONG``."""
    if limb.endswith("hand"):
        return SIDE[limb] * (0.5 * options.hand_spacing + hand_offset) + hold.along
    return SIDE[limb] * 0.5 * options.bounds.foot_spacing + hold.along


def rung_point(rung: Rung, along: float, frame: LadderFrame, limb: str) -> np.ndarray:
    if abs(along) > rung.half_length:
        raise IKInputError(
            f"{limb} on {rung.name}: its pad centre would be {along:+.3f} m from the rung "
            f"centre, outside the rails (|along| <= {rung.half_length} m); give a smaller @ALONG"
        )
    # rung.axis may point either way along the ladder's axis; use the ladder's
    sign = 1.0 if np.dot(rung.axis, frame.axis) > 0 else -1.0
    return rung.centre + sign * along * rung.axis


def foot_target(
    scene: Scene, limb: str, hold, frame: LadderFrame, options: IKOptions
) -> np.ndarray:
    """T_world_sole target for a foot on the ground or a rung, shape (4, 4)."""
    up = np.array([0.0, 0.0, 1.0])
    x = frame.forward
    y = np.cross(up, x)
    if isinstance(hold, OnGround):
        ground = scene.ground
        slot = SIDE[limb] * 0.5 * options.bounds.foot_spacing
        origin = frame.origin - options.ground_foot_distance * frame.forward + slot * frame.axis
        origin = origin.copy()
        origin[2] = ground.height
        return _pose(x, y, up, origin)
    rung = scene.rung(hold.index)
    point = rung_point(rung, lateral(limb, hold, options), frame, limb)
    origin = point + rung.radius * up - options.foot_rung_offset * x
    return _pose(x, y, up, origin)


def hand_pad_pose(
    point: np.ndarray, rung: Rung, frame: LadderFrame, shape: GraspShape
) -> np.ndarray:
    """T_world_pad of a palm on ``rung`` at ``point`` (on its axis, shape (3,) [m]) for
    ``shape``."""
    up = np.array([0.0, 0.0, 1.0])
    # radial directions of a horizontal rung: the upward one and the one toward the ladder
    radial_up = up - np.dot(up, rung.axis) * rung.axis
    radial_up /= np.linalg.norm(radial_up)
    radial_forward = np.cross(frame.axis, radial_up)
    if np.dot(radial_forward, frame.forward) < 0:
        radial_forward = -radial_forward
    a = shape.angle
    normal = math.cos(a) * radial_up - math.sin(a) * radial_forward  # rung -> pad
    fingers = math.sin(a) * radial_up + math.cos(a) * radial_forward
    contact = point + rung.radius * normal
    origin = contact - shape.palm_line * fingers
    y = np.cross(normal, fingers)
    return _pose(fingers, y, normal, origin)


def grasp_height(T_world_pad: np.ndarray, T_pad_hand: np.ndarray, rung: Rung) -> float:
    """Height of the hand frame above the rung axis for a pad pose [m]."""
    hand = (T_world_pad @ T_pad_hand)[:3, 3]
    return float(hand[2] - rung.centre[2])


def grasp_angle(
    rung: Rung, frame: LadderFrame, T_pad_hand: np.ndarray, palm_line: float,
    height: float, *, prefer: float = -0.8,
) -> float:
    """The pad angle [rad] at which the grasp point is ``height`` [m] above the rung axis,
    the solution nearest ``prefer`` [rad].

    The hand frame's height is c0 + c1 cos(a) + c2 sin(a) in the angle a (the pad's axes turn
    with a about the rung), so three poses give the coefficients and the root is closed-form.

    Raises:
        IKInputError: if no angle reaches ``height``.
    """
    samples = []
    for angle in (0.0, 0.5 * math.pi, math.pi):
        pose = hand_pad_pose(rung.centre, rung, frame, GraspShape(angle, palm_line))
        samples.append(grasp_height(pose, T_pad_hand, rung))
    c0 = 0.5 * (samples[0] + samples[2])
    c1 = 0.5 * (samples[0] - samples[2])
    c2 = samples[1] - c0
    amplitude = math.hypot(c1, c2)
    if amplitude < 1e-12 or abs(height - c0) > amplitude:
        raise IKInputError(
            f"grasp height {height} m: this hand's frame reaches {c0 - amplitude:.4f} to "
            f"{c0 + amplitude:.4f} m above the rung axis with palm_line = {palm_line} m; "
            "choose StanceBounds.grasp_height inside that range"
        )
    phase = math.atan2(c2, c1)
    offset = math.acos((height - c0) / amplitude)
    roots = [math.remainder(phase + offset, 2 * math.pi),
             math.remainder(phase - offset, 2 * math.pi)]
    return float(min(roots, key=lambda r: abs(r - prefer)))


def grasp_height_range(
    rung: Rung, frame: LadderFrame, T_pad_hand: np.ndarray, palm_line: float
) -> tuple[float, float]:
    """Least and greatest height of the hand frame above the rung axis over pad angles [m]."""
    samples = []
    for angle in (0.0, 0.5 * math.pi, math.pi):
        pose = hand_pad_pose(rung.centre, rung, frame, GraspShape(angle, palm_line))
        samples.append(grasp_height(pose, T_pad_hand, rung))
    c0 = 0.5 * (samples[0] + samples[2])
    amplitude = math.hypot(0.5 * (samples[0] - samples[2]), samples[1] - c0)
    return c0 - amplitude, c0 + amplitude
