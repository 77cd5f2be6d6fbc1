"""Contact points between a limb and its hold, from world-frame geometry.

Each function returns ``stability.Contact`` objects whose normals are the direction of the force
the hold applies to the robot: the ground's upward normal, or the rung surface's outward radial
direction at the contact point. Points lie on the hold's surface. :class:`ContactExtractor`
applies them to a robot in a configuration (``Scene.contacts`` is its front door).
"""

from __future__ import annotations

from collections.abc import Callable

import coal
import numpy as np
import pinocchio as pin

from scenes.errors import ContactExtractionError
from scenes.force_limits import Effector, ForceLimits, Part
from scenes.holds import Ground, Rung
from scenes.robot import Robot
from scenes.stance import Hold, Stance
from stability import Contact


def pad_ground_contacts(
    T_world_pad: np.ndarray,
    pad_size: np.ndarray,
    ground: Ground,
    *,
    tolerance: float,
    max_force: float,
    effector: str,
) -> list[Contact]:
    """The pad corners within ``tolerance`` [m] of the ground (or below it), on the ground.

    Args:
        T_world_pad: Pad frame pose, shape (4, 4); the pad lies in its xy plane.
        pad_size: Pad extents along the frame's x and y, shape (2,) [m].
        ground: The ground hold.
        tolerance: Largest gap that still counts as touching [m].
        max_force: Cap on each contact's normal force [N].
        effector: Limb name stored in each contact.
    """
    contacts = []
    hx, hy = 0.5 * np.asarray(pad_size, dtype=float)
    for corner in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)):
        point = T_world_pad[:3, :3] @ np.array([corner[0], corner[1], 0.0]) + T_world_pad[:3, 3]
        if ground.surface_distance(point) <= tolerance:
            on_ground = np.array([point[0], point[1], ground.height])
            contacts.append(Contact(on_ground, ground.normal, ground.mu, max_force, effector))
    return contacts


def _clip(interval: list[float], offset: float, slope: float, limit: float) -> None:
    """Shrink ``interval`` [t0, t1] to where |offset + slope t| <= limit."""
    _clip_below(interval, offset, slope, limit)
    _clip_below(interval, -offset, -slope, limit)


def _clip_below(interval: list[float], offset: float, slope: float, limit: float) -> None:
    """Shrink ``interval`` to where offset + slope t <= limit."""
    if abs(slope) < 1e-12:
        if offset > limit:
            interval[0], interval[1] = 1.0, -1.0
        return
    bound = (limit - offset) / slope
    if slope > 0:
        interval[1] = min(interval[1], bound)
    else:
        interval[0] = max(interval[0], bound)


def pad_rung_contacts(
    T_world_pad: np.ndarray,
    pad_size: np.ndarray,
    rung: Rung,
    *,
    tolerance: float,
    max_force: float,
    effector: str,
) -> list[Contact]:
    """The ends of the line where the rung's surface meets a flat pad.

    The rung's surface line facing the pad is clipped to the pad rectangle, to the rung's clear
    length and to the part within ``tolerance`` [m] of the pad face; its two ends are the
    contacts (one if they coincide, none if nothing is left).

    Args: as :func:`pad_ground_contacts`, with ``rung`` the hold.
    """
    rotation, origin = T_world_pad[:3, :3], T_world_pad[:3, 3]
    inward = rotation[:, 2]  # from the environment into the robot: from the rung toward the pad
    radial = inward - np.dot(inward, rung.axis) * rung.axis
    if np.linalg.norm(radial) < 1e-9:
        return []  # pad face perpendicular to the rung: no line contact
    radial = radial / np.linalg.norm(radial)
    # the facing surface line p(t) = base + t * axis, in pad coordinates
    foot_of_origin = rung.centre + np.dot(origin - rung.centre, rung.axis) * rung.axis
    base = foot_of_origin + rung.radius * radial
    local_base = rotation.T @ (base - origin)
    local_axis = rotation.T @ rung.axis
    along_base = rung.axial(base)
    hx, hy = 0.5 * np.asarray(pad_size, dtype=float)
    interval = [-np.inf, np.inf]
    _clip(interval, local_base[0], local_axis[0], hx)
    _clip(interval, local_base[1], local_axis[1], hy)
    _clip(interval, along_base, 1.0, rung.half_length)
    # gap between the pad face and the line: -z (z is inward); keep gap <= tolerance
    _clip_below(interval, -local_base[2], -local_axis[2], tolerance)
    if not interval[0] <= interval[1]:
        return []
    ends = [interval[0]] if interval[1] - interval[0] < 1e-9 else interval
    return [
        Contact(base + t * rung.axis, radial, rung.mu, max_force, effector) for t in ends
    ]


def closest_point_on_segment_to_line(
    a: np.ndarray, b: np.ndarray, point: np.ndarray, direction: np.ndarray
) -> np.ndarray:
    """The point of segment [a, b] closest to the line ``point + s * direction`` (unit), (3,)."""
    segment = b - a
    w = a - point
    # minimise |w + t segment - s direction|^2 over s, then t in [0, 1]
    projected = segment - np.dot(segment, direction) * direction
    denominator = np.dot(projected, projected)
    if denominator < 1e-18:
        t = 0.0  # segment parallel to the line: every point is as close
    else:
        w_perp = w - np.dot(w, direction) * direction
        t = float(np.clip(-np.dot(w_perp, projected) / denominator, 0.0, 1.0))
    return a + t * segment


def capsule_rung_contact(
    a: np.ndarray,
    b: np.ndarray,
    radius: float,
    rung: Rung,
    *,
    tolerance: float,
    max_force: float,
    effector: str,
) -> Contact | None:
    """The contact of a capsule (a finger phalanx: axis [a, b] [m], radius [m]) with a rung.

    Returns the rung-surface point nearest the capsule if their gap is at most ``tolerance``
    [m] and it lies within the rung's clear length; otherwise None.
    """
    nearest = closest_point_on_segment_to_line(a, b, rung.centre, rung.axis)
    if rung.surface_distance(nearest) - radius > tolerance:
        return None
    along = rung.axial(nearest)
    if abs(along) > rung.half_length:
        return None
    radial = rung.radial(nearest)
    position = rung.centre + along * rung.axis + rung.radius * radial
    return Contact(position, radial, rung.mu, max_force, effector)


class ContactExtractor:
    """The contact points of a robot's limbs on their holds, capped by its force limits.

    Owns a pinocchio Data and a GeometryData of the robot's collision model; each call writes
    them, so use one extractor per thread.

    Args:
        robot: The robot.
        force_limits: Caps for each point (palm, sole, phalanx).
        tolerance: Largest gap between a limb's point and its hold's surface that still counts
            as touching [m].
    """

    def __init__(self, robot: Robot, force_limits: ForceLimits, *, tolerance: float) -> None:
        self.robot = robot
        self.force_limits = force_limits
        self.tolerance = float(tolerance)
        self._data = robot.model.createData()
        self._geometry_data = pin.GeometryData(robot.collision_model)
        objects = robot.collision_model.geometryObjects
        # per hand: each phalanx capsule (or cylinder) as (geometry index, radius, half length)
        self._phalanges: dict[str, list[tuple[int, float, float]]] = {}
        for name, limb in robot.limbs.items():
            shapes = []
            for finger in limb.finger_links:
                for link in finger:
                    for index, geometry in enumerate(objects):
                        shape = geometry.geometry
                        if robot.geometry_link(index) == link and isinstance(
                            shape, (coal.Capsule, coal.Cylinder)
                        ):
                            shapes.append((index, float(shape.radius), float(shape.halfLength)))
            self._phalanges[name] = shapes
        self._pad_frames = {name: robot.frame_id(limb.pad_frame)
                            for name, limb in robot.limbs.items()}
        # per limb: its pad's effector, and for a hand its fingers' effector
        self._pads = {name: Effector.of_limb(name) for name in robot.limbs}
        self._fingers = {name: Effector(name, Part.FINGERS)
                         for name, pad in self._pads.items() if pad.part is Part.PALM}

    def contacts(
        self, q: np.ndarray, stance: Stance, hold_of: Callable[[Hold], Rung | Ground]
    ) -> list[Contact]:
        """Contact points of every limb on its hold, for ``stance`` in configuration ``q``.

        Feet and pads on the ground give the pad corners; a pad on a rung gives the ends of
        the rung's line on the pad; a hand on a rung adds one point per phalanx touching it.
        Phalanx points belong to the hand's FINGERS effector, the others to the limb's PALM
        or SOLE, each capped at that effector's :meth:`ForceLimits.point_cap`.

        Args:
            q: A checked configuration, shape (nq,).
            stance: The limbs' holds.
            hold_of: The scene's hold object for a stance entry.

        Raises:
            ContactExtractionError: if a limb with a hold has no point within the tolerance.
        """
        model = self.robot.model
        pin.framesForwardKinematics(model, self._data, q)
        pin.updateGeometryPlacements(model, self._data, self.robot.collision_model,
                                     self._geometry_data, q)
        limits = self.force_limits
        tolerance = self.tolerance
        result: list[Contact] = []
        for limb_name, hold in stance.items():
            limb = self.robot.limbs[limb_name]
            target = hold_of(hold)
            T_world_pad = self._data.oMf[self._pad_frames[limb_name]].homogeneous
            pad = self._pads[limb_name]
            pad_cap = limits.point_cap(pad)
            if isinstance(target, Ground):
                found = pad_ground_contacts(T_world_pad, limb.pad_size, target,
                                            tolerance=tolerance, max_force=pad_cap,
                                            effector=pad.name)
            else:
                found = pad_rung_contacts(T_world_pad, limb.pad_size, target,
                                          tolerance=tolerance, max_force=pad_cap,
                                          effector=pad.name)
                if pad.part is Part.PALM:
                    found += self._finger_contacts(limb_name, target)
            if not found:
                raise ContactExtractionError(
                    f"{limb_name} is assigned to {hold} but no point of it is within "
                    f"contacts.tolerance = {tolerance} m of {target.name}"
                )
            result.extend(found)
        return result

    def _finger_contacts(self, hand: str, rung: Rung) -> list[Contact]:
        fingers = self._fingers[hand]
        cap = self.force_limits.point_cap(fingers)
        contacts = []
        for index, radius, half in self._phalanges[hand]:
            placement = self._geometry_data.oMg[index]
            a = placement.act(np.array([0.0, 0.0, half]))
            b = placement.act(np.array([0.0, 0.0, -half]))
            contact = capsule_rung_contact(a, b, radius, rung, tolerance=self.tolerance,
                                           max_force=cap, effector=fingers.name)
            if contact is not None:
                contacts.append(contact)
        return contacts
