"""Climb planning: contact sequences over stances, OMPL constrained motions, a reusable
force-limited validity checker, and the ``rung.plan/1`` plan file.

The plan file and the errors import without OMPL; the planning modules (validity checker,
constraint, motions, sequences) are loaded on first use::

    from planner import load_plan          # no OMPL, no robot model
    from planner import ValidityChecker    # loads scenes (pinocchio, coal)
"""

from __future__ import annotations

import importlib

from planner.errors import (
    PlanFileError,
    PlannerError,
    PlannerInputError,
    UnknownPlannerError,
    UnreadablePlanFileError,
)
from planner.plan_file import (
    FORMAT,
    SEGMENT_KINDS,
    Plan,
    PlanHold,
    PlanMove,
    PlanStance,
    Segment,
    Waypoint,
    load_plan,
    save_plan,
)

#: Public names loaded on first access, and the module that defines each.
_LAZY: dict[str, str] = {
    "ValidityChecker": "planner.validity",
    "Reason": "planner.validity",
    "CollisionReason": "planner.validity",
    "JointLimitReason": "planner.validity",
    "HoldReason": "planner.validity",
    "StabilityReason": "planner.validity",
    "StateMetrics": "planner.validity",
    "ompl_validity_checker": "planner.validity",
    "StateLayout": "planner.layout",
    "HoldKinematics": "planner.constraint",
    "hold_constraint": "planner.constraint",
    "MotionPlanner": "planner.motion",
    "MotionOptions": "planner.motion",
    "MotionResult": "planner.motion",
    "PLANNERS": "planner.motion",
    "get_planner": "planner.motion",
    "seed_ompl": "planner.motion",
    "TimingOptions": "planner.timing",
    "segment_times": "planner.timing",
    "MoveFailure": "planner.moves",
    "MoveOptions": "planner.moves",
    "MovePlanner": "planner.moves",
    "MoveResult": "planner.moves",
    "TorqueCheckStats": "planner.moves",
    "PlannedSegment": "planner.moves",
    "ClimbOptions": "planner.sequence",
    "ClimbPlanner": "planner.sequence",
    "ClimbResult": "planner.sequence",
    "feet_on_rung": "planner.sequence",
    "gait_moves": "planner.sequence",
    "build_plan": "planner.assemble",
    "segment_friction_needs": "planner.friction",
    "segment_torque_needs": "planner.torque",
    "torque_need": "planner.torque",
    "TorqueModel": "planner.torque",
    "TorqueNeed": "planner.torque",
    "validate_plan": "planner.validate",
    "PlanReport": "planner.validate",
    "Violation": "planner.validate",
    "plan_stance": "planner.convert",
    "scene_stance": "planner.convert",
}

__all__ = [
    "FORMAT",
    "SEGMENT_KINDS",
    "Plan",
    "PlanFileError",
    "PlanHold",
    "PlanMove",
    "PlanStance",
    "PlannerError",
    "PlannerInputError",
    "Segment",
    "UnknownPlannerError",
    "UnreadablePlanFileError",
    "Waypoint",
    "load_plan",
    "save_plan",
    *sorted(_LAZY),
]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'planner' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
