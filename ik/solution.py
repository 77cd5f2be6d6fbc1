"""What the stance IK returns: a configuration with its contacts, verdict and diagnostics."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ik.candidates import CandidateSpec
from ik.errors import IKInputError
from ik.failures import FAILURES, Failure
from ik.phases import PhaseRecord
from scenes import GRAVITY, Stance
from stability import Contact, Verdict


@dataclass(frozen=True)
class LimbError:
    """How far a holding limb's pad is from its target.

    Attributes:
        limb: Limb name.
        hold: The hold, as in a stance string (``6@0.1``, ``ground``).
        position: Distance from the pad frame's origin to its target [m].
        orientation: Angle of the rotation from the pad frame to its target [rad].
    """

    limb: str
    hold: str
    position: float
    orientation: float

    def __post_init__(self) -> None:
        if not self.position >= 0.0:
            raise IKInputError.for_field(f"LimbError.position ({self.limb})", self.position,
                                         "a distance >= 0 [m]")
        if not self.orientation >= 0.0:
            raise IKInputError.for_field(f"LimbError.orientation ({self.limb})",
                                         self.orientation, "an angle >= 0 [rad]")

    def to_dict(self) -> dict:
        return {"limb": self.limb, "hold": self.hold, "position": self.position,
                "orientation": self.orientation}


@dataclass(frozen=True)
class Posture:
    """Table III measures of a pose.

    Attributes:
        torso_distance: Torso frame's distance behind the ladder plane [m] (None without a
            ladder).
        grasp_heights: Holding hand -> hand frame height above its rung's axis [m].
        foot_spacing: Distance between the soles along the rung axis [m] (None unless both
            feet hold).
        palm_yaws: Holding hand -> angle between the palm normal and the rung axis [deg].
    """

    torso_distance: float | None
    grasp_heights: dict[str, float]
    foot_spacing: float | None
    palm_yaws: dict[str, float]

    def to_dict(self) -> dict:
        return {
            "torso_distance": self.torso_distance,
            "grasp_heights": dict(self.grasp_heights),
            "foot_spacing": self.foot_spacing,
            "palm_yaws": dict(self.palm_yaws),
        }


@dataclass(frozen=True, eq=False)
class StanceSolution:
    """One candidate configuration for a stance, checked independently of placo.

    Attributes:
        stance: The stance solved.
        success: True when every acceptance check passed.
        failure: None on success, else one of :data:`FAILURES`.
        reason: What went wrong, for a person to act on ("" on success).
        q: Configuration [xyz, quaternion xyzw, joints], shape (nq,) [m, -, rad].
        joint_names: Names of q[7:].
        com: Centre of mass, shape (3,) [m].
        mass: Robot mass [kg].
        contacts: Contacts extracted by the scene at ``q`` (empty if none could be).
        effector_limits: Limb -> cap on its total normal force [N].
        verdict: ``lp`` verdict at ``com`` (None without contacts).
        com_target: The CoM the IK aimed at, shape (3,) [m] (None without a CoM region).
        com_region_radius: Distance from ``com_target`` to the feasible polygon's edge [m].
        clearance: Least signed distance over the checked, non-whitelisted pairs [m] (capped
            at the probe distance, 0.2 m).
        closest_pair: The pair at ``clearance`` (None when nothing is within the probe).
        limb_errors: Pad errors of the holding limbs.
        joint_limit_margin: Least distance of a joint from its limits [rad or m] (negative
            when violated).
        posture: Table III measures.
        score: Ranking score (higher is better; see :func:`ik.score`).
        candidate: The variation tried.
        iterations: placo steps taken.
        solve_time: Wall time [s].
        diagnosis: Why it failed, as data (None on success); ``reason`` is its text.
        phases: placo steps per phase, in the order the phases ran.
        balance_distance: With a ``balance`` region, the CoM's signed distance outside it [m]
            (negative inside; None without one or when it is empty).
        kept_holds: Limbs whose target was their pad pose in the caller's seed.
    """

    stance: Stance
    success: bool
    failure: str | None
    reason: str
    q: np.ndarray
    joint_names: tuple[str, ...]
    com: np.ndarray
    mass: float
    contacts: tuple[Contact, ...]
    effector_limits: dict[str, float]
    verdict: Verdict | None
    com_target: np.ndarray | None
    com_region_radius: float
    clearance: float
    closest_pair: tuple[str, str] | None
    limb_errors: tuple[LimbError, ...]
    joint_limit_margin: float
    posture: Posture
    score: float
    candidate: CandidateSpec
    iterations: int = 0
    solve_time: float = 0.0
    diagnosis: Failure | None = None
    phases: tuple[PhaseRecord, ...] = ()
    balance_distance: float | None = None
    kept_holds: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.failure is not None and self.failure not in FAILURES:
            raise IKInputError.for_field("StanceSolution.failure", self.failure,
                                         f"None or one of {', '.join(FAILURES)}")
        if self.success != (self.failure is None):
            raise IKInputError.for_field("StanceSolution.success", self.success,
                                         f"{self.failure is None} for failure = {self.failure!r}")
        if not self.success and not self.reason:
            raise IKInputError.for_field("StanceSolution.reason", self.reason,
                                         "a reason for a failed solution")
        if self.diagnosis is not None and self.diagnosis.kind != self.failure:
            raise IKInputError.for_field(
                "StanceSolution.diagnosis", self.diagnosis,
                f"a {self.failure!r} failure (as StanceSolution.failure), not a "
                f"{self.diagnosis.kind!r} one",
            )
        q = np.array(self.q, dtype=float)
        size = 7 + len(self.joint_names)
        if q.shape != (size,):
            raise IKInputError.for_field("StanceSolution.q", q.tolist(),
                                         f"an array of shape ({size},), not of shape {q.shape}")
        q.setflags(write=False)
        object.__setattr__(self, "q", q)
        com = np.array(self.com, dtype=float)
        com.setflags(write=False)
        object.__setattr__(self, "com", com)
        object.__setattr__(self, "contacts", tuple(self.contacts))

    @property
    def joints(self) -> dict[str, float]:
        """Joint name -> value [rad]."""
        return {name: float(v) for name, v in zip(self.joint_names, self.q[7:], strict=True)}

    @property
    def strength_ratio(self) -> float:
        """The lp strength ratio (inf without a verdict)."""
        return self.verdict.strength_ratio if self.verdict is not None else math.inf

    def to_dict(self) -> dict:
        """JSON-ready data; a superset of the ``rung check`` stance schema (``mass``,
        ``com``, ``contacts``, ``effector_limits``) and of the pose file ``rung hold --pose``
        reads (``stance``, ``base`` as [x, y, z, qx, qy, qz, qw], ``joints`` by name, ``q``
        with ``joint_names``)."""
        def number(value: float) -> float | str:
            return value if math.isfinite(value) else ("inf" if value > 0 else "-inf")

        return {
            "stance": str(self.stance),
            "success": self.success,
            "failure": self.failure,
            "reason": self.reason,
            "score": number(self.score),
            "mass": self.mass,
            "com": self.com.tolist(),
            "contacts": [contact.to_dict() for contact in self.contacts],
            "effector_limits": dict(self.effector_limits),
            "gravity": [0.0, 0.0, -GRAVITY],
            "verdicts": {"lp": None if self.verdict is None else self.verdict.to_dict()},
            "com_target": None if self.com_target is None else list(map(float, self.com_target)),
            "com_region_radius": self.com_region_radius,
            "clearance": number(self.clearance),
            "closest_pair": None if self.closest_pair is None else list(self.closest_pair),
            "limb_errors": [error.to_dict() for error in self.limb_errors],
            "joint_limit_margin": self.joint_limit_margin,
            "posture": self.posture.to_dict(),
            "candidate": self.candidate.to_dict(),
            "iterations": self.iterations,
            "solve_time": self.solve_time,
            "diagnosis": None if self.diagnosis is None else {
                "kind": self.diagnosis.kind, **_plain(dataclasses.asdict(self.diagnosis))},
            "phases": {record.phase.value: record.steps for record in self.phases},
            "balance_distance": self.balance_distance,
            "kept_holds": list(self.kept_holds),
            "base": self.q[:7].tolist(),
            "joints": self.joints,
            "q": self.q.tolist(),
            "joint_names": list(self.joint_names),
        }


def _plain(value):
    """``value`` with non-finite floats as strings and tuples as lists (strict JSON)."""
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(item) for item in value]
    if isinstance(value, float) and not math.isfinite(value):
        return "inf" if value > 0 else ("-inf" if value < 0 else "nan")
    return value
