"""How a planning state maps to a robot configuration.

A planning state is a flat vector: optionally the floating base (position [m], then rotation
vector [rad], the exponential coordinates of the base orientation relative to a reference
orientation), then the chosen joints [rad]. Every other joint keeps its reference value (the
fingers, typically, stay as the IK closed them). The rotation vector is relative to the
reference so that it stays small (far from the exp map's singularity at pi) during a move.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from planner.errors import PlannerInputError
from scenes import Scene


class StateLayout:
    """Base (6) and chosen joints as a flat planning vector.

    Args:
        scene: The scene whose robot the configurations belong to.
        reference: Configuration that supplies the fixed joints and the base orientation the
            rotation vector is relative to, shape (nq,).
        joints: Names of the joints the planner moves; None for every joint that is not a
            finger joint.
        base: Whether the floating base is part of the state.
    """

    def __init__(
        self,
        scene: Scene,
        reference: np.ndarray,
        joints: Sequence[str] | None = None,
        *,
        base: bool = True,
    ) -> None:
        robot = scene.robot
        self.scene = scene
        self.reference = robot.check_configuration(reference).copy()
        if joints is None:
            fingers = {j for limb in robot.limbs.values() for f in limb.fingers for j in f}
            joints = [name for name in robot.joint_names if name not in fingers]
        joints = list(joints)
        for name in joints:
            if name not in robot.joint_names:
                raise PlannerInputError("joints", name,
                                        f"a joint of {robot.description.name}")
        self.joints = tuple(joints)
        self.base = bool(base)
        self.q_index = np.array([robot.joint_q_index(name) for name in joints], dtype=int)
        self.v_index = self.q_index - 1  # pinocchio: v has the base's 6, q its 7
        self.offset = 6 if self.base else 0
        self.dimension = self.offset + len(joints)
        self.R_reference = pin.Quaternion(self.reference[3:7]).toRotationMatrix()
        quaternion = self.reference[3:7] / np.linalg.norm(self.reference[3:7])
        self._quaternion = tuple(float(v) for v in quaternion)
        model = robot.model
        lower = model.lowerPositionLimit[self.q_index]
        upper = model.upperPositionLimit[self.q_index]
        self.joint_lower = lower.copy()
        self.joint_upper = upper.copy()

    def to_configuration(self, state) -> np.ndarray:
        """The configuration of a state (an OMPL state or an array of length ``dimension``)."""
        x = self.vector(state)
        q = self.reference.copy()
        if self.base:
            self.write_base(x, q)
        q[self.q_index] = x[self.offset:]
        return q

    def write_base(self, x: np.ndarray, q: np.ndarray) -> None:
        """Write the base of the state vector ``x`` into ``q[:7]``, the free-flyer part of a
        configuration: position [m], then the quaternion (x, y, z, w) of R_reference exp3(r)."""
        px, py, pz, rx, ry, rz = x[:6].tolist()
        q[0], q[1], q[2] = px, py, pz
        # q_reference * (sin(t/2) r/t, cos(t/2)), written out (this runs once per
        # projection step)
        angle = math.sqrt(rx * rx + ry * ry + rz * rz)
        if angle < 1e-9:
            scale, bw = 0.5, 1.0
        else:
            scale, bw = math.sin(0.5 * angle) / angle, math.cos(0.5 * angle)
        bx, by, bz = rx * scale, ry * scale, rz * scale
        ax, ay, az, aw = self._quaternion
        q[3] = aw * bx + bw * ax + ay * bz - az * by
        q[4] = aw * by + bw * ay + az * bx - ax * bz
        q[5] = aw * bz + bw * az + ax * by - ay * bx
        q[6] = aw * bw - ax * bx - ay * by - az * bz

    def from_configuration(self, q: np.ndarray) -> np.ndarray:
        """The state vector of a configuration, shape (dimension,)."""
        q = np.asarray(q, dtype=float)
        x = np.empty(self.dimension)
        if self.base:
            x[:3] = q[:3]
            rotation = pin.Quaternion(q[3:7]).toRotationMatrix()
            x[3:6] = pin.log3(self.R_reference.T @ rotation)
        x[self.offset:] = q[self.q_index]
        return x

    def vector(self, state) -> np.ndarray:
        """A state's values as an array, shape (dimension,)."""
        if isinstance(state, np.ndarray):
            return state
        return np.fromiter((state[i] for i in range(self.dimension)), float, self.dimension)

    def write(self, x: np.ndarray, state) -> None:
        """Write the vector ``x`` into an OMPL state (a RealVectorStateSpace state, or a
        constrained space's state, which OMPL 2.0.1 fills through ``copy``)."""
        if hasattr(state, "copy") and not hasattr(state, "__setitem__"):
            state.copy([float(v) for v in x])
            return
        for i in range(self.dimension):
            state[i] = float(x[i])
