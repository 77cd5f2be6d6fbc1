"""Close a hand's fingers onto its rung: the paper's bisection to contact, joint by joint.

With the palm fixed on the rung, each finger's proximal joint closes until its phalanges are
``gap`` from the rung's surface, then the distal joint does the same. Distances are between
the phalanx capsules and the rung's axis line (radii subtracted), in the hand frame, so the
result depends only on where the hand sits on the rung.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

from scenes import Rung, Scene


def _segment_line_distance(a: np.ndarray, b: np.ndarray, point: np.ndarray,
                           direction: np.ndarray) -> float:
    """Distance between segment [a, b] and the line ``point + s direction`` (unit) [m]."""
    best = np.inf
    # the closest pair is at an endpoint or at the interior stationary point
    segment = b - a
    projected = segment - np.dot(segment, direction) * direction
    candidates = [0.0, 1.0]
    denominator = float(np.dot(projected, projected))
    if denominator > 1e-18:
        w = a - point
        w_perp = w - np.dot(w, direction) * direction
        candidates.append(float(np.clip(-np.dot(w_perp, projected) / denominator, 0.0, 1.0)))
    for t in candidates:
        p = a + t * segment - point
        best = min(best, float(np.linalg.norm(p - np.dot(p, direction) * direction)))
    return best


class FingerCloser:
    """Finger joint angles that wrap a hand around a rung, for one scene's robot.

    Args:
        scene: The scene.
        limb: The hand.
        scan_step: Step of the scan for first contact, before the bisection [rad].
        bisections: Bisection steps once the scan brackets the contact [-].
    """

    def __init__(self, scene: Scene, limb: str, *, scan_step: float = 0.05,
                 bisections: int = 30) -> None:
        self.scene = scene
        self.scan_step = scan_step
        self.bisections = bisections
        self.limb = scene.robot.limbs[limb]
        model = scene.model
        self.model = model
        self.data = model.createData()
        #: the hand frame is the joint frame that carries the pad (the wrist)
        self.hand_joint = int(model.frames[scene.frame_id(self.limb.pad_frame)].parentJoint)
        collision = scene.robot.collision_model
        self._phalanges: dict[str, list[tuple[int, float, float]]] = {}
        for index, geometry in enumerate(collision.geometryObjects):
            link = scene.robot.geometry_link(index)
            shape = geometry.geometry
            if isinstance(shape, (coal.Capsule, coal.Cylinder)):
                self._phalanges.setdefault(link, []).append(
                    (index, float(shape.radius), float(shape.halfLength))
                )
        self.collision = collision
        self._cache: dict[tuple, dict[str, float]] = {}
        self.q_index = {
            joint: scene.robot.joint_q_index(joint) for finger in self.limb.fingers
            for joint in finger
        }

    def _segments(self, q: np.ndarray, links: tuple[str, ...]) -> list[tuple]:
        """Capsule axes of ``links`` in the hand frame: (a, b, radius) each [m]."""
        pin.forwardKinematics(self.model, self.data, q)
        T_hand_world = self.data.oMi[self.hand_joint].inverse()
        result = []
        for link in links:
            for index, radius, half in self._phalanges.get(link, []):
                geometry = self.collision.geometryObjects[index]
                joint_pose = self.data.oMi[geometry.parentJoint]
                placement = T_hand_world * joint_pose * geometry.placement
                a = placement.act(np.array([0.0, 0.0, half]))
                b = placement.act(np.array([0.0, 0.0, -half]))
                result.append((a, b, radius))
        return result

    def _gap(self, q, links, axis_point, axis_direction, rung_radius) -> float:
        gaps = [
            _segment_line_distance(a, b, axis_point, axis_direction) - radius - rung_radius
            for a, b, radius in self._segments(q, links)
        ]
        return min(gaps) if gaps else np.inf

    def close(self, T_world_hand: np.ndarray, rung: Rung, gap: float) -> dict[str, float]:
        """Joint name -> angle [rad] of every finger joint of this hand, closed to ``gap``
        [m] from the rung's surface (or to the joint's upper limit if it never touches),
        with the hand frame at ``T_world_hand``, shape (4, 4)."""
        T_hand_world = np.linalg.inv(T_world_hand)
        axis_point = T_hand_world[:3, :3] @ rung.centre + T_hand_world[:3, 3]
        axis_direction = T_hand_world[:3, :3] @ rung.axis
        # the answer depends only on the rung's axis line in the hand frame
        foot = axis_point - np.dot(axis_point, axis_direction) * axis_direction
        sign = 1.0 if axis_direction[np.argmax(np.abs(axis_direction))] > 0 else -1.0
        key = (*np.round(foot, 9), *np.round(sign * axis_direction, 9), rung.radius, gap)
        if key in self._cache:
            return dict(self._cache[key])
        q = self.scene.robot.neutral()
        angles: dict[str, float] = {}
        for finger, links in zip(self.limb.fingers, self.limb.finger_links, strict=True):
            for depth, joint in enumerate(finger):
                index = self.q_index[joint]
                moving = links[depth:]
                lower = float(self.model.lowerPositionLimit[index])
                upper = float(self.model.upperPositionLimit[index])

                def gap_at(angle: float, index=index, moving=moving) -> float:
                    q[index] = angle
                    return self._gap(q, moving, axis_point, axis_direction, rung.radius)

                angle = lower
                if gap_at(lower) > gap:
                    previous = lower
                    angle = upper
                    for value in np.arange(lower + self.scan_step, upper + 1e-9, self.scan_step):
                        if gap_at(value) <= gap:
                            low, high = previous, float(value)
                            for _ in range(self.bisections):
                                middle = 0.5 * (low + high)
                                if gap_at(middle) > gap:
                                    low = middle
                                else:
                                    high = middle
                            angle = low
                            break
                        previous = float(value)
                q[index] = angle
                angles[joint] = float(angle)
        self._cache[key] = dict(angles)
        return angles
