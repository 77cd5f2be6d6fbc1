"""Why a candidate failed, as data: one frozen type per failure kind.

:func:`ik.acceptance.judge` returns one of these (or None); :func:`ik.reasons.reason` turns it
into the text a person reads. ``kind`` is the :data:`FAILURES` name stored in
:attr:`ik.StanceSolution.failure`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

#: Why a candidate failed (``None`` when it was accepted), in the order they are checked.
FAILURES = ("solver", "unreachable", "collision", "joint_limits", "posture", "no_contact",
            "unstable", "unbalanced")


@dataclass(frozen=True)
class PairClearance:
    """Signed distance between two bodies [m] (negative when they penetrate)."""

    first: str
    second: str
    distance: float


@dataclass(frozen=True)
class PadMiss:
    """A holding limb whose pad missed its target: ``limb``, ``hold`` (as in a stance
    string), ``position`` [m] and ``orientation`` [rad] errors."""

    limb: str
    hold: str
    position: float
    orientation: float


@dataclass(frozen=True)
class SolverFailed:
    """placo raised: in ``phase`` at ``step``, of ``placo_kind``, with placo's ``message``."""

    kind: ClassVar[str] = "solver"
    phase: str
    step: int
    placo_kind: str
    message: str


@dataclass(frozen=True)
class Unreachable:
    """Pads that missed their targets, worst first, and the closest blocking pair if any."""

    kind: ClassVar[str] = "unreachable"
    misses: tuple[PadMiss, ...]
    blocking: PairClearance | None


@dataclass(frozen=True)
class Blocked:
    """Pairs closer than ``need`` [m] (closest first, at most three)."""

    kind: ClassVar[str] = "collision"
    pairs: tuple[PairClearance, ...]
    need: float


@dataclass(frozen=True)
class OutsideJointLimits:
    """The joint farthest outside its limits: ``value`` [rad or m] and ``lower``/``upper``."""

    kind: ClassVar[str] = "joint_limits"
    joint: str
    value: float
    lower: float
    upper: float


@dataclass(frozen=True)
class BoundViolation:
    """One broken Table III bound.

    Attributes:
        measure: ``torso_distance`` [m], ``grasp_height`` [m] or ``palm_yaw`` [deg].
        limb: The hand measured (None for the torso).
        value: The measured value.
        low: The least allowed value.
        high: The greatest allowed value (None for no upper bound).
    """

    measure: str
    limb: str | None
    value: float
    low: float
    high: float | None


@dataclass(frozen=True)
class OutsidePosture:
    """The Table III bounds the pose breaks."""

    kind: ClassVar[str] = "posture"
    violations: tuple[BoundViolation, ...]


@dataclass(frozen=True)
class NoContact:
    """The scene found no contact for a holding limb; ``message`` is its explanation."""

    kind: ClassVar[str] = "no_contact"
    message: str


@dataclass(frozen=True)
class Unstable:
    """The ``lp`` verdict at the pose is unstable.

    Attributes:
        strength_ratio: ``lp`` strength ratio [-] (> 1; inf when no scaling helps).
        com_outside: Distance of the CoM outside the stance's feasible CoM region [m]
            (None when the region is empty).
        near_pair: A pair the collision constraint holds near (within twice its margin).
    """

    kind: ClassVar[str] = "unstable"
    strength_ratio: float
    com_outside: float | None
    near_pair: PairClearance | None


@dataclass(frozen=True)
class Unbalanced:
    """The CoM is outside the ``balance`` region the caller asked for.

    Attributes:
        distance: How far outside [m] (None when that region is empty).
    """

    kind: ClassVar[str] = "unbalanced"
    distance: float | None


Failure = (SolverFailed | Unreachable | Blocked | OutsideJointLimits | OutsidePosture
           | NoContact | Unstable | Unbalanced)
