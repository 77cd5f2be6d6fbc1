"""A small URDF writer for robots made of primitive shapes, with inertias from the shapes.

URDF has no capsule that urdfdom (and so pinocchio) reads: capsules are written as
``<cylinder>`` elements of the same radius whose ``length`` is the capsule's cylindrical part,
and the robot file's ``cylinders_are_capsules = true`` turns them back into capsules everywhere
(pinocchio/coal in :mod:`scenes.robot`, PyBullet in :mod:`scenes.pybullet_loader`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

from scenes.shapes import Shape


@dataclass(frozen=True)
class Geometry:
    """A shape placed in its link frame: origin xyz [m] and roll-pitch-yaw [rad]."""

    shape: Shape
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Link:
    """A rigid body whose mass sits uniformly in ``mass_shape``.

    Attributes:
        name: Link name.
        mass: [kg], > 0.
        mass_shape: Solid whose uniform density gives the inertia.
        mass_xyz, mass_rpy: Placement of that solid (and so of the centre of mass) [m], [rad].
        geometries: Collision (and visual) shapes; may be empty for motor links.
    """

    name: str
    mass: float
    mass_shape: Shape
    mass_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mass_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    geometries: tuple[Geometry, ...] = ()


@dataclass(frozen=True)
class Joint:
    """A ``revolute`` or ``fixed`` joint: limits [rad], effort [N m], velocity [rad/s]."""

    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 0.0
    velocity: float = 0.0


@dataclass
class UrdfBuilder:
    """Collects links and joints, then writes URDF text."""

    name: str
    links: list[Link] = field(default_factory=list)
    joints: list[Joint] = field(default_factory=list)

    def add_link(self, link: Link) -> None:
        self.links.append(link)

    def add_joint(self, joint: Joint) -> None:
        self.joints.append(joint)

    def to_xml(self) -> str:
        robot = ET.Element("robot", name=self.name)
        for link in self.links:
            robot.append(_link_element(link))
        for joint in self.joints:
            robot.append(_joint_element(joint))
        ET.indent(robot)
        return ET.tostring(robot, encoding="unicode") + "\n"


def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _origin(parent: ET.Element, xyz, rpy) -> None:
    ET.SubElement(parent, "origin", xyz=_fmt(xyz), rpy=_fmt(rpy))


def _shape_element(parent: ET.Element, shape: Shape) -> None:
    geometry = ET.SubElement(parent, "geometry")
    if shape.kind == "box":
        ET.SubElement(geometry, "box", size=_fmt(shape.size))
    elif shape.kind == "sphere":
        ET.SubElement(geometry, "sphere", radius=repr(shape.radius))
    else:  # capsules are written as cylinders (see module docstring)
        ET.SubElement(geometry, "cylinder", radius=repr(shape.radius), length=repr(shape.length))


def _link_element(link: Link) -> ET.Element:
    element = ET.Element("link", name=link.name)
    inertial = ET.SubElement(element, "inertial")
    _origin(inertial, link.mass_xyz, link.mass_rpy)
    ET.SubElement(inertial, "mass", value=repr(float(link.mass)))
    inertia = link.mass_shape.inertia(link.mass)
    ET.SubElement(
        inertial,
        "inertia",
        ixx=repr(float(inertia[0, 0])),
        ixy="0.0",
        ixz="0.0",
        iyy=repr(float(inertia[1, 1])),
        iyz="0.0",
        izz=repr(float(inertia[2, 2])),
    )
    for index, geometry in enumerate(link.geometries):
        for tag in ("visual", "collision"):
            child = ET.SubElement(element, tag, name=f"{link.name}_{index}")
            _origin(child, geometry.xyz, geometry.rpy)
            _shape_element(child, geometry.shape)
    return element


def _joint_element(joint: Joint) -> ET.Element:
    element = ET.Element("joint", name=joint.name, type=joint.kind)
    _origin(element, joint.xyz, joint.rpy)
    ET.SubElement(element, "parent", link=joint.parent)
    ET.SubElement(element, "child", link=joint.child)
    if joint.kind != "fixed":
        axis = np.asarray(joint.axis, dtype=float)
        ET.SubElement(element, "axis", xyz=_fmt(axis / np.linalg.norm(axis)))
        ET.SubElement(
            element,
            "limit",
            lower=repr(float(joint.lower)),
            upper=repr(float(joint.upper)),
            effort=repr(float(joint.effort)),
            velocity=repr(float(joint.velocity)),
        )
    return element


def cylinders_to_capsules(urdf_text: str) -> str:
    """The same URDF with every ``<cylinder>`` written as ``<capsule>`` (for PyBullet)."""
    root = ET.fromstring(urdf_text)
    for geometry in root.iter("geometry"):
        for cylinder in geometry.findall("cylinder"):
            cylinder.tag = "capsule"
    return ET.tostring(root, encoding="unicode")
