"""planner.segment_friction_needs: a segment's friction need is the largest need of its
waypoints, each computed alone by stability.least_friction_scale (which its own tests check
against a closed form and an independent LP), with the limits transform applied."""

from __future__ import annotations

import numpy as np
import pytest

from planner import Plan, PlanHold, PlanStance, Segment, Waypoint, segment_friction_needs
from scenes import GRAVITY
from stability import Contact, evaluate, least_friction_scale
from stability.examples import ladder_stance

MASS = 48.0
#: A configuration for the plan file's checks (base at the origin, one joint); the need
#: depends only on the contacts and the CoM.
Q = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0])
LIMITS = {"left_hand": 150.0, "right_hand": 150.0}
FOUR = PlanStance({"left_hand": PlanHold(rung=6), "right_hand": PlanHold(rung=6),
                   "left_foot": PlanHold(rung=2), "right_foot": PlanHold(rung=2)})


def _segment(contacts, coms, start: float = 0.0) -> Segment:
    waypoints = []
    for k, com in enumerate(coms):
        ratio = evaluate(contacts, com, MASS, effector_limits=LIMITS,
                         gravity=(0.0, 0.0, -GRAVITY)).strength_ratio
        waypoints.append(Waypoint(t=start + 0.1 * k, q=Q, com=np.asarray(com),
                                  strength_ratio=ratio, clearance=0.05,
                                  contacts=tuple(contacts)))
    return Segment(kind="shift", moving_limb=None, stance=0, support=FOUR,
                   whitelist=PlanStance({}), effector_limits=LIMITS, waypoints=tuple(waypoints))


def _plan(segments) -> Plan:
    return Plan(scene="ladder_caged", overrides=(), parameters={}, mass=MASS,
                joint_names=("waist_yaw",), stances=(FOUR,), segments=tuple(segments))


def test_a_segments_need_is_its_worst_waypoints():
    rng = np.random.default_rng(3)
    one = ladder_stance(1, mass=MASS, hand_limit=200.0)
    two = ladder_stance(2, mass=MASS, hand_limit=200.0)
    coms = np.column_stack([rng.uniform(-0.3, 0.0, 10), rng.uniform(-0.1, 0.1, 10),
                            rng.uniform(0.6, 0.9, 10)])
    plan = _plan([_segment(one, coms[:5]), _segment(two, coms[5:], start=1.0)])
    needs = segment_friction_needs(plan)
    for need, segment in zip(needs, plan.segments, strict=True):
        each = [least_friction_scale(list(w.contacts), w.com, MASS, effector_limits=LIMITS)
                for w in segment.waypoints]
        assert need == pytest.approx(max(each), abs=1e-3)
    assert any(0.0 < need < 1.0 for need in needs)  # the draw needs friction, and has it


def test_the_transform_is_applied():
    """Halving every friction coefficient in the transform doubles the need."""
    rng = np.random.default_rng(4)
    contacts = ladder_stance(1, mass=MASS, hand_limit=200.0)
    coms = np.column_stack([rng.uniform(-0.2, 0.0, 4), rng.uniform(-0.05, 0.05, 4),
                            rng.uniform(0.6, 0.8, 4)])
    plan = _plan([_segment(contacts, coms)])
    (full,) = segment_friction_needs(plan)
    assert 0.0 < full < 0.5

    def halve(cs, limits):
        return [Contact(c.position, c.normal, c.mu / 2, c.max_force, c.effector)
                for c in cs], limits

    (halved,) = segment_friction_needs(plan, halve)
    assert halved == pytest.approx(2 * full, abs=2e-3)
