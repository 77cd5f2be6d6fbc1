"""The built-in DRC-Hubo-like humanoid, generated from parameters as URDF.

Segment lengths and masses follow Table I of Ellenberg & Oh (torso 290 mm / 12 kg, upper and
lower leg 350 mm / 5.1 and 4.0 kg, foot 220 x 110 mm / 2.2 kg, upper and lower arm 250 mm / 3.5
and 2 kg); pelvis, head, hands and small motor links bring the total to about 53 kg. Joint
limits follow the public DRC Hubo model where known. In the zero configuration the robot
stands upright facing +x (y to its left, z up) with its arms hanging down, palms facing +x.

Frames: each sole and palm carries a contact pad, a fixed body whose frame (``left_sole``,
``left_palm``, ...) sits at the centre of the pad's contact face with +z along the pad's inward
normal (the direction a pushing environment applies force) and x along the pad's length
(toward the toes, or toward the fingertips).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
import pinocchio as pin

from scenes.errors import RobotFileError
from scenes.shapes import Shape
from scenes.urdf import Geometry, Joint, Link, UrdfBuilder

SIDES = {"left": 1.0, "right": -1.0}


@dataclass(frozen=True)
class HumanoidParameters:
    """Dimensions [m], masses [kg] and torques [N m] of the built-in humanoid."""

    torso_length: float = 0.29
    torso_mass: float = 12.0
    torso_depth: float = 0.20
    torso_width: float = 0.30
    upper_leg_length: float = 0.35
    upper_leg_mass: float = 5.1
    upper_leg_radius: float = 0.06
    lower_leg_length: float = 0.35
    lower_leg_mass: float = 4.0
    lower_leg_radius: float = 0.05
    foot_length: float = 0.22
    foot_width: float = 0.11
    foot_mass: float = 2.2  # foot body plus its sole pad
    ankle_height: float = 0.08  # ankle axes above the sole
    foot_forward: float = 0.03  # foot centre ahead of the ankle
    upper_arm_length: float = 0.25
    upper_arm_mass: float = 3.5
    upper_arm_radius: float = 0.045
    lower_arm_length: float = 0.25
    lower_arm_mass: float = 2.0
    lower_arm_radius: float = 0.04
    pelvis_size: tuple[float, float, float] = (0.16, 0.28, 0.12)
    pelvis_mass: float = 3.0
    hip_width: float = 0.20  # between the two hip joints
    hip_drop: float = 0.10  # hip joints below the pelvis centre
    shoulder_width: float = 0.44  # between the two shoulder joints
    head_radius: float = 0.10
    head_mass: float = 2.0
    palm_size: tuple[float, float, float] = (0.03, 0.08, 0.09)  # thickness, width, length
    hand_mass: float = 0.4  # palm body plus its pad
    finger_count: int = 3
    finger_spacing: float = 0.027
    phalanx_lengths: tuple[float, float] = (0.045, 0.035)
    phalanx_radius: float = 0.009
    phalanx_mass: float = 0.02
    finger_torque: float = 1.5  # Eq 7 of the paper
    pad_thickness: float = 0.005
    pad_mass: float = 0.05
    palm_pad_size: tuple[float, float] = (0.08, 0.07)  # along the fingers, across them
    motor_mass: float = 0.1  # each small link between two joint axes of one limb

    def __post_init__(self) -> None:
        for item in fields(self):
            value = getattr(self, item.name)
            values = value if isinstance(value, tuple) else (value,)
            for number in values:
                if not (isinstance(number, (int, float)) and math.isfinite(number) and number > 0):
                    raise RobotFileError.for_field(
                        f"HumanoidParameters.{item.name}", value,
                        "finite numbers > 0" if isinstance(value, tuple) else "a number > 0",
                    )
        if not isinstance(self.finger_count, int):
            raise RobotFileError.for_field(
                "HumanoidParameters.finger_count", self.finger_count, "an integer"
            )
        lightest = min(self.foot_mass, self.hand_mass)
        if self.pad_mass >= lightest:
            raise RobotFileError.for_field(
                "HumanoidParameters.pad_mass", self.pad_mass,
                f"a mass below foot_mass and hand_mass ({lightest:g} kg) [kg]",
            )

    def total_mass(self) -> float:
        """Mass of the whole robot [kg], summed from the parameters."""
        per_leg = self.upper_leg_mass + self.lower_leg_mass + self.foot_mass + 3 * self.motor_mass
        per_hand = self.hand_mass + 2 * self.finger_count * self.phalanx_mass
        per_arm = self.upper_arm_mass + self.lower_arm_mass + per_hand + 4 * self.motor_mass
        return self.pelvis_mass + self.torso_mass + self.head_mass + 2 * per_leg + 2 * per_arm

    def standing_height(self) -> float:
        """Height of the pelvis frame above the soles in the zero configuration [m]."""
        return self.hip_drop + self.upper_leg_length + self.lower_leg_length + self.ankle_height


def _capsule_along_minus_z(length: float, radius: float) -> Geometry:
    """A capsule spanning z in [-length, 0] of its link frame (its total extent is ``length``)."""
    return Geometry(Shape.capsule(radius, length - 2.0 * radius), xyz=(0.0, 0.0, -0.5 * length))


def _capsule_link(name: str, mass: float, length: float, radius: float) -> Link:
    geometry = _capsule_along_minus_z(length, radius)
    return Link(name, mass, geometry.shape, mass_xyz=geometry.xyz, geometries=(geometry,))


def _motor_link(name: str, mass: float) -> Link:
    return Link(name, mass, Shape.sphere(0.03))


def _mirror(side: float, lower: float, upper: float) -> tuple[float, float]:
    """Limits of a joint about x or z: the right side mirrors the left's."""
    return (lower, upper) if side > 0 else (-upper, -lower)


def _rpy(rotation: np.ndarray) -> tuple[float, float, float]:
    return tuple(float(v) for v in pin.rpy.matrixToRpy(rotation))


#: Pad frame orientation in the palm: z = inward normal (-x of the palm), x toward fingertips.
R_PALM_PAD = np.array([[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]])


def humanoid_urdf(parameters: HumanoidParameters | None = None) -> str:
    """URDF text of the humanoid; capsules are written as cylinders (see :mod:`scenes.urdf`)."""
    p = parameters or HumanoidParameters()
    builder = UrdfBuilder("rung_humanoid")
    pelvis = Shape.box(*p.pelvis_size)
    builder.add_link(Link("pelvis", p.pelvis_mass, pelvis, geometries=(Geometry(pelvis),)))

    torso = Shape.box(p.torso_depth, p.torso_width, p.torso_length)
    torso_centre = (0.0, 0.0, 0.5 * p.torso_length)
    builder.add_link(
        Link("torso", p.torso_mass, torso, torso_centre,
             geometries=(Geometry(torso, torso_centre),))
    )
    builder.add_joint(
        Joint("waist_yaw", "revolute", "pelvis", "torso", xyz=(0.0, 0.0, 0.5 * p.pelvis_size[2]),
              axis=(0, 0, 1), lower=-1.068, upper=1.068, effort=150.0, velocity=3.0)
    )
    head = Shape.sphere(p.head_radius)
    builder.add_link(Link("head", p.head_mass, head, geometries=(Geometry(head),)))
    builder.add_joint(
        Joint("neck", "fixed", "torso", "head",
              xyz=(0.0, 0.0, p.torso_length + p.head_radius + 0.05))
    )
    for side_name, side in SIDES.items():
        _add_leg(builder, p, side_name, side)
        _add_arm(builder, p, side_name, side)
    return builder.to_xml()


def _add_leg(builder: UrdfBuilder, p: HumanoidParameters, name: str, side: float) -> None:
    s = f"{name}_"
    builder.add_link(_motor_link(f"{s}hip_yaw_link", p.motor_mass))
    builder.add_link(_motor_link(f"{s}hip_roll_link", p.motor_mass))
    builder.add_link(
        _capsule_link(f"{s}upper_leg", p.upper_leg_mass, p.upper_leg_length, p.upper_leg_radius)
    )
    builder.add_link(
        _capsule_link(f"{s}lower_leg", p.lower_leg_mass, p.lower_leg_length, p.lower_leg_radius)
    )
    builder.add_link(_motor_link(f"{s}ankle_link", p.motor_mass))
    foot_height = p.ankle_height - p.pad_thickness
    foot = Shape.box(p.foot_length, p.foot_width, foot_height)
    foot_centre = (p.foot_forward, 0.0, -0.5 * foot_height)
    builder.add_link(
        Link(f"{s}foot", p.foot_mass - p.pad_mass, foot, foot_centre,
             geometries=(Geometry(foot, foot_centre),))
    )
    pad = Shape.box(p.foot_length, p.foot_width, p.pad_thickness)
    pad_centre = (0.0, 0.0, 0.5 * p.pad_thickness)  # inside the foot side of the contact face
    builder.add_link(Link(f"{s}sole", p.pad_mass, pad, pad_centre,
                          geometries=(Geometry(pad, pad_centre),)))

    leg_effort, leg_velocity = 200.0, 4.0
    hip = (0.0, side * 0.5 * p.hip_width, -p.hip_drop)
    lo, hi = _mirror(side, -1.2, 1.2)
    builder.add_joint(Joint(f"{s}hip_yaw", "revolute", "pelvis", f"{s}hip_yaw_link", xyz=hip,
                            axis=(0, 0, 1), lower=lo, upper=hi, effort=leg_effort,
                            velocity=leg_velocity))
    lo, hi = _mirror(side, -0.373, 0.559)
    builder.add_joint(Joint(f"{s}hip_roll", "revolute", f"{s}hip_yaw_link", f"{s}hip_roll_link",
                            axis=(1, 0, 0), lower=lo, upper=hi, effort=leg_effort,
                            velocity=leg_velocity))
    builder.add_joint(Joint(f"{s}hip_pitch", "revolute", f"{s}hip_roll_link", f"{s}upper_leg",
                            axis=(0, 1, 0), lower=-1.855, upper=1.601, effort=leg_effort,
                            velocity=leg_velocity))
    builder.add_joint(Joint(f"{s}knee", "revolute", f"{s}upper_leg", f"{s}lower_leg",
                            xyz=(0.0, 0.0, -p.upper_leg_length), axis=(0, 1, 0), lower=-0.766,
                            upper=2.706, effort=leg_effort, velocity=leg_velocity))
    builder.add_joint(Joint(f"{s}ankle_pitch", "revolute", f"{s}lower_leg", f"{s}ankle_link",
                            xyz=(0.0, 0.0, -p.lower_leg_length), axis=(0, 1, 0), lower=-1.643,
                            upper=2.252, effort=leg_effort, velocity=leg_velocity))
    lo, hi = _mirror(side, -0.436, 0.436)
    builder.add_joint(Joint(f"{s}ankle_roll", "revolute", f"{s}ankle_link", f"{s}foot",
                            axis=(1, 0, 0), lower=lo, upper=hi, effort=leg_effort,
                            velocity=leg_velocity))
    builder.add_joint(Joint(f"{s}sole_pad", "fixed", f"{s}foot", f"{s}sole",
                            xyz=(p.foot_forward, 0.0, -p.ankle_height)))


def _add_arm(builder: UrdfBuilder, p: HumanoidParameters, name: str, side: float) -> None:
    s = f"{name}_"
    builder.add_link(_motor_link(f"{s}shoulder_pitch_link", p.motor_mass))
    builder.add_link(_motor_link(f"{s}shoulder_roll_link", p.motor_mass))
    builder.add_link(
        _capsule_link(f"{s}upper_arm", p.upper_arm_mass, p.upper_arm_length, p.upper_arm_radius)
    )
    builder.add_link(
        _capsule_link(f"{s}lower_arm", p.lower_arm_mass, p.lower_arm_length, p.lower_arm_radius)
    )
    builder.add_link(_motor_link(f"{s}wrist_yaw_link", p.motor_mass))
    builder.add_link(_motor_link(f"{s}wrist_pitch_link", p.motor_mass))
    thickness, width, length = p.palm_size
    palm = Shape.box(thickness, width, length)
    palm_top = 0.01  # gap between the wrist axes and the palm
    palm_centre = (0.0, 0.0, -palm_top - 0.5 * length)
    builder.add_link(Link(f"{s}hand", p.hand_mass - p.pad_mass, palm, palm_centre,
                          geometries=(Geometry(palm, palm_centre),)))
    pad = Shape.box(p.palm_pad_size[0], p.palm_pad_size[1], p.pad_thickness)
    pad_centre = (0.0, 0.0, 0.5 * p.pad_thickness)
    builder.add_link(Link(f"{s}palm", p.pad_mass, pad, pad_centre,
                          geometries=(Geometry(pad, pad_centre),)))

    arm_effort, arm_velocity = 100.0, 4.0
    shoulder = (0.0, side * 0.5 * p.shoulder_width, p.torso_length)
    builder.add_joint(Joint(f"{s}shoulder_pitch", "revolute", "torso", f"{s}shoulder_pitch_link",
                            xyz=shoulder, axis=(0, 1, 0), lower=-3.14, upper=3.14,
                            effort=arm_effort, velocity=arm_velocity))
    lo, hi = _mirror(side, -0.618, 3.152)
    builder.add_joint(Joint(f"{s}shoulder_roll", "revolute", f"{s}shoulder_pitch_link",
                            f"{s}shoulder_roll_link", axis=(1, 0, 0), lower=lo, upper=hi,
                            effort=arm_effort, velocity=arm_velocity))
    lo, hi = _mirror(side, -2.0, 2.0)
    builder.add_joint(Joint(f"{s}shoulder_yaw", "revolute", f"{s}shoulder_roll_link",
                            f"{s}upper_arm", axis=(0, 0, 1), lower=lo, upper=hi,
                            effort=arm_effort, velocity=arm_velocity))
    builder.add_joint(Joint(f"{s}elbow", "revolute", f"{s}upper_arm", f"{s}lower_arm",
                            xyz=(0.0, 0.0, -p.upper_arm_length), axis=(0, 1, 0), lower=-2.325,
                            upper=0.683, effort=arm_effort, velocity=arm_velocity))
    lo, hi = _mirror(side, -3.14, 3.14)
    builder.add_joint(Joint(f"{s}wrist_yaw", "revolute", f"{s}lower_arm", f"{s}wrist_yaw_link",
                            xyz=(0.0, 0.0, -p.lower_arm_length), axis=(0, 0, 1), lower=lo,
                            upper=hi, effort=30.0, velocity=arm_velocity))
    builder.add_joint(Joint(f"{s}wrist_pitch", "revolute", f"{s}wrist_yaw_link",
                            f"{s}wrist_pitch_link", axis=(0, 1, 0), lower=-1.6, upper=1.6,
                            effort=30.0, velocity=arm_velocity))
    lo, hi = _mirror(side, -1.6, 1.6)
    builder.add_joint(Joint(f"{s}wrist_roll", "revolute", f"{s}wrist_pitch_link", f"{s}hand",
                            axis=(1, 0, 0), lower=lo, upper=hi, effort=30.0,
                            velocity=arm_velocity))
    builder.add_joint(Joint(f"{s}palm_pad", "fixed", f"{s}hand", f"{s}palm",
                            xyz=(0.5 * thickness + p.pad_thickness, 0.0, palm_centre[2]),
                            rpy=_rpy(R_PALM_PAD)))

    finger_base_z = -palm_top - length
    for index in range(p.finger_count):
        offset = (index - 0.5 * (p.finger_count - 1)) * p.finger_spacing
        finger = f"{s}finger{index + 1}"
        parent = f"{s}hand"
        origin = (0.0, side * offset, finger_base_z)
        for phalanx, phalanx_length in zip(("proximal", "distal"), p.phalanx_lengths, strict=True):
            link = f"{finger}_{phalanx}"
            builder.add_link(_capsule_link(link, p.phalanx_mass, phalanx_length, p.phalanx_radius))
            # axis -y: a positive angle curls the finger toward the palm's side (+x)
            builder.add_joint(Joint(f"{link}_joint", "revolute", parent, link, xyz=origin,
                                    axis=(0, -1, 0), lower=0.0, upper=1.75,
                                    effort=p.finger_torque, velocity=6.0))
            parent = link
            origin = (0.0, 0.0, -phalanx_length)
