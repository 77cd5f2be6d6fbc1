"""The climb: a contact sequence over stances, found by weighted A* with lazy edge evaluation.

Nodes are stances; an edge moves one limb to another hold (:mod:`planner.moves`). The gait
(:func:`gait_moves`) proposes the usual single-limb moves: hands first, then feet, one rung
per move, or two when the limb trails the other one by a rung; a move is proposed only when
the hands stay a plausible reach above the feet. The heuristic counts the rungs the feet
still have to climb (or descend), two per move at most, so it never overestimates.

Edges are evaluated lazily: a successor enters the open list at its optimistic cost, and the
move that reaches it is planned only when it is popped (from its parent's actual
configuration). Results are cached by (stance, move). The first stance popped that meets the
goal ends the search; when the budget runs out, the plan that got closest is returned with
the failure that stopped it.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace

import numpy as np

from planner.errors import PlannerError, PlannerInputError
from planner.moves import MoveFailure, MoveOptions, MovePlanner, MoveResult
from scenes import OnGround, OnRung, Scene, Stance

logger = logging.getLogger(__name__)

HANDS = ("left_hand", "right_hand")
FEET = ("left_foot", "right_foot")


@dataclass(frozen=True)
class ClimbOptions:
    """Tuning of the contact-sequence search.

    Attributes:
        weight: Heuristic weight of the A* [-] (1 is plain A*; larger is greedier).
        reach_min: Least height of a hand's rung above a foot's hold [m].
        reach_max: Greatest height of a hand's rung above a foot's hold [m].
        max_evaluations: Moves planned by one search before it gives up.
        start_attempts: Default starts tried (hands on the rung nearest the start height,
            then the next) when the search from one gets stuck.
        start_hand_heights: Preferred heights of the start's hand rung [m], nearest first.
        move: Options of each move.
    """

    weight: float = 2.0
    reach_min: float = 0.7
    reach_max: float = 1.4
    max_evaluations: int = 80
    start_attempts: int = 2
    start_hand_height: float = 1.2
    move: MoveOptions = field(default_factory=MoveOptions)

    def __post_init__(self) -> None:
        if not (isinstance(self.weight, (int, float)) and self.weight >= 1.0):
            raise PlannerInputError("weight", self.weight, "a number >= 1")
        if not (0.0 < self.reach_min < self.reach_max):
            raise PlannerInputError("reach_min", (self.reach_min, self.reach_max),
                                    "0 < reach_min < reach_max [m]")
        if isinstance(self.max_evaluations, bool) or not isinstance(self.max_evaluations, int) \
                or self.max_evaluations < 1:
            raise PlannerInputError("max_evaluations", self.max_evaluations, "an integer >= 1")
        if isinstance(self.start_attempts, bool) or not isinstance(self.start_attempts, int) \
                or self.start_attempts < 1:
            raise PlannerInputError("start_attempts", self.start_attempts, "an integer >= 1")
        if not isinstance(self.move, MoveOptions):
            raise PlannerInputError("move", self.move, "a MoveOptions")


@dataclass(frozen=True, eq=False)
class ClimbResult:
    """A planned climb, or as much of it as could be planned.

    Attributes:
        success: True when the goal was reached.
        start: The start stance.
        start_q: Its configuration, shape (nq,).
        moves: The planned moves from the start, in order.
        failure: Why the climb stopped (None on success).
        evaluations: Moves planned by the search (including failed ones), over every
            default start it tried.
        planning_time: Wall time of the search [s], over every default start it tried.
    """

    success: bool
    start: Stance
    start_q: np.ndarray
    moves: tuple[MoveResult, ...]
    failure: MoveFailure | str | None
    evaluations: int
    planning_time: float

    @property
    def stances(self) -> list[Stance]:
        return [self.start] + [move.target for move in self.moves]

    def failure_text(self) -> str | None:
        if self.failure is None:
            return None
        return self.failure if isinstance(self.failure, str) else self.failure.describe()


def _height(scene: Scene, hold) -> float:
    if isinstance(hold, OnGround):
        return 0.0 if scene.ground is None else float(scene.ground.height)
    return float(scene.rung(hold.index).centre[2])


def _level(hold) -> int:
    """Rung index of a hold (0 for the ground)."""
    return 0 if isinstance(hold, OnGround) else hold.index


def gait_moves(scene: Scene, stance: Stance, options: ClimbOptions,
               direction: int) -> Iterator[tuple[str, object]]:
    """The gait's moves from ``stance``: (limb, new hold), hands first.

    Args:
        scene: The scene (rung heights).
        stance: The current four-point stance.
        options: Reach bounds.
        direction: +1 to climb, -1 to descend.
    """
    count = len(scene.rungs)
    order = HANDS + FEET if direction > 0 else FEET + HANDS
    for limb in order:
        hold = stance.hold_of(limb)
        if hold is None:
            continue
        partner = stance.hold_of(_partner(limb))
        for step in (1, 2):
            level = _level(hold) + direction * step
            if limb in HANDS:
                if not 1 <= level <= count:
                    continue
                new = OnRung(level)
            elif level <= 0:
                if scene.ground is None or level < 0 or isinstance(hold, OnGround):
                    continue
                new = OnGround()
            elif level > count:
                continue
            else:
                new = OnRung(level)
            if partner is not None and abs(_level(new) - _level(partner)) > 1:
                continue
            candidate = stance.with_hold(limb, new)
            if _reachable(scene, candidate, options):
                yield limb, new


def _partner(limb: str) -> str:
    side, kind = limb.split("_")
    return ("right_" if side == "left" else "left_") + kind


def _reachable(scene: Scene, stance: Stance, options: ClimbOptions) -> bool:
    hands = [_height(scene, stance.hold_of(h)) for h in HANDS if stance.hold_of(h) is not None]
    feet = [_height(scene, stance.hold_of(f)) for f in FEET if stance.hold_of(f) is not None]
    for hand in hands:
        for foot in feet:
            if not options.reach_min <= hand - foot <= options.reach_max:
                return False
    return True


Goal = Callable[[Stance], bool]


def feet_on_rung(rung: int) -> Goal:
    """Goal: both feet on rung ``rung``."""
    def reached(stance: Stance) -> bool:
        return all(isinstance(stance.hold_of(f), OnRung) and stance.hold_of(f).index == rung
                   for f in FEET)

    return reached


class ClimbPlanner:
    """Plans climbs in one scene.

    Args:
        scene: The scene.
        options: Search and move tuning.
        progress: Called with (event, data) as the search goes: ``("start", stance)``,
            ``("begin", (limb, stance, next stance))`` before a move is planned and
            ``("move", MoveResult)`` after it (success or not).
    """

    def __init__(self, scene: Scene, options: ClimbOptions | None = None,
                 progress: Callable[[str, object], None] | None = None) -> None:
        self.scene = scene
        self.options = options or ClimbOptions()
        if not isinstance(self.options, ClimbOptions):
            raise PlannerInputError("options", self.options, "a ClimbOptions")
        self.moves = MovePlanner(scene, self.options.move)
        self.progress = progress or (lambda event, data: None)
        self._cache: dict[tuple[Stance, str, object], MoveResult] = {}
        self._start_reasons: list[str] = []

    # -- start -------------------------------------------------------------------------------

    def start(self, stance: Stance | None = None) -> tuple[Stance, np.ndarray]:
        """The start stance and configuration: ``stance`` solved by the IK, or feet on the
        ground with the hands on the rung nearest :attr:`ClimbOptions.start_hand_height`
        that the IK reaches.

        Raises:
            PlannerError: no start configuration could be found (the message says why).
        """
        scene = self.scene
        solver = self.moves.solver
        if stance is not None:
            scene.check_stance(stance)
            if len(stance.items()) != 4:
                raise PlannerInputError("from", str(stance), "a stance where all four limbs "
                                        "hold (LIMB=HOLD for each of the four limbs)")
            solution = solver.solve(stance)
            if not solution.success:
                raise PlannerError(f"the start stance {stance} has no IK solution: "
                                   f"{solution.reason}")
            return stance, solution.q
        for candidate in self._default_starts():
            return candidate
        raise PlannerError("no start with the feet on the ground: " + "; ".join(
            self._start_reasons))

    def _default_starts(self) -> Iterator[tuple[Stance, np.ndarray]]:
        """Feet on the ground, both hands on one rung, the rungs nearest
        :attr:`ClimbOptions.start_hand_height` first (four tried), as the IK solves them."""
        scene = self.scene
        if scene.ground is None or not scene.rungs:
            raise PlannerInputError("from", None, "a --from stance (this scene has no ground "
                                    "or no ladder for the default start)")
        rungs = sorted(range(1, len(scene.rungs) + 1),
                       key=lambda i: abs(scene.rung(i).centre[2] - self.options.start_hand_height))
        self._start_reasons = []
        for index in rungs[:4]:
            candidate = Stance(left_hand=OnRung(index), right_hand=OnRung(index),
                               left_foot=OnGround(), right_foot=OnGround())
            solution = self.moves.solver.solve(candidate)
            if solution.success:
                yield candidate, solution.q
            else:
                self._start_reasons.append(f"hands on rung {index}: {solution.reason}")

    # -- search ------------------------------------------------------------------------------

    def _least_hand_rung(self, feet_rung: int) -> int | None:
        """The lowest rung a hand can hold with both feet on ``feet_rung`` (None: none)."""
        foot = _height(self.scene, OnRung(feet_rung))
        for index in range(feet_rung, len(self.scene.rungs) + 1):
            if _height(self.scene, OnRung(index)) - foot >= self.options.reach_min:
                return index
        return None

    def _goal(self, goal, start: Stance):
        """(predicate, heuristic, direction) of a goal given as a rung, stance or predicate."""
        count = len(self.scene.rungs)
        if isinstance(goal, bool):
            raise PlannerInputError("goal", goal, "a rung index, a stance or a predicate")
        if isinstance(goal, int):
            if not 1 <= goal <= count:
                raise PlannerInputError("to_rung", goal, f"a rung 1..{count} of this ladder")
            reached = feet_on_rung(goal)
            targets = {f: goal for f in FEET}
        elif isinstance(goal, Stance):
            self.scene.check_stance(goal)
            if len(goal.items()) != 4:
                raise PlannerInputError("to", str(goal), "a stance where all four limbs hold")

            def reached(stance: Stance, goal=goal) -> bool:
                return stance == goal

            targets = {limb: _level(hold) for limb, hold in goal.items()}
        elif callable(goal):
            return goal, (lambda stance: 0.0), 1
        else:
            raise PlannerInputError("goal", goal, "a rung index, a stance or a predicate")
        start_level = sum(_level(start.hold_of(f)) for f in FEET)
        goal_level = sum(targets.get(f, 0) for f in FEET)
        direction = 1 if goal_level >= start_level else -1
        if isinstance(goal, int):
            # any goal stance has its hands at least reach_min above the feet: the hands'
            # rungs still to climb count too (the heuristic stays a lower bound)
            least = self._least_hand_rung(goal) if direction > 0 else None
            if least is not None:
                targets.update({hand: least for hand in HANDS})

        def h(stance: Stance) -> float:
            remaining = 0
            for limb, level in targets.items():
                current = _level(stance.hold_of(limb))
                if limb in HANDS and isinstance(goal, int):
                    remaining += max(0, level - current)  # a lower bound only
                else:
                    remaining += abs(level - current)
            return math.ceil(remaining / 2)

        return reached, h, direction

    def plan(self, goal: Goal | Stance | int, *, start: Stance | None = None) -> ClimbResult:
        """Plan from the start to the goal.

        Args:
            goal: A rung index (both feet on it), a four-point stance, or a predicate on
                stances (then the search has no heuristic).
            start: Start stance (None: the default start).
        """
        if start is not None:
            start_stance, start_q = self.start(start)
            return self._search(goal, start_stance, start_q)
        # the default start: hands on the rung nearest the start height first; when the
        # search gets stuck from it, the next rung the IK reaches
        result = None
        evaluations, planning_time = 0, 0.0  # over every start tried
        for attempt, (start_stance, start_q) in enumerate(self._default_starts()):
            if attempt >= self.options.start_attempts:
                break
            found = self._search(goal, start_stance, start_q)
            evaluations += found.evaluations
            planning_time += found.planning_time
            if found.success:
                result = found
                break
            if result is None or len(found.moves) > len(result.moves):
                result = found
        if result is None:
            raise PlannerError("no start with the feet on the ground: " + "; ".join(
                self._start_reasons))
        return replace(result, evaluations=evaluations, planning_time=planning_time)

    def _search(self, goal, start_stance: Stance, start_q: np.ndarray) -> ClimbResult:
        """Weighted A* with lazy edges from one start."""
        began = time.perf_counter()
        self.progress("start", start_stance)
        options = self.options
        counter = itertools.count()

        goal, h, direction = self._goal(goal, start_stance)

        # node: (stance, q, moves so far)
        open_list: list = []
        best = (h(start_stance), 0, start_stance, start_q, ())
        if goal(start_stance):
            return ClimbResult(True, start_stance, start_q, (), None, 0,
                               time.perf_counter() - began)
        # ties go to the deeper node (-g), then to the gait's order (the counter)
        heapq.heappush(open_list, (options.weight * h(start_stance), 0, next(counter), 0,
                                   start_stance, None, None))
        parents: dict[Stance, tuple[np.ndarray, tuple[MoveResult, ...]]] = {}
        closed: set[Stance] = set()
        evaluations = 0
        budget: MoveFailure | None = None
        # the failed move tried from the stance nearest the goal (least h, then deepest):
        # what blocked the climb where it got furthest, not whichever failure came last
        closest: tuple[float, int, MoveFailure] | None = None
        while open_list:
            _, _, _, g, stance, parent, move = heapq.heappop(open_list)
            if stance in closed:
                continue
            if parent is None:
                q, history = start_q, ()
            else:
                parent_q, parent_history = parents[parent]
                limb, hold = move
                key = (parent, limb, hold)
                result = self._cache.get(key)
                if result is None:
                    if evaluations >= options.max_evaluations:
                        budget = MoveFailure(
                            limb, str(parent), str(stance), "goal", "budget",
                            f"the search planned {evaluations} moves without reaching the goal")
                        break
                    evaluations += 1
                    self.progress("begin", (limb, parent, stance))
                    result = self.moves.plan(parent_q, parent, limb, hold)
                    self._cache[key] = result
                    self.progress("move", result)
                if not result.success:
                    nearness = (h(parent), -len(parent_history))
                    if closest is None or nearness < closest[:2]:
                        closest = (*nearness, result.failure)
                    continue
                q, history = result.end_q, parent_history + (result,)
            closed.add(stance)
            parents[stance] = (q, history)
            if goal(stance):
                return ClimbResult(True, start_stance, start_q, history, None, evaluations,
                                   time.perf_counter() - began)
            if (h(stance), -len(history)) < (best[0], -len(best[4])):
                best = (h(stance), 0, stance, q, history)
            for limb, hold in gait_moves(self.scene, stance, options, direction):
                child = stance.with_hold(limb, hold)
                if child in closed:
                    continue
                f = g + 1 + options.weight * h(child)
                heapq.heappush(open_list, (f, -(g + 1), next(counter), g + 1, child, stance,
                                           (limb, hold)))
        failure = (closest[2] if closest is not None else None) or budget or (
            f"no move of the gait leads on from {best[2]} (hands "
            f"{options.reach_min:g}-{options.reach_max:g} m above the feet, feet and hands "
            "at most a rung apart)")
        return ClimbResult(False, start_stance, start_q, best[4], failure, evaluations,
                           time.perf_counter() - began)
