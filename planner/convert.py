"""Between the scene's stances and the plan file's (which names holds as plain data)."""

from __future__ import annotations

from planner.plan_file import PlanHold, PlanStance
from scenes import OnGround, OnRung, Stance


def plan_stance(stance: Stance | None) -> PlanStance:
    """The plan file's form of a stance (None: every limb free)."""
    holds = {}
    for limb, hold in (stance.items() if stance is not None else []):
        holds[limb] = PlanHold() if isinstance(hold, OnGround) else PlanHold(hold.index,
                                                                           hold.along)
    return PlanStance(holds)


def scene_stance(stance: PlanStance) -> Stance:
    """The scene's form of a plan stance."""
    holds = {}
    for limb, hold in stance.items():
        holds[limb] = OnGround() if hold.ground else OnRung(hold.rung, float(hold.along))
    return Stance(**holds)
