"""The Scene: robot model, world, holds, collision queries and contact extraction."""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from scenes.collision import Collision, CollisionChecker
from scenes.config import DEFAULT_PRESET, SceneConfig, load_scene_config
from scenes.contacts import capsule_rung_contact, pad_ground_contacts, pad_rung_contacts
from scenes.errors import (
    ContactExtractionError,
    RobotFileError,
    SceneConfigError,
    StanceError,
)
from scenes.holds import Ground, Rung
from scenes.robot import Robot
from scenes.robot_file import LIMBS, load_robot_description, resolve_robot_file
from scenes.stance import Hold, OnGround, OnRung, Stance
from scenes.world import World, build_world
from stability import Contact

#: Standard gravity [m/s^2].
GRAVITY = 9.80665
#: A hand's finger contacts form an effector of their own, named ``<hand>_fingers``.
FINGERS_SUFFIX = "_fingers"


def finger_effector(hand: str) -> str:
    """The effector name of a hand's finger contacts (``left_hand`` -> ``left_hand_fingers``)."""
    return hand + FINGERS_SUFFIX


class Scene:
    """A robot in a world of fixed primitives.

    A Scene owns its pinocchio Model, a GeometryModel holding the robot's and the world's coal
    shapes, and their data; queries write that data, so use one Scene per thread.

    Attributes:
        config: The validated scene config.
        source: The scene file (None when built from a config in code).
        robot: The robot (pinocchio model, robot-only collision model, limbs).
        world: World objects, rungs and ground.
        collision: The collision checker (combined GeometryModel, broadphase).
    """

    def __init__(self, config: SceneConfig, *, source: Path | None = None) -> None:
        self.config = config
        self.source = source
        label = str(source) if source else "<scene config>"
        try:
            robot_path = resolve_robot_file(
                config.robot.file, relative_to=source.parent if source else None
            )
        except RobotFileError as error:
            raise SceneConfigError(
                f"{label}: robot.file = {config.robot.file!r}: {error}"
            ) from error
        self.robot = Robot(load_robot_description(robot_path))
        self.world: World = build_world(config, source=label)
        self.collision = CollisionChecker(self.robot, self.world)
        self.data = self.robot.model.createData()
        self._robot_gdata = pin.GeometryData(self.robot.collision_model)
        self._allowed_cache: dict = {}
        # per link: its capsules (and cylinders), the phalanges' contact shapes
        self._capsules: dict[str, list[int]] = {}
        for index, geometry in enumerate(self.robot.collision_model.geometryObjects):
            if isinstance(geometry.geometry, (coal.Capsule, coal.Cylinder)):
                self._capsules.setdefault(self.robot.geometry_link(index), []).append(index)
        weight = self.robot.mass * GRAVITY
        self._foot_limit = config.limits.foot_weight_factor * weight
        self._palm_limit = config.limits.palm_weight_factor * weight
        self._hand_limits = {}
        for limb in ("left_hand", "right_hand"):
            limit = config.limits.hand_max_force
            if limit is None:
                limit = self.robot.limbs[limb].pull_capacity
            if not limit > 0:
                raise SceneConfigError(
                    f"{label}: limits.hand_max_force is unset and {limb} has no fingers: "
                    "expected a hand force cap [N]"
                )
            self._hand_limits[limb] = limit

    @classmethod
    def load(cls, name_or_path: str | Path = DEFAULT_PRESET, overrides=()) -> Scene:
        """Load a preset name (``ladder_caged``) or scene file, with ``--set`` overrides."""
        config, path = load_scene_config(name_or_path, overrides)
        return cls(config, source=path)

    # -- model access ------------------------------------------------------------------------

    @property
    def model(self) -> pin.Model:
        return self.robot.model

    @property
    def geometry_model(self) -> pin.GeometryModel:
        """Robot and world geometry together (world objects on joint 0)."""
        return self.collision.geometry_model

    @property
    def name(self) -> str:
        return self.config.name

    @property
    def rungs(self) -> tuple[Rung, ...]:
        return self.world.rungs

    @property
    def ground(self) -> Ground | None:
        return self.world.ground

    def rung(self, index: int) -> Rung:
        """Rung ``index`` (1 = lowest)."""
        if not 1 <= index <= len(self.rungs):
            valid = f"1..{len(self.rungs)}" if self.rungs else "none (this scene has no ladder)"
            raise StanceError(f"rung {index} out of range; valid rungs: {valid}")
        return self.rungs[index - 1]

    def hold(self, hold: Hold) -> Rung | Ground:
        """The hold object a stance entry refers to."""
        if isinstance(hold, OnRung):
            rung = self.rung(hold.index)
            # ``along`` shifts a limb from its slot, which may sit up to half the rung off its
            # centre; the IK, which knows the slots, checks the limb's point against the rails.
            if abs(hold.along) > 2.0 * rung.half_length:
                raise StanceError(
                    f"rung {hold.index}@{hold.along:g}: a shift along the rung must be within "
                    f"+-{2.0 * rung.half_length:.3f} m (the rung is "
                    f"{2.0 * rung.half_length:.3f} m long)"
                )
            return rung
        if self.ground is None:
            raise StanceError("this scene has no ground (ground.enabled = false)")
        return self.ground

    def holds(self) -> dict[str, Rung | Ground]:
        """Hold name (``rung_1``.., ``ground``) -> hold."""
        result: dict[str, Rung | Ground] = {rung.name: rung for rung in self.rungs}
        if self.ground is not None:
            result[self.ground.name] = self.ground
        return result

    def parse_stance(self, text: str) -> Stance:
        """Parse and check a stance string against this scene (see :meth:`Stance.parse`)."""
        stance = Stance.parse(text, rung_count=len(self.rungs), has_ground=self.ground is not None)
        self.check_stance(stance)
        return stance

    def check_stance(self, stance: Stance) -> None:
        """Raise :class:`StanceError` if a hold of ``stance`` is not in this scene."""
        for _, hold in stance.items():
            self.hold(hold)

    def frame_id(self, name: str) -> int:
        return self.robot.frame_id(name)

    def frame_pose(self, q: np.ndarray, name: str) -> np.ndarray:
        """T_world_frame of a named frame, shape (4, 4)."""
        frame = self.frame_id(name)
        q = self.robot.check_configuration(q)
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, frame).homogeneous

    def link_poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Link name -> T_world_link, shape (4, 4) each."""
        q = self.robot.check_configuration(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return {
            frame.name: self.data.oMf[index].homogeneous
            for index, frame in enumerate(self.model.frames)
            if frame.type == pin.FrameType.BODY
        }

    def center_of_mass(self, q: np.ndarray) -> np.ndarray:
        """Whole-body centre of mass in the world, shape (3,) [m]."""
        return pin.centerOfMass(self.model, self.data, self.robot.check_configuration(q)).copy()

    def standing_configuration(self) -> np.ndarray:
        """The zero joint configuration standing on the ground at ``robot.start_xy`` and
        ``robot.start_yaw``, the lowest sole on z = 0."""
        yaw = math.radians(self.config.robot.start_yaw)
        quaternion = (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))
        q = self.robot.configuration(base_quaternion_xyzw=quaternion)
        lowest = min(
            self.frame_pose(q, self.robot.limbs[limb].pad_frame)[2, 3]
            for limb in ("left_foot", "right_foot")
        )
        x, y = self.config.robot.start_xy
        q[:3] = (x, y, -lowest)
        return q

    # -- collisions --------------------------------------------------------------------------

    def allowed_pairs(
        self, stance: Stance | None = None, allow: Iterable[tuple[str, str]] = ()
    ) -> frozenset[tuple[str, str]]:
        """(robot link, world object) pairs that may touch: each limb's contact links with the
        world object of its hold in ``stance``, plus the explicit ``allow`` pairs."""
        allow = tuple((str(link), str(item)) for link, item in allow)
        key = (stance, allow)
        if key in self._allowed_cache:
            return self._allowed_cache[key]
        pairs = set()
        for link, item in allow:
            self.collision.geometries_of(link)
            self.collision.geometries_of(item)
            pairs.add((link, item))
        if stance is not None:
            for limb, hold in stance.items():
                target = self.hold(hold)
                name = "ground" if isinstance(target, Ground) else target.name
                for link in self.robot.limbs[limb].contact_links:
                    if link in self.collision.owner:
                        pairs.add((link, name))
        result = frozenset(pairs)
        if len(self._allowed_cache) < 256:
            self._allowed_cache[key] = result
        return result

    def checked_pairs(
        self, stance: Stance | None = None, allow: Iterable[tuple[str, str]] = ()
    ) -> list[tuple[str, str]]:
        """The (robot link, world object or robot link) name pairs a check with this stance
        tests, without repeats, in a fixed order (e.g. to hand an IK its collision pairs)."""
        allowed = self.allowed_pairs(stance, allow)
        owner = self.collision.owner
        pairs = []
        for i, j in self.collision.self_pairs + self.collision.world_pairs:
            pair = (owner[i], owner[j])
            if pair not in allowed and pair not in pairs:
                pairs.append(pair)
        return pairs

    def is_collision_free(
        self,
        q: np.ndarray,
        *,
        stance: Stance | None = None,
        allow: Iterable[tuple[str, str]] = (),
        margin: float = 0.0,
    ) -> bool:
        """True if the robot touches neither the world nor itself, except the pairs allowed by
        ``stance`` and ``allow``, within ``margin`` [m]."""
        q = self.robot.check_configuration(q)
        return self.collision.is_collision_free(
            q, allowed=self.allowed_pairs(stance, allow), margin=margin
        )

    def collisions(
        self,
        q: np.ndarray,
        *,
        stance: Stance | None = None,
        allow: Iterable[tuple[str, str]] = (),
        margin: float = 0.0,
    ) -> list[Collision]:
        """Every pair closer than ``margin`` [m] except the allowed ones, deepest first."""
        q = self.robot.check_configuration(q)
        return self.collision.collisions(
            q, allowed=self.allowed_pairs(stance, allow), margin=margin
        )

    def distance(self, q: np.ndarray, first: str, second: str) -> float:
        """Signed distance [m] between a robot link and a world object (or another link),
        negative when penetrating."""
        return self.collision.distance(self.robot.check_configuration(q), first, second)

    # -- contacts ----------------------------------------------------------------------------

    def effector_force_limit(self, effector: str) -> float:
        """Cap on an effector's total normal force [N].

        A foot: ``limits.foot_weight_factor`` m g. A hand is two effectors: its palm (the hand
        resting or pushing on a hold, limited by the arm: ``limits.palm_weight_factor`` m g)
        and its fingers, ``finger_effector(hand)`` (the grip, limited by the finger torque:
        ``limits.hand_max_force`` or Eq 7's n_f tau_f / L_f).
        """
        limb = effector.removesuffix(FINGERS_SUFFIX)
        spec = self._limb(limb)
        if effector != limb:
            if not spec.is_hand:
                raise StanceError(f"effector {effector!r}: {limb} has no fingers")
            return self._hand_limits[limb]
        return self._palm_limit if spec.is_hand else self._foot_limit

    def limb_effectors(self, limb: str) -> tuple[str, ...]:
        """The effectors of a limb: the limb itself, and for a hand its fingers too."""
        spec = self._limb(limb)
        return (limb, finger_effector(limb)) if spec.is_hand else (limb,)

    def point_force_limit(self, limb: str, link: str) -> float:
        """Cap on the normal force of one contact point on ``link`` of ``limb`` [N]: a
        phalanx tau_f / L_f, any other hand link ``limits.palm_weight_factor`` m g, a foot
        link the foot's limit."""
        spec = self._limb(limb)
        if any(link in finger for finger in spec.finger_links):
            return spec.finger_force
        return self._palm_limit if spec.is_hand else self._foot_limit

    def _limb(self, limb: str):
        if limb not in self.robot.limbs:
            raise StanceError(f"unknown limb {limb!r}; valid limbs: {', '.join(LIMBS)}")
        return self.robot.limbs[limb]

    def effector_limits(self, stance: Stance) -> dict[str, float]:
        """Effector -> :meth:`effector_force_limit` for the limbs that hold something in
        ``stance`` (a hand contributes its palm and its fingers)."""
        return {
            effector: self.effector_force_limit(effector)
            for limb, _ in stance.items()
            for effector in self.limb_effectors(limb)
        }

    def contacts(self, q: np.ndarray, stance: Stance) -> list[Contact]:
        """Contact points of every limb on its hold, for ``stance`` in configuration ``q``.

        Feet and pads on the ground give the pad corners; a pad on a rung gives the ends of
        the rung's line on the pad; a hand on a rung adds one point per phalanx touching it.
        Normals are the hold surface's (direction of the force on the robot). Each point
        is capped at the foot limit (feet), ``limits.palm_weight_factor`` m g (palm points)
        or tau_f / L_f (phalanges). Phalanx contacts belong to the effector
        ``<hand>_fingers``, all others to their limb; :meth:`effector_limits` caps each
        effector's total.

        Raises:
            ContactExtractionError: if a limb with a hold has no point within
                ``contacts.tolerance`` of it.
        """
        q = self.robot.check_configuration(q)
        self.check_stance(stance)
        pin.framesForwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.robot.collision_model,
                                     self._robot_gdata, q)
        tolerance = self.config.contacts.tolerance
        result: list[Contact] = []
        for limb_name, hold in stance.items():
            limb = self.robot.limbs[limb_name]
            target = self.hold(hold)
            T_world_pad = self.data.oMf[self.frame_id(limb.pad_frame)].homogeneous
            pad_cap = self.point_force_limit(limb_name, limb.pad_frame)
            if isinstance(target, Ground):
                found = pad_ground_contacts(T_world_pad, limb.pad_size, target,
                                            tolerance=tolerance, max_force=pad_cap,
                                            effector=limb_name)
            else:
                found = pad_rung_contacts(T_world_pad, limb.pad_size, target,
                                          tolerance=tolerance, max_force=pad_cap,
                                          effector=limb_name)
                found += self._finger_contacts(limb_name, target, tolerance)
            if not found:
                raise ContactExtractionError(
                    f"{limb_name} is assigned to {hold} but no point of it is within "
                    f"contacts.tolerance = {tolerance} m of {target.name}"
                )
            result.extend(found)
        return result

    def _finger_contacts(self, limb_name: str, rung: Rung, tolerance: float) -> list[Contact]:
        limb = self.robot.limbs[limb_name]
        contacts = []
        geometry_data = self._robot_gdata
        objects = self.robot.collision_model.geometryObjects
        for finger in limb.finger_links:
            for link in finger:
                for index in self._capsules.get(link, []):
                    geometry = objects[index].geometry
                    placement = geometry_data.oMg[index]
                    half = geometry.halfLength
                    a = placement.act(np.array([0.0, 0.0, half]))
                    b = placement.act(np.array([0.0, 0.0, -half]))
                    contact = capsule_rung_contact(
                        a, b, geometry.radius, rung, tolerance=tolerance,
                        max_force=self.point_force_limit(limb_name, link),
                        effector=finger_effector(limb_name),
                    )
                    if contact is not None:
                        contacts.append(contact)
        return contacts

    # -- summary -----------------------------------------------------------------------------

    def summary(self) -> dict:
        """Plain data for ``rung scene show``: robot, ladder, cage, holds, limits."""
        from scenes.validation import to_table

        robot = self.robot
        model = robot.model
        q = self.standing_configuration()
        poses = self.link_poses(q)

        def gap(a: str, b: str) -> float:
            return float(np.linalg.norm(poses[a][:3, 3] - poses[b][:3, 3]))

        lengths = {}
        for side in ("left", "right"):
            for label, (a, b) in {
                "upper_leg": ("upper_leg", "lower_leg"),
                "lower_leg": ("lower_leg", "foot"),
                "upper_arm": ("upper_arm", "lower_arm"),
                "lower_arm": ("lower_arm", "hand"),
            }.items():
                if f"{side}_{a}" in poses and f"{side}_{b}" in poses:
                    lengths[f"{side}_{label}"] = gap(f"{side}_{a}", f"{side}_{b}")
        world_kinds: dict[str, int] = {}
        for item in self.world.objects:
            world_kinds[item.kind] = world_kinds.get(item.kind, 0) + 1
        stance_all = Stance(**{limb: OnGround() for limb in LIMBS}) if self.ground else None
        limits = self.effector_limits(stance_all) if stance_all else {}
        return {
            "scene": self.name,
            "source": str(self.source) if self.source else None,
            "robot": {
                "name": robot.description.name,
                "file": str(robot.description.source),
                "mass_kg": robot.mass,
                "dof": len(robot.joint_names),
                "nq": model.nq,
                "links": len(robot.link_names),
                "collision_geometries": robot.collision_model.ngeoms,
                "standing_base_height_m": float(q[2]),
                "link_lengths_m": lengths,
                "limbs": {
                    name: {
                        "pad_frame": limb.pad_frame,
                        "pad_size_m": limb.pad_size.tolist(),
                        "fingers": len(limb.fingers),
                        "finger_torque_Nm": limb.finger_torque,
                        "pull_capacity_N": limb.pull_capacity,
                    }
                    for name, limb in robot.limbs.items()
                },
            },
            "config": to_table(self.config),
            "world_objects": world_kinds,
            "self_collision_pairs": len(self.collision.self_pairs),
            "world_collision_pairs": len(self.collision.world_pairs),
            "effector_limits_N": limits,
            "holds": [hold.to_dict() for hold in self.holds().values()],
        }
