"""The Scene: a robot in a world of holds, its force limits, collision queries and contacts.

The Scene loads and composes; the policies live in their own modules: force limits in
:mod:`scenes.force_limits`, contact extraction in :mod:`scenes.contacts`, collision whitelists in
:mod:`scenes.collision`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pinocchio as pin

from scenes.collision import Collision, CollisionChecker, PreparedChecker
from scenes.config import DEFAULT_PRESET, SceneConfig, load_scene_config
from scenes.contacts import ContactExtractor
from scenes.errors import RobotFileError, SceneConfigError, StanceError
from scenes.force_limits import (  # noqa: F401  (FINGERS_SUFFIX, finger_effector: re-exported)
    FINGERS_SUFFIX,
    Effector,
    ForceLimits,
    finger_effector,
)
from scenes.holds import Ground, Rung
from scenes.robot import Robot
from scenes.robot_file import (
    BUILTIN_ROBOTS,
    load_robot_description,
    resolve_robot_file,
)
from scenes.stance import Hold, OnRung, Stance
from scenes.world import World, build_world
from stability import STANDARD_GRAVITY, Contact
from stability.validation import relocated

#: Standard gravity [m/s^2]: stability's one constant (the same object).
GRAVITY = STANDARD_GRAVITY
#: How many (stance, allow) whitelists a Scene remembers.
_WHITELIST_CACHE_SIZE = 256


class Scene:
    """A robot in a world of fixed primitives.

    A Scene owns its pinocchio Model, a GeometryModel holding the robot's and the world's coal
    shapes, and their data; queries write that data, so use one Scene per thread.

    Attributes:
        config: The validated scene config.
        source: The scene file (None when built from a config in code).
        robot: The robot (pinocchio model, robot-only collision model, limbs).
        world: World objects, rungs and ground.
        collision: The collision checker (combined GeometryModel, broadphase, whitelists).
        force_limits: The robot's contact force limits in this scene.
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
            raise SceneConfigError.for_field(
                "robot.file", config.robot.file,
                f"a robot file or a built-in robot ({', '.join(BUILTIN_ROBOTS)}): {error}",
                source=label,
            ) from error
        self.robot = Robot(load_robot_description(robot_path))
        self.world: World = build_world(config, source=label)
        self.collision = CollisionChecker(self.robot, self.world)
        self.data = self.robot.model.createData()
        self._whitelists: dict[tuple, PreparedChecker] = {}
        try:
            self._force_limits = ForceLimits.build(config.limits, self.robot, gravity=GRAVITY)
        except SceneConfigError as error:
            raise relocated(error, SceneConfigError, label) from error
        self._contacts = ContactExtractor(
            self.robot, self._force_limits, tolerance=config.contacts.tolerance
        )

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
    def force_limits(self) -> ForceLimits:
        """The robot's contact force limits in this scene (built once from ``[limits]`` and
        the robot file)."""
        return self._force_limits

    @property
    def rungs(self) -> tuple[Rung, ...]:
        return self.world.rungs

    @property
    def ground(self) -> Ground | None:
        return self.world.ground

    def rung(self, index: int) -> Rung:
        """Rung ``index`` (1 = lowest)."""
        if not 1 <= index <= len(self.rungs):
            valid = (f"a rung number in 1..{len(self.rungs)}" if self.rungs
                     else "no rung (this scene has no ladder)")
            raise StanceError.for_field("rung", index, valid)
        return self.rungs[index - 1]

    def hold(self, hold: Hold) -> Rung | Ground:
        """The hold object a stance entry refers to."""
        if isinstance(hold, OnRung):
            rung = self.rung(hold.index)
            # ``along`` shifts a limb from its slot, which may sit up to half the rung off its
            # centre; the IK, which knows the slots, checks the limb's point against the rails.
            if abs(hold.along) > 2.0 * rung.half_length:
                raise StanceError.for_field(
                    f"rung {hold.index} along", hold.along,
                    f"a shift along the rung within +-{2.0 * rung.half_length:.3f} m (the rung "
                    f"is {2.0 * rung.half_length:.3f} m long)",
                )
            return rung
        if self.ground is None:
            raise StanceError.for_field(
                "hold", str(hold), "a rung (this scene has no ground: ground.enabled = false)"
            )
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

    # -- collisions ---------------------------------------------------------------------------

    def prepared_checker(
        self, stance: Stance | None = None, allow: Iterable[tuple[str, str]] = ()
    ) -> PreparedChecker:
        """The collision checker with ``stance``'s whitelist (and the ``allow`` pairs) prepared.

        Keep it for repeated queries: its whitelist is built once, and switching between
        prepared checkers costs one mask copy (:meth:`CollisionChecker.for_pairs`).
        """
        allow = tuple((str(link), str(item)) for link, item in allow)
        key = (stance, allow)
        prepared = self._whitelists.get(key)
        if prepared is None:
            holds = {}
            if stance is not None:
                for limb, hold in stance.items():
                    target = self.hold(hold)
                    holds[limb] = "ground" if isinstance(target, Ground) else target.name
            prepared = self.collision.for_pairs(self.collision.stance_pairs(holds, allow))
            if len(self._whitelists) < _WHITELIST_CACHE_SIZE:
                self._whitelists[key] = prepared
        return prepared

    def allowed_pairs(
        self, stance: Stance | None = None, allow: Iterable[tuple[str, str]] = ()
    ) -> frozenset[tuple[str, str]]:
        """(robot link, world object) pairs that may touch: each limb's contact links with the
        world object of its hold in ``stance``, plus the explicit ``allow`` pairs."""
        return self.prepared_checker(stance, allow).allowed

    def checked_pairs(
        self, stance: Stance | None = None, allow: Iterable[tuple[str, str]] = ()
    ) -> list[tuple[str, str]]:
        """The (robot link, world object or robot link) name pairs a check with this stance
        tests, without repeats, in a fixed order (e.g. to hand an IK its collision pairs)."""
        return self.prepared_checker(stance, allow).checked_pairs()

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
        return self.prepared_checker(stance, allow).is_collision_free(q, margin=margin)

    def collisions(
        self,
        q: np.ndarray,
        *,
        stance: Stance | None = None,
        allow: Iterable[tuple[str, str]] = (),
        margin: float = 0.0,
    ) -> list[Collision]:
        """Every pair closer than ``margin`` [m] except the allowed ones, deepest first."""
        return self.prepared_checker(stance, allow).collisions(q, margin=margin)

    def distance(self, q: np.ndarray, first: str, second: str) -> float:
        """Signed distance [m] between a robot link and a world object (or another link),
        negative when penetrating."""
        return self.collision.distance(self.robot.check_configuration(q), first, second)

    # -- force limits and contacts ---------------------------------------------------------

    def effector_force_limit(self, effector: str) -> float:
        """Cap on an effector's total normal force [N] (see :mod:`scenes.force_limits`).

        A foot: ``limits.foot_weight_factor`` m g. A hand is two effectors: its palm (the hand
        resting or pushing on a hold, limited by the arm: ``limits.palm_weight_factor`` m g)
        and its fingers, ``finger_effector(hand)`` (the grip, limited by the finger torque:
        ``limits.hand_max_force`` or Eq 7's n_f tau_f / L_f).

        Raises:
            StanceError: for an unknown effector or a ``body:<link>`` one (uncapped).
        """
        parsed = Effector.parse(effector)
        cap = self._force_limits.effector_cap(parsed)
        if cap is None:
            raise StanceError.for_field(
                "effector", effector, "a limb or a hand's fingers (a body contact has no cap on "
                "its total)"
            )
        return cap

    def limb_effectors(self, limb: str) -> tuple[str, ...]:
        """The effectors of a limb: the limb itself, and for a hand its fingers too."""
        return tuple(e.name for e in self._force_limits.limb_effectors(limb))

    def point_force_limit(self, limb: str, link: str) -> float:
        """Cap on the normal force of one contact point on ``link`` of ``limb`` [N]: a
        phalanx tau_f / L_f, any other hand link ``limits.palm_weight_factor`` m g, a foot
        link the foot's limit."""
        limits = self._force_limits
        return limits.point_cap(limits.link_effector(link, limb))

    def effector_limits(self, stance: Stance) -> dict[str, float]:
        """Effector -> :meth:`effector_force_limit` for the limbs that hold something in
        ``stance`` (a hand contributes its palm and its fingers)."""
        return self._force_limits.effector_limits(limb for limb, _ in stance.items())

    def contact_limits(self, contacts: Iterable[Contact]) -> dict[str, float]:
        """Effector -> cap [N] for the effectors that have a point among ``contacts`` (what
        ``stability`` accepts without ``allow_unused_limits``: a palm off its rung while its
        fingers hook it has no cap to pass); ``body:<link>`` effectors are uncapped."""
        return self._force_limits.contact_limits(contacts)

    def contacts(self, q: np.ndarray, stance: Stance) -> list[Contact]:
        """Contact points of every limb on its hold, for ``stance`` in configuration ``q``.

        Feet and pads on the ground give the pad corners; a pad on a rung gives the ends of
        the rung's line on the pad; a hand on a rung adds one point per phalanx touching it.
        Normals are the hold surface's (direction of the force on the robot). Each point
        is capped at the foot limit (feet), ``limits.palm_weight_factor`` m g (palm points)
        or tau_f / L_f (phalanges). Phalanx contacts belong to the effector
        ``<hand>_fingers``, all others to their limb; :meth:`effector_limits` caps each
        effector's total. See :class:`scenes.contacts.ContactExtractor`.

        Raises:
            ContactExtractionError: if a limb with a hold has no point within
                ``contacts.tolerance`` of it.
        """
        q = self.robot.check_configuration(q)
        self.check_stance(stance)
        return self._contacts.contacts(q, stance, self.hold)
