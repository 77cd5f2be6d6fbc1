"""Whole-body stance IK with placo: a stance (which limb holds which rung) becomes a
configuration whose contacts hold the robot, checked independently of placo::

    from scenes import Scene
    from ik import solve_stance
    scene = Scene.load("ladder_caged")
    solution = solve_stance(scene, "left_hand=6,right_hand=6,left_foot=2,right_foot=2")
    solution.success, solution.reason, solution.verdict.strength_ratio
"""

from ik.bounds import IKOptions, StanceBounds
from ik.com_target import InteriorPoint, chebyshev_centre
from ik.errors import IKError, IKInputError, IKSolverError
from ik.fingers import FingerCloser
from ik.placo_robot import PlacoRobot
from ik.solution import FAILURES, CandidateSpec, LimbError, Posture, StanceSolution
from ik.solver import StanceSolver, default_candidates, score, solve_stance
from ik.targets import GraspShape, LadderFrame, foot_target, grasp_angle, hand_pad_pose

__all__ = [
    "FAILURES",
    "CandidateSpec",
    "FingerCloser",
    "GraspShape",
    "IKError",
    "IKInputError",
    "IKOptions",
    "IKSolverError",
    "InteriorPoint",
    "LadderFrame",
    "LimbError",
    "PlacoRobot",
    "Posture",
    "StanceBounds",
    "StanceSolution",
    "StanceSolver",
    "chebyshev_centre",
    "default_candidates",
    "foot_target",
    "grasp_angle",
    "hand_pad_pose",
    "score",
    "solve_stance",
]
