"""One constrained motion: OMPL 2.0.1 plans with the support's holds kept exact.

The planning state is the floating base and every body joint (:class:`StateLayout`; fingers
stay as they are). An ``ob.ProjectedStateSpace`` over that ambient space, with the holds as an
``ob.Constraint`` (:mod:`planner.constraint`), samples and interpolates only on the
manifold where every holding pad sits on its hold: each new state is projected back by
Newton's method, so the holds stay exact to the projection tolerance (1e-5) in every state,
not merely at checked points. ``ob.ConstrainedSpaceInformation`` checks motions along the
manifold's geodesics.

A motion is planned with a clearance margin (OMPL checks motions at discrete points), then
simplified, densified (at most 0.02 rad per joint and 1 cm of base travel between waypoints,
each waypoint projected onto the holds) and every waypoint re-checked at margin 0; a motion
that fails that check is refused, never returned.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from planner.constraint import HoldKinematics, hold_constraint
from planner.errors import PlannerInputError, UnknownPlannerError
from planner.layout import StateLayout
from planner.validity import Reason, ValidityChecker
from scenes import Scene, Stance

logger = logging.getLogger(__name__)

#: Largest joint change between consecutive waypoints [rad].
MAX_JOINT_STEP = 0.02
#: Largest base travel between consecutive waypoints [m].
MAX_BASE_STEP = 0.01


def _planner_factories() -> dict[str, Callable]:
    from ompl import geometric as og

    return {
        "RRTConnect": og.RRTConnect,
        "RRT": og.RRT,
        "KPIECE1": og.KPIECE1,
        "BKPIECE1": og.BKPIECE1,
        "LBKPIECE1": og.LBKPIECE1,
        "PRM": og.PRM,
    }


#: Planner names the registry knows (OMPL geometric planners that work on constrained
#: spaces), default first.
PLANNERS = ("RRTConnect", "RRT", "KPIECE1", "BKPIECE1", "LBKPIECE1", "PRM")


def get_planner(name: str) -> Callable:
    """The OMPL planner class registered as ``name``.

    Raises:
        UnknownPlannerError: the name is not registered; the message lists the valid ones.
    """
    if name not in PLANNERS:
        raise UnknownPlannerError("planner", name, f"one of {', '.join(PLANNERS)}")
    return _planner_factories()[name]


_SEEDED = False


def seed_ompl(seed: int) -> None:
    """Seed OMPL's random generator. OMPL 2.0.1 accepts this once per process (before any
    planner is built); later calls are ignored with a log line."""
    global _SEEDED
    from ompl import util as ou

    if _SEEDED:
        logger.debug("OMPL already seeded in this process; seed %d ignored", seed)
        return
    ou.RNG.setSeed(int(seed))
    _SEEDED = True


def quiet_ompl() -> None:
    """Keep OMPL's own console output to warnings and errors."""
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_WARN)


@dataclass(frozen=True)
class MotionOptions:
    """Tuning of one constrained motion.

    Attributes:
        planner: Registered planner name (:data:`PLANNERS`).
        time_limit: Planning time budget [s].
        margin: Collision margin while planning [m] (paths are re-checked at 0).
        padding: Ambient bounds extend this far beyond start and goal per coordinate
            [m for the base, rad otherwise]; joint-limit-wide bounds make projection-based
            sampling waste its time far from the motion.
        max_checks: Budget of state-validity checks per motion: the planner stops at this
            count (or at ``time_limit``, whichever comes first), so a seed gives the same
            motion however busy the machine is, unless the time limit ends it first.
        delta: Step of the projected space's manifold traversal [-] (OMPL's default 0.05).
        friction_scale: Share of each contact's friction coefficient a plan may rely on
            [-]: every state must be stable with the coefficients times this (see
            :class:`ValidityChecker`). Below 1 it is a safety factor against a controller
            that does not realise the checker's force distribution.
    """

    planner: str = "RRTConnect"
    time_limit: float = 10.0
    margin: float = 0.008
    padding: float = 0.3
    max_checks: int = 8000
    delta: float = 0.05
    friction_scale: float = 1.0

    def __post_init__(self) -> None:
        get_planner(self.planner)
        if isinstance(self.max_checks, bool) or not isinstance(self.max_checks, int) or \
                self.max_checks < 1:
            raise PlannerInputError("max_checks", self.max_checks, "an integer >= 1")
        for name in ("time_limit", "padding", "delta"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(value) and value > 0
            ):
                raise PlannerInputError(name, value, "a number > 0")
        if isinstance(self.friction_scale, bool) or not isinstance(
            self.friction_scale, (int, float)) or not 0.0 < self.friction_scale <= 1.0:
            raise PlannerInputError("friction_scale", self.friction_scale,
                                    "a factor in (0, 1] [-]")
        if not (isinstance(self.margin, (int, float)) and 0.0 <= self.margin < 0.1):
            raise PlannerInputError("margin", self.margin, "a collision margin in [0, 0.1) [m]")


@dataclass(frozen=True, eq=False)
class MotionResult:
    """What one motion came to.

    Attributes:
        success: True when ``path`` is a checked path from start to goal.
        failure: None, or why not: ``invalid_start``, ``invalid_goal``, ``goal_off_holds``,
            ``timeout`` (no exact solution in time), ``recheck`` (a dense waypoint failed the
            margin-0 check) or ``projection`` (densifying could not stay on the holds).
        reason: A sentence for a person.
        detail: The typed validity reason behind ``invalid_*`` and ``recheck`` (or None).
        path: The dense, checked configurations, shape (nq,) each (empty on failure).
        planning_time: Wall time [s].
        margin: The margin planned with [m] (lowered below the requested one when the start
            or goal is closer to something).
        projections: Projections the constraint made.
        projection_time: CPU time of those projections [s].
        validity_checks: States OMPL checked.
        validity_time: CPU time of those checks [s].
    """

    success: bool
    failure: str | None
    reason: str
    detail: Reason | None = None
    path: tuple[np.ndarray, ...] = field(default=())
    planning_time: float = 0.0
    margin: float = 0.0
    projections: int = 0
    projection_time: float = 0.0
    validity_checks: int = 0
    validity_time: float = 0.0


class MotionPlanner:
    """Plans constrained motions in one scene.

    Args:
        scene: The scene.
        options: Tuning (planner, time limit, margin).
    """

    def __init__(self, scene: Scene, options: MotionOptions | None = None) -> None:
        self.scene = scene
        self.options = options or MotionOptions()
        if not isinstance(self.options, MotionOptions):
            raise PlannerInputError("options", self.options, "a MotionOptions")
        quiet_ompl()

    def plan(
        self,
        start_q: np.ndarray,
        goal_q: np.ndarray,
        support: Stance,
        *,
        whitelist: Stance | None = None,
        time_limit: float | None = None,
    ) -> MotionResult:
        """A path from ``start_q`` to ``goal_q`` with the ``support``'s holds fixed (their
        poses taken from ``start_q``), every waypoint valid at margin 0.

        Args:
            start_q: Start configuration, shape (nq,); must be valid.
            goal_q: Goal configuration, shape (nq,); projected onto the start's holds first.
            support: The holding limbs (a moving limb is free).
            whitelist: Holds the free limb may touch (None: strict).
            time_limit: Overrides the options' budget [s].
        """
        began = time.perf_counter()
        scene = self.scene
        options = self.options
        start_q = scene.robot.check_configuration(start_q).copy()
        goal_q = scene.robot.check_configuration(goal_q).copy()
        strict = ValidityChecker(scene, support, reference=start_q, whitelist=whitelist,
                                 friction_scale=options.friction_scale)

        stats: dict = {}

        def failed(kind: str, reason: str, detail=None, margin=0.0):
            return MotionResult(False, kind, reason, detail, (), time.perf_counter() - began,
                                margin, **stats)

        reason = strict.explain(start_q)
        if reason is not None:
            return failed("invalid_start", f"the start is invalid: {reason.describe()}", reason)
        layout = StateLayout(scene, start_q)
        kinematics = HoldKinematics(scene, layout, [limb for limb, _ in support.items()],
                                    start_q)
        start_x = layout.from_configuration(start_q)
        goal_x = layout.from_configuration(goal_q)
        if not kinematics.project(goal_x):
            residual = kinematics.residual(goal_x)
            return failed("goal_off_holds", "the goal cannot be brought onto the support's "
                          f"holds (residual {float(np.max(np.abs(residual))):.2e})")
        goal_q = layout.to_configuration(goal_x)
        reason = strict.explain(goal_q)
        if reason is not None:
            return failed("invalid_goal", f"the goal is invalid: {reason.describe()}", reason)
        # plan with a margin, lowered to what the end points allow
        margin = min(options.margin, 0.9 * strict.clearance(start_q),
                     0.9 * strict.clearance(goal_q))
        margin = max(margin, 0.0)
        checker = ValidityChecker(scene, support, reference=start_q, margin=margin,
                                  whitelist=whitelist, friction_scale=options.friction_scale)
        if np.allclose(start_x, goal_x, atol=1e-9):
            return MotionResult(True, None, "", None, (start_q,), time.perf_counter() - began,
                                margin, 0)
        raw, stats, status = self._solve(layout, kinematics, checker, start_x, goal_x,
                                         time_limit or options.time_limit)
        if raw is None:
            return failed("timeout", f"no path within {time_limit or options.time_limit:g} s "
                          f"or {options.max_checks} state checks ({status})", None, margin)
        dense = densify(raw, kinematics)
        if dense is None:
            return failed("projection", "densifying the path could not stay on the holds",
                          None, margin)
        path = [layout.to_configuration(x) for x in dense]
        for index, q in enumerate(path):
            reason = strict.explain(q)
            if reason is not None:
                return failed("recheck", f"waypoint {index} of {len(path)} failed the margin-0 "
                              f"re-check: {reason.describe()}", reason, margin)
        return MotionResult(True, None, "", None, tuple(path), time.perf_counter() - began,
                            margin, **stats)

    def _solve(self, layout, kinematics, checker, start_x, goal_x, time_limit):
        """Run OMPL; the state path as vectors (or None), the projection and validity counts
        and CPU times, and the planner status text. Every OMPL object lives and dies inside
        this call."""
        from ompl import base as ob
        from ompl import geometric as og

        from planner.validity import ompl_validity_checker

        options = self.options
        dimension = layout.dimension
        space = ob.RealVectorStateSpace(dimension)
        bounds = ob.RealVectorBounds(dimension)
        low = np.minimum(start_x, goal_x) - options.padding
        high = np.maximum(start_x, goal_x) + options.padding
        offset = layout.offset
        low[offset:] = np.maximum(low[offset:], layout.joint_lower)
        high[offset:] = np.minimum(high[offset:], layout.joint_upper)
        for i in range(dimension):
            bounds.setLow(i, float(low[i]))
            bounds.setHigh(i, float(max(high[i], low[i] + 1e-9)))
        space.setBounds(bounds)
        constraint = hold_constraint(kinematics)
        constrained = ob.ProjectedStateSpace(space, constraint)
        constrained.setDelta(options.delta)
        information = ob.ConstrainedSpaceInformation(constrained)
        setup = og.SimpleSetup(information)
        adapter = ompl_validity_checker(checker, layout.to_configuration)
        counts = {"validity_checks": 0, "validity_time": 0.0}

        def is_valid(state) -> bool:
            started = time.process_time()
            counts["validity_checks"] += 1
            valid = adapter(state)
            counts["validity_time"] += time.process_time() - started
            return valid

        setup.setStateValidityChecker(is_valid)
        start, goal = constrained.allocState(), constrained.allocState()
        start.copy([float(v) for v in start_x])
        goal.copy([float(v) for v in goal_x])
        setup.setStartAndGoalStates(start, goal)
        setup.setPlanner(get_planner(options.planner)(information))
        deadline = time.perf_counter() + float(time_limit)

        def exhausted() -> bool:
            return (counts["validity_checks"] >= options.max_checks
                    or time.perf_counter() >= deadline)

        status = setup.solve(ob.PlannerTerminationCondition(exhausted))
        text = status.asString()
        stats = {"projections": constraint.projections,
                 "projection_time": constraint.projection_time, **counts}
        if not setup.haveExactSolutionPath():
            return None, stats, text
        path = setup.getSolutionPath()
        # simplification to completion (not for a time): the same path for the same seed
        setup.getPathSimplifier().simplifyMax(path)
        states = [np.array([path.getState(i)[k] for k in range(dimension)])
                  for i in range(path.getStateCount())]
        stats = {"projections": constraint.projections,
                 "projection_time": constraint.projection_time, **counts}
        return states, stats, text


def densify(states: list[np.ndarray], kinematics: HoldKinematics) -> list[np.ndarray] | None:
    """Waypoints at most :data:`MAX_JOINT_STEP` [rad] per joint and :data:`MAX_BASE_STEP` [m]
    of base travel apart, each projected onto the holds; None when a projection fails."""
    layout = kinematics.layout
    result = [np.array(states[0], dtype=float)]
    for target in states[1:]:
        target = np.array(target, dtype=float)
        pending = [target]
        current = result[-1]
        guard = 0
        while pending:
            guard += 1
            if guard > 10000:
                return None
            nxt = pending[-1]
            if _close(current, nxt, layout):
                result.append(nxt)
                current = nxt
                pending.pop()
                continue
            middle = 0.5 * (current + nxt)
            if not kinematics.project(middle):
                return None
            pending.append(middle)
    return result


def _close(a: np.ndarray, b: np.ndarray, layout: StateLayout) -> bool:
    """Whether two state vectors are within one densification step."""
    offset = layout.offset
    if offset and float(np.linalg.norm(b[:3] - a[:3])) > MAX_BASE_STEP:
        return False
    if offset and float(np.max(np.abs(b[3:6] - a[3:6]))) > MAX_JOINT_STEP:
        return False
    return float(np.max(np.abs(b[offset:] - a[offset:]))) <= MAX_JOINT_STEP
