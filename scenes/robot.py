"""A robot: pinocchio model, collision geometry (coal primitives) and its four limbs."""

from __future__ import annotations

import difflib
import logging
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from scenes.errors import ConfigurationError, RobotFileError, UnknownFrameError
from scenes.robot_file import LIMBS, RobotDescription, load_robot_description
from stability.wrench import STANDARD_GRAVITY

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class Limb:
    """A limb resolved against the model.

    Attributes:
        name: ``left_hand``, ``right_hand``, ``left_foot`` or ``right_foot``.
        pad_frame: Frame at the centre of the pad's contact face; +z is the inward normal.
        pad_size: Contact rectangle extents along the pad frame's x and y, shape (2,) [m].
        contact_links: Links that may touch the hold this limb holds.
        fingers: Per finger, its joints from the palm outward.
        finger_links: Per finger, the child link of each of those joints.
        finger_torque: Torque limit of each finger joint [N m] (0 without fingers).
        finger_effective_length: Eq 7's effective finger length L_f [m] (0 without fingers).
    """

    name: str
    pad_frame: str
    pad_size: np.ndarray
    contact_links: tuple[str, ...]
    fingers: tuple[tuple[str, ...], ...]
    finger_links: tuple[tuple[str, ...], ...]
    finger_torque: float
    finger_effective_length: float

    @property
    def is_hand(self) -> bool:
        return bool(self.fingers)

    @property
    def finger_force(self) -> float:
        """Pull one finger can hold, tau_f / L_f [N] (0 without fingers)."""
        if not self.fingers:
            return 0.0
        return self.finger_torque / self.finger_effective_length

    @property
    def pull_capacity(self) -> float:
        """Eq 7 of the paper: n_f tau_f / L_f [N] (0 without fingers)."""
        return len(self.fingers) * self.finger_force

    def pad_corners(self) -> np.ndarray:
        """Pad rectangle corners in the pad frame, shape (4, 3) [m], counter-clockwise."""
        hx, hy = 0.5 * self.pad_size
        return np.array([[hx, hy, 0.0], [-hx, hy, 0.0], [-hx, -hy, 0.0], [hx, -hy, 0.0]])


def cylinders_to_capsules(geometry_model: pin.GeometryModel) -> None:
    """Replace, in place, every cylinder of a GeometryModel by the capsule it stands for (same
    radius and cylindrical length). Use it on any model built from a robot whose robot file
    says ``cylinders_are_capsules`` (e.g. placo's ``robot.collision_model``)."""
    for geometry in geometry_model.geometryObjects:
        if isinstance(geometry.geometry, coal.Cylinder):
            shape = geometry.geometry
            geometry.geometry = coal.Capsule(shape.radius, 2.0 * shape.halfLength)


def _check_inertials(urdf_text: str, source: Path) -> None:
    """Every link needs an inertial with a positive mass (PyBullet would give it 1 kg)."""
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as error:
        raise RobotFileError(f"{source}: URDF is not valid XML: {error}") from error
    for link in root.iter("link"):
        mass = link.find("inertial/mass")
        if mass is None or float(mass.get("value", "0")) <= 0.0:
            raise RobotFileError(
                f"{source}: URDF link {link.get('name')!r} has no inertial with a mass > 0 "
                "(every link needs one; PyBullet would give it 1 kg)"
            )


class Robot:
    """A floating-base robot with its collision geometry and limbs.

    Attributes:
        description: The parsed robot file and URDF.
        model: pinocchio model with a free-flyer root joint (q = [xyz, quat xyzw, joints]).
        collision_model: pinocchio GeometryModel of the robot's coal primitives.
        limbs: Limb name -> :class:`Limb`.
        mass: Total mass [kg].
        joint_names: Actuated joint names in pinocchio's order (the order of q[7:]).
    """

    def __init__(self, description: RobotDescription) -> None:
        self.description = description
        text = description.urdf_text
        _check_inertials(text, description.source)
        try:
            self.model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
            self.collision_model = pin.buildGeomFromUrdfString(
                self.model, text, pin.GeometryType.COLLISION
            )
        except (RuntimeError, ValueError) as error:
            raise RobotFileError(
                f"{description.source}: pinocchio cannot read the URDF: {error}"
            ) from error
        # pinocchio's default is 9.81; the project's one constant (PyBullet's too)
        self.model.gravity.linear[:] = (0.0, 0.0, -STANDARD_GRAVITY)
        if description.config.robot.cylinders_are_capsules:
            cylinders_to_capsules(self.collision_model)
        self.mass = float(pin.computeTotalMass(self.model))
        self.joint_names = tuple(self.model.names[2:])
        self._joint_q_index = {
            name: self.model.idx_qs[self.model.getJointId(name)] for name in self.joint_names
        }
        for name in self.joint_names:
            if self.model.nqs[self.model.getJointId(name)] != 1:
                raise RobotFileError(
                    f"{description.source}: joint {name!r} has "
                    f"{self.model.nqs[self.model.getJointId(name)]} coordinates; only revolute "
                    "and prismatic joints are supported"
                )
        self.link_names = tuple(
            frame.name for frame in self.model.frames if frame.type == pin.FrameType.BODY
        )
        self.limbs = {name: self._resolve_limb(name) for name in LIMBS}
        self.self_collision_ignore = tuple(
            (self._check_link(a, "robot.self_collision_ignore"),
             self._check_link(b, "robot.self_collision_ignore"))
            for a, b in description.config.robot.self_collision_ignore
        )
        logger.info(
            "robot %s: %.2f kg, %d joints, %d geometries",
            description.name, self.mass, len(self.joint_names), self.collision_model.ngeoms,
        )

    @classmethod
    def load(cls, name_or_path: str | Path = "humanoid") -> Robot:
        """Load a robot from a built-in name or a robot file path."""
        return cls(load_robot_description(name_or_path))

    def write_urdf(self, path: str | Path, *, capsule_tags: bool = False) -> Path:
        """Write the robot's URDF to ``path`` (for placo or a simulator) and return it.

        Args:
            path: Output file.
            capsule_tags: Write capsules as ``<capsule>`` (PyBullet reads them; urdfdom, and so
                pinocchio and placo, do not). Otherwise cylinders stand for capsules and
                :func:`cylinders_to_capsules` restores them in a loaded GeometryModel.
        """
        from scenes.urdf import cylinders_to_capsules as capsule_text

        text = self.description.urdf_text
        if capsule_tags and self.description.config.robot.cylinders_are_capsules:
            text = capsule_text(text)
        path = Path(path)
        path.write_text(text)
        return path

    # -- names -------------------------------------------------------------------------------

    def frame_id(self, name: str) -> int:
        """Index of a frame (link, joint or extra frame) by name.

        Raises:
            UnknownFrameError: naming close matches (pinocchio alone would return nframes).
        """
        if not self.model.existFrame(name):
            names = [frame.name for frame in self.model.frames]
            close = difflib.get_close_matches(name, names, n=5)
            hint = f"; close names: {', '.join(close)}" if close else ""
            raise UnknownFrameError(
                f"robot {self.description.name!r} has no frame {name!r}{hint} "
                f"({len(names)} frames)"
            )
        return int(self.model.getFrameId(name))

    def chain_joints(self, frame: str) -> tuple[str, ...]:
        """Names of the joints from the named frame up to the floating base, nearest first."""
        model = self.model
        joint = int(model.frames[self.frame_id(frame)].parentJoint)
        names = []
        while joint > 1:  # 0 is the universe, 1 the floating base
            names.append(model.names[joint])
            joint = int(model.parents[joint])
        return tuple(names)

    def joint_q_index(self, name: str) -> int:
        """Index in q of a one-coordinate joint."""
        if name not in self._joint_q_index:
            close = difflib.get_close_matches(name, self.joint_names, n=5)
            hint = f"; close names: {', '.join(close)}" if close else ""
            raise UnknownFrameError(
                f"robot {self.description.name!r} has no joint {name!r}{hint}"
            )
        return self._joint_q_index[name]

    def _check_link(self, name: str, where: str) -> str:
        if name not in self.link_names:
            close = difflib.get_close_matches(name, self.link_names, n=5)
            hint = f" (close names: {', '.join(close)})" if close else ""
            raise RobotFileError.for_field(where, name, f"a link of the URDF{hint}",
                                           source=str(self.description.source))
        return name

    def _resolve_limb(self, name: str) -> Limb:
        config = self.description.limb(name)
        where = f"limbs.{name}"
        if not self.model.existFrame(config.pad_frame):
            raise RobotFileError.for_field(f"{where}.pad_frame", config.pad_frame,
                                           "a frame of the URDF",
                                           source=str(self.description.source))
        links = tuple(
            self._check_link(link, f"{where}.contact_links") for link in config.contact_links
        )
        finger_links = []
        for finger in config.fingers:
            children = []
            for joint in finger:
                if joint not in self.joint_names:
                    raise RobotFileError.for_field(
                        f"{where}.fingers", joint, "names of movable joints of the URDF",
                        source=str(self.description.source),
                    )
                joint_id = self.model.getJointId(joint)
                children.append(self._joint_link(joint_id))
            finger_links.append(tuple(children))
        pad_size = np.array(config.pad_size, dtype=float)
        pad_size.setflags(write=False)
        return Limb(
            name=name,
            pad_frame=config.pad_frame,
            pad_size=pad_size,
            contact_links=links,
            fingers=config.fingers,
            finger_links=tuple(finger_links),
            finger_torque=config.finger_torque or 0.0,
            finger_effective_length=config.finger_effective_length or 0.0,
        )

    def _joint_link(self, joint_id: int) -> str:
        """The body (link) that a joint moves directly."""
        for frame in self.model.frames:
            if frame.type == pin.FrameType.BODY and frame.parentJoint == joint_id:
                parent_frame = self.model.frames[frame.parentFrame]
                if parent_frame.type == pin.FrameType.JOINT:
                    return frame.name
        raise RobotFileError(f"joint {self.model.names[joint_id]!r} moves no link")

    def geometry_link(self, geometry_index: int) -> str:
        """Name of the link a robot geometry object belongs to."""
        geometry = self.collision_model.geometryObjects[geometry_index]
        return self.model.frames[geometry.parentFrame].name

    # -- configurations ----------------------------------------------------------------------

    def neutral(self) -> np.ndarray:
        """The zero configuration with the base at the origin, shape (nq,)."""
        return pin.neutral(self.model)

    def configuration(
        self,
        joint_values: Mapping[str, float] | None = None,
        *,
        base_position=(0.0, 0.0, 0.0),
        base_quaternion_xyzw=(0.0, 0.0, 0.0, 1.0),
    ) -> np.ndarray:
        """A configuration from named joint values [rad] (others 0) and a base pose.

        Args:
            joint_values: Joint name -> value [rad or m].
            base_position: Base frame origin in the world, shape (3,) [m].
            base_quaternion_xyzw: Base orientation, shape (4,), normalised here.
        """
        q = self.neutral()
        position = np.asarray(base_position, dtype=float)
        quaternion = np.asarray(base_quaternion_xyzw, dtype=float)
        if position.shape != (3,):
            raise ConfigurationError.for_field("base_position", position.tolist(),
                                               "an array of shape (3,) [m]")
        if quaternion.shape != (4,) or np.linalg.norm(quaternion) == 0:
            raise ConfigurationError.for_field("base_quaternion_xyzw", quaternion.tolist(),
                                               "a non-zero array of shape (4,)")
        q[:3] = position
        q[3:7] = quaternion / np.linalg.norm(quaternion)
        for name, value in (joint_values or {}).items():
            q[self.joint_q_index(name)] = float(value)
        return q

    def joint_values(self, q: np.ndarray) -> dict[str, float]:
        """Joint name -> value of a configuration."""
        q = self.check_configuration(q)
        return {name: float(q[index]) for name, index in self._joint_q_index.items()}

    def check_configuration(self, q) -> np.ndarray:
        """``q`` as a float array of shape (nq,), or raise :class:`ConfigurationError`."""
        array = np.asarray(q, dtype=float)
        if array.shape != (self.model.nq,):
            raise ConfigurationError.for_field(
                "configuration", array.tolist(),
                f"an array of shape ({self.model.nq},) for robot {self.description.name!r}, "
                f"not of shape {array.shape}",
            )
        if not np.all(np.isfinite(array)):
            raise ConfigurationError.for_field("configuration", array.tolist(), "finite numbers")
        return array

    def random_configuration(self, rng: np.random.Generator, *, base_position=(0.0, 0.0, 1.0)):
        """A configuration with joints uniform within their limits and a random base orientation.

        Args:
            rng: numpy random generator (seed it for reproducible results).
            base_position: Base origin [m], shape (3,).
        """
        lower = self.model.lowerPositionLimit[7:]
        upper = self.model.upperPositionLimit[7:]
        q = self.neutral()
        q[:3] = base_position
        quaternion = rng.normal(size=4)
        q[3:7] = quaternion / np.linalg.norm(quaternion)
        q[7:] = rng.uniform(lower, upper)
        return q
