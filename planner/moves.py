"""One move: a limb from its hold to another, the other three holding.

A move is planned in five steps, each a segment of checked waypoints:

1. goal: the IK of the next stance, warm-started from the current configuration (the holds
   that stay keep their exact pad poses), with the CoM aimed inside the feasible CoM region of
   the three-point support that stays, so the swing ends stable;
2. shift: when the current CoM is outside that region, a constrained motion with all four
   holds fixed to the IK of the current stance balanced over that region (skipped when the
   CoM is already inside);
3. lift: the hand's fingers open, then the pad moves about 5 cm straight off its hold along
   the hold's contact normal (only that hold whitelisted for that limb);
4. swing: OMPL constrained planning with the three holds fixed and a strict checker (no hold
   whitelisted for the swinging limb), from the end of the lift to the start of the place;
5. place: the lift of the goal configuration reversed: the pad comes down onto its new hold
   along its normal, then a hand's fingers close (only the new hold whitelisted).

Every waypoint is checked at margin 0 by a :class:`ValidityChecker` of its segment's support.
A failure names the move, the step and why (:class:`MoveFailure`); the planner retries the
swing and then the next IK candidate before giving up.
"""

from __future__ import annotations

import itertools
import logging
import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from planner.constraint import HoldKinematics
from planner.errors import PlannerInputError
from planner.layout import StateLayout
from planner.motion import MAX_BASE_STEP, MAX_JOINT_STEP, MotionOptions, MotionPlanner
from planner.torque import TorqueModel, TorqueNeed, torque_need
from planner.validity import Reason, StabilityReason, ValidityChecker
from scenes import Scene, Stance

logger = logging.getLogger(__name__)

#: An IK answer whose pads are this close to their targets is finished by the snap [m] ...
SNAP_POSITION = 0.02
#: ... and within this angle [rad].
SNAP_ORIENTATION = 0.05
#: Steps of a move, in order.
STEPS = ("goal", "shift", "lift", "swing", "place")


#: Turns of the shift's extra CoM rays from the straight line to the region's centre [deg].
RAY_TURNS = (15.0, -15.0, 30.0, -30.0, 45.0, -45.0, 60.0, -60.0, 75.0, -75.0, 90.0, -90.0)
#: Balanced postures a shift tries to reach before it gives up (each a constrained motion).
SHIFT_MOTIONS = 2
#: Waypoints of a move's lift, swing and place between those whose torque need is checked
#: (each segment's last is checked too; each check is an LP of about 4 ms). Measured over two
#: climbs' lifts, swings and places, every waypoint computed: a need changes by at most 0.015
#: from one waypoint to the next, and no waypoint between checked ones needs more than 0.015
#: above the largest checked need of its segment.
TORQUE_STRIDE = 10
#: The stance IK's sole pitch on a rung of the planner's stances [rad] (``ik.IKOptions``'s
#: ``foot_pitch``: heel down, the sole meeting the rung this far around its top toward the
#: robot). A climber hangs behind the ladder, so its feet must push it back: on a flat sole
#: only friction can, on a pitched one the rung's normal carries part of it. Measured on the
#: default climb (README, Climb planning): see there for the needs at other pitches.
FOOT_PITCH = 0.2
#: How far a ray is followed [m], and in what steps.
RAY_REACH = 0.3
RAY_STEP = 0.005


@dataclass(frozen=True)
class MoveOptions:
    """Tuning of a move.

    Attributes:
        lift_height: How far a pad moves straight off (and onto) its hold [m].
        lift_extra: How much further it may go, 1 cm at a time, until the limb is clear of
            its hold by the swing's planning margin [m].
        hand_retreat: How far a hand then draws back toward the climber, horizontally, before
            its swing (and comes forward after it) [m]: a hand above a rung reaches past
            it, and the forearm would sweep through the next rung.
        retreat_keeps_com: Whether the retreat also holds the CoM's horizontal position
            (the body then leans in, and the shins can meet the rungs).
        via_retreat: A swing passes through a via point this far behind the middle of its
            start and goal pad poses [m] (0: no via point); without a valid via point it is
            planned in one piece.
        ik_candidates: IK candidates tried for the goal, in the IK's order.
        swing_attempts: Swing plans tried per IK candidate (OMPL draws new samples each time).
        balance_inside: A shift is made when the CoM is less than this far inside the
            three-point region [m].
        shift_inside: A shift brings the CoM this far inside the region [m].
        friction_reserve: Shares of each mu (one, or several in increasing order) below the
            motions' ``friction_scale``: each move is first planned with every state stable
            at the first share, then at the next, and only when all fail at the motions' own
            share: where the geometry allows it, a plan then keeps friction in reserve for
            what the plan does not model (a controller's force errors, the swing's
            dynamics). None: no such attempts.
        torque_share: The largest share of any body joint's torque limit with which the
            move's three-point postures must hold statically (:func:`planner.torque.torque_need`
            on the support's contacts at the checked friction share), > 0 [-]: the shift's
            end, the goal, and every :data:`TORQUE_STRIDE`-th waypoint of the lift, swing and
            place. None: joint torques are not checked.
        foot_pitch: The stance IK's ``foot_pitch`` for a solver built here (heel down, the
            sole turned about the rung's axis: ``ik.IKOptions``) [rad]; see :data:`FOOT_PITCH`.
        motion: Options of the constrained motions.
    """

    lift_height: float = 0.05
    lift_extra: float = 0.05
    hand_retreat: float = 0.12
    retreat_keeps_com: bool = False
    via_retreat: float = 0.15
    ik_candidates: int = 3
    swing_attempts: int = 1
    balance_inside: float = 0.03
    shift_inside: float = 0.04
    friction_reserve: float | tuple[float, ...] | None = None
    torque_share: float | None = 1.0
    foot_pitch: float = FOOT_PITCH
    motion: MotionOptions = field(default_factory=MotionOptions)

    def __post_init__(self) -> None:
        if not (isinstance(self.lift_height, (int, float)) and 0.0 < self.lift_height <= 0.2):
            raise PlannerInputError("lift_height", self.lift_height, "a height in (0, 0.2] [m]")
        for name in ("ik_candidates", "swing_attempts"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise PlannerInputError(name, value, "an integer >= 1")
        if not isinstance(self.motion, MotionOptions):
            raise PlannerInputError("motion", self.motion, "a MotionOptions")
        from ik import IKInputError, IKOptions

        try:  # the IK's own check of the value it will be given
            IKOptions(foot_pitch=self.foot_pitch)
        except IKInputError as error:
            raise PlannerInputError("foot_pitch", self.foot_pitch, error.expected) from None
        share = self.torque_share
        if share is not None and (isinstance(share, bool) or not isinstance(share, (int, float))
                                  or not (math.isfinite(share) and share > 0.0)):
            raise PlannerInputError("torque_share", share,
                                    "None, or a share of the joints' torque limits > 0 [-]")
        reserve = self.friction_reserve
        shares = (reserve,) if isinstance(reserve, (int, float)) else reserve
        if reserve is not None and (
            not isinstance(shares, tuple) or not shares
            or any(isinstance(v, bool) or not isinstance(v, (int, float))
                   or not 0.0 < v <= 1.0 for v in shares)
            or any(b <= a for a, b in itertools.pairwise(shares))
        ):
            raise PlannerInputError("friction_reserve", reserve,
                                    "None, or shares of mu in (0, 1] [-], increasing")

    @property
    def reserve_shares(self) -> tuple[float, ...]:
        """:attr:`friction_reserve` as a tuple (empty for None)."""
        reserve = self.friction_reserve
        if reserve is None:
            return ()
        return (float(reserve),) if isinstance(reserve, (int, float)) else tuple(
            float(v) for v in reserve)


@dataclass(frozen=True)
class TorqueCheckStats:
    """Counts of a move planner's torque checks.

    Attributes:
        checks: Postures whose torque need was computed.
        exceeded: Of those, the ones above :attr:`MoveOptions.torque_share` (each ended an
            IK candidate or skipped a shift posture).
        seconds: Wall time they took [s].
    """

    checks: int = 0
    exceeded: int = 0
    seconds: float = 0.0

    def __add__(self, other: TorqueCheckStats) -> TorqueCheckStats:
        return TorqueCheckStats(self.checks + other.checks, self.exceeded + other.exceeded,
                                self.seconds + other.seconds)


@dataclass(frozen=True)
class MoveFailure:
    """Why a move could not be made.

    Attributes:
        limb: The limb that was to move.
        source: The stance it was to leave (stance text).
        target: The stance it was to reach (stance text).
        step: The step that failed (one of :data:`STEPS`).
        kind: ``ik`` (no goal configuration), ``unstable`` (no stable three-point support),
            ``timeout`` (no swing within the time limit), ``collision``, ``off_holds``,
            ``joint_limits`` or ``invalid`` (a waypoint failed its check), ``projection``,
            ``torque`` (a posture needs more of a joint's torque than
            :attr:`MoveOptions.torque_share`).
        reason: A sentence for a person.
        com_distance: For ``unstable``: the CoM's distance outside the three-point region [m].
        detail: The typed validity reason, when one decided it.
    """

    limb: str
    source: str
    target: str
    step: str
    kind: str
    reason: str
    com_distance: float | None = None
    detail: Reason | None = None

    def describe(self) -> str:
        return (f"move {self.limb} {self.source} -> {self.target}: {self.step} failed "
                f"({self.kind}): {self.reason}")


@dataclass(frozen=True, eq=False)
class PlannedSegment:
    """A segment of a move before timing.

    Attributes:
        kind: ``shift``, ``lift``, ``swing`` or ``place``.
        moving_limb: The moving limb (None for a shift).
        support: The holds kept exact.
        whitelist: Holds the moving limb may touch (None: none).
        path: The checked configurations, shape (nq,) each.
        checker: The margin-0 checker that passed every waypoint.
    """

    kind: str
    moving_limb: str | None
    support: Stance
    whitelist: Stance | None
    path: tuple[np.ndarray, ...]
    checker: ValidityChecker


@dataclass(frozen=True, eq=False)
class MoveResult:
    """A planned (or failed) move.

    Attributes:
        limb: The moving limb.
        source: Stance left.
        target: Stance reached.
        segments: Checked segments, in order (empty on failure).
        end_q: Configuration at the end (None on failure), shape (nq,).
        failure: Why it failed (None on success).
        planning_time: Wall time [s].
        attempts: Swing plans tried.
    """

    limb: str
    source: Stance
    target: Stance
    segments: tuple[PlannedSegment, ...]
    end_q: np.ndarray | None
    failure: MoveFailure | None
    planning_time: float
    attempts: int = 0

    @property
    def success(self) -> bool:
        return self.failure is None


class _Failed(Exception):
    """Internal: a step failed; carries the MoveFailure."""

    def __init__(self, failure: MoveFailure) -> None:
        super().__init__(failure.describe())
        self.failure = failure


def _kind_of(reason: Reason | None) -> str:
    from planner.validity import CollisionReason, HoldReason, JointLimitReason

    if isinstance(reason, CollisionReason):
        return "collision"
    if isinstance(reason, StabilityReason):
        return "unstable"
    if isinstance(reason, HoldReason):
        return "off_holds"
    if isinstance(reason, JointLimitReason):
        return "joint_limits"
    return "invalid"


class MovePlanner:
    """Plans single-limb moves in one scene.

    Args:
        scene: The scene.
        options: Tuning.
        solver: The stance IK (an ``ik.StanceSolver``); built for the scene if None.
    """

    def __init__(self, scene: Scene, options: MoveOptions | None = None, solver=None) -> None:
        from ik import IKOptions, StanceSolver

        self.scene = scene
        self.options = options or MoveOptions()
        if not isinstance(self.options, MoveOptions):
            raise PlannerInputError("options", self.options, "a MoveOptions")
        self.solver = solver or StanceSolver(scene,
                                             IKOptions(foot_pitch=self.options.foot_pitch))
        self.motion = MotionPlanner(scene, self.options.motion)
        #: Share of the friction every checked state may rely on (the motions' option).
        self._friction = self.options.motion.friction_scale
        #: The planners tried first, one per friction reserve share, lowest first.
        self._reserved: tuple[MovePlanner, ...] = tuple(
            MovePlanner(scene, replace(self.options, friction_reserve=None,
                                       motion=replace(self.options.motion,
                                                      friction_scale=share)),
                        solver=self.solver)
            for share in self.options.reserve_shares if share < self._friction)
        from ik import LadderFrame

        self._forward = np.asarray(LadderFrame.of(scene).forward, dtype=float)
        self._torque = None if self.options.torque_share is None else TorqueModel(scene)
        self._torque_stats = TorqueCheckStats()
        robot = scene.robot
        self._finger_index = {
            limb: np.array([robot.joint_q_index(j) for f in spec.fingers for j in f], dtype=int)
            for limb, spec in robot.limbs.items()
        }

    # -- the move ----------------------------------------------------------------------------

    def plan(self, q: np.ndarray, stance: Stance, limb: str, hold) -> MoveResult:
        """Move ``limb`` from its hold in ``stance`` to ``hold`` starting at ``q``.

        Args:
            q: Current configuration, valid for ``stance``, shape (nq,).
            stance: Current stance (every limb of the move's support holds in it).
            limb: The limb to move.
            hold: Its new hold (``scenes.OnRung`` or ``scenes.OnGround``).
        """
        spent, tries = 0.0, 0
        for reserved in self._reserved:
            result = reserved._plan(q, stance, limb, hold)
            spent, tries = spent + result.planning_time, tries + result.attempts
            if result.failure is None:
                break
            logger.info("%s -> %s: no plan at %g of mu (%s)", limb, hold, reserved._friction,
                        result.failure.describe())
        else:
            result = self._plan(q, stance, limb, hold)
            spent, tries = spent + result.planning_time, tries + result.attempts
        if not self._reserved:
            return result
        return replace(result, planning_time=spent, attempts=tries)

    def _plan(self, q: np.ndarray, stance: Stance, limb: str, hold) -> MoveResult:
        began = time.perf_counter()
        scene = self.scene
        q = scene.robot.check_configuration(q).copy()
        if stance.hold_of(limb) is None:
            raise PlannerInputError("limb", limb, f"a limb that holds something in {stance}")
        target = stance.with_hold(limb, hold)
        scene.check_stance(target)
        support = stance.with_hold(limb, None)
        attempts = 0
        last: MoveFailure | None = None
        try:
            three = self._checker(support, q)
        except Exception as error:  # contacts could not be extracted at q
            failure = MoveFailure(limb, str(stance), str(target), "goal", "invalid",
                                  f"the support of the move cannot be built at the current "
                                  f"configuration: {error}")
            return MoveResult(limb, stance, target, (), None, failure,
                              time.perf_counter() - began)
        if three.region.empty:
            failure = MoveFailure(limb, str(stance), str(target), "shift", "unstable",
                                  f"the three-point support {support} can hold no CoM within "
                                  "its force limits", com_distance=math.inf)
            return MoveResult(limb, stance, target, (), None, failure,
                              time.perf_counter() - began)
        from ik import default_candidates

        specs = default_candidates(self.options.ik_candidates, self.solver.options)
        for spec in specs:
            try:
                goal = self._goal(q, target, spec, three, limb, stance)
                self._check_torque(goal, three, limb, stance, target, "goal", "the goal")
                shifted = self._shift(q, stance, spec, three, limb, target)
                start_of_swing = shifted.path[-1] if shifted is not None else q
                lift = self._guarded(start_of_swing, support, limb, stance, "lift", target)
                place = self._guarded(goal, support, limb, target, "place", stance)
                swing = None
                for _ in range(self.options.swing_attempts):
                    attempts += 1
                    swing = self._swing(lift.path[-1], place.path[0], support, limb, stance,
                                        target)
                    if swing is not None:
                        break
                if swing is None:
                    raise _Failed(self._last_swing_failure)
                for segment in (lift, swing, place):
                    self._check_torque_path(segment, three, limb, stance, target)
            except _Failed as failed:
                last = failed.failure
                logger.info("%s (candidate %d)", last.describe(), spec.index)
                continue
            segments = tuple(s for s in (shifted, lift, swing, place) if s is not None)
            return MoveResult(limb, stance, target, segments, place.path[-1].copy(), None,
                              time.perf_counter() - began, attempts)
        return MoveResult(limb, stance, target, (), None, last, time.perf_counter() - began,
                          attempts)

    # -- steps -------------------------------------------------------------------------------

    def _checker(self, support: Stance, reference: np.ndarray,
                 whitelist: Stance | None = None) -> ValidityChecker:
        """A margin-0 checker of ``support`` with its holds as at ``reference``, at the
        motions' friction share."""
        return ValidityChecker(self.scene, support, reference=reference, whitelist=whitelist,
                               friction_scale=self._friction)

    def _fail(self, limb, source, target, step, kind, reason, **extra) -> _Failed:
        return _Failed(MoveFailure(limb, str(source), str(target), step, kind, reason, **extra))

    # -- joint torques -----------------------------------------------------------------------

    def _excess_torque(self, q: np.ndarray, support: ValidityChecker) -> TorqueNeed | None:
        """The torque need of ``q`` on ``support``'s contacts (at its checked friction) when
        it is above :attr:`MoveOptions.torque_share`; None when within it or not checked."""
        if self._torque is None:
            return None
        began = time.perf_counter()
        need = torque_need(self._torque, q, support.checked_contacts, support.effector_limits)
        exceeded = need.share > self.options.torque_share
        self._torque_stats += TorqueCheckStats(1, int(exceeded), time.perf_counter() - began)
        return need if exceeded else None

    @property
    def torque_stats(self) -> TorqueCheckStats:
        """The torque checks made so far (the friction reserve's attempts included)."""
        return sum((planner._torque_stats for planner in self._reserved), self._torque_stats)

    def _torque_failure(self, need: TorqueNeed, limb, source, target, step, where) -> _Failed:
        held = (f"needs {need.share:.2f} of {need.joint}'s torque limit" if need.joint
                else "cannot be held by any force distribution")
        return self._fail(limb, source, target, step, "torque",
                          f"{where} {held} (at most {self.options.torque_share:g} allowed)")

    def _check_torque(self, q, support, limb, source, target, step, where) -> None:
        need = self._excess_torque(q, support)
        if need is not None:
            raise self._torque_failure(need, limb, source, target, step, where)

    def _check_torque_path(self, segment: PlannedSegment, support, limb, source, target
                           ) -> None:
        """Every :data:`TORQUE_STRIDE`-th waypoint of ``segment`` and its last."""
        if self._torque is None:
            return
        path = segment.path
        for index in sorted(set(range(0, len(path), TORQUE_STRIDE)) | {len(path) - 1}):
            self._check_torque(path[index], support, limb, source, target, segment.kind,
                               f"waypoint {index} of the {segment.kind}")

    def _goal(self, q, target, spec, three, limb, stance) -> np.ndarray:
        support = stance.with_hold(limb, None)
        arrived = self._checker(support, q, Stance(**{limb: target.hold_of(limb)}))
        # warm start from the current configuration first, the IK's own seed second (the
        # holds' targets are the same, and the goal is snapped onto the current holds);
        # without the balance region last: the goal must still be stable on the three holds
        # that stay
        reason = ""
        for seed, balance in ((q, three.region), (None, three.region), (q, None), (None, None)):
            solution = self.solver.solve(target, seed_q=seed, spec=spec, balance=balance)
            # an answer whose only fault is its CoM outside the region is walked into it
            unbalanced = solution.failure == "unbalanced" and solution.q is not None
            if not (solution.success or unbalanced or self._near_miss(solution)):
                reason = reason or f"IK of {target} failed: {solution.reason}"
                continue
            pad = self.solver.targets(target, spec).pads[limb]
            try:
                goal = self._snap(solution.q, q, support, limb, stance, target, pad)
            except _Failed:
                reason = reason or (f"IK of {target} failed: {solution.reason}"
                                    if not solution.success else "the goal cannot be "
                                    "brought onto the current holds")
                continue
            found = arrived.explain(goal)
            if found is None:
                return goal
            if isinstance(found, StabilityReason):
                walked = self._walked(goal, target, three, arrived)
                if walked is not None:
                    return walked
            reason = reason or (f"the IK of {target} is invalid on the three holds that stay: "
                                f"{found.describe()}")
        raise self._fail(limb, stance, target, "goal", "ik", reason)

    def _walked(self, q, stance, three, checker) -> np.ndarray | None:
        """``q`` with its CoM walked into ``three``'s region, every hold of ``stance`` kept
        (:meth:`_walk_aims`), the first that ``checker`` passes; None when none does."""
        for aim in self._walk_aims(q, three):
            candidate = self._balance(q, stance, three, q, aim=aim)
            if candidate is not None and checker.explain(candidate) is None:
                return candidate
        return None

    def _near_miss(self, solution) -> bool:
        """An IK answer whose only fault is a pad a little off its target: the snap onto the
        exact holds finishes it, and the checks decide."""
        if solution.failure != "unreachable" or solution.q is None:
            return False
        return all(error.position <= SNAP_POSITION and error.orientation <= SNAP_ORIENTATION
                   for error in solution.limb_errors)

    def _snap(self, goal, q, support, limb, source, target, pad) -> np.ndarray:
        """``goal`` with the support's pads exactly where they are at ``q`` (the IK meets
        its targets to its own tolerance) and the moving pad on its target ``pad``
        (T_world_pad, shape (4, 4))."""
        scene = self.scene
        layout = StateLayout(scene, goal)
        limbs = [name for name, _ in support.items()]
        kinematics = HoldKinematics(scene, layout, limbs + [limb], goal)
        exact = HoldKinematics(scene, layout, limbs, q)
        for index, placement in enumerate(exact.targets):
            kinematics.retarget(index, placement)
        kinematics.retarget(len(limbs), pin.SE3(np.asarray(pad[:3, :3]),
                                                np.asarray(pad[:3, 3])))
        x = layout.from_configuration(goal)
        if not kinematics.project(x):
            raise self._fail(limb, source, target, "goal", "projection",
                             "the goal configuration cannot be brought onto the current holds")
        return layout.to_configuration(x)

    def _shift(self, q, stance, spec, three, limb, target) -> PlannedSegment | None:
        com = self.scene.center_of_mass(q)
        # the CoM inside the region, and the joints can hold it there: no shift
        inside = three.com_distance(com) <= -self.options.balance_inside
        excess = self._excess_torque(q, three) if inside else None
        if inside and excess is None:
            return None
        balanced = None
        four = self._checker(stance, q)
        solution = self.solver.solve(stance, seed_q=q, spec=spec, balance=three.region)
        candidates = []
        if solution.success or self._near_miss(solution):
            snapped = self._onto(solution.q, stance, q)
            if snapped is not None and four.is_valid(snapped):
                candidates.append(lambda: snapped)
                candidates.append(lambda: self._balance(snapped, stance, three, q))
        for aim in self._walk_aims(q, three):
            candidates.append(lambda aim=aim: self._balance(q, stance, three, q, aim=aim))
        result = None
        motions = 0
        for make in candidates:
            candidate = make()
            if not (candidate is not None and four.is_valid(candidate)
                    and three.com_distance(self.scene.center_of_mass(candidate)) <= 0.0):
                continue
            over = self._excess_torque(candidate, three)
            if over is not None:
                excess = over
                continue
            balanced = candidate
            result = self.motion.plan(q, balanced, stance)
            motions += 1
            if result.success or motions >= SHIFT_MOTIONS:
                break
        if balanced is None and excess is not None:
            raise self._torque_failure(excess, limb, stance, target, "shift",
                                       f"no posture tried on {stance.with_hold(limb, None)} "
                                       "is held by the joints: the last")
        if balanced is None:
            raise self._fail(limb, stance, target, "shift", "unstable",
                             f"no stable three-point support for {limb}: the CoM is "
                             f"{1000 * three.com_distance(com):.1f} mm outside the region of "
                             f"{stance.with_hold(limb, None)} and no collision-free posture on "
                             "the four holds brings it inside",
                             com_distance=three.com_distance(com))
        if not result.success:
            raise self._fail(limb, stance, target, "shift", result.failure or "invalid",
                             f"shift motion: {result.reason}", detail=result.detail)
        end = result.path[-1]
        distance = three.com_distance(self.scene.center_of_mass(end))
        if distance > 0.0:
            raise self._fail(limb, stance, target, "shift", "unstable",
                             f"after the shift the CoM is still {1000 * distance:.1f} mm "
                             f"outside the region of {stance.with_hold(limb, None)}",
                             com_distance=distance)
        # the four-point checker that chose the balanced posture also passed every waypoint
        return PlannedSegment("shift", None, stance, None, result.path, four)

    def _onto(self, q, stance, holds_q) -> np.ndarray | None:
        """``q`` projected onto ``stance``'s holds as they are at ``holds_q`` (None when the
        projection does not converge)."""
        layout = StateLayout(self.scene, q)
        kinematics = HoldKinematics(self.scene, layout, [name for name, _ in stance.items()],
                                    holds_q)
        x = layout.from_configuration(q)
        return layout.to_configuration(x) if kinematics.project(x) else None

    def _walk_aims(self, q: np.ndarray, three) -> list[np.ndarray | None]:
        """Where :meth:`_balance` walks the CoM of ``q``, in turn: the region's centre (None),
        then, as the centre may lie where the shins meet the next rung up, along the rays of
        :meth:`_ray_aims`."""
        return [None, *self._ray_aims(self.scene.center_of_mass(q), three)]

    def _ray_aims(self, com: np.ndarray, three) -> list[np.ndarray]:
        """CoM aims for :meth:`_balance` off the straight line to the region's centre: along
        the horizontal rays from ``com`` turned by :data:`RAY_TURNS` from it, the first
        point :attr:`MoveOptions.shift_inside` inside the region (rays that find none within
        :data:`RAY_REACH` are left out), shortest first."""
        region = three.region
        if region.polygon is None:
            return []
        centre = region.frame.lift(region.polygon.vertices.mean(axis=0))[0]
        heading = centre[:2] - com[:2]
        if float(np.linalg.norm(heading)) < 1e-9:
            return []
        heading /= np.linalg.norm(heading)
        aims = []
        steps = np.arange(RAY_STEP, RAY_REACH + 1e-12, RAY_STEP)
        for turn in RAY_TURNS:
            c, s = math.cos(math.radians(turn)), math.sin(math.radians(turn))
            direction = np.array([c * heading[0] - s * heading[1],
                                  s * heading[0] + c * heading[1], 0.0])
            points = com[None, :] + steps[:, None] * direction[None, :]
            distance = region.polygon.signed_distance(region.frame.project(points))
            inside = np.flatnonzero(distance <= -self.options.shift_inside)
            if len(inside):
                aims.append((float(steps[inside[0]]), points[inside[0]]))
        return [point for _, point in sorted(aims, key=lambda pair: pair[0])]

    def _balance(self, q, stance, three, holds_q, aim: np.ndarray | None = None
                 ) -> np.ndarray | None:
        """``q`` moved, all four holds fixed, until its CoM is :attr:`MoveOptions.shift_inside`
        inside ``three``'s region (Gauss-Newton on the holds and the CoM's horizontal
        position, least-norm steps), the CoM walked straight at ``aim`` (the region's
        centre when None); None when that cannot be reached."""
        scene = self.scene
        region = three.region
        centre = region.frame.lift(region.polygon.vertices.mean(axis=0))[0] if aim is None \
            else np.asarray(aim, dtype=float)
        layout = StateLayout(scene, q)
        kinematics = HoldKinematics(scene, layout, [name for name, _ in stance.items()],
                                    holds_q)
        model, data = scene.model, scene.model.createData()
        x = layout.from_configuration(q)
        inside = self.options.shift_inside
        for _ in range(60):
            configuration = layout.to_configuration(x)
            com = pin.centerOfMass(model, data, configuration)
            distance = three.com_distance(com)
            if distance <= -inside:
                if kinematics.project(x):
                    configuration = layout.to_configuration(x)
                    if three.com_distance(scene.center_of_mass(configuration)) <= 0.0:
                        return configuration
                return None
            direction = centre[:2] - com[:2]
            step_length = min(0.01, float(np.linalg.norm(direction)))
            if step_length < 1e-6:
                return None
            wanted = com[:2] + direction / np.linalg.norm(direction) * step_length
            residual, jacobian = kinematics.evaluate(x)
            J_com = pin.jacobianCenterOfMass(model, data, configuration)[:2]
            R_base = layout.R_reference @ pin.exp3(x[3:6])
            com_rows = np.hstack([J_com[:, :3] @ R_base.T, J_com[:, 3:6] @ pin.Jexp3(x[3:6]),
                                  J_com[:, layout.v_index]])
            A = np.vstack([jacobian, com_rows])
            b = -np.concatenate([residual, com[:2] - wanted])
            gram = A @ A.T + 1e-9 * np.eye(len(A))
            x = x + A.T @ np.linalg.solve(gram, b)
            joints = x[layout.offset:]
            np.clip(joints, layout.joint_lower, layout.joint_upper, out=joints)
        return None

    def _guarded(self, q, support, limb, holding, kind, other) -> PlannedSegment:
        """The lift (``kind="lift"``, from ``q`` on ``holding``'s hold of ``limb``) or the
        place (``kind="place"``, ``q`` on the new hold, the path reversed)."""
        hold = holding.hold_of(limb)
        whitelist = Stance(**{limb: hold})
        checker = self._checker(support, q, whitelist)
        source, target = (holding, other) if kind == "lift" else (other, holding)
        reason = checker.explain(q)
        if reason is not None:
            raise self._fail(limb, source, target, kind, _kind_of(reason),
                             f"the {kind}'s end on the hold is invalid: {reason.describe()}",
                             detail=reason)
        path = [q.copy()]
        # a hand opens its fingers first (the place closes them last)
        fingers = self._finger_index[limb]
        if len(fingers) and np.any(q[fingers] != 0.0):
            closed = q[fingers].copy()
            steps = max(1, math.ceil(float(np.max(np.abs(closed))) / MAX_JOINT_STEP))
            for k in range(1, steps + 1):
                step = path[-1].copy()
                step[fingers] = closed * (1.0 - k / steps)
                path.append(step)
        # then the pad straight off its hold, along the hold's contact normal
        normal = self._hold_normal(path[-1], limb, hold)
        path += self._line(path[-1], support, limb, normal * self.options.lift_height, kind,
                           source, target)
        # further, 1 cm at a time, until the limb is clear of its hold by the swing's
        # planning margin (open fingers can still graze a thin rung after lift_height)
        wanted = self.options.motion.margin
        extra = 0.0
        gap = self._hold_gap(path[-1], limb, hold)
        up = np.array([0.0, 0.0, 1.0])
        directions = [normal, up, -self._forward, (up - self._forward) / math.sqrt(2.0)]
        while gap < wanted and extra < self.options.lift_extra - 1e-9:
            # the 1 cm step (along the normal, up, back or up and back) that opens the gap
            # most: open fingers can slide along a rung while the palm lifts off it
            best = None
            for direction in directions:
                try:
                    more = self._line(path[-1], support, limb, direction * 0.01, kind,
                                      source, target)
                except _Failed:
                    continue
                opened = self._hold_gap(more[-1], limb, hold)
                if opened > gap + 1e-4 and (best is None or opened > best[0]):
                    best = (opened, more)
            if best is None:
                break
            gap, more = best
            path += more
            extra += 0.01
        for index, waypoint in enumerate(path):
            reason = checker.explain(waypoint)
            if reason is not None:
                raise self._fail(limb, source, target, kind, _kind_of(reason),
                                 f"waypoint {index} of the {kind}: {reason.describe()}",
                                 detail=reason)
        # a hand then draws back toward the climber, clear of the rungs, under the strict
        # check (its hold no longer whitelisted): as far as it stays valid, up to
        # hand_retreat (the swing's planner does the rest)
        if limb in ("left_hand", "right_hand") and self.options.hand_retreat > 0.0:
            strict = self._checker(support, q)
            for fraction in (1.0, 2.0 / 3.0, 1.0 / 3.0):
                back = -self._forward * self.options.hand_retreat * fraction
                try:
                    retreat = self._line(path[-1], support, limb, back, kind, source, target,
                                         keep_com=self.options.retreat_keeps_com)
                except _Failed:
                    continue
                # valid, and no closer to the hold it left than before (a retreat can bring
                # open fingers back against the rung)
                if (all(strict.is_valid(waypoint) for waypoint in retreat)
                        and self._hold_gap(retreat[-1], limb, hold) >= min(gap, wanted)):
                    path += retreat
                    break
        if kind == "place":
            path.reverse()
        return PlannedSegment(kind, limb, support, whitelist, tuple(path), checker)

    def _hold_gap(self, q, limb, hold) -> float:
        """Least signed distance of ``limb``'s contact links from the object of ``hold`` [m]."""
        scene = self.scene
        name = scene.hold(hold).name
        links = [link for link in scene.robot.limbs[limb].contact_links
                 if link in scene.collision.owner]
        return min(scene.distance(q, link, name) for link in links)

    def _hold_normal(self, q, limb, hold) -> np.ndarray:
        """Mean contact normal of ``limb`` on ``hold`` at ``q`` (away from the hold)."""
        contacts = self.scene.contacts(q, Stance(**{limb: hold}))
        normal = np.mean([c.normal for c in contacts if c.effector == limb] or
                         [c.normal for c in contacts], axis=0)
        return normal / np.linalg.norm(normal)

    def _line(self, q, support, limb, displacement, kind, source, target, *,
              keep_com: bool = False) -> list[np.ndarray]:
        """Configurations moving ``limb``'s pad along ``displacement`` [m] (orientation kept)
        with the ``support`` holds fixed (and with ``keep_com`` the CoM's horizontal position
        too), at most one densification step apart."""
        scene = self.scene
        model = scene.model
        data = model.createData()
        com = pin.centerOfMass(model, data, q)[:2].copy() if keep_com else None
        layout = StateLayout(scene, q)
        limbs = [name for name, _ in support.items()] + [limb]
        kinematics = HoldKinematics(scene, layout, limbs, q)
        start = kinematics.targets[-1].copy()
        length = float(np.linalg.norm(displacement))
        steps = max(2, math.ceil(length / (0.5 * MAX_BASE_STEP)))
        for _ in range(4):
            x = layout.from_configuration(q)
            path = []
            ok = True
            for k in range(1, steps + 1):
                kinematics.retarget(len(limbs) - 1, pin.SE3(
                    start.rotation, start.translation + displacement * k / steps))
                previous = x.copy()
                if not (kinematics.project(x) if com is None
                        else _project_with_com(kinematics, x, com, model, data)):
                    ok = False
                    break
                if not _within_step(previous, x, layout):
                    ok = False
                    break
                path.append(layout.to_configuration(x))
            if ok:
                return path
            steps *= 2
        raise self._fail(limb, source, target, kind, "projection",
                         f"the pad cannot move {1000 * length:.0f} mm straight off the hold "
                         "with the other holds fixed (joint limits or reach)")

    def _swing(self, start, goal, support, limb, source, target) -> PlannedSegment | None:
        """The swing, through a via point drawn back from the rungs when one is valid (two
        easier motions instead of one around the rung: a foot stepping up beside the other
        between closely spaced rungs found no path in 8000 checks without it)."""
        legs = [(start, goal)]
        if self.options.via_retreat > 0.0:
            via = self._via(start, goal, support, limb)
            if via is not None:
                legs = [(start, via), (via, goal)]
        path: list[np.ndarray] = []
        for first, last in legs:
            result = self.motion.plan(first, last, support)
            if not result.success:
                kind = {"timeout": "timeout", "projection": "projection"}.get(
                    result.failure, _kind_of(result.detail))
                self._last_swing_failure = MoveFailure(
                    limb, str(source), str(target), "swing", kind, result.reason,
                    detail=result.detail)
                return None
            path += list(result.path if not path else result.path[1:])
        return PlannedSegment("swing", limb, support, None, tuple(path),
                              self._checker(support, start))

    def _via(self, start, goal, support, limb) -> np.ndarray | None:
        """A valid configuration with the support's holds as at ``start`` and the swinging
        pad halfway between its start and goal poses, drawn back toward the climber by
        :attr:`MoveOptions.via_retreat` (or a fraction of it); None when none is valid."""
        scene = self.scene
        frame = scene.robot.limbs[limb].pad_frame
        T_start, T_goal = scene.frame_pose(start, frame), scene.frame_pose(goal, frame)
        layout = StateLayout(scene, start)
        limbs = [name for name, _ in support.items()]
        kinematics = HoldKinematics(scene, layout, limbs + [limb], start)
        strict = self._checker(support, start)
        middle = pin.SE3.Interpolate(pin.SE3(T_start), pin.SE3(T_goal), 0.5)
        x_start, x_goal = layout.from_configuration(start), layout.from_configuration(goal)
        model = scene.model
        data = model.createData()
        # the CoM held where it is at the start (the arm reaching back would pull it out of
        # the support's region), or, failing that, left free
        com = 0.5 * (pin.centerOfMass(model, data, start)[:2]
                     + pin.centerOfMass(model, data, goal)[:2])
        for fraction in (1.0, 2.0 / 3.0, 1.0 / 3.0):
            placement = pin.SE3(middle.rotation, middle.translation
                                - self._forward * self.options.via_retreat * fraction)
            kinematics.retarget(len(limbs), placement)
            for keep_com in (True, False):
                x = 0.5 * (x_start + x_goal)
                converged = (_project_with_com(kinematics, x, com, model, data) if keep_com
                             else kinematics.project(x))
                if not converged:
                    continue
                q = layout.to_configuration(x)
                if strict.is_valid(q):
                    return q
        return None

def _project_with_com(kinematics: HoldKinematics, x: np.ndarray, com_xy: np.ndarray, model,
                      data, iterations: int = 30) -> bool:
    """Gauss-Newton (least-norm steps) on the hold rows and the CoM's horizontal position,
    joints clamped to their limits; ``x`` in place; True when both converged."""
    from planner.constraint import PROJECTION_TOLERANCE

    layout = kinematics.layout
    for _ in range(iterations):
        q = layout.to_configuration(x)
        residual, jacobian = kinematics.evaluate(x)
        com = pin.centerOfMass(model, data, q)
        error = np.concatenate([residual, com[:2] - com_xy])
        if float(np.abs(error).max()) <= PROJECTION_TOLERANCE:
            return True
        J_com = pin.jacobianCenterOfMass(model, data, q)[:2]
        R_base = layout.R_reference @ pin.exp3(x[3:6])
        rows = np.hstack([J_com[:, :3] @ R_base.T, J_com[:, 3:6] @ pin.Jexp3(x[3:6]),
                          J_com[:, layout.v_index]])
        A = np.vstack([jacobian, rows])
        gram = A @ A.T
        gram.flat[:: len(gram) + 1] += 1e-10
        x -= A.T @ np.linalg.solve(gram, error)
        joints = x[layout.offset:]
        np.clip(joints, layout.joint_lower, layout.joint_upper, out=joints)
    return False


def _within_step(a: np.ndarray, b: np.ndarray, layout: StateLayout) -> bool:
    offset = layout.offset
    return (float(np.linalg.norm(b[:3] - a[:3])) <= MAX_BASE_STEP
            and float(np.max(np.abs(b[3:offset] - a[3:offset]))) <= MAX_JOINT_STEP
            and float(np.max(np.abs(b[offset:] - a[offset:]))) <= MAX_JOINT_STEP)
