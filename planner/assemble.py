"""A planned climb as a ``rung.plan/1`` plan: timed segments with per-waypoint metrics."""

from __future__ import annotations

import logging
from collections.abc import Sequence

from planner.convert import plan_stance
from planner.moves import MoveFailure
from planner.plan_file import Plan, PlanMove, Segment, Waypoint
from planner.sequence import ClimbResult
from planner.timing import TimingOptions, segment_times
from scenes import Scene

logger = logging.getLogger(__name__)


def build_plan(
    scene: Scene,
    climb: ClimbResult,
    *,
    scene_name: str,
    overrides: Sequence[str] = (),
    timing: TimingOptions | None = None,
) -> Plan:
    """The plan of ``climb`` (complete or partial).

    Args:
        scene: The scene it was planned in.
        climb: The search's result.
        scene_name: Preset name or scene file, for the plan's ``scene.name``.
        overrides: The ``--set`` overrides applied.
        timing: Velocity and acceleration limits.

    A partial plan (``climb.success`` false) lists the move that stopped it as ``failed``.
    """
    from scenes.validation import to_table

    stances = [plan_stance(s) for s in climb.stances]
    segments: list[Segment] = []
    moves: list[PlanMove] = []
    t0 = 0.0
    for index, move in enumerate(climb.moves):
        first = len(segments)
        worst_ratio, least_clearance = 0.0, float("inf")
        for planned in move.segments:
            times = segment_times(scene, planned.path, timing)
            waypoints = []
            for q, t in zip(planned.path, times, strict=True):
                metrics = planned.checker.metrics(q)
                worst_ratio = max(worst_ratio, metrics.strength_ratio)
                least_clearance = min(least_clearance, metrics.clearance)
                waypoints.append(Waypoint(t=t0 + float(t), q=q, com=metrics.com,
                                          strength_ratio=metrics.strength_ratio,
                                          clearance=metrics.clearance,
                                          contacts=metrics.contacts))
            t0 = waypoints[-1].t
            segments.append(Segment(
                kind=planned.kind,
                moving_limb=planned.moving_limb,
                stance=index,
                support=plan_stance(planned.support),
                whitelist=plan_stance(planned.whitelist),
                effector_limits=planned.checker.effector_limits,
                waypoints=tuple(waypoints),
            ))
        moves.append(PlanMove(
            limb=move.limb, from_stance=index, to_stance=index + 1,
            segments=(first, len(segments) - 1) if len(segments) > first else None,
            planning_time=move.planning_time, status="planned",
            max_strength_ratio=worst_ratio, min_clearance=least_clearance,
        ))
    if isinstance(climb.failure, MoveFailure):
        moves.append(PlanMove(
            limb=climb.failure.limb, from_stance=len(climb.moves), to_stance=None,
            segments=None, planning_time=0.0, status="failed",
            reason=climb.failure.describe(),
        ))
    return Plan(
        scene=scene_name,
        overrides=tuple(overrides),
        parameters=to_table(scene.config),
        mass=scene.robot.mass,
        joint_names=scene.robot.joint_names,
        stances=tuple(stances),
        segments=tuple(segments),
        moves=tuple(moves),
        complete=climb.success,
        failure=climb.failure_text(),
    )
