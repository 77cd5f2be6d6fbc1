"""Force limits of a robot's effectors: typed effectors, per-point and per-effector caps [N].

An effector is a group of contact points whose summed normal force has one cap:

- a foot's sole (``left_foot``): its points and its total capped at ``limits.foot_weight_factor``
  robot weights m g;
- a hand's palm (``left_hand``): the hand resting or pushing on a hold, limited by the arm: each
  point and the total capped at ``limits.palm_weight_factor`` m g;
- a hand's fingers (``left_hand_fingers``): the grip, limited by the finger torque: each phalanx
  point at tau_f / L_f, the total at ``limits.hand_max_force`` or, unset, Eq 7's n_f tau_f / L_f;
- any other robot link touching the world (``body:<link>``, a knee on a rung, seen only by a
  simulator): each point capped like a foot point, the total uncapped.

:class:`ForceLimits` is built once per scene from its ``[limits]`` table and the robot file;
``stability`` takes plain effector names and numbers, which come from here
(:meth:`ForceLimits.effector_limits`, :meth:`ForceLimits.point_cap`).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from scenes.errors import SceneConfigError, StanceError
from scenes.robot_file import LIMBS
from stability import Contact

if TYPE_CHECKING:
    from scenes.config import LimitsConfig
    from scenes.robot import Robot

#: The two hands and the two feet, in :data:`scenes.LIMBS` order.
HANDS = LIMBS[:2]
FEET = LIMBS[2:]
#: A hand's finger contacts form an effector of their own, named ``<hand>_fingers``.
FINGERS_SUFFIX = "_fingers"
#: A robot link outside every limb's contact links is an effector named ``body:<link>``.
BODY_PREFIX = "body:"


class EffectorError(StanceError):
    """An effector name or part that does not exist.

    Attributes:
        field: What was being read (``"effector"`` for a name, ``"Effector.limb"``, ...).
        value: The offending value.
        expected: What would have been accepted.
    """


class Part(enum.Enum):
    """Which part of a limb (or of the body) a group of contact points belongs to."""

    PALM = "palm"
    FINGERS = "fingers"
    SOLE = "sole"
    BODY = "body"


_VALID_NAMES = (
    f"a limb ({', '.join(LIMBS)}), a hand's fingers (left_hand{FINGERS_SUFFIX}, "
    f"right_hand{FINGERS_SUFFIX}) or {BODY_PREFIX}<link>"
)


@dataclass(frozen=True)
class Effector:
    """A limb part (or a body link) whose contact points share one cap on their total force.

    Attributes:
        limb: ``left_hand`` or ``right_hand`` (PALM, FINGERS), ``left_foot`` or ``right_foot``
            (SOLE); None for BODY.
        part: The part.
        link: The robot link of a BODY effector; None otherwise.
    """

    limb: str | None
    part: Part
    link: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.part, Part):
            raise EffectorError.for_field(
                "Effector.part", self.part,
                f"a scenes.Part: one of {', '.join(p.name for p in Part)}",
            )
        if self.part is Part.BODY:
            if self.limb is not None:
                raise EffectorError.for_field("Effector.limb", self.limb,
                                              "None for a BODY effector")
            if not isinstance(self.link, str) or not self.link:
                raise EffectorError.for_field("Effector.link", self.link,
                                              "a link name for a BODY effector")
            return
        if self.link is not None:
            raise EffectorError.for_field("Effector.link", self.link,
                                          "None (only BODY effectors name a link)")
        limbs = HANDS if self.part in (Part.PALM, Part.FINGERS) else FEET
        if self.limb not in limbs:
            if self.part is Part.FINGERS and self.limb in FEET:
                why = f"{self.limb} has no fingers"
            else:
                why = f"the limbs with a {self.part.name} part"
            raise EffectorError.for_field("Effector.limb", self.limb,
                                          f"one of {', '.join(limbs)} ({why})")

    @classmethod
    def of_limb(cls, limb: str) -> Effector:
        """A limb's own effector: a hand's PALM, a foot's SOLE."""
        if limb in HANDS:
            return cls(limb, Part.PALM)
        if limb in FEET:
            return cls(limb, Part.SOLE)
        raise EffectorError.for_field("limb", limb, f"one of {', '.join(LIMBS)}")

    @classmethod
    def fingers(cls, hand: str) -> Effector:
        """A hand's FINGERS effector."""
        if hand not in LIMBS:
            cls.of_limb(hand)  # raises: unknown limb
        return cls(hand, Part.FINGERS)

    @classmethod
    def body(cls, link: str) -> Effector:
        """The BODY effector of a robot link outside every limb's contact links."""
        return cls(None, Part.BODY, link)

    @classmethod
    def parse(cls, name: str) -> Effector:
        """The effector a plain name stands for (the inverse of :attr:`name`).

        Raises:
            EffectorError: for a name that is none of ``<limb>``, ``<hand>_fingers`` and
                ``body:<link>``.
        """
        if not isinstance(name, str):
            raise EffectorError.for_field("effector", name, f"a string naming {_VALID_NAMES}")
        if name.startswith(BODY_PREFIX):
            link = name[len(BODY_PREFIX):]
            if not link:
                raise EffectorError.for_field("effector", name,
                                              f"{BODY_PREFIX}<link> with a link name")
            return cls.body(link)
        if name.endswith(FINGERS_SUFFIX):
            limb = name.removesuffix(FINGERS_SUFFIX)
            if limb in HANDS:
                return cls(limb, Part.FINGERS)
            if limb in FEET:
                raise EffectorError.for_field("effector", name,
                                              f"{_VALID_NAMES} ({limb} has no fingers)")
        elif name in LIMBS:
            return cls.of_limb(name)
        else:
            limb = name
        raise EffectorError.for_field("effector", name,
                                      f"{_VALID_NAMES} (no limb is named {limb!r})")

    @property
    def name(self) -> str:
        """The plain name ``stability`` and the JSON files use: ``left_hand``,
        ``left_hand_fingers``, ``left_foot``, ``body:<link>``."""
        if self.part is Part.BODY:
            return BODY_PREFIX + self.link
        if self.part is Part.FINGERS:
            return self.limb + FINGERS_SUFFIX
        return self.limb

    def __str__(self) -> str:
        return self.name


def finger_effector(hand: str) -> str:
    """The effector name of a hand's finger contacts (``left_hand`` -> ``left_hand_fingers``)."""
    return Effector.fingers(hand).name


def _positive(name: str, value: float, unit: str) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise SceneConfigError.for_field(name, value, f"a number > 0 [{unit}]")
    return float(value)


@dataclass(frozen=True)
class GripLimits:
    """One hand's finger limits (Eq 7 of the paper).

    Attributes:
        fingers: Number of fingers n_f [-] (0 for a hand without fingers).
        finger_torque: Torque limit of each finger joint tau_f these caps assume [N m]
            (0 without fingers).
        effective_length: Eq 7's effective finger length L_f [m] (0 without fingers).
        phalanx: Cap on one phalanx contact point, tau_f / L_f [N] (0 without fingers).
        grip: Cap on the fingers' summed normal force [N]: ``limits.hand_max_force`` or
            n_f tau_f / L_f, scaled with the torque.
        phalanges: The links of the fingers' phalanges.
    """

    fingers: int
    finger_torque: float
    effective_length: float
    phalanx: float
    grip: float
    phalanges: frozenset[str]

    def __post_init__(self) -> None:
        _positive("grip", self.grip, "N")
        for name in ("finger_torque", "effective_length", "phalanx"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0 and (value > 0) == (self.fingers > 0)):
                raise SceneConfigError.for_field(
                    name, value, f"a number > 0 with fingers, 0 without ({self.fingers} fingers)"
                )

    def scaled(self, factor: float) -> GripLimits:
        """The limits with the finger torque, and so every cap, times ``factor`` [-]."""
        return replace(
            self,
            finger_torque=self.finger_torque * factor,
            phalanx=self.phalanx * factor,
            grip=self.grip * factor,
        )


@dataclass(frozen=True)
class ForceLimits:
    """A robot's contact force limits in one scene [N].

    Build it with :meth:`build`; ``scene.force_limits`` is the scene's. It is frozen (treat
    its mappings as read-only): :meth:`scaled` and :meth:`with_finger_torque` return new limits.

    Attributes:
        weight: The robot's weight m g [N].
        foot: Cap on each foot's total normal force and on each of its points [N].
        palm: Cap on each palm's total normal force and on each of its points [N].
        body_point: Cap on each point of a BODY effector [N] (a foot point's cap when built;
            :meth:`scaled` leaves it).
        hands: Hand -> its :class:`GripLimits`.
        owners: Contact link of a limb -> the effector its points belong to (a phalanx: its
            hand's FINGERS; any other contact link: the limb's PALM or SOLE).
    """

    weight: float
    foot: float
    palm: float
    body_point: float
    hands: Mapping[str, GripLimits]
    owners: Mapping[str, Effector] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("weight", "foot", "palm", "body_point"):
            _positive(name, getattr(self, name), "N")
        if set(self.hands) != set(HANDS):
            raise SceneConfigError.for_field(
                "hands", sorted(self.hands), f"grip limits for {', '.join(HANDS)}"
            )
        for hand, grip in self.hands.items():
            if not isinstance(grip, GripLimits):
                raise SceneConfigError.for_field(f"hands[{hand!r}]", grip, "a scenes.GripLimits")
        for link, effector in self.owners.items():
            if not isinstance(effector, Effector) or effector.part is Part.BODY:
                raise SceneConfigError.for_field(
                    f"owners[{link!r}]", effector, "a limb's scenes.Effector"
                )
        # copies, so the caller's dicts cannot change them (plain dicts: ForceLimits pickles)
        object.__setattr__(self, "hands", dict(self.hands))
        object.__setattr__(self, "owners", dict(self.owners))
        # per limb, its effectors' plain names and caps (effector_limits is called per query)
        by_limb = {
            limb: tuple((e.name, self.effector_cap(e)) for e in self.limb_effectors(limb))
            for limb in LIMBS
        }
        object.__setattr__(self, "_by_limb", by_limb)

    @classmethod
    def build(cls, limits: LimitsConfig, robot: Robot, *, gravity: float) -> ForceLimits:
        """The limits of ``robot`` under a scene's ``[limits]`` table.

        Args:
            limits: The scene's limits config.
            robot: The robot (its mass, and from its robot file each hand's fingers, finger
                torque and effective length).
            gravity: Magnitude of gravity [m/s^2].

        Raises:
            SceneConfigError: if a hand has no fingers and ``limits.hand_max_force`` is unset.
        """
        weight = robot.mass * _positive("gravity", gravity, "m/s^2")
        hands = {}
        owners: dict[str, Effector] = {}
        for name in LIMBS:
            limb = robot.limbs[name]
            own = Effector.of_limb(name)
            phalanges = frozenset(link for finger in limb.finger_links for link in finger)
            for link in limb.contact_links:
                owners[link] = Effector(name, Part.FINGERS) if link in phalanges else own
            if name not in HANDS:
                continue
            grip = limits.hand_max_force
            if grip is None:
                grip = limb.pull_capacity
            if not grip > 0:
                raise SceneConfigError.for_field(
                    "limits.hand_max_force", None,
                    f"a hand force cap [N] ({name} has no fingers to derive one from)",
                )
            hands[name] = GripLimits(
                fingers=len(limb.fingers),
                finger_torque=limb.finger_torque,
                effective_length=limb.finger_effective_length,
                phalanx=limb.finger_force,
                grip=grip,
                phalanges=phalanges,
            )
        foot = limits.foot_weight_factor * weight
        return cls(
            weight=weight,
            foot=foot,
            palm=limits.palm_weight_factor * weight,
            body_point=foot,
            hands=hands,
            owners=owners,
        )

    # -- scaling -----------------------------------------------------------------------------

    def scaled(self, *, finger: float = 1.0, foot: float = 1.0) -> ForceLimits:
        """The limits with the grip scaled by ``finger`` [-] and the feet's caps by ``foot`` [-].

        A hand's grip comes from its finger torque (Eq 7), so ``finger`` scales each phalanx
        point and each FINGERS total (as a finger torque ``finger`` times the nominal would);
        palm and body points keep their caps.
        """
        for name, value in (("finger", finger), ("foot", foot)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise SceneConfigError.for_field(f"{name} scale", value, "a number > 0 [-]")
        return replace(
            self,
            foot=self.foot * foot,
            hands={hand: grip.scaled(finger) for hand, grip in self.hands.items()},
        )

    def with_finger_torque(self, torque: float) -> ForceLimits:
        """The limits with every finger joint's torque limit set to ``torque`` [N m]: each
        hand's phalanx and grip caps scale by ``torque`` over its current torque (a hand
        without fingers keeps its grip cap)."""
        _positive("finger torque", torque, "N m")
        hands = {
            hand: grip.scaled(torque / grip.finger_torque) if grip.fingers else grip
            for hand, grip in self.hands.items()
        }
        return replace(self, hands=hands)

    @property
    def finger_torque(self) -> float:
        """The finger joints' torque limit these caps assume [N m] (the robot file's unless
        scaled), common to both hands.

        Raises:
            SceneConfigError: if the hands' torques differ or no hand has fingers.
        """
        torques = {grip.finger_torque for grip in self.hands.values() if grip.fingers}
        if len(torques) != 1:
            found = {hand: grip.finger_torque for hand, grip in self.hands.items()}
            raise SceneConfigError.for_field(
                "finger torques", found, "one torque [N m] for both hands' fingers"
            )
        return torques.pop()

    # -- queries -----------------------------------------------------------------------------

    def effector_cap(self, effector: Effector | str) -> float | None:
        """Cap on an effector's summed normal force [N]; None for a BODY effector (uncapped)."""
        effector = _effector(effector)
        part = effector.part
        if part is Part.SOLE:
            return self.foot
        if part is Part.PALM:
            return self.palm
        if part is Part.FINGERS:
            return self.hands[effector.limb].grip
        return None

    def point_cap(self, effector: Effector | str) -> float:
        """Cap on the normal force of one contact point of ``effector`` [N]."""
        effector = _effector(effector)
        part = effector.part
        if part is Part.SOLE:
            return self.foot
        if part is Part.PALM:
            return self.palm
        if part is Part.FINGERS:
            return self.hands[effector.limb].phalanx
        return self.body_point

    def limb_effectors(self, limb: str) -> tuple[Effector, ...]:
        """A limb's effectors: a foot's SOLE; a hand's PALM and FINGERS."""
        own = Effector.of_limb(limb)
        return (own, Effector(limb, Part.FINGERS)) if own.part is Part.PALM else (own,)

    def link_effector(self, link: str, limb: str | None = None) -> Effector:
        """The effector of a contact point on robot ``link``.

        Args:
            link: The robot link touching a hold.
            limb: The limb holding it; None: the limb whose contact links hold ``link``, or a
                BODY effector for a link outside every limb's contact links.
        """
        if limb is None:
            return self.owners.get(link) or Effector.body(link)
        own = Effector.of_limb(limb)
        if own.part is Part.PALM and link in self.hands[limb].phalanges:
            return Effector(limb, Part.FINGERS)
        return own

    def effector_limits(self, limbs: Iterable[str]) -> dict[str, float]:
        """Plain effector name -> cap [N] for every effector of ``limbs`` (for ``stability``)."""
        result = {}
        for limb in limbs:
            caps = self._by_limb.get(limb)
            if caps is None:
                Effector.of_limb(limb)  # raises: unknown limb
            result.update(caps)
        return result

    def contact_limits(self, contacts: Iterable[Contact]) -> dict[str, float]:
        """Plain effector name -> cap [N] for the effectors among ``contacts`` (BODY effectors
        are uncapped, so left out)."""
        result = {}
        for contact in contacts:
            if contact.effector not in result:
                cap = self.effector_cap(contact.effector)
                if cap is not None:
                    result[contact.effector] = cap
        return result

    def recap(self, contacts: Iterable[Contact]) -> list[Contact]:
        """``contacts`` with each point's cap set to its effector's :meth:`point_cap` (e.g.
        after :meth:`scaled`)."""
        return [
            Contact(c.position, c.normal, c.mu, self.point_cap(c.effector), c.effector)
            for c in contacts
        ]


def _effector(effector: Effector | str) -> Effector:
    return effector if isinstance(effector, Effector) else Effector.parse(effector)
