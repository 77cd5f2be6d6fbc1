"""The contact-sequence search, with the motion planning replaced by a stub: the gait's
moves, the goal reached in the fewest moves, lazy evaluation with a cache, and a failure
that names the move that blocked the climb."""

from __future__ import annotations

import numpy as np
import pytest

from planner import ClimbOptions, ClimbPlanner, MoveFailure, MoveResult, gait_moves
from planner.errors import PlannerInputError
from scenes import OnGround, OnRung, Stance

START = Stance(left_hand=OnRung(4), right_hand=OnRung(4), left_foot=OnGround(),
               right_foot=OnGround())


class StubMoves:
    """Stands in for MovePlanner: every move succeeds unless listed in ``blocked``."""

    def __init__(self, blocked=()):
        self.blocked = set(blocked)
        self.calls = []
        self.solver = None

    def plan(self, q, stance, limb, hold):
        target = stance.with_hold(limb, hold)
        self.calls.append((stance, limb, hold))
        if (limb, hold) in self.blocked:
            failure = MoveFailure(limb, str(stance), str(target), "swing", "timeout",
                                  "no path within 10 s")
            return MoveResult(limb, stance, target, (), None, failure, 0.1)
        return MoveResult(limb, stance, target, (), q, None, 0.1)


def _planner(scene, blocked=(), **options):
    planner = ClimbPlanner(scene, ClimbOptions(**options))
    planner.moves = StubMoves(blocked)
    planner._default_starts = lambda: iter([(START, np.zeros(scene.model.nq))])
    return planner


def test_gait_from_the_ground(caged_scene):
    moves = list(gait_moves(caged_scene, START, ClimbOptions(), +1))
    # hands cannot go higher while the feet are on the ground (reach), feet go to rung 1;
    # rung 2 would leave them more than a rung apart from the other foot
    assert moves == [("left_foot", OnRung(1)), ("right_foot", OnRung(1))]


def test_climb_to_rung_four_in_the_fewest_moves(caged_scene):
    planner = _planner(caged_scene)
    climb = planner.plan(4)
    assert climb.success
    final = climb.stances[-1]
    assert final.left_foot == OnRung(4) and final.right_foot == OnRung(4)
    # 8 foot rungs and (7 - 4) * 2 = 6 hand rungs, at most two rungs per move
    assert len(climb.moves) <= 14
    assert climb.evaluations == len(planner.moves.calls)
    # every consecutive stance differs by one limb
    for before, after in zip(climb.stances, climb.stances[1:], strict=False):
        changed = [limb for limb in ("left_hand", "right_hand", "left_foot", "right_foot")
                   if before.hold_of(limb) != after.hold_of(limb)]
        assert len(changed) == 1


def test_edges_are_evaluated_once(caged_scene):
    planner = _planner(caged_scene)
    planner.plan(3)
    keys = [(str(stance), limb, hold) for stance, limb, hold in planner.moves.calls]
    assert len(keys) == len(set(keys))


def test_a_blocked_move_is_named(caged_scene):
    blocked = {("left_foot", OnRung(1)), ("right_foot", OnRung(1))}
    planner = _planner(caged_scene, blocked)
    climb = planner.plan(4)
    assert not climb.success
    assert isinstance(climb.failure, MoveFailure)
    assert climb.failure.step == "swing" and climb.failure.kind == "timeout"
    assert climb.moves == ()
    assert "foot" in climb.failure_text()


def test_the_failure_named_is_the_one_nearest_the_goal(caged_scene):
    """Moves fail at several heights (the right foot cannot step onto rung 1, no foot onto
    rung 3): the failure reported is one tried from a stance with the feet highest, however
    many failures lower down the search meets afterwards."""
    blocked = {("right_foot", OnRung(1)), ("left_foot", OnRung(3)), ("right_foot", OnRung(3))}
    planner = _planner(caged_scene, blocked)
    climb = planner.plan(4)
    assert not climb.success

    def feet_level(stance) -> int:
        return sum(h.index if isinstance(h, OnRung) else 0
                   for h in (stance.left_foot, stance.right_foot))

    failed = [feet_level(stance) for stance, limb, hold in planner.moves.calls
              if (limb, hold) in blocked]
    assert len(set(failed)) >= 2  # failures at more than one height
    source = caged_scene.parse_stance(climb.failure.source)
    assert feet_level(source) == max(failed)
    last = [feet_level(stance) for stance, limb, hold in planner.moves.calls
            if (limb, hold) in blocked][-1]
    assert last < max(failed)  # the last failure came from lower down


def test_counts_cover_every_start_tried(caged_scene):
    """The first default start gets nowhere, the second reaches the goal: the result counts
    the moves and the time of both searches."""
    from planner import ClimbResult

    other = Stance(left_hand=OnRung(3), right_hand=OnRung(3), left_foot=OnGround(),
                   right_foot=OnGround())
    planner = _planner(caged_scene, start_attempts=2)
    q = np.zeros(caged_scene.model.nq)
    planner._default_starts = lambda: iter([(START, q), (other, q)])
    outcomes = iter([ClimbResult(False, START, q, (), "stuck", 3, 1.5),
                     ClimbResult(True, other, q, (), None, 5, 2.0)])
    planner._search = lambda goal, stance, start_q: next(outcomes)
    climb = planner.plan(2)
    assert climb.success and climb.start == other
    assert climb.evaluations == 8
    assert climb.planning_time == pytest.approx(3.5)


def test_budget(caged_scene):
    planner = _planner(caged_scene, max_evaluations=3)
    climb = planner.plan(4)
    assert not climb.success
    assert len(climb.moves) == 3
    assert "budget" in climb.failure_text() or "planned 3 moves" in climb.failure_text()


def test_bad_goals(caged_scene):
    planner = _planner(caged_scene)
    with pytest.raises(PlannerInputError, match=r"1\.\.12"):
        planner.plan(13)
    with pytest.raises(PlannerInputError, match="all four limbs"):
        planner.plan(Stance(left_hand=OnRung(5)))


def test_down_climb(caged_scene):
    high = Stance(left_hand=OnRung(8), right_hand=OnRung(8), left_foot=OnRung(4),
                  right_foot=OnRung(4))
    planner = _planner(caged_scene)
    planner._default_starts = lambda: iter([(high, np.zeros(caged_scene.model.nq))])
    climb = planner.plan(1)
    assert climb.success
    final = climb.stances[-1]
    assert final.left_foot == OnRung(1) and final.right_foot == OnRung(1)
    levels = [s.left_foot.index + s.right_foot.index for s in climb.stances]
    assert levels[-1] < levels[0]
