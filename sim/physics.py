"""One robot pose in one PyBullet client: pinning, joint servos, contact and CoM readings.

The caller passes a client id (or none: a new DIRECT client is connected and owned here); the
default client is never used. Joints are matched by name.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pybullet

from scenes import GRAVITY, Scene
from scenes.pybullet_loader import PybulletScene, contact_friction, link_poses, load_pybullet
from sim.errors import SimError, SimInputError
from sim.limits import grip_scale
from sim.settings import SimSettings

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class EngineContact:
    """One contact point PyBullet reports between a robot link and a world object.

    Attributes:
        link: Robot link name.
        world_object: Scene world object name ("ground", "rung_3", ...).
        position: Point on the world object, shape (3,) [m].
        normal: Unit normal from the world object towards the robot, shape (3,).
        normal_force: Normal force PyBullet applied [N].
        distance: Signed distance, negative when penetrating [m].
    """

    link: str
    world_object: str
    position: np.ndarray
    normal: np.ndarray
    normal_force: float
    distance: float
    friction_force: np.ndarray


def engine_friction(loaded: PybulletScene) -> dict[str, float]:
    """The engine's combined robot/world lateral friction, read back from PyBullet:
    ``{"ground": mu, "rungs": mu}`` (rungs and cage bars; absent kinds left out) [-].

    Raises:
        SimError: if two rungs or bars combine differently with the robot.
    """
    values: dict[str, set[float]] = {}
    for name, combined in contact_friction(loaded).items():
        kind = "ground" if name == "ground" else "rungs"
        values.setdefault(kind, set()).add(round(combined["lateral"], 12))
    for kind, found in values.items():
        if len(found) != 1:
            raise SimError(f"PyBullet {kind} friction differs between bodies: {sorted(found)}")
    return {kind: found.pop() for kind, found in values.items()}


class Simulation:
    """A scene loaded into PyBullet with the robot held in a pose by its joint servos.

    State is explicit and mutable: :meth:`step` advances the physics, :meth:`release` removes
    the pin on the base. Use :meth:`close` (or ``with``) to disconnect an owned client.

    Args:
        scene: The scene (robot and world).
        q: Pose to hold, shape (nq,).
        settings: Physics settings.
        client: PyBullet client id; None connects a new DIRECT client.
        gui: Connect a GUI client instead of DIRECT (only when ``client`` is None).
        finger_torque: Torque limit of every finger joint [N m]; default the robot file's.
        closing_limbs: Hands whose fingers are driven ``settings.finger_squeeze`` beyond the
            pose, to press on their rung.
        external_force: A constant force on the robot's base link, applied at its frame
            origin, in the world frame, shape (3,) [N] (a carried load, a rope, wind).
    """

    def __init__(
        self,
        scene: Scene,
        q: np.ndarray,
        *,
        settings: SimSettings | None = None,
        client: int | None = None,
        gui: bool = False,
        finger_torque: float | None = None,
        closing_limbs: tuple[str, ...] = (),
        external_force=None,
    ) -> None:
        settings = SimSettings() if settings is None else settings
        self.scene = scene
        self.settings = settings
        # Check every input before a client is connected, so a bad one leaks nothing.
        self.external_force = (
            None if external_force is None else np.asarray(external_force, dtype=float)
        )
        if self.external_force is not None and (
            self.external_force.shape != (3,) or not np.all(np.isfinite(self.external_force))
        ):
            raise SimInputError.for_field("external_force", external_force, "3 finite numbers [N]")
        if gui and client is not None:
            raise SimInputError.for_field(
                "client", client, "None with gui=True (the GUI opens its own client)")
        q = scene.robot.check_configuration(q)
        if client is None and gui:
            client = pybullet.connect(pybullet.GUI)
            self._owns_gui = True
        else:
            self._owns_gui = False
        self.loaded: PybulletScene = load_pybullet(scene, client=client, q=q)
        self.client = self.loaded.client
        pybullet.setGravity(0.0, 0.0, -GRAVITY, physicsClientId=self.client)
        pybullet.setTimeStep(settings.time_step, physicsClientId=self.client)
        pybullet.setPhysicsEngineParameter(
            numSolverIterations=settings.solver_iterations, physicsClientId=self.client
        )
        self.q0 = scene.robot.check_configuration(q).copy()
        #: Combined robot/world friction read back from the engine, by kind [-].
        self.friction = engine_friction(self.loaded)
        self.time = 0.0
        self._world_names = {body: name for name, body in self.loaded.world.items()}
        self._link_names = {index: name for name, index in self.loaded.links.items()}
        self._masses = {
            index: pybullet.getDynamicsInfo(self.loaded.robot, index, physicsClientId=self.client)[
                0
            ]
            for index in self.loaded.links.values()
        }
        #: Finger torque over the robot file's: the scale on every grip limit (Eq 7) [-].
        self.grip = grip_scale(scene.force_limits, finger_torque)
        self._servo(finger_torque, closing_limbs)
        self._pin = self._pin_base()

    # -- set-up ------------------------------------------------------------------------------

    def _servo(self, finger_torque: float | None, closing_limbs: tuple[str, ...]) -> None:
        model = self.scene.model
        robot = self.scene.robot
        finger_joints = {
            joint: limb.name
            for limb in robot.limbs.values()
            for finger in limb.fingers
            for joint in finger
        }
        names, indices, targets, forces = [], [], [], []
        for name, value in robot.joint_values(self.q0).items():
            joint_id = model.getJointId(name)
            effort = float(model.effortLimit[model.joints[joint_id].idx_v])
            if name in finger_joints:
                limb = robot.limbs[finger_joints[name]]
                effort = limb.finger_torque if finger_torque is None else finger_torque
                if limb.name in closing_limbs:
                    upper = float(model.upperPositionLimit[model.joints[joint_id].idx_q])
                    value = min(value + self.settings.finger_squeeze, upper)
            names.append(name)
            indices.append(self.loaded.joints[name])
            targets.append(value)
            forces.append(effort)
        #: Names of the servoed joints, the order of :meth:`track` and :meth:`joint_positions`.
        self.servo_joints: tuple[str, ...] = tuple(names)
        self._joint_indices = indices
        #: Joint name -> torque limit its servo runs at [N m] (fingers at the finger torque).
        self.torque_limits = {
            name: force for name, force in zip(robot.joint_values(self.q0), forces, strict=True)
        }
        self._finger_joints = set(finger_joints)
        self._servo_forces = forces
        pybullet.setJointMotorControlArray(
            self.loaded.robot,
            indices,
            pybullet.POSITION_CONTROL,
            targetPositions=targets,
            forces=forces,
            positionGains=[self.settings.position_gain] * len(indices),
            velocityGains=[self.settings.velocity_gain] * len(indices),
            physicsClientId=self.client,
        )

    def _pin_base(self) -> int:
        position, orientation = pybullet.getBasePositionAndOrientation(
            self.loaded.robot, physicsClientId=self.client
        )
        return pybullet.createConstraint(
            self.loaded.robot,
            -1,
            -1,
            -1,
            pybullet.JOINT_FIXED,
            [0, 0, 0],
            [0, 0, 0],
            position,
            childFrameOrientation=orientation,
            physicsClientId=self.client,
        )

    # -- running -----------------------------------------------------------------------------

    def step(self, steps: int = 1) -> None:
        """Advance the physics by ``steps`` time steps."""
        for _ in range(steps):
            if self.external_force is not None:  # PyBullet clears forces after every step
                origin = self.base_pose()[:3, 3]
                pybullet.applyExternalForce(
                    self.loaded.robot,
                    -1,
                    self.external_force.tolist(),
                    origin.tolist(),
                    pybullet.WORLD_FRAME,
                    physicsClientId=self.client,
                )
            pybullet.stepSimulation(physicsClientId=self.client)
        self.time += steps * self.settings.time_step

    def track(self, positions: np.ndarray, velocities: np.ndarray | None = None,
              slots: np.ndarray | None = None) -> None:
        """Move every servo's target to ``positions`` [rad], in :attr:`servo_joints` order,
        shape (n,), with velocity targets ``velocities`` [rad/s] (zero when None); the torque
        limits stay those set at construction. ``slots`` (indices into :attr:`servo_joints`)
        limits this to those servos; the others keep their mode."""
        count = len(self._joint_indices)
        positions = np.asarray(positions, dtype=float)
        velocities = np.zeros(count) if velocities is None else np.asarray(velocities, float)
        if positions.shape != (count,) or velocities.shape != (count,):
            raise SimError(
                f"track: positions and velocities must have shape ({count},), got "
                f"{positions.shape} and {velocities.shape}"
            )
        indices, forces = self._joint_indices, self._servo_forces
        if slots is not None:
            slots = np.asarray(slots, dtype=int)
            positions, velocities = positions[slots], velocities[slots]
            indices = [indices[i] for i in slots]
            forces = [forces[i] for i in slots]
        pybullet.setJointMotorControlArray(
            self.loaded.robot,
            indices,
            pybullet.POSITION_CONTROL,
            targetPositions=positions.tolist(),
            targetVelocities=velocities.tolist(),
            forces=forces,
            positionGains=[self.settings.position_gain] * len(indices),
            velocityGains=[self.settings.velocity_gain] * len(indices),
            physicsClientId=self.client,
        )

    def set_servo_limits(self, limits) -> None:
        """Set the torque limit [N m] the servos of the named joints run at from the next
        :meth:`track` on (``limits``: joint name -> torque >= 0)."""
        for name, torque in limits.items():
            if name not in self.servo_joints:
                raise SimInputError.for_field("servo limit joint", name,
                                              "a servoed joint of the robot")
            torque = float(torque)
            if not (np.isfinite(torque) and torque >= 0.0):
                raise SimInputError.for_field(f"servo limit of {name}", torque,
                                              "a finite torque >= 0 [N m]")
            self._servo_forces[self.servo_joints.index(name)] = torque

    def joint_positions(self) -> np.ndarray:
        """Measured positions of the servoed joints, :attr:`servo_joints` order [rad]."""
        states = pybullet.getJointStates(
            self.loaded.robot, self._joint_indices, physicsClientId=self.client
        )
        return np.array([state[0] for state in states], dtype=float)

    def release(self) -> None:
        """Remove the pin on the base: from now on only the contacts hold the robot."""
        if self._pin is not None:
            pybullet.removeConstraint(self._pin, physicsClientId=self.client)
            self._pin = None

    @property
    def pinned(self) -> bool:
        return self._pin is not None

    # -- readings ----------------------------------------------------------------------------

    def base_pose(self) -> np.ndarray:
        """T_world_base of the robot's base link (its URDF frame), shape (4, 4)."""
        position, orientation = pybullet.getBasePositionAndOrientation(
            self.loaded.robot, physicsClientId=self.client
        )
        T_world_inertial = np.eye(4)
        T_world_inertial[:3, :3] = np.reshape(pybullet.getMatrixFromQuaternion(orientation), (3, 3))
        T_world_inertial[:3, 3] = position
        return T_world_inertial @ np.linalg.inv(self.loaded.T_base_inertial)

    def link_pose(self, name: str) -> np.ndarray:
        """T_world_link of a robot link, shape (4, 4)."""
        if name not in self.loaded.links:
            raise SimError(f"unknown robot link {name!r}")
        return link_poses(self.loaded)[name]

    def center_of_mass(self) -> np.ndarray:
        """Whole-body CoM from PyBullet's link inertial frames, shape (3,) [m]."""
        total = np.zeros(3)
        mass = 0.0
        for index, link_mass in self._masses.items():
            if index == -1:
                position, _ = pybullet.getBasePositionAndOrientation(
                    self.loaded.robot, physicsClientId=self.client
                )
            else:
                position = pybullet.getLinkState(
                    self.loaded.robot, index, physicsClientId=self.client
                )[0]
            total += link_mass * np.asarray(position)
            mass += link_mass
        return total / mass

    def torque_usage(self) -> dict[str, float]:
        """|applied motor torque| / its limit for every non-finger joint at the last step [-]
        (1 means the servo is saturated)."""
        names = [n for n in self.torque_limits if n not in self._finger_joints]
        states = pybullet.getJointStates(
            self.loaded.robot, [self.loaded.joints[n] for n in names], physicsClientId=self.client
        )
        return {
            name: abs(state[3]) / self.torque_limits[name]
            for name, state in zip(names, states, strict=True)
            if self.torque_limits[name] > 0
        }

    def contacts(self) -> list[EngineContact]:
        """Every contact point between the robot and the world at this step."""
        points = pybullet.getContactPoints(bodyA=self.loaded.robot, physicsClientId=self.client)
        found = []
        for point in points:
            body_b = point[2]
            if body_b not in self._world_names:
                continue  # self-contact
            found.append(
                EngineContact(
                    link=self._link_names[point[3]],
                    world_object=self._world_names[body_b],
                    position=np.asarray(point[6], dtype=float),
                    normal=np.asarray(point[7], dtype=float),
                    normal_force=float(point[9]),
                    distance=float(point[8]),
                    friction_force=point[10] * np.asarray(point[11], dtype=float)
                    + point[12] * np.asarray(point[13], dtype=float),
                )
            )
        return found

    def close(self) -> None:
        """Disconnect the client if this simulation opened it."""
        if self._owns_gui and pybullet.isConnected(physicsClientId=self.client):
            pybullet.disconnect(physicsClientId=self.client)
        else:
            self.loaded.disconnect()

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
