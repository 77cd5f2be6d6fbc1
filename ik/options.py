"""Everything that tunes the stance IK, in one frozen options object.

:class:`IKOptions` holds the targets' geometry, the acceptance tolerances and, in nested
groups, every constant of the reach loop (:class:`ReachOptions`), the task weights
(:class:`TaskWeights`), the heuristic seed (:class:`SeedOptions`), the candidate pattern
(:class:`CandidatePattern`) and the ranking score (:class:`ScoreWeights`). No module of ``ik``
keeps a tuning constant of its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ik.errors import IKInputError
from stability.validation import require

#: Largest ``IKOptions.foot_pitch`` [rad]: past about 30 deg a sole on a rung is no longer a
#: stance on it (it wraps the rung's side).
MAX_FOOT_PITCH = 0.5


def _check(condition: bool, name: str, value, expected: str) -> None:
    """Raise :class:`IKInputError` about field ``name`` (with ``.field``, ``.value`` and
    ``.expected``, worded by :func:`stability.validation.require`) unless ``condition``."""
    require(condition, name, value, expected, error=IKInputError)


def _finite(*values: float) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
               for v in values)


def _positive(owner: str, obj, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(obj, name)
        _check(_finite(value) and value > 0, f"{owner}.{name}", value, "a number > 0")


def _whole(owner: str, obj, names: tuple[str, ...], minimum: int) -> None:
    for name in names:
        value = getattr(obj, name)
        _check(isinstance(value, int) and not isinstance(value, bool) and value >= minimum,
               f"{owner}.{name}", value, f"an integer >= {minimum}")


@dataclass(frozen=True)
class StanceBounds:
    """Table III of Ellenberg & Oh, the bounds on a ladder pose.

    Attributes:
        torso_distance: Range of the torso frame's distance from the ladder plane (the plane of
            the rung axes) [m].
        grasp_height: Range of the grasp point's height above its rung's axis [m]; the grasp
            point is the hand frame (the wrist axes' intersection).
        foot_spacing: Distance between the two feet along the rungs [m] (a target: feet with
            no ``@along`` offset are placed this far apart).
        palm_yaw_min: Least angle between a holding palm's normal and the rung axis (+Y for an
            untilted ladder) [deg].
    """

    torso_distance: tuple[float, float] = (0.25, 0.65)
    grasp_height: tuple[float, float] = (0.09, 0.11)
    foot_spacing: float = 0.24
    palm_yaw_min: float = 60.0

    def __post_init__(self) -> None:
        for name in ("torso_distance", "grasp_height"):
            low, high = getattr(self, name)
            _check(_finite(low, high) and 0.0 <= low <= high, f"StanceBounds.{name}",
                   (low, high), "two finite numbers 0 <= min <= max [m]")
        _check(_finite(self.foot_spacing) and self.foot_spacing > 0,
               "StanceBounds.foot_spacing", self.foot_spacing, "a number > 0 [m]")
        _check(_finite(self.palm_yaw_min) and 0.0 <= self.palm_yaw_min <= 90.0,
               "StanceBounds.palm_yaw_min", self.palm_yaw_min, "an angle in [0, 90] [deg]")


@dataclass(frozen=True)
class TaskWeights:
    """Weights of placo's soft tasks [-].

    Attributes:
        foot: A foot's pad task (heavier than a hand's, so an unreachable hold shows at a hand).
        hand: A hand's pad task.
        relaxed_factor: Pads made soft again after an infeasible hard step weigh this many
            times their reach weight.
        com: The CoM task of the balance phase.
        torso: The torso's distance from the ladder during the reach.
        torso_orientation: The torso upright during the reach.
        torso_balance: Both torso tasks once the CoM leads (balance phase).
        posture: The posture task toward the seed's joints.
    """

    foot: float = 1000.0
    hand: float = 300.0
    relaxed_factor: float = 10.0
    com: float = 10.0
    torso: float = 1.0
    torso_orientation: float = 1.0
    torso_balance: float = 0.05
    posture: float = 0.05

    def __post_init__(self) -> None:
        _positive("TaskWeights", self, ("foot", "hand", "relaxed_factor", "com", "torso",
                                        "torso_orientation", "torso_balance", "posture"))


@dataclass(frozen=True)
class ReachOptions:
    """The phases of one solve (see :mod:`ik.phases`).

    Attributes:
        hard_switch_position: Pad position error below which the pad tasks turn hard [m].
        hard_switch_orientation: Pad orientation error below which they turn hard [rad].
        max_relaxations: Infeasible hard steps after which the pads stay soft [-].
        converged_fraction: The pads have converged when the worst position error is below
            this fraction of ``IKOptions.position_tolerance`` [-].
        target_step_position: Largest move of a pad or CoM target per step [m] (placo does
            not limit the floating base's speed; far targets would throw the body through
            obstacles).
        target_step_orientation: Largest turn of a pad target per step [rad].
        stall_distance: The reach gives up when the worst pad error has not dropped by this
            much [m] ...
        stall_steps: ... in this many steps [-].
        balance_iterations: Most steps of the balance phase [-].
        settle_iterations: Steps of the settle phase (pads soft at the end: they settle
            without the CoM task) [-].
        still_step: A step whose largest joint change is below this is "still" [rad or m].
        still_steps: The balance phase ends after this many still steps in a row [-].
        cull_every: Steps between two culls of placo's collision pairs [-].
        cull_reach: Inflation of the culled bounding boxes [m].
        collision_trigger: The collision constraint acts from ``collision_margin`` plus this
            distance [m].
    """

    hard_switch_position: float = 0.01
    hard_switch_orientation: float = 0.1
    max_relaxations: int = 3
    converged_fraction: float = 0.1
    target_step_position: float = 0.03
    target_step_orientation: float = 0.06
    stall_distance: float = 1e-3
    stall_steps: int = 60
    balance_iterations: int = 40
    settle_iterations: int = 40
    still_step: float = 2e-4
    still_steps: int = 3
    cull_every: int = 5
    cull_reach: float = 0.25
    collision_trigger: float = 0.05

    def __post_init__(self) -> None:
        _positive("ReachOptions", self, (
            "hard_switch_position", "hard_switch_orientation", "converged_fraction",
            "target_step_position", "target_step_orientation", "stall_distance", "still_step",
            "cull_reach", "collision_trigger"))
        _whole("ReachOptions", self, ("stall_steps", "still_steps", "cull_every"), 1)
        _whole("ReachOptions", self, ("max_relaxations", "balance_iterations",
                                      "settle_iterations"), 0)


@dataclass(frozen=True)
class SeedOptions:
    """The heuristic seed's pelvis height, as fractions of the leg length L (sole to pelvis
    at the neutral posture) [-].

    Attributes:
        low: Lowest pelvis height above the highest standing sole (a full crouch).
        high: Highest pelvis height above it (legs nearly straight).
        below_hands: With hands holding, the pelvis starts this far below the lowest hand ...
        below_hands_crouch: ... plus this times the candidate's crouch.
        hands_only: Without feet, the pelvis starts this far below the lowest hand.
    """

    low: float = 0.5
    high: float = 0.95
    below_hands: float = 0.4
    below_hands_crouch: float = 0.4
    hands_only: float = 0.8

    def __post_init__(self) -> None:
        _positive("SeedOptions", self, ("low", "high", "below_hands", "hands_only"))
        _check(_finite(self.below_hands_crouch) and self.below_hands_crouch >= 0,
               "SeedOptions.below_hands_crouch", self.below_hands_crouch, "a number >= 0")
        _check(self.low <= self.high, "SeedOptions.low", self.low,
               f"at most SeedOptions.high ({self.high})")


@dataclass(frozen=True)
class CandidatePattern:
    """The variations :func:`ik.default_candidates` cycles through; candidate k takes entry
    k mod n of each list (all lists have the same length n).

    Attributes:
        torso_distance: Torso distances behind the ladder plane [m] (clipped to the bounds).
        torso_step: Added to the torso distance on each further cycle through the lists [m].
        grasp_fraction: Grasp heights as fractions of ``StanceBounds.grasp_height`` [-].
        crouch: Seed pelvis heights as fractions of the legs' range [-].
        wrist_twist: Seed wrist twist magnitudes [rad].
        hand_offset: Hands moved outward along their rungs [m].
    """

    torso_distance: tuple[float, ...] = (0.40, 0.35, 0.45, 0.30, 0.50)
    torso_step: float = 0.02
    grasp_fraction: tuple[float, ...] = (0.25, 0.1, 0.35, 0.2, 0.3)
    crouch: tuple[float, ...] = (0.2, 0.3, 0.1, 0.25, 0.15)
    wrist_twist: tuple[float, ...] = (2.0, 1.6, 1.2, 1.8, 1.4)
    hand_offset: tuple[float, ...] = (0.0, 0.02, -0.02, 0.03, -0.03)

    def __post_init__(self) -> None:
        lists = ("torso_distance", "grasp_fraction", "crouch", "wrist_twist", "hand_offset")
        n = len(self.torso_distance)
        for name in lists:
            values = getattr(self, name)
            _check(isinstance(values, tuple) and len(values) == n and n >= 1
                   and _finite(*values), f"CandidatePattern.{name}", values,
                   f"{n} finite numbers (as many as torso_distance)")
        _check(all(0.0 <= v <= 1.0 for v in self.grasp_fraction + self.crouch),
               "CandidatePattern.grasp_fraction/crouch", (self.grasp_fraction, self.crouch),
               "fractions in [0, 1]")
        _check(_finite(self.torso_step), "CandidatePattern.torso_step", self.torso_step,
               "a finite number [m]")


@dataclass(frozen=True)
class ScoreWeights:
    """The ranking score ``(1 - min(ratio, ratio_cap)) + clearance_weight min(clearance,
    clearance_cap) + margin_weight min(margin, margin_cap)``, minus ``failure_penalty`` for
    a failed candidate (higher is better).

    Attributes:
        ratio_cap: Largest strength ratio counted [-].
        clearance_weight: Weight of the clearance [1/m].
        clearance_cap: Clearance beyond which it no longer counts [m].
        margin_weight: Weight of the joint-limit margin [1/rad].
        margin_cap: Margin beyond which it no longer counts [rad].
        failure_penalty: Subtracted from a failed candidate [-] (larger than any spread of
            the other terms, so failures rank last).
    """

    ratio_cap: float = 10.0
    clearance_weight: float = 2.0
    clearance_cap: float = 0.05
    margin_weight: float = 0.5
    margin_cap: float = 0.2
    failure_penalty: float = 10.0

    def __post_init__(self) -> None:
        _positive("ScoreWeights", self, ("ratio_cap", "clearance_weight", "clearance_cap",
                                         "margin_weight", "margin_cap", "failure_penalty"))


@dataclass(frozen=True)
class IKOptions:
    """Tuning of :func:`ik.solve_stance`.

    Attributes:
        bounds: Table III posture bounds.
        hand_spacing: Distance between the two hands along their rungs when no ``@along``
            offset is given [m].
        palm_line: Where the rung's contact line sits on the palm pad, from the pad centre
            toward the fingertips [m] (inside half the pad length).
        grasp_margin: A grasp height target keeps this far inside ``bounds.grasp_height``
            (the pads reach their targets to ``position_tolerance`` and
            ``orientation_tolerance``, which moves the grasp point by about 1 mm) [m].
        grasp_min_tilt: A grasp height target keeps the grasp point at least this far (about
            the rung axis) from straight above the axis, the top of the hand's reach where
            the arm has no room left [rad]; on the 40 mm rung the highest default candidate
            has 0.17.
        grasp_angle_prefer: Of the two pad angles that give a grasp height, the one nearer
            this is taken [rad] (negative: the palm behind the rung, a hook).
        ground_foot_distance: Horizontal distance from the ladder plane back to a sole centre
            standing on the ground [m].
        foot_rung_offset: Distance from a sole's centre forward to the rung axis it stands
            on [m] (the rung under the ball of the foot).
        foot_pitch: Angle a sole on a rung is turned about the rung's axis, heel down and
            toes up [rad]: the sole then meets the rung this far around its top toward the
            robot, where the rung's normal leans back and carries part of the backward push a
            stance hanging behind the ladder needs from its feet, which friction carries
            alone on a flat sole. 0 stands flat on the rung's top line.
        torso_frame: Frame whose distance from the ladder plane Table III bounds.
        dt: placo step [s]; with the URDF velocity limits it bounds each step.
        max_iterations: Steps of the reach, hard-hold and balance phases per candidate.
        collision_margin: Distance the soft collision constraint keeps [m].
        collision_weight: Weight of the soft collision constraint.
        acceptance_clearance: Least clearance of an accepted pose, outside the whitelisted
            contact pairs [m].
        clearance_probe: Pairs farther apart than this are not measured (the reported
            clearance is capped at it) [m].
        near_collision_factor: An unstable pose's reason names a pair closer than this many
            ``collision_margin`` (the collision constraint may be what kept the CoM out) [-].
        position_tolerance: Largest accepted contact position error [m].
        orientation_tolerance: Largest accepted contact orientation error [rad].
        bound_slack: Slack of the Table III and joint-limit checks (rounding) [m, rad, deg].
        finger_gap: Gap the closing fingers stop at, short of the rung [m].
        finger_scan_step: The closing scan's step before its bisection [rad].
        finger_bisections: Bisection steps of the closing [-].
        region_tolerance: Tolerance of the feasible CoM polygon [m].
        keep_seeded_holds: With a caller's seed, a limb whose pad already lies on the hold
            the stance gives it keeps that pad pose as its target (and a hand its fingers).
        seed_along_tolerance: A seeded pad counts as on its hold when it is within this of
            the stance's position along the rung [m] (and touches the rung, see
            :func:`ik.targets.pad_on_hold`).
        reach: The phases' constants.
        weights: Task weights.
        seed: The heuristic seed's pelvis heights.
        candidates: The default candidates' pattern.
        score: The ranking score's weights.
    """

    bounds: StanceBounds = StanceBounds()
    hand_spacing: float = 0.40
    palm_line: float = 0.035
    grasp_margin: float = 0.002
    grasp_min_tilt: float = 0.15
    grasp_angle_prefer: float = -0.8
    ground_foot_distance: float = 0.30
    foot_rung_offset: float = 0.05
    foot_pitch: float = 0.0
    torso_frame: str = "torso"
    dt: float = 0.05
    max_iterations: int = 400
    collision_margin: float = 0.02
    collision_weight: float = 100.0
    acceptance_clearance: float = 0.01
    clearance_probe: float = 0.2
    near_collision_factor: float = 2.0
    position_tolerance: float = 1e-3
    orientation_tolerance: float = 0.01
    bound_slack: float = 1e-6
    finger_gap: float = 1e-3
    finger_scan_step: float = 0.05
    finger_bisections: int = 30
    region_tolerance: float = 5e-3
    keep_seeded_holds: bool = True
    seed_along_tolerance: float = 0.05
    reach: ReachOptions = ReachOptions()
    weights: TaskWeights = TaskWeights()
    seed: SeedOptions = SeedOptions()
    candidates: CandidatePattern = CandidatePattern()
    score: ScoreWeights = ScoreWeights()

    def __post_init__(self) -> None:
        for name, kind in (("bounds", StanceBounds), ("reach", ReachOptions),
                           ("weights", TaskWeights), ("seed", SeedOptions),
                           ("candidates", CandidatePattern), ("score", ScoreWeights)):
            value = getattr(self, name)
            _check(isinstance(value, kind), f"IKOptions.{name}", value, f"an ik.{kind.__name__}")
        _positive("IKOptions", self, (
            "hand_spacing", "ground_foot_distance", "dt", "collision_weight",
            "clearance_probe", "near_collision_factor", "position_tolerance",
            "orientation_tolerance", "finger_gap", "finger_scan_step", "region_tolerance",
            "seed_along_tolerance"))
        for name in ("palm_line", "foot_rung_offset", "grasp_angle_prefer"):
            value = getattr(self, name)
            _check(_finite(value), f"IKOptions.{name}", value, "a finite number")
        for name in ("collision_margin", "acceptance_clearance", "grasp_margin", "bound_slack"):
            value = getattr(self, name)
            _check(_finite(value) and value >= 0, f"IKOptions.{name}", value, "a number >= 0")
        _check(_finite(self.foot_pitch) and abs(self.foot_pitch) <= MAX_FOOT_PITCH,
               "IKOptions.foot_pitch", self.foot_pitch,
               f"an angle within +-{MAX_FOOT_PITCH:g} rad")
        _check(_finite(self.grasp_min_tilt) and 0.0 <= self.grasp_min_tilt < 0.5 * math.pi,
               "IKOptions.grasp_min_tilt", self.grasp_min_tilt, "an angle in [0, pi/2) [rad]")
        _whole("IKOptions", self, ("max_iterations", "finger_bisections"), 1)
        _check(isinstance(self.torso_frame, str) and bool(self.torso_frame),
               "IKOptions.torso_frame", self.torso_frame, "a frame name")
        _check(isinstance(self.keep_seeded_holds, bool), "IKOptions.keep_seeded_holds",
               self.keep_seeded_holds, "true or false")
