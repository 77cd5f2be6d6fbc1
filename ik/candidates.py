"""Candidate variations of a stance and their ranking score."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ik.errors import IKInputError
from ik.options import IKOptions, ScoreWeights
from stability.validation import real


@dataclass(frozen=True)
class CandidateSpec:
    """The variation one candidate tries.

    Attributes:
        index: Position in the candidate list.
        torso_distance: Target distance of the torso behind the ladder plane [m].
        grasp_height: Preferred height of each holding hand's frame above its rung's axis
            [m]; the target keeps inside the heights the hand reaches on that rung (see
            :func:`ik.targets.grasp_window`).
        crouch: Seed pelvis height, as a fraction of the legs' range [-].
        wrist_twist: Seed magnitude of each holding arm's twist joint [rad] (the robot
            file's ``seed.<hand>.twist_joint``; unused without one).
        hand_offset: Each hand moved outward along its rung from its slot [m].
    """

    index: int
    torso_distance: float
    grasp_height: float
    crouch: float
    wrist_twist: float
    hand_offset: float = 0.0

    def __post_init__(self) -> None:
        for name in ("torso_distance", "grasp_height", "crouch", "wrist_twist", "hand_offset"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise IKInputError.for_field(f"CandidateSpec.{name}", value, "a finite number")
        if not 0.0 <= self.crouch <= 1.0:
            raise IKInputError.for_field("CandidateSpec.crouch", self.crouch,
                                         "a fraction in [0, 1]")

    def to_dict(self) -> dict:
        return {"index": self.index, "torso_distance": self.torso_distance,
                "grasp_height": self.grasp_height, "crouch": self.crouch,
                "wrist_twist": self.wrist_twist, "hand_offset": self.hand_offset}


def default_candidates(count: int, options: IKOptions) -> list[CandidateSpec]:
    """``count`` candidate variations from ``options.candidates``: torso distances and grasp
    heights inside the Table III ranges, hand positions along the rungs, and seeds (crouch,
    wrist twist)."""
    if not isinstance(count, int) or isinstance(count, bool) or count < 1:
        raise IKInputError.for_field("candidate count", count, "an integer >= 1")
    pattern = options.candidates
    low, high = options.bounds.torso_distance
    g_low, g_high = options.bounds.grasp_height
    n = len(pattern.torso_distance)
    result = []
    for k in range(count):
        i, cycle = k % n, k // n
        torso = pattern.torso_distance[i] + pattern.torso_step * cycle
        result.append(CandidateSpec(
            index=k,
            torso_distance=float(np.clip(torso, low, high)),
            grasp_height=float(g_low + pattern.grasp_fraction[i] * (g_high - g_low)),
            crouch=pattern.crouch[i],
            wrist_twist=pattern.wrist_twist[i],
            hand_offset=pattern.hand_offset[i],
        ))
    return result


@dataclass(frozen=True)
class ScoreTerms:
    """What the ranking score of a candidate is computed from.

    Attributes:
        strength_ratio: ``lp`` strength ratio [-] (inf without a verdict).
        clearance: Least clearance outside the whitelisted pairs [m].
        joint_limit_margin: Least distance of a body joint from its limits [rad or m].
        success: Whether every acceptance check passed.
    """

    strength_ratio: float
    clearance: float
    joint_limit_margin: float
    success: bool

    def __post_init__(self) -> None:
        real("ScoreTerms.strength_ratio", self.strength_ratio, allow_inf=True, error=IKInputError)
        real("ScoreTerms.clearance", self.clearance, error=IKInputError)
        real("ScoreTerms.joint_limit_margin", self.joint_limit_margin, error=IKInputError)


def score(terms: ScoreTerms, weights: ScoreWeights | None = None) -> float:
    """Ranking score of a candidate (higher is better); see :class:`ik.ScoreWeights`."""
    w = weights or ScoreWeights()
    value = 1.0 - min(terms.strength_ratio, w.ratio_cap)
    value += w.clearance_weight * min(terms.clearance, w.clearance_cap)
    value += w.margin_weight * min(terms.joint_limit_margin, w.margin_cap)
    if not terms.success:
        value -= w.failure_penalty
    return float(value)
