"""TEST FIXTURE, not a planned climb: a small ``rung.plan/1`` plan for the viewer's playback
tests, built from two IK solutions.

The four-point stance (hands on rung 6, feet on rung 2) is held for 0.5 s (a "shift" segment),
then the left foot "swings" to rung 3 by linear interpolation from the first IK configuration
through a three-point one (left foot free) to the second, while the hands and the right foot
hold. Nothing checks that path against collisions the way
the planner would; every waypoint's metrics (CoM, lp strength ratio, clearance, contacts) are
computed from its q with scenes and stability, so they are true of the waypoint.
"""

from __future__ import annotations

import numpy as np

from ik import StanceSolver
from planner import Plan, PlanHold, PlanStance, Segment, Waypoint
from scenes import GRAVITY, OnRung, Scene, Stance
from stability import evaluate

START = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"
GOAL = "left_hand=6,right_hand=6,left_foot=3,right_foot=2"
#: Waypoints of the swing [-] (odd: the middle one is the three-point pose) and its duration [s].
SWING_WAYPOINTS = 7
SWING_DURATION = 1.5


def _plan_stance(stance: Stance) -> PlanStance:
    holds = {}
    for limb, hold in stance.items():
        holds[limb] = PlanHold(hold.index, hold.along) if isinstance(hold, OnRung) else PlanHold()
    return PlanStance(holds)


def _interpolate(q0: np.ndarray, q1: np.ndarray, s: float) -> np.ndarray:
    q = (1.0 - s) * q0 + s * q1
    if q0[3:7] @ q1[3:7] < 0:
        q[3:7] = (1.0 - s) * q0[3:7] - s * q1[3:7]
    q[3:7] /= np.linalg.norm(q[3:7])
    return q


def _waypoint(scene: Scene, q: np.ndarray, t: float, support: Stance) -> Waypoint:
    contacts = scene.contacts(q, support)
    com = scene.center_of_mass(q)
    verdict = evaluate(contacts, com, scene.robot.mass,
                       effector_limits=scene.effector_limits(support),
                       gravity=[0.0, 0.0, -GRAVITY])
    nearest = scene.collisions(q, stance=support, margin=0.2)
    clearance = min((c.distance for c in nearest), default=0.2)
    return Waypoint(t=t, q=q, com=com, strength_ratio=verdict.strength_ratio,
                    clearance=clearance, contacts=tuple(contacts))


def fixture_plan(scene: Scene, solver: StanceSolver | None = None) -> Plan:
    """The test-fixture plan on ``scene`` (the default caged ladder)."""
    solver = solver or StanceSolver(scene)
    start = scene.parse_stance(START)
    goal = scene.parse_stance(GOAL)
    first = solver.candidates(start, 1)[0]
    last = solver.candidates(goal, 1, seed_q=first.q)[0]
    if not (first.success and last.success):
        raise AssertionError(f"fixture IK failed: {first.reason} / {last.reason}")
    support = start.with_hold("left_foot", None)
    free = solver.candidates(support, 1, seed_q=first.q)[0]  # the free leg folded clear
    hold = [_waypoint(scene, first.q.copy(), t, start) for t in (0.0, 0.5)]
    swing = []
    for k in range(SWING_WAYPOINTS):
        s = k / (SWING_WAYPOINTS - 1)  # first -> free (s = 0.5) -> last
        q = (_interpolate(first.q, free.q, 2.0 * s) if s <= 0.5
             else _interpolate(free.q, last.q, 2.0 * s - 1.0))
        swing.append(_waypoint(scene, q, 0.5 + SWING_DURATION * s, support))
    limits = scene.effector_limits
    segments = (
        Segment("shift", None, 0, _plan_stance(start), PlanStance({}), limits(start),
                tuple(hold)),
        Segment("swing", "left_foot", 0, _plan_stance(support),
                PlanStance({"left_foot": PlanHold(3)}), limits(support), tuple(swing)),
    )
    return Plan(
        scene=scene.name, overrides=(), parameters={}, mass=scene.robot.mass,
        joint_names=tuple(first.joint_names),
        stances=(_plan_stance(start), _plan_stance(goal)),
        segments=segments,
    )
