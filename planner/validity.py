"""A reusable state-validity checker: joint limits, holds, force-limited static stability and
collisions for one support (stance), for rung's planner and anyone else's.

One :class:`ValidityChecker` serves one support: the limbs that hold, their hold poses (taken
from a reference configuration), and optionally holds a moving limb may touch (its old hold
while lifting off it). It prepares everything once, so a query costs tens of microseconds:

- joint limits of every joint, from the robot model (values exactly on a limit are valid);
- holds: every holding pad within 1 mm and 0.01 rad of its reference pose;
- stability: the support's contacts are those of the reference configuration (the holds do
  not move), so the CoM region of the force-limited support is built once
  (:func:`stability.com_region`) and each state tests its CoM against it (``method="region"``);
  ``method="lp"`` solves the prepared :class:`stability.ForceLimitedProblem` per state instead
  (needed with dynamics or an external wrench);
- collisions of the robot with the world and itself, within ``margin``, except the pairs the
  support and the whitelist allow (a holding limb's contact links with its hold).

:meth:`ValidityChecker.is_valid` answers fast; :meth:`ValidityChecker.explain` returns the first
failed check as a typed reason. :func:`ompl_validity_checker` wraps a checker for
``SpaceInformation.setStateValidityChecker``.
"""

from __future__ import annotations

import logging
import math
import threading
import weakref
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from planner.errors import PlannerInputError
from scenes import Scene, Stance
from scenes.collision import CollisionChecker
from stability import (
    Contact,
    ContactSet,
    ForceLimitedProblem,
    com_region,
    disturbance_wrench,
)

logger = logging.getLogger(__name__)

#: A holding pad may leave its reference pose by this much [m] ...
HOLD_POSITION_TOLERANCE = 1e-3
#: ... and turn by this angle [rad].
HOLD_ORIENTATION_TOLERANCE = 0.01
#: Joint values this far past a limit still count as on it (rounding of IK answers) [rad].
LIMIT_TOLERANCE = 1e-9
#: Clearance is measured among pairs closer than this [m]; farther states report this value.
CLEARANCE_HORIZON = 0.1
METHODS = ("region", "lp")


# -- reasons ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Reason:
    """Why a state is invalid (base class)."""

    def describe(self) -> str:  # pragma: no cover - every subclass overrides it
        raise NotImplementedError


@dataclass(frozen=True)
class JointLimitReason(Reason):
    """A joint is outside its limits.

    Attributes:
        joint: Joint name.
        value: Its value [rad or m].
        lower: Lower limit.
        upper: Upper limit.
    """

    joint: str
    value: float
    lower: float
    upper: float

    def describe(self) -> str:
        return (f"joint {self.joint} = {self.value:.4f} outside its limits "
                f"[{self.lower:.4f}, {self.upper:.4f}]")


@dataclass(frozen=True)
class HoldReason(Reason):
    """A holding pad left its hold.

    Attributes:
        limb: The holding limb.
        position_error: Distance of its pad from the reference pose [m].
        orientation_error: Rotation angle from the reference orientation [rad].
    """

    limb: str
    position_error: float
    orientation_error: float

    def describe(self) -> str:
        return (f"{self.limb} is off its hold by {1000 * self.position_error:.2f} mm and "
                f"{self.orientation_error:.4f} rad (allowed {1000 * HOLD_POSITION_TOLERANCE:g} mm"
                f", {HOLD_ORIENTATION_TOLERANCE:g} rad)")


@dataclass(frozen=True)
class StabilityReason(Reason):
    """The support cannot hold the robot within its force limits.

    Attributes:
        strength_ratio: ``lp`` strength ratio [-] (> 1; ``inf`` when no scale suffices).
        com_distance: Horizontal distance of the CoM outside the support's feasible CoM region
            [m] (<= 0 when inside it, as with a dynamic load; ``inf`` when the region is empty).
        com: The CoM, shape (3,) [m].
        friction_scale: The checker's friction scale: both numbers are for every contact's
            friction coefficient times this [-].
    """

    strength_ratio: float
    com_distance: float
    com: tuple[float, float, float]
    friction_scale: float = 1.0

    def describe(self) -> str:
        where = ("the support holds no CoM" if math.isinf(self.com_distance)
                 else f"CoM {1000 * self.com_distance:.1f} mm outside the support's region")
        at = "" if self.friction_scale == 1.0 else f" at {self.friction_scale:g} mu"
        return f"unstable{at}: strength ratio {self.strength_ratio:.3f} > 1, {where}"


@dataclass(frozen=True)
class CollisionReason(Reason):
    """Two bodies are closer than the margin.

    Attributes:
        first: Robot link.
        second: World object, or robot link for a self collision.
        distance: Signed distance [m], negative when penetrating.
        margin: The checker's margin [m].
        is_self: True for a self collision.
    """

    first: str
    second: str
    distance: float
    margin: float
    is_self: bool

    def describe(self) -> str:
        kind = "self collision" if self.is_self else "collision"
        return (f"{kind} {self.first} / {self.second}: distance {1000 * self.distance:.2f} mm "
                f"(margin {1000 * self.margin:g} mm)")


@dataclass(frozen=True, eq=False)
class StateMetrics:
    """What a plan stores at a waypoint.

    Attributes:
        com: Centre of mass, shape (3,) [m].
        strength_ratio: ``lp`` strength ratio of the support with the contacts' own friction
            coefficients [-].
        clearance: Signed distance of the nearest checked pair [m], at most
            :data:`CLEARANCE_HORIZON`.
        contacts: The support's contacts.
    """

    com: np.ndarray
    strength_ratio: float
    clearance: float
    contacts: tuple[Contact, ...]


# -- the checker --------------------------------------------------------------------------------


class _SharedCheckers(threading.local):
    """Per thread: the collision checker of each scene, shared by that thread's validity
    checkers (a query applies its own whitelist and margin first, so sharing is safe within
    a thread; other threads get their own)."""

    def __init__(self) -> None:
        self.by_scene: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


_SHARED = _SharedCheckers()


def _collision_checker(scene: Scene) -> CollisionChecker:
    checker = _SHARED.by_scene.get(scene)
    if checker is None:
        checker = CollisionChecker(scene.robot, scene.world)
        _SHARED.by_scene[scene] = checker
    return checker



class ValidityChecker:
    """Validity of configurations for one support.

    Args:
        scene: The scene (robot, world, holds, limits).
        stance: The support: the limbs that hold, and their holds. A moving limb is free here.
        reference: A configuration in which every holding limb is on its hold, shape (nq,);
            its pad poses are the holds' poses and its contacts the support's.
        margin: Collision margin [m], >= 0.
        method: ``"region"`` (CoM in the prepared feasible CoM region) or ``"lp"`` (the
            prepared force-limited problem solved per state).
        whitelist: Holds a free limb may touch without holding (e.g. its old hold while it
            lifts off); None for a strict check.
        external_wrench: External (force [N], moment about the CoM [N m]) on the robot, shape
            (6,); implies ``method="lp"``.
        com_acceleration: CoM acceleration [m/s^2], shape (3,); implies ``method="lp"``.
        friction_scale: Stability is checked with every contact's friction coefficient
            times this, in (0, 1] [-]: the share of the friction a plan may rely on. The
            contacts and :meth:`metrics` keep the scene's coefficients.

    Not thread-safe: queries write the checker's pinocchio data (the collision geometry is
    shared by the checkers of one scene in one thread; each thread gets its own).

    Raises:
        PlannerInputError: a bad method, margin, stance or reference (the reference's holding
            limbs must touch their holds).
    """

    def __init__(
        self,
        scene: Scene,
        stance: Stance,
        *,
        reference: np.ndarray,
        margin: float = 0.0,
        method: str = "region",
        whitelist: Stance | None = None,
        external_wrench=None,
        com_acceleration=None,
        friction_scale: float = 1.0,
    ) -> None:
        if method not in METHODS:
            raise PlannerInputError("method", method, f"one of {', '.join(METHODS)}")
        if isinstance(margin, bool) or not isinstance(margin, (int, float)) or not (
            math.isfinite(margin) and margin >= 0.0
        ):
            raise PlannerInputError("margin", margin, "a collision margin >= 0 [m]")
        if not isinstance(stance, Stance):
            raise PlannerInputError("stance", stance, "a scenes.Stance")
        if not stance.items():
            raise PlannerInputError("stance", str(stance), "at least one holding limb")
        if isinstance(friction_scale, bool) or not isinstance(friction_scale, (int, float)) or (
            not 0.0 < friction_scale <= 1.0
        ):
            raise PlannerInputError("friction_scale", friction_scale, "a factor in (0, 1] [-]")
        if whitelist is not None and not isinstance(whitelist, Stance):
            raise PlannerInputError("whitelist", whitelist, "a scenes.Stance or None")
        self.scene = scene
        self.stance = stance
        self.whitelist = whitelist
        self.margin = float(margin)
        self.dynamic = external_wrench is not None or com_acceleration is not None
        self.method = "lp" if self.dynamic else method
        self._external_wrench = None if external_wrench is None else np.asarray(
            external_wrench, dtype=float)
        self._com_acceleration = None if com_acceleration is None else np.asarray(
            com_acceleration, dtype=float)
        robot = scene.robot
        self.model = robot.model
        self.data = self.model.createData()
        self.mass = robot.mass
        self.reference = robot.check_configuration(reference).copy()
        self.lower = self.model.lowerPositionLimit[7:].copy()
        self.upper = self.model.upperPositionLimit[7:].copy()
        self.joint_names = robot.joint_names
        # collisions: one geometry checker per scene and thread (building one takes tens of
        # milliseconds), this support's whitelist prepared on it once
        self.collision = _collision_checker(scene)
        self.allowed = scene.allowed_pairs(stance) | (
            scene.allowed_pairs(whitelist) if whitelist is not None else frozenset())
        self._prepared = self.collision.for_pairs(self.allowed)
        # holds: reference pad poses
        pin.framesForwardKinematics(self.model, self.data, self.reference)
        self.pads: list[tuple[str, int, np.ndarray, np.ndarray]] = []
        for limb, _ in stance.items():
            frame = scene.frame_id(robot.limbs[limb].pad_frame)
            placement = self.data.oMf[frame]
            self.pads.append((limb, frame, placement.translation.copy(),
                              placement.rotation.copy()))
        # stability: the support's contacts are fixed with the holds
        self.contacts = tuple(scene.contacts(self.reference, stance))
        self.effector_limits = scene.contact_limits(self.contacts)
        self.friction_scale = float(friction_scale)
        checked = self.contacts if self.friction_scale == 1.0 else tuple(
            Contact(c.position, c.normal, c.mu * self.friction_scale, c.max_force, c.effector)
            for c in self.contacts)
        #: The contacts whose stability is checked: :attr:`contacts` at ``friction_scale``.
        self.checked_contacts: tuple[Contact, ...] = checked
        self.contact_set = ContactSet.build(checked, self.effector_limits,
                                            allow_unused_limits=True)
        self.problem = ForceLimitedProblem(self.contact_set)
        self._own_friction = self.problem if self.friction_scale == 1.0 else (
            ForceLimitedProblem(ContactSet.build(self.contacts, self.effector_limits,
                                                 allow_unused_limits=True)))
        self.region = com_region(checked, self.mass, effector_limits=self.effector_limits,
                                 allow_unused_limits=True)
        if self.region.polygon is not None and len(self.region.polygon.vertices) >= 3:
            polygon = self.region.polygon
            # world xy half-planes of the region: n . (P (c - o)) <= offset
            self._halfplane_normals = polygon.normals @ self.region.frame.axes  # (k, 3)
            self._halfplane_offsets = polygon.offsets + self._halfplane_normals @ (
                self.region.frame.origin)
        else:
            self._halfplane_normals = None
            self._halfplane_offsets = None
        logger.debug("validity checker for %s: %d contacts, region from %d LPs in %.1f ms",
                     stance, len(self.contacts), self.region.lp_count,
                     1000 * self.region.build_time)

    # -- single checks -----------------------------------------------------------------------

    def _limits_ok(self, q: np.ndarray) -> bool:
        joints = q[7:]
        return bool(np.all(joints >= self.lower - LIMIT_TOLERANCE)
                    and np.all(joints <= self.upper + LIMIT_TOLERANCE))

    def _hold_errors(self) -> list[tuple[str, float, float]]:
        """(limb, position error, angle) per pad; needs forward kinematics of ``self.data``."""
        errors = []
        for limb, frame, position, rotation in self.pads:
            placement = pin.updateFramePlacement(self.model, self.data, frame)
            distance = float(np.linalg.norm(placement.translation - position))
            cosine = 0.5 * (float(np.trace(rotation.T @ placement.rotation)) - 1.0)
            angle = math.acos(max(-1.0, min(1.0, cosine)))
            errors.append((limb, distance, angle))
        return errors

    def _holds_ok(self) -> bool:
        for _, frame, position, rotation in self.pads:
            placement = pin.updateFramePlacement(self.model, self.data, frame)
            if float(np.linalg.norm(placement.translation - position)) > HOLD_POSITION_TOLERANCE:
                return False
            cosine = 0.5 * (float(np.trace(rotation.T @ placement.rotation)) - 1.0)
            if cosine < math.cos(HOLD_ORIENTATION_TOLERANCE):
                return False
        return True

    def _com(self, q: np.ndarray) -> np.ndarray:
        return pin.centerOfMass(self.model, self.data, q, False).copy()

    def com_distance(self, com: np.ndarray) -> float:
        """Horizontal distance of ``com`` outside the support's CoM region [m]; negative
        inside; ``inf`` when the region is empty."""
        if self.region.polygon is None:
            return math.inf
        return float(self.region.polygon.signed_distance(
            self.region.frame.project(np.asarray(com, dtype=float)))[0])

    def _wrench(self, com: np.ndarray) -> np.ndarray:
        return -disturbance_wrench(
            com, self.mass, reference=self.contact_set.reference,
            com_acceleration=self._com_acceleration, external_wrench=self._external_wrench)

    def strength_ratio(self, com: np.ndarray, *, checked: bool = True) -> float:
        """``lp`` strength ratio of the support at ``com`` [-]: with the friction the checker
        checks (``checked``), or with the contacts' own coefficients."""
        problem = self.problem if checked else self._own_friction
        return problem.solve(self._wrench(np.asarray(com, dtype=float))).strength_ratio

    def _stable(self, com: np.ndarray) -> bool:
        if self.method == "lp":
            return self.strength_ratio(com) <= 1.0
        if self._halfplane_normals is None:
            return bool(self.region.contains(com)[0])
        return bool(np.all(self._halfplane_normals @ com <= self._halfplane_offsets + 1e-9))

    # -- public queries ----------------------------------------------------------------------

    def is_valid(self, q: np.ndarray) -> bool:
        """Whether ``q`` (shape (nq,)) passes every check; cheapest checks first."""
        if not self._limits_ok(q):
            return False
        pin.forwardKinematics(self.model, self.data, q)
        if not self._holds_ok():
            return False
        if not self._stable(self._com(q)):
            return False
        return self._prepared.is_collision_free(q, margin=self.margin)

    def explain(self, q: np.ndarray) -> Reason | None:
        """The first failed check of ``q`` as a typed reason (joint limits, holds, stability,
        collisions in that order), or None when ``q`` is valid."""
        q = self.scene.robot.check_configuration(q)
        joints = q[7:]
        low = joints < self.lower - LIMIT_TOLERANCE
        high = joints > self.upper + LIMIT_TOLERANCE
        if np.any(low | high):
            excess = np.maximum(self.lower - joints, joints - self.upper)
            k = int(np.argmax(excess))
            return JointLimitReason(self.joint_names[k], float(joints[k]),
                                    float(self.lower[k]), float(self.upper[k]))
        pin.forwardKinematics(self.model, self.data, q)
        for limb, distance, angle in self._hold_errors():
            if distance > HOLD_POSITION_TOLERANCE or angle > HOLD_ORIENTATION_TOLERANCE:
                return HoldReason(limb, distance, angle)
        com = self._com(q)
        if not self._stable(com):
            return StabilityReason(self.strength_ratio(com), self.com_distance(com),
                                   tuple(float(v) for v in com), self.friction_scale)
        found = self._prepared.collisions(q, margin=self.margin)
        if found:
            worst = found[0]
            return CollisionReason(worst.first, worst.second, worst.distance, self.margin,
                                   worst.is_self)
        return None

    def clearance(self, q: np.ndarray) -> float:
        """Signed distance of the nearest checked pair [m] (at most :data:`CLEARANCE_HORIZON`)."""
        found = self._prepared.collisions(q, margin=CLEARANCE_HORIZON)
        return found[0].distance if found else CLEARANCE_HORIZON

    def metrics(self, q: np.ndarray) -> StateMetrics:
        """CoM, ``lp`` strength ratio, clearance and contacts of ``q`` (for a plan)."""
        q = self.scene.robot.check_configuration(q)
        pin.forwardKinematics(self.model, self.data, q)
        com = self._com(q)
        return StateMetrics(com, self.strength_ratio(com, checked=False), self.clearance(q),
                            self.contacts)


# -- OMPL ---------------------------------------------------------------------------------------


def ompl_validity_checker(
    checker: ValidityChecker, to_configuration: Callable[[object], np.ndarray]
) -> Callable[[object], bool]:
    """A callable that ``ob.SpaceInformation.setStateValidityChecker`` accepts.

    Args:
        checker: The validity checker.
        to_configuration: Maps an OMPL state of your space to a configuration, shape (nq,)
            (for example :meth:`planner.layout.StateLayout.to_configuration`).

    OMPL 2.0.1's bindings take a plain Python callable ``state -> bool``; exceptions inside
    it would abort the planner from C++, so a state that cannot be converted counts as
    invalid and is logged.
    """
    if not isinstance(checker, ValidityChecker):
        raise PlannerInputError("checker", checker, "a planner.ValidityChecker")
    if not callable(to_configuration):
        raise PlannerInputError("to_configuration", to_configuration,
                                "a callable mapping an OMPL state to q")

    def is_valid(state) -> bool:
        try:
            return checker.is_valid(to_configuration(state))
        except Exception:  # never let an exception cross into OMPL's C++
            logger.exception("could not check an OMPL state; counting it invalid")
            return False

    return is_valid


def first_invalid(checker: ValidityChecker, path: Iterable[np.ndarray]) -> tuple[int, Reason]:
    """Index and reason of the first invalid configuration of ``path``, or (-1, None)."""
    for index, q in enumerate(path):
        if not checker.is_valid(q):
            reason = checker.explain(q)
            return index, reason
    return -1, None
