"""Build a Scene in PyBullet: the same URDF (capsules as capsules) and the same world shapes.

The caller owns the physics client: pass its id (``pybullet.connect(pybullet.DIRECT)``), or
pass none and a new DIRECT client is connected for this scene; the default client is never
used. Joints and links are mapped by name, never by index.

Contact parameters: Bullet combines two bodies' friction coefficients by multiplying them
(restitution too; rolling and spinning friction as rolling_a * friction_b + rolling_b *
friction_a). Every robot link therefore gets lateral friction :data:`ROBOT_FRICTION` (1.0)
and every world body the scene's coefficient, so each robot/world contact runs at exactly the
scene's mu; rolling friction, spinning friction and restitution are 0 on both sides (rigid,
non-bouncing point contacts, as the estimators assume). :func:`contact_friction` reads the
combined values back from the engine.
"""

from __future__ import annotations

import logging
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import pybullet

from scenes.errors import ScenesError
from scenes.scene import Scene
from scenes.shapes import Shape

logger = logging.getLogger(__name__)


#: Lateral friction of every robot link [-]: 1.0, so a contact's combined (product)
#: coefficient is the world body's, which is the scene's mu.
ROBOT_FRICTION = 1.0


class PybulletLoadError(ScenesError):
    """PyBullet refused the robot or a world shape."""


def set_contact_dynamics(client: int, body: int, link: int, friction: float) -> None:
    """Give one body's link lateral friction ``friction`` [-] and zero rolling friction,
    spinning friction and restitution (see the module docstring)."""
    pybullet.changeDynamics(
        body,
        link,
        lateralFriction=float(friction),
        rollingFriction=0.0,
        spinningFriction=0.0,
        restitution=0.0,
        physicsClientId=client,
    )


@dataclass(frozen=True, eq=False)
class PybulletScene:
    """Handles of a scene loaded into one PyBullet client.

    Attributes:
        client: Physics client id.
        robot: Body id of the robot.
        world: World object name -> body id.
        joints: Joint name -> PyBullet joint index (movable and fixed joints).
        links: Link name -> PyBullet link index (-1 for the base link).
        T_base_inertial: Base link's inertial frame in its link frame, shape (4, 4).
        owns_client: True if the loader connected the client (``disconnect`` closes it).
    """

    client: int
    robot: int
    world: dict[str, int]
    joints: dict[str, int]
    links: dict[str, int]
    T_base_inertial: np.ndarray
    owns_client: bool

    def disconnect(self) -> None:
        """Close the client if the loader opened it."""
        if self.owns_client and pybullet.isConnected(physicsClientId=self.client):
            pybullet.disconnect(physicsClientId=self.client)


def _pose(position, quaternion_xyzw) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.array(
        pybullet.getMatrixFromQuaternion(quaternion_xyzw), dtype=float
    ).reshape(3, 3)
    T[:3, 3] = position
    return T


def _quaternion(rotation: np.ndarray) -> list[float]:
    return pin.Quaternion(np.asarray(rotation, dtype=float)).coeffs().tolist()  # x, y, z, w


def _shape_arguments(shape: Shape) -> dict:
    if shape.kind == "box":
        return {"shapeType": pybullet.GEOM_BOX, "halfExtents": [0.5 * s for s in shape.size]}
    if shape.kind == "sphere":
        return {"shapeType": pybullet.GEOM_SPHERE, "radius": shape.radius}
    kind = pybullet.GEOM_CYLINDER if shape.kind == "cylinder" else pybullet.GEOM_CAPSULE
    return {"shapeType": kind, "radius": shape.radius, "length": shape.length}


def load_pybullet(scene: Scene, *, client: int | None = None, q=None) -> PybulletScene:
    """Load the scene's robot and world into a PyBullet client.

    Args:
        scene: The scene.
        client: Physics client id; None connects a new DIRECT client.
        q: Initial configuration, shape (nq,); default the standing configuration.

    Raises:
        PybulletLoadError: if PyBullet cannot load the robot (wrapping its error).
    """
    owns = client is None
    if owns:
        client = pybullet.connect(pybullet.DIRECT)
    flags = pybullet.URDF_USE_INERTIA_FROM_FILE
    with tempfile.TemporaryDirectory(prefix="rung_urdf_") as folder:
        path = scene.robot.write_urdf(
            Path(folder) / f"{scene.robot.description.name}.urdf", capsule_tags=True
        )
        try:
            robot = pybullet.loadURDF(str(path), flags=flags, physicsClientId=client)
        except pybullet.error as error:
            raise PybulletLoadError(
                f"PyBullet cannot load robot {scene.robot.description.name!r} "
                f"(from {scene.robot.description.source}): {error}"
            ) from error
    joints, links = {}, {}
    base_name = pybullet.getBodyInfo(robot, physicsClientId=client)[0].decode()
    links[base_name] = -1
    for index in range(pybullet.getNumJoints(robot, physicsClientId=client)):
        info = pybullet.getJointInfo(robot, index, physicsClientId=client)
        joints[info[1].decode()] = index
        links[info[12].decode()] = index
        if info[2] != pybullet.JOINT_FIXED:
            # no motors holding the joints: the caller chooses the control mode
            pybullet.setJointMotorControl2(robot, index, pybullet.VELOCITY_CONTROL, force=0.0,
                                           physicsClientId=client)
    for index in links.values():
        set_contact_dynamics(client, robot, index, ROBOT_FRICTION)
    dynamics = pybullet.getDynamicsInfo(robot, -1, physicsClientId=client)
    T_base_inertial = _pose(dynamics[3], dynamics[4])
    T_base_inertial.setflags(write=False)
    world = {}
    for item in scene.world.objects:
        arguments = _shape_arguments(item.shape)
        collision = pybullet.createCollisionShape(
            **{k: v for k, v in arguments.items() if k != "length"},
            **({"height": arguments["length"]} if "length" in arguments else {}),
            physicsClientId=client,
        )
        body = pybullet.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=collision,
            basePosition=item.T_world_object[:3, 3].tolist(),
            baseOrientation=_quaternion(item.T_world_object[:3, :3]),
            physicsClientId=client,
        )
        friction = scene.config.friction.ground if item.kind == "ground" else (
            scene.config.friction.rungs
        )
        set_contact_dynamics(client, body, -1, friction / ROBOT_FRICTION)
        world[item.name] = body
    loaded = PybulletScene(client, robot, world, joints, links, T_base_inertial, owns)
    set_configuration(loaded, scene, scene.standing_configuration() if q is None else q)
    logger.info("loaded scene %s into PyBullet client %d", scene.name, client)
    return loaded


def contact_friction(loaded: PybulletScene) -> dict[str, dict[str, float]]:
    """The engine's combined contact parameters of the robot against each world object, read
    back with ``getDynamicsInfo``.

    Returns:
        World object name -> {"lateral", "rolling", "spinning", "restitution"}: the largest
        combined value over the robot's links (equal on every link when loaded here) [-].
    """
    def info(body: int, link: int) -> tuple[float, float, float, float]:
        d = pybullet.getDynamicsInfo(body, link, physicsClientId=loaded.client)
        return d[1], d[6], d[7], d[5]  # lateral, rolling, spinning friction, restitution

    robot = [info(loaded.robot, index) for index in loaded.links.values()]
    combined = {}
    for name, body in loaded.world.items():
        lateral_w, rolling_w, spinning_w, restitution_w = info(body, -1)
        combined[name] = {
            "lateral": max(lat * lateral_w for lat, _, _, _ in robot),
            "rolling": max(rol * lateral_w + rolling_w * lat for lat, rol, _, _ in robot),
            "spinning": max(spi * lateral_w + spinning_w * lat for lat, _, spi, _ in robot),
            "restitution": max(res * restitution_w for _, _, _, res in robot),
        }
    return combined


def set_configuration(loaded: PybulletScene, scene: Scene, q) -> None:
    """Reset the robot to configuration ``q`` (shape (nq,)), joints matched by name."""
    q = scene.robot.check_configuration(q)
    T_world_base = np.eye(4)
    T_world_base[:3, :3] = pin.Quaternion(np.asarray(q[3:7])).matrix()
    T_world_base[:3, 3] = q[:3]
    T_world_inertial = T_world_base @ loaded.T_base_inertial
    pybullet.resetBasePositionAndOrientation(
        loaded.robot, T_world_inertial[:3, 3].tolist(), _quaternion(T_world_inertial[:3, :3]),
        physicsClientId=loaded.client,
    )
    for name, value in scene.robot.joint_values(q).items():
        if name not in loaded.joints:
            raise PybulletLoadError(f"PyBullet robot has no joint {name!r}")
        pybullet.resetJointState(loaded.robot, loaded.joints[name], value,
                                 physicsClientId=loaded.client)


def link_poses(loaded: PybulletScene) -> dict[str, np.ndarray]:
    """Link name -> T_world_link (the URDF link frame, not the inertial frame), (4, 4) each."""
    position, orientation = pybullet.getBasePositionAndOrientation(
        loaded.robot, physicsClientId=loaded.client
    )
    poses = {}
    for name, index in loaded.links.items():
        if index == -1:
            poses[name] = _pose(position, orientation) @ np.linalg.inv(loaded.T_base_inertial)
            continue
        state = pybullet.getLinkState(loaded.robot, index, computeForwardKinematics=True,
                                      physicsClientId=loaded.client)
        poses[name] = _pose(state[4], state[5])
    return poses
