"""Whole-body stance IK with placo: a stance (which limb holds which rung) becomes a
configuration whose contacts hold the robot, checked independently of placo::

    from scenes import Scene
    from ik import solve_stance
    scene = Scene.load("ladder_caged")
    solution = solve_stance(scene, "left_hand=6,right_hand=6,left_foot=2,right_foot=2")
    solution.success, solution.reason, solution.verdict.strength_ratio

Modules: ``options`` (every tunable), ``candidates`` (variations and their score), ``seed``
(the start), ``targets`` (pad and finger targets), ``phases`` (placo's reach loop),
``placo_errors`` (placo's failures classified), ``acceptance`` (measure and judge),
``failures`` and ``reasons`` (why, as data and as text), ``solver`` (the orchestration).
"""

from ik.acceptance import Measurements, judge, measure
from ik.candidates import CandidateSpec, ScoreTerms, default_candidates, score
from ik.com_target import InteriorPoint, chebyshev_centre
from ik.errors import IKError, IKInputError, IKSolverError
from ik.failures import (
    FAILURES,
    Blocked,
    BoundViolation,
    Failure,
    NoContact,
    OutsideJointLimits,
    OutsidePosture,
    PadMiss,
    PairClearance,
    SolverFailed,
    Unbalanced,
    Unreachable,
    Unstable,
)
from ik.fingers import FingerCloser
from ik.options import (
    CandidatePattern,
    IKOptions,
    ReachOptions,
    ScoreWeights,
    SeedOptions,
    StanceBounds,
    TaskWeights,
)
from ik.phases import CoMAim, IKStep, PadError, Phase, PhaseRecord, ReachResult
from ik.placo_errors import PlacoFailure, PlacoFailureKind, PlacoSolveError, classify
from ik.placo_robot import PlacoRobot
from ik.reasons import reason
from ik.solution import LimbError, Posture, StanceSolution
from ik.solver import StanceSolver, solve_stance
from ik.targets import (
    GraspShape,
    LadderFrame,
    StanceTargets,
    TargetBuilder,
    foot_target,
    grasp_angle,
    grasp_window,
    hand_pad_pose,
    pad_on_hold,
)

__all__ = [
    "FAILURES",
    "Blocked",
    "BoundViolation",
    "CandidatePattern",
    "CandidateSpec",
    "CoMAim",
    "Failure",
    "FingerCloser",
    "GraspShape",
    "IKError",
    "IKInputError",
    "IKOptions",
    "IKSolverError",
    "IKStep",
    "InteriorPoint",
    "LadderFrame",
    "LimbError",
    "Measurements",
    "NoContact",
    "OutsideJointLimits",
    "OutsidePosture",
    "PadError",
    "PadMiss",
    "PairClearance",
    "Phase",
    "PhaseRecord",
    "PlacoFailure",
    "PlacoFailureKind",
    "PlacoRobot",
    "PlacoSolveError",
    "Posture",
    "ReachOptions",
    "ReachResult",
    "ScoreTerms",
    "ScoreWeights",
    "SeedOptions",
    "SolverFailed",
    "StanceBounds",
    "StanceSolution",
    "StanceSolver",
    "StanceTargets",
    "TargetBuilder",
    "TaskWeights",
    "Unbalanced",
    "Unreachable",
    "Unstable",
    "chebyshev_centre",
    "classify",
    "default_candidates",
    "foot_target",
    "grasp_angle",
    "grasp_window",
    "hand_pad_pose",
    "judge",
    "measure",
    "pad_on_hold",
    "reason",
    "score",
    "solve_stance",
]
