"""Re-check any ``rung.plan/1`` plan, waypoint by waypoint, from ``q`` alone.

Independent of the planner's own checker: contacts are extracted again from each waypoint's
configuration, ``lp`` stability is solved again (:func:`stability.evaluate`), collisions are
queried again, and each holding pad is compared with its pose where that hold began (the
first waypoint at which the limb held it), so a hold that drifts over several segments is
caught too.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from planner.convert import scene_stance
from planner.errors import PlannerInputError
from planner.plan_file import Plan
from planner.validity import (
    HOLD_ORIENTATION_TOLERANCE,
    HOLD_POSITION_TOLERANCE,
    LIMIT_TOLERANCE,
)
from scenes import Scene, Stance
from stability import evaluate

logger = logging.getLogger(__name__)

CHECKS = ("joint_limits", "holds", "contacts", "stability", "collision")


@dataclass(frozen=True)
class Violation:
    """One failed check at one waypoint.

    Attributes:
        segment: Segment index.
        waypoint: Waypoint index in the segment.
        t: Its time [s].
        check: One of :data:`CHECKS`.
        message: What failed, with the numbers.
        value: The offending number (distance [m], strength ratio, joint value, pad error).
    """

    segment: int
    waypoint: int
    t: float
    check: str
    message: str
    value: float = math.nan


@dataclass(frozen=True)
class PlanReport:
    """The result of re-checking a plan.

    Attributes:
        waypoints: Waypoints checked.
        violations: Every failed check, in plan order.
        max_strength_ratio: Largest recomputed ``lp`` strength ratio [-].
        min_clearance: Least recomputed signed distance of a checked pair [m] (capped at the
            probe distance, 0.1 m).
        max_hold_error: Largest pad drift from its hold's first pose [m].
        complete: Whether the plan says it is complete.
    """

    waypoints: int
    violations: tuple[Violation, ...] = field(default=())
    max_strength_ratio: float = 0.0
    min_clearance: float = math.inf
    max_hold_error: float = 0.0
    complete: bool = True

    @property
    def valid(self) -> bool:
        return not self.violations


def validate_plan(
    plan: Plan,
    scene: Scene,
    *,
    progress: Callable[[int, int], None] | None = None,
) -> PlanReport:
    """Re-check every waypoint of ``plan`` in ``scene``.

    Raises:
        PlannerInputError: the plan does not fit the scene (joint names, a hold the scene
            lacks).
    """
    robot = scene.robot
    if tuple(plan.joint_names) != tuple(robot.joint_names):
        missing = sorted(set(robot.joint_names) - set(plan.joint_names))
        extra = sorted(set(plan.joint_names) - set(robot.joint_names))
        if missing or extra:
            raise PlannerInputError("joint_names", (missing + extra)[:3],
                                    f"the joints of {robot.description.name} "
                                    f"(missing {missing[:3]}, unknown {extra[:3]})")
    order = np.array([robot.joint_q_index(name) for name in plan.joint_names], dtype=int)
    model = scene.model
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    stances = {}
    for index, segment in enumerate(plan.segments):
        for key in ("support", "whitelist"):
            try:
                stance = scene_stance(getattr(segment, key))
                scene.check_stance(stance)
            except Exception as error:
                raise PlannerInputError(f"segments[{index}].{key}",
                                        getattr(segment, key).to_text(),
                                        f"holds of this scene ({error})") from error
            stances[(index, key)] = stance
    violations: list[Violation] = []
    first_pose: dict[tuple[str, object], pin.SE3] = {}
    total = sum(len(s.waypoints) for s in plan.segments)
    done = 0
    worst_ratio, least_clearance, worst_hold = 0.0, math.inf, 0.0
    for s_index, segment in enumerate(plan.segments):
        support: Stance = stances[(s_index, "support")]
        whitelist: Stance = stances[(s_index, "whitelist")]
        allowed = scene.allowed_pairs(support) | scene.allowed_pairs(whitelist)
        for w_index, waypoint in enumerate(segment.waypoints):
            done += 1
            if progress is not None:
                progress(done, total)

            def violation(check: str, message: str, value: float = math.nan, *,
                          where=(s_index, w_index, waypoint.t)) -> None:
                violations.append(Violation(*where, check, message, value))

            q = np.array(waypoint.q, dtype=float)
            q_scene = q.copy()
            q_scene[order] = q[7:]
            q = q_scene
            # joint limits
            outside = np.flatnonzero((q[7:] < lower[7:] - LIMIT_TOLERANCE)
                                     | (q[7:] > upper[7:] + LIMIT_TOLERANCE))
            for k in outside[:3]:
                violation("joint_limits", f"joint {robot.joint_names[k]} = {q[7 + k]:.4f} "
                          f"outside [{lower[7 + k]:.4f}, {upper[7 + k]:.4f}]", float(q[7 + k]))
            # holds: each holding pad stays where its hold began
            for limb, hold in support.items():
                frame = robot.limbs[limb].pad_frame
                pose = pin.SE3(scene.frame_pose(q, frame))
                key = (limb, hold)
                if key not in first_pose:
                    first_pose[key] = pose
                    continue
                reference = first_pose[key]
                position = float(np.linalg.norm(pose.translation - reference.translation))
                angle = float(np.linalg.norm(pin.log3(reference.rotation.T @ pose.rotation)))
                worst_hold = max(worst_hold, position)
                if position > HOLD_POSITION_TOLERANCE or angle > HOLD_ORIENTATION_TOLERANCE:
                    violation("holds", f"{limb} moved {1000 * position:.2f} mm and "
                              f"{angle:.4f} rad from where it took hold {hold}", position)
            # stability, from contacts extracted again
            try:
                contacts = scene.contacts(q, support)
            except Exception as error:
                violation("contacts", f"no contacts for {support}: {error}")
                contacts = None
            if contacts is not None:
                verdict = evaluate(contacts, scene.center_of_mass(q), robot.mass, "lp",
                                   effector_limits=scene.contact_limits(contacts))
                worst_ratio = max(worst_ratio, verdict.strength_ratio)
                if not verdict.stable:
                    violation("stability", f"lp strength ratio {verdict.strength_ratio:.3f} "
                              f"> 1 on {support}", verdict.strength_ratio)
            # collisions
            found = scene.collisions(q, allow=allowed, margin=0.1)
            clearance = found[0].distance if found else 0.1
            least_clearance = min(least_clearance, clearance)
            hits = [c for c in found if c.distance < 0.0]
            for hit in hits[:2]:
                violation("collision", f"{'self ' if hit.is_self else ''}collision "
                          f"{hit.first} / {hit.second}: {1000 * hit.distance:.2f} mm",
                          hit.distance)
    return PlanReport(total, tuple(violations), worst_ratio, least_clearance, worst_hold,
                      plan.complete)
