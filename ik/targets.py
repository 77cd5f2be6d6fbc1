"""Where each holding limb's pad must be: T_world_pad targets for feet and hands.

Conventions (those of :mod:`scenes`): a pad frame sits on the pad's contact face with +z along
its inward normal (the direction the hold pushes) and +x toward the toes or fingertips.

* A foot on the ground: the sole flat, x along the ladder's forward direction, ``ground_foot
  distance`` behind the ladder plane.
* A foot on a rung: the sole on the rung's top line, the rung axis ``foot_rung_offset``
  ahead of the sole centre, turned about the rung axis by ``foot_pitch`` (heel down): the
  sole is tangent to the rung that far around its top toward the robot.
* A hand on a rung (a hook grasp): the palm pad tangent to the rung with the rung's contact
  line ``palm_line`` from the pad centre toward the fingertips, turned about the rung axis by
  the angle at which the hand frame (the grasp point) is ``grasp_height`` above the rung axis,
  fingers pointing down behind the rung and curling under it.

A grasp height target follows the rung: it is kept inside the heights the hand frame reaches on
that rung (which shrink with its diameter) and inside the Table III bounds
(:func:`grasp_window`).

Lateral positions: a limb's slot is +-``hand_spacing``/2 (hands) or +-``foot_spacing``/2
(feet) about the rung centre, left positive; a stance's ``@ALONG`` is added to the slot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ik.errors import IKInputError
from ik.fingers import FingerCloser
from ik.limbs import SIDE, is_foot, is_hand
from ik.options import IKOptions, StanceBounds
from scenes import OnGround, OnRung, Rung, Scene, Stance

#: Relative rounding allowed when a height sits exactly at the top of the hand's reach [-].
_ROUNDING = 1e-12
#: Below this amplitude [m] the hand frame sits on the rung axis: no angle sets its height.
_DEGENERATE = 1e-12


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
    if is_hand(limb):
        return SIDE[limb] * (0.5 * options.hand_spacing + hand_offset) + hold.along
    return SIDE[limb] * 0.5 * options.bounds.foot_spacing + hold.along


def rung_point(rung: Rung, along: float, frame: LadderFrame, limb: str) -> np.ndarray:
    if abs(along) > rung.half_length:
        raise IKInputError.for_field(
            f"{limb} pad on {rung.name}", round(along, 6),
            f"a position within +-{rung.half_length} m of the rung centre (beyond it the pad "
            "centre is outside the rails); give a smaller @ALONG",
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
    normal, toes = foot_rung_frame(frame, options.foot_pitch)
    origin = point + rung.radius * normal - options.foot_rung_offset * toes
    return _pose(toes, y, normal, origin)


def foot_rung_frame(frame: LadderFrame, pitch: float) -> tuple[np.ndarray, np.ndarray]:
    """A sole's normal and its toes' direction on a rung, turned by ``pitch`` [rad] about the
    lateral axis from (up, forward): the normal leans back toward the robot and the toes
    rise. Shape (3,) each."""
    up = np.array([0.0, 0.0, 1.0])
    c, s = math.cos(pitch), math.sin(pitch)
    return c * up - s * frame.forward, c * frame.forward + s * up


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
    height: float, *, prefer: float | None = None,
) -> float:
    """The pad angle [rad] at which the grasp point is ``height`` [m] above the rung axis,
    the solution nearest ``prefer`` [rad] (``IKOptions.grasp_angle_prefer`` if None).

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
    if amplitude < _DEGENERATE or abs(height - c0) > amplitude * (1.0 + _ROUNDING):
        raise IKInputError.for_field(
            "grasp height", height,
            f"a height [m] this hand's frame reaches, {c0 - amplitude:.4f} to "
            f"{c0 + amplitude:.4f} m above the rung axis with palm_line = {palm_line} m; "
            "choose StanceBounds.grasp_height inside that range",
        )
    phase = math.atan2(c2, c1)
    offset = math.acos(min(1.0, max(-1.0, (height - c0) / amplitude)))
    roots = [math.remainder(phase + offset, 2 * math.pi),
             math.remainder(phase - offset, 2 * math.pi)]
    if prefer is None:
        prefer = IKOptions().grasp_angle_prefer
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


def grasp_window(
    rung: Rung, frame: LadderFrame, T_pad_hand: np.ndarray, palm_line: float,
    bounds: StanceBounds, margin: float, min_tilt: float = 0.0,
) -> tuple[float, float]:
    """Grasp heights above the rung axis [m] that the hand frame reaches on ``rung`` at least
    ``min_tilt`` [rad] from straight above the axis, and that lie ``margin`` [m] inside
    ``bounds.grasp_height``: (low, high).

    The hand frame turns about the rung axis at a fixed distance from it, which shrinks with
    the rung's radius, so thin rungs lower the window's top.

    Raises:
        IKInputError: if no height meets both (naming the rung, its diameter and both ranges).
    """
    reach_low, reach_high = grasp_height_range(rung, frame, T_pad_hand, palm_line)
    centre, amplitude = 0.5 * (reach_low + reach_high), 0.5 * (reach_high - reach_low)
    top = centre + amplitude * math.cos(min_tilt)
    bound_low, bound_high = bounds.grasp_height
    low = max(bound_low + margin, reach_low)
    high = min(bound_high - margin, top)
    if low > high:
        raise IKInputError.for_field(
            "StanceBounds.grasp_height", bounds.grasp_height,
            f"a range [m] (kept {margin} m inside) that meets {reach_low:.4f} to {top:.4f} m "
            f"above the axis of {rung.name} ({2e3 * rung.radius:.1f} mm diameter), where this "
            f"hand's frame reaches with palm_line = {palm_line} m and grasp_min_tilt = "
            f"{min_tilt} rad; widen the bounds or move palm_line toward the fingertips",
        )
    return low, high


def _line_crosses_pad(T_world_pad: np.ndarray, pad_size: np.ndarray, point: np.ndarray,
                      direction: np.ndarray) -> bool:
    """Whether the line ``point + s direction`` projected on the pad plane crosses the pad
    rectangle (extents ``pad_size`` along the pad's x and y [m])."""
    R, origin = T_world_pad[:3, :3], T_world_pad[:3, 3]
    p = R.T @ (np.asarray(point) - origin)
    d = R.T @ np.asarray(direction)
    d2 = d[:2]
    if np.linalg.norm(d2) < _DEGENERATE:  # the line pierces the pad plane
        hx, hy = 0.5 * np.asarray(pad_size)
        return abs(p[0]) <= hx and abs(p[1]) <= hy
    hx, hy = 0.5 * np.asarray(pad_size)
    corners = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    side = d2[0] * (corners[:, 1] - p[1]) - d2[1] * (corners[:, 0] - p[0])
    return bool(side.min() <= 0.0 <= side.max())


def pad_on_hold(
    scene: Scene, limb: str, hold, T_world_pad: np.ndarray, frame: LadderFrame,
    options: IKOptions,
) -> bool:
    """Whether a pad at ``T_world_pad``, shape (4, 4), already holds ``hold``: its face on the
    hold within ``options.position_tolerance`` [m] and ``options.orientation_tolerance``
    [rad] (a sole flat on the ground or at ``options.foot_pitch`` on a rung, a palm tangent
    to its rung with the rung's line across the pad), and
    for a rung within ``options.seed_along_tolerance`` [m] of the stance's place along it."""
    normal, origin = T_world_pad[:3, 2], T_world_pad[:3, 3]
    position, angle = options.position_tolerance, options.orientation_tolerance
    up = np.array([0.0, 0.0, 1.0])
    flat = float(np.dot(normal, up)) >= math.cos(angle)
    if isinstance(hold, OnGround):
        return flat and abs(float(origin[2]) - scene.ground.height) <= position
    rung = scene.rung(hold.index)
    if is_foot(limb) and not (
            float(np.dot(normal, foot_rung_frame(frame, options.foot_pitch)[0]))
            >= math.cos(angle)):
        return False
    if not is_foot(limb) and abs(float(np.dot(normal, rung.axis))) > math.sin(angle):
        return False
    depth = float(np.dot(origin - rung.centre, normal))
    if abs(depth - rung.radius) > position:
        return False
    pad_size = scene.robot.limbs[limb].pad_size
    if not _line_crosses_pad(T_world_pad, pad_size, rung.centre, rung.axis):
        return False
    sign = 1.0 if np.dot(rung.axis, frame.axis) > 0 else -1.0
    along = sign * float(np.dot(origin - rung.centre, rung.axis))
    return abs(along - lateral(limb, hold, options)) <= options.seed_along_tolerance


@dataclass(frozen=True, eq=False)
class StanceTargets:
    """Where a stance's holding limbs must be, for one candidate.

    Attributes:
        pads: Holding limb -> T_world_pad target, shape (4, 4) [m].
        fingers: Finger joint -> angle [rad] of each holding hand whose fingers close on its
            rung for this target (hands kept from the seed are not listed).
        grasp_heights: Holding hand -> its target's grasp height above the rung axis [m].
        kept: Limbs whose target is their pad pose in the caller's seed (already on the hold).
    """

    pads: dict[str, np.ndarray]
    fingers: dict[str, float]
    grasp_heights: dict[str, float]
    kept: tuple[str, ...] = ()


class TargetBuilder:
    """Pad and finger targets of stances in one scene.

    Attributes:
        frame: The ladder's frame.
        T_pad_hand: Hand -> the hand frame (the joint carrying the pad) in the pad frame,
            shape (4, 4).
        hand_joint: Hand -> pinocchio joint id of its hand frame.
        closers: Hand -> its :class:`FingerCloser` (hands with fingers).
    """

    def __init__(self, scene: Scene, options: IKOptions) -> None:
        self.scene = scene
        self.options = options
        self.frame = LadderFrame.of(scene)
        model = scene.model
        data = model.createData()
        pin.forwardKinematics(model, data, scene.robot.neutral())
        pin.updateFramePlacements(model, data)
        self.hand_joint: dict[str, int] = {}
        self.T_pad_hand: dict[str, np.ndarray] = {}
        self.closers: dict[str, FingerCloser] = {}
        for name, limb in scene.robot.limbs.items():
            if not is_hand(name):
                continue
            pad = scene.frame_id(limb.pad_frame)
            joint = int(model.frames[pad].parentJoint)
            self.hand_joint[name] = joint
            self.T_pad_hand[name] = (data.oMf[pad].inverse() * data.oMi[joint]).homogeneous
            if limb.is_hand:
                self.closers[name] = FingerCloser(
                    scene, name, scan_step=options.finger_scan_step,
                    bisections=options.finger_bisections)

    def hand_target(self, limb: str, hold: OnRung, hand_offset: float,
                    grasp_height: float) -> tuple[np.ndarray, float]:
        """T_world_pad of a hand on its rung, shape (4, 4), and the grasp height it has [m]:
        ``grasp_height`` [m] kept inside :func:`grasp_window` for that rung."""
        options = self.options
        rung = self.scene.rung(hold.index)
        along = lateral(limb, hold, options, hand_offset)
        point = rung_point(rung, along, self.frame, limb)
        low, high = grasp_window(rung, self.frame, self.T_pad_hand[limb], options.palm_line,
                                 options.bounds, options.grasp_margin, options.grasp_min_tilt)
        height = float(np.clip(grasp_height, low, high))
        angle = grasp_angle(rung, self.frame, self.T_pad_hand[limb], options.palm_line,
                            height, prefer=options.grasp_angle_prefer)
        return hand_pad_pose(point, rung, self.frame, GraspShape(angle, options.palm_line)), height

    def build(self, stance: Stance, spec, seed_q: np.ndarray | None = None) -> StanceTargets:
        """The targets of ``stance`` for candidate ``spec`` (a :class:`ik.CandidateSpec`).

        With ``seed_q`` (shape (nq,)) and ``options.keep_seeded_holds``, a limb whose pad at
        ``seed_q`` already lies on its hold (:func:`pad_on_hold`) keeps that pad pose.
        """
        scene, options = self.scene, self.options
        pads: dict[str, np.ndarray] = {}
        fingers: dict[str, float] = {}
        heights: dict[str, float] = {}
        kept: list[str] = []
        for limb, hold in stance.items():
            if is_hand(limb) and not isinstance(hold, OnRung):
                raise IKInputError.for_field(
                    limb, str(hold), f"a rung in stance {stance} (hands can only hold rungs)"
                )
            if seed_q is not None and options.keep_seeded_holds:
                current = scene.frame_pose(seed_q, scene.robot.limbs[limb].pad_frame)
                if pad_on_hold(scene, limb, hold, current, self.frame, options):
                    pads[limb] = current
                    kept.append(limb)
                    if is_hand(limb):
                        heights[limb] = grasp_height(current, self.T_pad_hand[limb],
                                                     scene.rung(hold.index))
                    continue
            if is_foot(limb):
                pads[limb] = foot_target(scene, limb, hold, self.frame, options)
                continue
            pads[limb], heights[limb] = self.hand_target(limb, hold, spec.hand_offset,
                                                         spec.grasp_height)
            if limb in self.closers:
                fingers.update(self.closers[limb].close(
                    pads[limb] @ self.T_pad_hand[limb], scene.rung(hold.index),
                    options.finger_gap))
        return StanceTargets(pads, fingers, heights, tuple(kept))
