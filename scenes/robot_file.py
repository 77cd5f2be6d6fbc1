"""Robot files: a URDF plus the mapping of the four limbs to frames, pads, fingers and limits.

A robot file is TOML::

    [robot]
    name = "my_robot"
    urdf = "my_robot.urdf"          # relative to this file; "builtin:humanoid" for the generator
    cylinders_are_capsules = false  # true: every URDF cylinder stands for a capsule
    self_collision_ignore = [["torso", "head"]]   # link pairs never checked against each other

    [limbs.left_foot]
    pad_frame = "left_sole"   # frame at the pad's contact-face centre, +z its inward normal
    pad_size = [0.22, 0.11]   # [m] extents of the contact rectangle along the frame's x and y
    contact_links = ["left_foot", "left_sole"]   # links that may touch the hold this limb holds

    [limbs.left_hand]
    pad_frame = "left_palm"
    pad_size = [0.08, 0.07]
    contact_links = ["left_hand", "left_palm", "left_finger1_proximal", ...]
    fingers = [["left_finger1_proximal_joint", "left_finger1_distal_joint"], ...]
    finger_torque = 1.5                 # [N m] per finger joint (Eq 7's tau_f)
    finger_effective_length = 0.0382    # [m] Eq 7's L_f: hand pull = n_f tau_f / L_f

All four limbs (left_hand, right_hand, left_foot, right_foot) are required.

An optional seed posture tells the stance IK where to start (joint name -> value [rad or m];
joints not named start at 0)::

    [seed]
    joints = { left_knee = 1.4, right_knee = 1.4 }      # every solve
    [seed.left_hand]
    holding = { left_shoulder_pitch = -2.4, left_wrist_yaw = 2.0 }   # when it holds a rung
    free = { left_shoulder_pitch = -0.2 }                            # when it holds nothing
    twist_joint = "left_wrist_yaw"  # in ``holding``: each IK candidate sets its magnitude
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from scenes.errors import RobotFileError
from scenes.validation import FieldError, finite, from_table, located, read_toml, require

#: The four limbs every robot maps, in a fixed order.
LIMBS = ("left_hand", "right_hand", "left_foot", "right_foot")

#: Built-in robot name -> robot file shipped in the package.
BUILTIN_ROBOTS = {"humanoid": Path(__file__).parent / "robots" / "humanoid.toml"}

#: URDF generators a robot file may name as ``urdf = "builtin:NAME"``.
BUILTIN_URDF_PREFIX = "builtin:"


@dataclass(frozen=True)
class LimbConfig:
    """One limb of a robot file (see the module docstring for the meaning of each field)."""

    pad_frame: str = ""
    pad_size: tuple[float, float] = (0.0, 0.0)
    contact_links: tuple[str, ...] = ()
    fingers: tuple[tuple[str, ...], ...] = ()
    finger_torque: float | None = None
    finger_effective_length: float | None = None

    def __post_init__(self) -> None:
        require(bool(self.pad_frame), "pad_frame", self.pad_frame, "a frame name")
        require(
            all(finite(s) and s > 0 for s in self.pad_size),
            "pad_size",
            list(self.pad_size),
            "two lengths > 0 [m]",
        )
        require(bool(self.contact_links), "contact_links", list(self.contact_links),
                "at least one link name")
        for index, finger in enumerate(self.fingers):
            require(bool(finger), f"fingers[{index}]", list(finger), "at least one joint name")
        if self.fingers:
            require(
                self.finger_torque is not None and self.finger_torque > 0,
                "finger_torque",
                self.finger_torque,
                "a torque > 0 [N m] (required with fingers)",
            )
            require(
                self.finger_effective_length is not None and self.finger_effective_length > 0,
                "finger_effective_length",
                self.finger_effective_length,
                "a length > 0 [m] (required with fingers)",
            )

    @property
    def pull_capacity(self) -> float:
        """Eq 7 of the paper: n_f tau_f / L_f [N]; 0 for a limb without fingers."""
        if not self.fingers:
            return 0.0
        return len(self.fingers) * self.finger_torque / self.finger_effective_length


@dataclass(frozen=True)
class LimbsConfig:
    left_hand: LimbConfig | None = None
    right_hand: LimbConfig | None = None
    left_foot: LimbConfig | None = None
    right_foot: LimbConfig | None = None

    def __post_init__(self) -> None:
        for limb in LIMBS:
            require(getattr(self, limb) is not None, limb, None, "a [limbs.NAME] table")


@dataclass(frozen=True)
class RobotSection:
    name: str = ""
    urdf: str = ""
    cylinders_are_capsules: bool = False
    self_collision_ignore: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        require(bool(self.name), "name", self.name, "a robot name")
        require(bool(self.urdf), "urdf", self.urdf, "a URDF path or builtin:humanoid")


@dataclass(frozen=True)
class ArmSeed:
    """Seed values of one hand's arm (see the module docstring).

    Attributes:
        holding: (joint, value) pairs when the hand holds a rung [rad or m].
        free: (joint, value) pairs when the hand holds nothing [rad or m].
        twist_joint: A joint of ``holding`` whose magnitude each IK candidate varies ("" none).
    """

    holding: tuple[tuple[str, float], ...] = ()
    free: tuple[tuple[str, float], ...] = ()
    twist_joint: str = ""

    def __post_init__(self) -> None:
        require(not self.twist_joint or self.twist_joint in dict(self.holding), "twist_joint",
                self.twist_joint, "a joint named in this hand's holding table")


@dataclass(frozen=True)
class SeedPosture:
    """The stance IK's seed posture: ``joints`` always, each hand's ``holding`` or ``free``
    values by whether it holds (pairs of joint name and value [rad or m])."""

    joints: tuple[tuple[str, float], ...] = ()
    left_hand: ArmSeed = ArmSeed()
    right_hand: ArmSeed = ArmSeed()


def _joint_values(value, key: str) -> tuple[tuple[str, float], ...]:
    require(isinstance(value, dict), key, value, "a table of joint name = value [rad or m]")
    for name, number in value.items():
        require(finite(number) and not isinstance(number, bool), f"{key}.{name}", number,
                "a finite number [rad or m]")
    return tuple((str(name), float(number)) for name, number in value.items())


def _read_seed(table) -> SeedPosture:
    """A ``[seed]`` table as a :class:`SeedPosture` (raises FieldError naming the key)."""
    require(isinstance(table, dict), "seed", table, "a table")
    keys = ("joints", "left_hand", "right_hand")
    for key in table:
        require(key in keys, f"seed.{key}", table[key], f"one of the keys {', '.join(keys)}")
    arms = {}
    for hand in ("left_hand", "right_hand"):
        arm = table.get(hand, {})
        require(isinstance(arm, dict), f"seed.{hand}", arm, "a table")
        for key in arm:
            require(key in ("holding", "free", "twist_joint"), f"seed.{hand}.{key}", arm[key],
                    "one of the keys holding, free, twist_joint")
        twist = arm.get("twist_joint", "")
        require(isinstance(twist, str), f"seed.{hand}.twist_joint", twist, "a joint name")
        try:
            arms[hand] = ArmSeed(
                holding=_joint_values(arm.get("holding", {}), f"seed.{hand}.holding"),
                free=_joint_values(arm.get("free", {}), f"seed.{hand}.free"),
                twist_joint=twist,
            )
        except FieldError as error:
            prefix = "" if error.key.startswith("seed.") else f"seed.{hand}."
            raise FieldError(prefix + error.key, error.value, error.expected) from error
    return SeedPosture(joints=_joint_values(table.get("joints", {}), "seed.joints"), **arms)


@dataclass(frozen=True)
class RobotFileConfig:
    robot: RobotSection | None = None
    limbs: LimbsConfig | None = None
    seed: SeedPosture = SeedPosture()

    def __post_init__(self) -> None:
        require(self.robot is not None, "robot", None, "a [robot] table")
        require(self.limbs is not None, "limbs", None, "[limbs.*] tables")


@dataclass(frozen=True)
class RobotDescription:
    """A parsed robot file with its URDF text.

    Attributes:
        config: The validated robot file.
        urdf_text: The URDF (generated for ``builtin:`` robots).
        source: Path of the robot file.
    """

    config: RobotFileConfig
    urdf_text: str
    source: Path

    @property
    def name(self) -> str:
        return self.config.robot.name

    def limb(self, name: str) -> LimbConfig:
        return getattr(self.config.limbs, name)


def resolve_robot_file(name_or_path: str, *, relative_to: Path | None = None) -> Path:
    """The robot file for a built-in name (``humanoid``) or a path (relative to ``relative_to``)."""
    if name_or_path in BUILTIN_ROBOTS:
        return BUILTIN_ROBOTS[name_or_path]
    path = Path(name_or_path)
    if not path.is_absolute() and relative_to is not None:
        path = relative_to / path
    if not path.is_file():
        raise RobotFileError(
            f"robot file {str(path)!r} not found; give a path or a built-in robot: "
            f"{', '.join(BUILTIN_ROBOTS)}"
        )
    return path


def load_robot_description(name_or_path: str | Path = "humanoid") -> RobotDescription:
    """Read and validate a robot file and its URDF."""
    path = resolve_robot_file(str(name_or_path))
    table = read_toml(path, RobotFileError)
    seed_table = table.pop("seed", None)
    config = from_table(RobotFileConfig, table, source=str(path), error_class=RobotFileError)
    if seed_table is not None:
        try:
            config = dataclasses.replace(config, seed=_read_seed(seed_table))
        except FieldError as error:
            raise located(RobotFileError, str(path), error.key, error.value,
                          error.expected) from error
    urdf = config.robot.urdf
    if urdf.startswith(BUILTIN_URDF_PREFIX):
        generator = urdf[len(BUILTIN_URDF_PREFIX):]
        if generator != "humanoid":
            raise RobotFileError.for_field("robot.urdf", urdf,
                                           "a URDF path or builtin:humanoid", source=str(path))
        from scenes.humanoid import humanoid_urdf

        text = humanoid_urdf()
    else:
        urdf_path = path.parent / urdf
        try:
            text = urdf_path.read_text()
        except OSError as error:
            raise RobotFileError.for_field(
                "robot.urdf", urdf, f"a readable URDF file ({urdf_path}: {error.strerror})",
                source=str(path),
            ) from error
    return RobotDescription(config=config, urdf_text=text, source=path)
