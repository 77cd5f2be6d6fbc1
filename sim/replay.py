"""Replay a planned climb (``rung.plan/1``) in PyBullet, with a verdict per segment and move.

The plan meets a world it was not planned in. The robot starts pinned in the plan's first
waypoint (servos and the holding hands' fingers settle), the pin is released, and the joint
servos (torque-limited, position control with velocity feed-forward) track the plan's
time-parameterised waypoints, linearly interpolated at every physics step. The base is not
actuated: only the contacts hold and move it.

Fingers: a hand that leaves its hold opens its fingers (to their lower limits) first, while
the arm holds the segment's first waypoint for ``finger_time``; a hand that arrives closes
them onto the plan's grasp (the IK's finger bisection; ``grasp_squeeze`` past it, at the
finger torque limit, when set) for ``finger_time`` before the next segment loads it. Those
pauses are inserted into the plan's clock; the plan's ``t`` is kept beside the replay's.

At every sample (``sample_every`` physics steps) the replay reads the engine's contacts,
turns them into ``stability.Contact``s and evaluates them with ``lp`` at the simulated CoM
(as ``hold_pose`` does), and measures the tracking error of every body joint and of the
base, which limbs touch which world objects, and how far every supporting pad is from where
the plan has it. The first of these failures ends the segment, its move and the replay:

- ``lost_hold``: a supporting limb touched nothing of its hold for ``lost_after``;
- ``slipped``: a supporting pad is more than ``slip_distance`` from the plan's;
- ``fell``: the base is more than ``drift_limit`` from the plan's;
- ``tracking``: a body joint (or the base's orientation) stayed further than the declared
  bound from the plan's for ``tracking_after``.

Every threshold lives in :class:`ReplaySettings` with its reason (:meth:`describe`).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim.errors import SimError, SimInputError
from sim.settings import SimSettings
from stability.errors import InputError

logger = logging.getLogger(__name__)

#: What a failed replay ran into, most specific first.
FAILURE_KINDS = ("lost_hold", "slipped", "fell", "tracking")
#: Phases of a segment's replay.
PHASES = ("pinned", "settle", "open", "track", "close", "final")
#: Progress callback: (simulated time done [s], simulated time planned [s]).
Progress = Callable[[float, float], None]


class ReplayInputError(SimInputError, InputError):
    """A plan cannot be replayed in this scene (another world, unknown joints, no segments);
    ``field``, ``value`` and ``expected`` name the plan's field."""


@dataclass(frozen=True)
class ReplaySettings:
    """How a plan is replayed, and every threshold of its verdicts.

    Attributes:
        physics: Physics settings (step, solver, servo gains, finger squeeze, pinned time)
            and the shared held/fell thresholds used here: ``drift_limit`` (fell),
            ``fall_limit`` (stop at once), ``slip_distance``, ``lost_after`` and
            ``sample_every``.
        settle_time: The first waypoint is held this long after the pin is released, before
            the plan's clock starts [s].
        finger_time: A hand's fingers open (before it leaves its hold) or close (after it
            arrives) while the arm holds still, this long [s].
        grasp_squeeze: Holding fingers are driven this far past the plan's grasp (the IK's
            finger bisection to contact) [rad]. 0 holds the grasp, pressing only when the
            hand is loaded (lp's model: each phalanx up to tau_f / L_f); a squeeze presses at
            the torque limit from the start, internal forces lp does not model (measured:
            0.5 rad let the fixture's pads creep 5 mm and the planner's first move slip at
            0.5 s; with 0 they stayed within 2 mm and the move was made).
        final_hold: The last waypoint is held this long after the plan ends, and the final
            stance must hold [s].
        joint_error_limit: Largest tracking error of a body joint [rad] (fingers are driven
            by the grip, not the plan, and are not counted).
        base_angle_limit: Largest error of the base's orientation [rad].
        tracking_after: A tracking error must last this long to fail the replay [s].
        after_failure: Simulated time kept after the first failure, so the record shows what
            followed [s].
        friction_check: The plan's contacts are also evaluated with every friction
            coefficient scaled by this [-]: lp's strength ratio scales force caps, not
            friction, and a plan at ratio 0.69 slipped in physics where 0.9 mu gave it 1.05.
    """

    physics: SimSettings = field(default_factory=SimSettings)
    settle_time: float = 0.2
    finger_time: float = 0.3
    grasp_squeeze: float = 0.0
    final_hold: float = 1.0
    joint_error_limit: float = 0.2
    base_angle_limit: float = 0.1
    tracking_after: float = 0.1
    after_failure: float = 0.5
    friction_check: float = 0.9

    def __post_init__(self) -> None:
        if not isinstance(self.physics, SimSettings):
            raise ReplayInputError.for_field("physics", self.physics, "a SimSettings")
        for name in ("settle_time", "finger_time", "final_hold", "tracking_after",
                     "after_failure", "grasp_squeeze"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(value) and value >= 0
            ):
                raise ReplayInputError.for_field(f"ReplaySettings.{name}", value,
                                                 "a finite number >= 0 [s or rad]")
        if isinstance(self.friction_check, bool) or not isinstance(
            self.friction_check, (int, float)) or not 0 < self.friction_check <= 1:
            raise ReplayInputError.for_field("ReplaySettings.friction_check",
                                             self.friction_check, "a factor in (0, 1] [-]")
        for name in ("joint_error_limit", "base_angle_limit"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ReplayInputError.for_field(f"ReplaySettings.{name}", value,
                                                 "a number > 0 [rad]")

    def to_dict(self) -> dict:
        return {
            "physics": self.physics.to_dict(),
            "settle_time": self.settle_time,
            "finger_time": self.finger_time,
            "grasp_squeeze": self.grasp_squeeze,
            "final_hold": self.final_hold,
            "joint_error_limit": self.joint_error_limit,
            "base_angle_limit": self.base_angle_limit,
            "tracking_after": self.tracking_after,
            "after_failure": self.after_failure,
            "friction_check": self.friction_check,
        }

    def describe(self) -> list[tuple[str, str, str]]:
        """(name, value with unit, reason) of every setting, for a report's table."""
        p = self.physics
        return [
            ("time_step", f"{p.time_step * 1e3:g} ms", "the paper's ODE setup used 1 ms"),
            ("solver_iterations", f"{p.solver_iterations}", "contact forces converge"),
            ("control", "every step", "servo targets interpolated at every physics step"),
            ("pin_time", f"{p.pin_time:g} s", "servos and fingers settle while pinned"),
            ("settle_time", f"{self.settle_time:g} s",
             "contacts settle after release before the plan's clock starts"),
            ("finger_time", f"{self.finger_time:g} s",
             "fingers open or close while the arm holds still"),
            ("grasp_squeeze", f"{self.grasp_squeeze:g} rad",
             "holding fingers driven past the plan's grasp (0: hold it; lp's model)"),
            ("final_hold", f"{self.final_hold:g} s", "the final stance must hold this long"),
            ("sample_every", f"{p.sample_every} steps", "contacts, lp and errors sampled"),
            ("lost_after", f"{p.lost_after:g} s",
             "a supporting limb off its hold this long lost it"),
            ("slip_distance", f"{p.slip_distance * 100:g} cm",
             "a supporting pad this far from the plan's slipped"),
            ("drift_limit", f"{p.drift_limit * 100:g} cm", "base this far from the plan's fell"),
            ("fall_limit", f"{p.fall_limit * 100:g} cm", "the replay stops at once"),
            ("joint_error_limit", f"{self.joint_error_limit:g} rad",
             "body joint tracking bound (fingers follow the grip)"),
            ("base_angle_limit", f"{self.base_angle_limit:g} rad",
             "base orientation tracking bound"),
            ("tracking_after", f"{self.tracking_after:g} s",
             "a tracking error must last this long"),
            ("after_failure", f"{self.after_failure:g} s",
             "simulated after the first failure, to record what followed"),
            ("friction_check", f"{self.friction_check:g} mu",
             "plan also evaluated with less friction (lp's ratio does not scale friction)"),
            ("position_gain", f"{p.position_gain:g}", "servo stiffness (PyBullet kp)"),
            ("velocity_gain", f"{p.velocity_gain:g}", "servo damping (PyBullet kd)"),
        ]


@dataclass(frozen=True)
class ReplayFailure:
    """The first thing that went wrong.

    Attributes:
        kind: One of :data:`FAILURE_KINDS`.
        time: Replay time since the base was released [s].
        plan_time: The plan's ``t`` at that moment [s].
        segment: Index of the plan segment running.
        move: Index of its move (None when the plan has none for it).
        phase: One of :data:`PHASES`.
        limb: The limb that lost its hold or slipped (None for fell; the joint's limb or
            None for tracking).
        reason: One sentence a person can act on.
        value: The measured quantity ([m] or [rad] or [s]).
        limit: The bound it passed (same unit).
    """

    kind: str
    time: float
    plan_time: float
    segment: int
    move: int | None
    phase: str
    limb: str | None
    reason: str
    value: float
    limit: float

    def __post_init__(self) -> None:
        if self.kind not in FAILURE_KINDS:
            raise SimError(f"ReplayFailure.kind = {self.kind!r}: expected one of "
                           f"{', '.join(FAILURE_KINDS)}")
        if self.phase not in PHASES:
            raise SimError(f"ReplayFailure.phase = {self.phase!r}: expected one of "
                           f"{', '.join(PHASES)}")

    def to_dict(self) -> dict:
        return {
            "kind": self.kind, "time": self.time, "plan_time": self.plan_time,
            "segment": self.segment, "move": self.move, "phase": self.phase,
            "limb": self.limb, "reason": self.reason, "value": self.value,
            "limit": self.limit,
        }


@dataclass(frozen=True, eq=False)
class ReplaySample:
    """One sample of a replay.

    Attributes:
        time: Replay time since the base was released [s].
        plan_time: The plan's ``t`` tracked at that moment [s].
        segment: Index of the plan segment running.
        phase: One of :data:`PHASES`.
        base_error: Distance of the base from the plan's [m].
        base_angle_error: Angle between the base's orientation and the plan's [rad].
        joint_errors: |measured - planned| of every body joint, ``ReplayResult.joints``
            order, shape (n,) [rad].
        strength_ratio: ``lp`` strength ratio of the engine's contacts at the simulated CoM,
            with the replay's grip [-] (inf: no contact can hold it; NaN: not evaluated).
        touching: Limb -> the world objects its contact links touch.
        body_contacts: ``link:object`` of robot links outside every limb touching the world.
        pad_errors: Supporting limb -> distance of its pad from the plan's [m].
        forces: Limb -> (summed normal force [N], summed friction force magnitude [N]) the
            engine applied on its contact links.
        friction_use: Limb -> the largest |friction| / (mu normal) over its loaded points
            [-] (1: sliding).
    """

    time: float
    plan_time: float
    segment: int
    phase: str
    base_error: float
    base_angle_error: float
    joint_errors: np.ndarray
    strength_ratio: float
    touching: Mapping[str, tuple[str, ...]]
    body_contacts: tuple[str, ...]
    pad_errors: Mapping[str, float]
    forces: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    friction_use: Mapping[str, float] = field(default_factory=dict)

    @property
    def joint_error(self) -> float:
        """Largest body joint tracking error [rad]."""
        return float(np.max(self.joint_errors)) if len(self.joint_errors) else 0.0

    def to_dict(self) -> dict:
        return {
            "time": self.time, "plan_time": self.plan_time, "segment": self.segment,
            "phase": self.phase, "base_error": self.base_error,
            "base_angle_error": self.base_angle_error, "joint_error": self.joint_error,
            "joint_errors": self.joint_errors.tolist(),
            "strength_ratio": _ratio_json(self.strength_ratio),
            "touching": {limb: list(objects) for limb, objects in self.touching.items()},
            "body_contacts": list(self.body_contacts),
            "pad_errors": dict(self.pad_errors),
            "forces": {limb: list(f) for limb, f in self.forces.items()},
            "friction_use": dict(self.friction_use),
        }


@dataclass(frozen=True)
class SegmentVerdict:
    """What happened to one plan segment.

    Attributes:
        index: Segment index in the plan.
        kind: ``shift``, ``lift``, ``swing`` or ``place``.
        moving_limb: The limb it moves (None for a shift).
        move: Index of its move (None when the plan's moves do not cover it).
        status: ``completed``, ``failed`` or ``not_run`` (a failure came before it).
        failure: The failure, when ``failed``.
        start: Replay time its first phase began [s] (None when not run).
        end: Replay time its last phase ended or the replay stopped [s] (None when not run).
        predicted_ratio: Largest ``lp`` strength ratio the plan file gives its waypoints [-].
        predicted_ratio_at_torque: The same recomputed from the plan's contacts with the
            grip scaled to the replay's finger torque (Eq 7) [-].
        predicted_ratio_low_friction: The same with every friction coefficient scaled by
            ``ReplaySettings.friction_check`` [-] (above 1: the plan has less friction margin
            than that).
        measured_ratio: Largest online ``lp`` ratio of the engine's contacts during it [-]
            (NaN when none was sampled).
        measured_ratio_median: Median of those [-].
        max_joint_error: Largest body joint tracking error [rad] and ``worst_joint`` its name.
        max_base_error: Largest base position error [m].
    """

    index: int
    kind: str
    moving_limb: str | None
    move: int | None
    status: str
    failure: ReplayFailure | None
    start: float | None
    end: float | None
    predicted_ratio: float
    predicted_ratio_at_torque: float
    predicted_ratio_low_friction: float
    measured_ratio: float
    measured_ratio_median: float
    max_joint_error: float
    worst_joint: str | None
    max_base_error: float

    def to_dict(self) -> dict:
        return {
            "index": self.index, "kind": self.kind, "moving_limb": self.moving_limb,
            "move": self.move, "status": self.status,
            "failure": None if self.failure is None else self.failure.to_dict(),
            "start": self.start, "end": self.end,
            "predicted_ratio": _ratio_json(self.predicted_ratio),
            "predicted_ratio_at_torque": _ratio_json(self.predicted_ratio_at_torque),
            "predicted_ratio_low_friction": _ratio_json(self.predicted_ratio_low_friction),
            "measured_ratio": _ratio_json(self.measured_ratio),
            "measured_ratio_median": _ratio_json(self.measured_ratio_median),
            "max_joint_error": self.max_joint_error, "worst_joint": self.worst_joint,
            "max_base_error": self.max_base_error,
        }


@dataclass(frozen=True)
class MoveVerdict:
    """What happened to one move (one limb to its next hold: its segments together).

    Attributes:
        index: Move index (the plan's ``moves`` order, or derived from the segments).
        limb: The moving limb (None for shifts at the end of a plan).
        segments: Indices [first, last] of its segments.
        status: ``completed``, ``failed`` or ``not_run``.
        failure: The failure, when ``failed``.
        predicted_ratio: Largest plan-file ``lp`` ratio over its segments [-].
        predicted_ratio_at_torque: Largest recomputed at the replay's finger torque [-].
        predicted_ratio_low_friction: Largest with the friction scaled by
            ``ReplaySettings.friction_check`` [-].
        measured_ratio: Largest online ``lp`` ratio of the engine's contacts [-].
    """

    index: int
    limb: str | None
    segments: tuple[int, int]
    status: str
    failure: ReplayFailure | None
    predicted_ratio: float
    predicted_ratio_at_torque: float
    predicted_ratio_low_friction: float
    measured_ratio: float

    def to_dict(self) -> dict:
        return {
            "index": self.index, "limb": self.limb, "segments": list(self.segments),
            "status": self.status,
            "failure": None if self.failure is None else self.failure.to_dict(),
            "predicted_ratio": _ratio_json(self.predicted_ratio),
            "predicted_ratio_at_torque": _ratio_json(self.predicted_ratio_at_torque),
            "predicted_ratio_low_friction": _ratio_json(self.predicted_ratio_low_friction),
            "measured_ratio": _ratio_json(self.measured_ratio),
        }


@dataclass(frozen=True, eq=False)
class ReplayResult:
    """A replayed plan.

    Attributes:
        completed: True when every segment ran and the final stance held, with no failure.
        reason: One sentence: completed, or the failure.
        failure: The first failure (None when completed).
        segments: One verdict per plan segment.
        moves: One verdict per move.
        samples: The time series.
        joints: Names of the body joints in ``ReplaySample.joint_errors``.
        settings: The settings used.
        finger_torque: Finger joint torque limit [N m].
        grip: ``finger_torque`` over the robot file's: the scale on every grip limit [-].
        friction: The engine's combined robot/world friction, read back by kind [-].
        plan_duration: The plan's own duration [s].
        simulated_time: Simulated time after release (pauses included) [s].
        wall_time: Wall time of the stepping loop [s].
        steps: Physics steps taken (pinned phase included).
    """

    completed: bool
    reason: str
    failure: ReplayFailure | None
    segments: tuple[SegmentVerdict, ...]
    moves: tuple[MoveVerdict, ...]
    samples: tuple[ReplaySample, ...]
    joints: tuple[str, ...]
    settings: ReplaySettings
    finger_torque: float
    grip: float
    friction: Mapping[str, float]
    plan_duration: float
    simulated_time: float
    wall_time: float
    steps: int

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds (pinned phase included) per wall second of the loop [-]."""
        simulated = self.steps * self.settings.physics.time_step
        return simulated / self.wall_time if self.wall_time > 0 else math.inf

    def to_dict(self, *, samples: bool = True) -> dict:
        data = {
            "completed": self.completed,
            "reason": self.reason,
            "failure": None if self.failure is None else self.failure.to_dict(),
            "segments": [s.to_dict() for s in self.segments],
            "moves": [m.to_dict() for m in self.moves],
            "joints": list(self.joints),
            "settings": self.settings.to_dict(),
            "finger_torque": self.finger_torque,
            "grip": self.grip,
            "friction": dict(self.friction),
            "plan_duration": self.plan_duration,
            "simulated_time": self.simulated_time,
            "wall_time": self.wall_time,
            "steps": self.steps,
            "real_time_factor": self.real_time_factor,
        }
        if samples:
            data["samples"] = [s.to_dict() for s in self.samples]
        return data


def _ratio_json(ratio: float):
    if ratio is None or math.isnan(ratio):
        return None
    return ratio if math.isfinite(ratio) else "inf"


# -- the plan against the scene -------------------------------------------------------------


def _first_difference(planned, actual, path: str):
    """(path, planned, actual) of the first leaf where two plain-data trees differ, or None."""
    if isinstance(planned, Mapping) and isinstance(actual, Mapping):
        for key in sorted(set(planned) | set(actual), key=str):
            if key not in planned or key not in actual:
                return (f"{path}.{key}", planned.get(key, "<missing>"),
                        actual.get(key, "<missing>"))
            found = _first_difference(planned[key], actual[key], f"{path}.{key}")
            if found:
                return found
        return None
    if isinstance(planned, (list, tuple)) and isinstance(actual, (list, tuple)):
        if len(planned) != len(actual):
            return path, planned, actual
        for index, (a, b) in enumerate(zip(planned, actual, strict=True)):
            found = _first_difference(a, b, f"{path}[{index}]")
            if found:
                return found
        return None
    if isinstance(planned, bool) or isinstance(actual, bool):
        return None if planned is actual else (path, planned, actual)
    if isinstance(planned, (int, float)) and isinstance(actual, (int, float)):
        same = math.isclose(float(planned), float(actual), rel_tol=1e-9, abs_tol=1e-12)
        return None if same else (path, planned, actual)
    return None if planned == actual else (path, planned, actual)


def check_plan_scene(scene, plan) -> None:
    """Refuse a plan made in another world than ``scene``: its resolved scene parameters,
    robot mass, joint names and holds must be the scene's.

    Raises:
        ReplayInputError: naming the plan field that differs, its value and the scene's.
    """
    import json

    from scenes.validation import to_table

    actual = json.loads(json.dumps(to_table(scene.config)))
    planned = json.loads(json.dumps(dict(plan.parameters)))
    difference = _first_difference(planned, actual, "scene.parameters")
    if difference is not None:
        where, value, expected = difference
        raise ReplayInputError.for_field(
            where, value,
            f"the scene's {expected!r} (the plan was made in another world; replay it in "
            f"its own scene: {plan.scene!r} with overrides {list(plan.overrides)})",
        )
    mass = scene.robot.mass
    if not math.isclose(plan.mass, mass, rel_tol=1e-6):
        raise ReplayInputError.for_field("mass", plan.mass,
                                         f"the scene robot's mass {mass:.6g} kg")
    names = set(scene.robot.joint_names)
    missing = sorted(names - set(plan.joint_names))
    extra = sorted(set(plan.joint_names) - names)
    if missing or extra:
        raise ReplayInputError.for_field(
            "joint_names", (extra or missing)[0],
            f"the scene robot's joints (plan lacks {missing[:3]}, has unknown {extra[:3]})",
        )
    rung_count = len(scene.rungs)
    places = [(f"stances[{i}]", s) for i, s in enumerate(plan.stances)]
    for i, segment in enumerate(plan.segments):
        places += [(f"segments[{i}].support", segment.support),
                   (f"segments[{i}].whitelist", segment.whitelist)]
    for where, stance in places:
        for limb, hold in stance.items():
            if hold.ground and scene.ground is None:
                raise ReplayInputError.for_field(f"{where}.holds.{limb}", hold.to_dict(),
                                                 "a rung: this scene has no ground")
            if not hold.ground and hold.rung > rung_count:
                raise ReplayInputError.for_field(f"{where}.holds.{limb}.rung", hold.rung,
                                                 f"a rung of this scene (1..{rung_count})")
    if not plan.segments:
        raise ReplayInputError.for_field("segments", [], "at least one segment to replay")


def scene_of_plan(plan):
    """The plan's own scene: its preset or file with its overrides, checked against the
    plan's resolved parameters (:func:`check_plan_scene`)."""
    from scenes import Scene

    scene = Scene.load(plan.scene, overrides=list(plan.overrides))
    check_plan_scene(scene, plan)
    return scene


# -- predictions ----------------------------------------------------------------------------


def predicted_ratios(plan, grip: float, friction: float = 1.0) -> list[list[float]]:
    """Per segment, per waypoint: ``lp`` strength ratio of the plan's own contacts at the
    plan's CoM, with the grip limits scaled by ``grip`` (Eq 7), every friction coefficient
    by ``friction``, and the segment's effector limits [-]."""
    from scenes import GRAVITY
    from sim.limits import scale_limits
    from stability import Contact, evaluate

    result = []
    for segment in plan.segments:
        ratios = []
        for waypoint in segment.waypoints:
            if not waypoint.contacts:
                ratios.append(math.inf)
                continue
            contacts = waypoint.contacts
            if friction != 1.0:
                contacts = [Contact(c.position, c.normal, c.mu * friction, c.max_force,
                                    c.effector) for c in contacts]
            contacts, limits = scale_limits(contacts, segment.effector_limits, finger=grip)
            verdict = evaluate(contacts, waypoint.com, plan.mass, method="lp",
                               effector_limits=limits, gravity=(0.0, 0.0, -GRAVITY),
                               allow_unused_limits=True)
            ratios.append(verdict.strength_ratio)
        result.append(ratios)
    return result


# -- the replay's timeline ------------------------------------------------------------------


@dataclass(frozen=True)
class _Phase:
    """One stretch of the replay: which segment, what the fingers do, which limbs must
    hold which object, and the plan times it tracks."""

    name: str
    segment: int
    start: float
    end: float
    support: Mapping[str, str]
    hands: Mapping[str, str]  # hand -> "hold", "open" or "plan"


def _hold_name(scene, hold) -> str:
    return "ground" if hold.ground else scene.rung(hold.rung).name


def _support(scene, stance) -> dict[str, str]:
    return {limb: _hold_name(scene, hold) for limb, hold in stance.items()}


def _moves(plan) -> list[tuple[str | None, int, int]]:
    """(limb, first segment, last segment) of each move: the plan's ``moves`` when they
    cover the segments, else consecutive segments of one limb from one stance (a shift
    joins the move after it)."""
    if plan.moves and all(m.segments is not None for m in plan.moves):
        covered = sorted(i for m in plan.moves for i in range(m.segments[0], m.segments[1] + 1))
        if covered == list(range(len(plan.segments))):
            return [(m.limb, m.segments[0], m.segments[1]) for m in plan.moves]
    moves: list[tuple[str | None, int, int]] = []
    first = 0
    for index, segment in enumerate(plan.segments):
        following = plan.segments[index + 1] if index + 1 < len(plan.segments) else None
        if segment.moving_limb is None:
            continue  # a shift joins the next segment's move
        if following is not None and (following.moving_limb == segment.moving_limb
                                      and following.stance == segment.stance):
            continue
        moves.append((segment.moving_limb, first, index))
        first = index + 1
    if first < len(plan.segments):  # trailing shifts: a move without a limb
        moves.append((None, first, len(plan.segments) - 1))
    return moves


class _Timeline:
    """The plan's waypoints on the replay's clock, with the finger pauses inserted."""

    def __init__(self, scene, plan, settings: ReplaySettings) -> None:
        hands = [name for name, limb in scene.robot.limbs.items() if limb.is_hand]
        segments = plan.segments
        first = segments[0]
        start_stance = plan.stances[first.stance]
        state = {h: ("hold" if start_stance.holds[h] is not None
                     and not start_stance.holds[h].ground else "plan") for h in hands}
        #: hand -> the plan's finger values it closes around (shape (nq,) plan q to read)
        self.grasp_q: dict[str, list[tuple[float, np.ndarray]]] = {
            h: [(-math.inf, first.waypoints[0].q)] for h in hands
        }
        times: list[float] = []
        plan_times: list[float] = []
        qs: list[np.ndarray] = []
        phases: list[_Phase] = []
        clock = 0.0
        offset = 0.0  # replay time minus plan time
        w0 = first.waypoints[0]

        def hold(q: np.ndarray, plan_t: float, duration: float) -> None:
            nonlocal clock, offset
            times.extend([clock, clock + duration])
            plan_times.extend([plan_t, plan_t])
            qs.extend([q, q])
            clock += duration
            offset += duration

        start_support = _support(scene, start_stance)
        offset = -w0.t
        hold(w0.q, w0.t, settings.settle_time)
        phases.append(_Phase("settle", 0, 0.0, clock, start_support, dict(state)))
        for index, segment in enumerate(segments):
            support = _support(scene, segment.support)
            limb = segment.moving_limb
            if limb in hands and state[limb] == "hold":
                begin = clock
                hold(segment.waypoints[0].q, segment.waypoints[0].t, settings.finger_time)
                state[limb] = "open"
                phases.append(_Phase("open", index, begin, clock, support, dict(state)))
            begin = clock
            for waypoint in segment.waypoints:
                t = waypoint.t + offset
                if times and t < times[-1]:
                    t = times[-1]
                times.append(t)
                plan_times.append(waypoint.t)
                qs.append(waypoint.q)
            clock = times[-1]
            phases.append(_Phase("track", index, begin, clock, support, dict(state)))
            following = segments[index + 1] if index + 1 < len(segments) else None
            if limb in hands and state[limb] == "open" and (
                following is None or following.support.holds[limb] is not None
            ):
                # close around the plan's grasp: the first later waypoint that holds with it
                grasp = segment.waypoints[-1].q
                for later in segments[index + 1:]:
                    if later.support.holds[limb] is not None:
                        grasp = later.waypoints[0].q
                        break
                begin = clock
                last = segment.waypoints[-1]
                hold(last.q, last.t, settings.finger_time)
                state[limb] = "hold"
                self.grasp_q[limb].append((begin, grasp))
                phases.append(_Phase("close", index, begin, clock, support, dict(state)))
        last_segment = segments[-1]
        final = last_segment.support
        final_support = _support(scene, final)
        for limb, hold_ in last_segment.whitelist.items():
            if last_segment.kind == "place":
                final_support[limb] = _hold_name(scene, hold_)
        last = last_segment.waypoints[-1]
        begin = clock
        hold(last.q, last.t, settings.final_hold)
        phases.append(_Phase("final", len(segments) - 1, begin, clock, final_support,
                             dict(state)))
        self.times = np.array(times)
        self.plan_times = np.array(plan_times)
        self.q = np.array(qs)
        self.phases = phases
        self.duration = clock

    def phase_at(self, t: float, hint: int) -> int:
        index = hint
        while index + 1 < len(self.phases) and t >= self.phases[index].end - 1e-12:
            index += 1
        return index

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(planned q, its time derivative over the interval, plan time) at replay time
        ``t``; the derivative's base part is left as a plain difference [1/s]."""
        times = self.times
        if t <= times[0]:
            return self.q[0], np.zeros(self.q.shape[1]), self.plan_times[0]
        if t >= times[-1]:
            return self.q[-1], np.zeros(self.q.shape[1]), self.plan_times[-1]
        k = int(np.searchsorted(times, t, side="right")) - 1
        span = times[k + 1] - times[k]
        if span <= 0:
            return self.q[k + 1], np.zeros(self.q.shape[1]), self.plan_times[k + 1]
        s = (t - times[k]) / span
        q = self.q[k] + s * (self.q[k + 1] - self.q[k])
        q[3:7] /= np.linalg.norm(q[3:7])
        rate = (self.q[k + 1] - self.q[k]) / span
        plan_t = self.plan_times[k] + s * (self.plan_times[k + 1] - self.plan_times[k])
        return q, rate, float(plan_t)

    def grasp(self, hand: str, t: float) -> np.ndarray:
        """The plan configuration whose finger values ``hand`` closes around at ``t``."""
        chosen = self.grasp_q[hand][0][1]
        for begin, q in self.grasp_q[hand]:
            if t >= begin - 1e-12:
                chosen = q
        return chosen


# -- the replay -----------------------------------------------------------------------------


def replay(
    scene,
    plan,
    *,
    settings: ReplaySettings | None = None,
    finger_torque: float | None = None,
    gui: bool = False,
    progress: Progress | None = None,
    video: str | Path | None = None,
    video_fps: float = 25.0,
    video_size: tuple[int, int] = (640, 480),
) -> ReplayResult:
    """Replay ``plan`` in PyBullet and judge every segment and move.

    Args:
        scene: The scene the plan was made in (checked against the plan's parameters);
            None loads the plan's own scene.
        plan: A ``planner.Plan`` (``rung.plan/1``).
        settings: Replay settings and thresholds (defaults: :class:`ReplaySettings`).
        finger_torque: Finger joint torque limit [N m]; default the robot file's.
        gui: Watch in a PyBullet GUI window, paced to real time.
        progress: Called as ``progress(done, total)`` with simulated seconds.
        video: Write an MP4 of the replay here (PyBullet's software renderer).
        video_fps: Frames per simulated second of the video.
        video_size: (width, height) of the video's frames [px].

    Raises:
        ReplayInputError: the plan does not belong to ``scene`` or a value is invalid.
    """
    from planner.plan_file import Plan

    if not isinstance(plan, Plan):
        raise ReplayInputError.for_field("plan", type(plan).__name__, "a planner.Plan")
    settings = ReplaySettings() if settings is None else settings
    if not isinstance(settings, ReplaySettings):
        raise ReplayInputError.for_field("settings", settings, "a ReplaySettings")
    if scene is None:
        scene = scene_of_plan(plan)
    else:
        check_plan_scene(scene, plan)
    nominal = scene.robot.limbs["left_hand"].finger_torque
    if finger_torque is None:
        torque = nominal
    else:
        if isinstance(finger_torque, bool) or not isinstance(finger_torque, (int, float)) or (
            not (math.isfinite(finger_torque) and finger_torque > 0)
        ):
            raise ReplayInputError.for_field("finger_torque", finger_torque,
                                             "a finite torque > 0 [N m]")
        torque = float(finger_torque)
    if video is not None:
        video = Path(video)
    grip = 1.0 if nominal == 0 else torque / nominal
    predicted_at_torque = predicted_ratios(plan, grip)
    low_friction = predicted_ratios(plan, grip, settings.friction_check)
    runner = _Runner(scene, plan, settings, torque, gui, progress, video, video_fps,
                     video_size)
    try:
        return runner.run((predicted_at_torque, low_friction), grip)
    finally:
        runner.close()


class _Runner:
    """One replay: the simulation, the timeline and the checks (used by :func:`replay`)."""

    def __init__(self, scene, plan, settings, torque, gui, progress, video, fps, size):
        from sim.physics import Simulation

        self.scene = scene
        self.plan = plan
        self.settings = settings
        self.torque = torque
        self.gui = gui
        self.progress = progress
        self.timeline = _Timeline(scene, plan, settings)
        robot = scene.robot
        self.hands = [name for name, limb in robot.limbs.items() if limb.is_hand]
        q0 = plan.segments[0].waypoints[0].q
        self.q_index = {name: 7 + k for k, name in enumerate(plan.joint_names)}
        # the plan's q in the scene's pinocchio layout
        self.to_scene = np.array(list(range(7)) + [self.q_index[n] for n in robot.joint_names])
        self.simulation = Simulation(scene, q0[self.to_scene], settings=settings.physics,
                                     gui=gui, finger_torque=torque,
                                     closing_limbs=())
        self.recorder = None
        try:
            sim = self.simulation
            servo = sim.servo_joints
            self.servo_plan = np.array([self.q_index[n] for n in servo])
            fingers = {j: limb.name for limb in robot.limbs.values() for f in limb.fingers
                       for j in f}
            self.finger_slots = {h: np.array([i for i, n in enumerate(servo)
                                              if fingers.get(n) == h]) for h in self.hands}
            self.body = np.array([i for i, n in enumerate(servo) if n not in fingers])
            self.joints = tuple(servo[i] for i in self.body)
            self.joint_limb = {}
            for limb in robot.limbs.values():
                for joint in _chain_joints(scene, limb.pad_frame):
                    self.joint_limb.setdefault(joint, limb.name)
            model = scene.model
            lower = np.array([model.lowerPositionLimit[robot.joint_q_index(n)] for n in servo])
            upper = np.array([model.upperPositionLimit[robot.joint_q_index(n)] for n in servo])
            self.lower, self.upper = lower, upper
            self.pads = {name: _PadReader(scene, sim, limb.pad_frame)
                         for name, limb in robot.limbs.items()}
            self.data = model.createData()
            self.pad_ids = {name: scene.frame_id(limb.pad_frame)
                            for name, limb in robot.limbs.items()}
            from sim.engine_contacts import TOUCH_DISTANCE, owners

            self.owners = owners(scene)
            self.world_names = {body: name for name, body in sim.loaded.world.items()}
            self.index_link = {index: name for name, index in sim.loaded.links.items()}
            self.touch_distance = TOUCH_DISTANCE
            self.links_of = {name: set(limb.contact_links) for name, limb in robot.limbs.items()}
            if video is not None:
                from sim.replay_video import VideoRecorder

                self.recorder = VideoRecorder(scene, sim, video, fps=fps, size=size)
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        if self.recorder is not None:
            self.recorder.close()
            self.recorder = None
        self.simulation.close()

    # -- control ---------------------------------------------------------------------------

    def _targets(self, t: float, phase: _Phase) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                       float]:
        q, rate, plan_t = self.timeline.sample(t)
        targets = q[self.servo_plan].copy()
        velocities = rate[self.servo_plan].copy()
        squeeze = self.settings.grasp_squeeze
        for hand, slots in self.finger_slots.items():
            if not len(slots):
                continue
            mode = phase.hands.get(hand, "plan")
            if mode == "hold":
                grasp = self.timeline.grasp(hand, t)[self.servo_plan[slots]]
                targets[slots] = np.minimum(grasp + squeeze, self.upper[slots])
                velocities[slots] = 0.0
            elif mode == "open":
                targets[slots] = self.lower[slots]
                velocities[slots] = 0.0
        return q, targets, velocities, plan_t

    # -- the loop --------------------------------------------------------------------------

    def run(self, predictions, grip: float) -> ReplayResult:
        from sim.hold import online_strength_ratio

        sim = self.simulation
        physics = self.settings.physics
        dt = physics.time_step
        timeline = self.timeline
        pin_steps = max(0, round(physics.pin_time / dt))
        total_steps = pin_steps + math.ceil(timeline.duration / dt - 1e-9)
        samples: list[ReplaySample] = []
        failure: ReplayFailure | None = None
        stop_at = math.inf
        away_since: dict[str, float] = {}
        tracking_since: float | None = None
        phase_index = 0
        steps = 0
        wall_start = time.perf_counter()
        phase0 = timeline.phases[0]
        _, targets0, _, _ = self._targets(0.0, phase0)
        while steps < total_steps:
            if steps < pin_steps:
                t = (steps - pin_steps) * dt  # negative while pinned
                sim.track(targets0)
            else:
                if sim.pinned:
                    sim.release()
                t = (steps - pin_steps) * dt
                phase_index = timeline.phase_at(t, phase_index)
                _, targets, velocities, _ = self._targets(t, timeline.phases[phase_index])
                sim.track(targets, velocities)
            sim.step()
            steps += 1
            t_after = (steps - pin_steps) * dt
            if self.recorder is not None:
                self.recorder.maybe_capture(t_after + physics.pin_time)
            if self.gui:
                _pace(wall_start, steps * dt)
            if steps % physics.sample_every and steps != total_steps:
                continue
            if self.progress is not None:
                self.progress(steps * dt, total_steps * dt)
            if steps <= pin_steps:
                continue
            phase_index = timeline.phase_at(t_after, phase_index)
            phase = timeline.phases[phase_index]
            sample = self._sample(t_after, phase, online_strength_ratio)
            samples.append(sample)
            if failure is None:
                failure, away_since, tracking_since = self._check(
                    sample, phase, away_since, tracking_since)
                if failure is not None:
                    logger.info("replay: %s", failure.reason)
                    stop_at = t_after + self.settings.after_failure
            if t_after >= stop_at - 1e-12 or sample.base_error > physics.fall_limit:
                break
        wall = time.perf_counter() - wall_start
        simulated = max(0.0, (steps - pin_steps) * dt)
        return self._result(samples, failure, predictions, grip, wall, simulated,
                            steps)

    def _sample(self, t: float, phase: _Phase, online_strength_ratio) -> ReplaySample:
        sim = self.simulation
        scene = self.scene
        q_plan, _, plan_t = self.timeline.sample(t)
        measured = sim.joint_positions()
        errors = np.abs(measured[self.body] - q_plan[self.servo_plan[self.body]])
        T_base = sim.base_pose()
        base_error = float(np.linalg.norm(T_base[:3, 3] - q_plan[:3]))
        R_plan = _rotation_xyzw(q_plan[3:7])
        cos = (np.trace(R_plan.T @ T_base[:3, :3]) - 1.0) / 2.0
        base_angle = float(math.acos(max(-1.0, min(1.0, cos))))
        points = sim.contacts()
        touching: dict[str, set[str]] = {limb: set() for limb in self.links_of}
        body: set[str] = set()
        for point in points:
            if point.distance > self.touch_distance:
                continue
            owner = self.owners.get(point.link)
            if owner is None:
                body.add(f"{point.link}:{point.world_object}")
            else:
                touching[owner[0]].add(point.world_object)
        import pinocchio as pin

        pin.framesForwardKinematics(scene.model, self.data, q_plan[self.to_scene])
        pad_errors = {}
        for limb in phase.support:
            planned = self.data.oMf[self.pad_ids[limb]].translation
            pad_errors[limb] = float(np.linalg.norm(self.pads[limb].position() - planned))
        ratio = online_strength_ratio(scene, sim, points)
        forces, friction_use = self._forces()
        return ReplaySample(
            time=round(t, 9), plan_time=plan_t, segment=phase.segment, phase=phase.name,
            base_error=base_error, base_angle_error=base_angle, joint_errors=errors,
            strength_ratio=ratio,
            touching={limb: tuple(sorted(v)) for limb, v in touching.items()},
            body_contacts=tuple(sorted(body)), pad_errors=pad_errors, forces=forces,
            friction_use=friction_use,
        )

    def _forces(self) -> tuple[dict[str, tuple[float, float]], dict[str, float]]:
        """Per limb: the engine's summed normal and friction forces on its contact links,
        and the largest friction use |f_t| / (mu f_n) of a loaded point."""
        import pybullet

        sim = self.simulation
        friction = self.scene.config.friction
        normal: dict[str, float] = {}
        tangential: dict[str, np.ndarray] = {}
        use: dict[str, float] = {}
        names = sim.loaded.links
        index_link = self.index_link
        for point in pybullet.getContactPoints(bodyA=sim.loaded.robot,
                                               physicsClientId=sim.client):
            world = self.world_names.get(point[2])
            owner = self.owners.get(index_link.get(point[3], ""))
            if world is None or owner is None or point[9] <= 0.0:
                continue
            limb = owner[0]
            f_t = point[10] * np.asarray(point[11]) + point[12] * np.asarray(point[13])
            normal[limb] = normal.get(limb, 0.0) + float(point[9])
            tangential[limb] = tangential.get(limb, np.zeros(3)) + f_t
            mu = friction.ground if world == "ground" else friction.rungs
            if point[9] > 1.0 and mu > 0:  # points under 1 N are settling noise
                use[limb] = max(use.get(limb, 0.0),
                                float(np.linalg.norm(f_t)) / (mu * float(point[9])))
        del names
        forces = {limb: (normal[limb], float(np.linalg.norm(tangential[limb])))
                  for limb in normal}
        return forces, use

    def _check(self, sample: ReplaySample, phase: _Phase, away_since, tracking_since):
        physics = self.settings.physics
        t = sample.time
        moves = self._move_of_segment()

        def failed(kind, limb, reason, value, limit) -> ReplayFailure:
            return ReplayFailure(kind=kind, time=t, plan_time=sample.plan_time,
                                 segment=phase.segment, move=moves.get(phase.segment),
                                 phase=phase.name, limb=limb, reason=reason,
                                 value=float(value), limit=float(limit))

        where = self._where(phase)
        away = {limb: since for limb, since in away_since.items() if limb in phase.support}
        for limb, hold in phase.support.items():
            if hold in sample.touching.get(limb, ()):
                away.pop(limb, None)
                continue
            since = away.setdefault(limb, t)
            if t - since >= physics.lost_after - 1e-9:
                return failed("lost_hold", limb,
                              f"{limb} lost its hold {hold} at {since:.3f} s ({where}): it "
                              f"touched nothing of it for {t - since:.3f} s",
                              t - since, physics.lost_after), away, tracking_since
        for limb, error in sample.pad_errors.items():
            if error > physics.slip_distance:
                return failed("slipped", limb,
                              f"{limb} slipped {error * 100:.1f} cm from its planned place "
                              f"on {phase.support[limb]} at {t:.3f} s ({where})",
                              error, physics.slip_distance), away, tracking_since
        if sample.base_error > physics.drift_limit:
            return failed("fell", None,
                          f"the base fell {sample.base_error * 100:.1f} cm from the plan's at "
                          f"{t:.3f} s ({where})",
                          sample.base_error, physics.drift_limit), away, tracking_since
        joint = int(np.argmax(sample.joint_errors)) if len(sample.joint_errors) else 0
        off_joint = sample.joint_error > self.settings.joint_error_limit
        off_base = sample.base_angle_error > self.settings.base_angle_limit
        if off_joint or off_base:
            tracking_since = t if tracking_since is None else tracking_since
            if t - tracking_since >= self.settings.tracking_after - 1e-9:
                if off_joint:
                    name = self.joints[joint]
                    return failed("tracking", self.joint_limb.get(name),
                                  f"joint {name} tracked {sample.joint_error:.3f} rad off the "
                                  f"plan for {t - tracking_since:.3f} s from "
                                  f"{tracking_since:.3f} s ({where})",
                                  sample.joint_error, self.settings.joint_error_limit), \
                        away, tracking_since
                return failed("tracking", None,
                              f"the base turned {sample.base_angle_error:.3f} rad off the "
                              f"plan for {t - tracking_since:.3f} s ({where})",
                              sample.base_angle_error, self.settings.base_angle_limit), \
                    away, tracking_since
        else:
            tracking_since = None
        return None, away, tracking_since

    def _move_of_segment(self) -> dict[int, int]:
        if not hasattr(self, "_move_table"):
            self._move_list = _moves(self.plan)
            self._move_table = {i: k for k, (_, a, b) in enumerate(self._move_list)
                                for i in range(a, b + 1)}
        return self._move_table

    def _where(self, phase: _Phase) -> str:
        segment = self.plan.segments[phase.segment]
        move = self._move_of_segment().get(phase.segment)
        limb = segment.moving_limb or "no limb"
        text = f"segment {phase.segment} ({segment.kind} of {limb}"
        text += f", move {move})" if move is not None else ")"
        return text if phase.name == "track" else f"{text}, {phase.name} phase"

    def _result(self, samples, failure, predictions, grip, wall, simulated, steps):
        predicted_at_torque, low_friction = predictions
        plan = self.plan
        moves_table = self._move_of_segment()
        by_segment: dict[int, list[ReplaySample]] = {}
        for sample in samples:
            by_segment.setdefault(sample.segment, []).append(sample)
        spans: dict[int, list[float]] = {}
        for phase in self.timeline.phases:
            spans.setdefault(phase.segment, [phase.start, phase.end])
            spans[phase.segment][1] = phase.end
        end_time = samples[-1].time if samples else 0.0
        verdicts = []
        for index, segment in enumerate(plan.segments):
            own = by_segment.get(index, [])
            start, end = spans[index]
            if failure is not None and index > failure.segment:
                status, start, end = "not_run", None, None
            elif failure is not None and index == failure.segment:
                status, end = "failed", min(end, end_time)
            else:
                status = "completed"
            ratios = [s.strength_ratio for s in own if not math.isnan(s.strength_ratio)]
            worst = max(own, key=lambda s: s.joint_error, default=None)
            verdicts.append(SegmentVerdict(
                index=index, kind=segment.kind, moving_limb=segment.moving_limb,
                move=moves_table.get(index), status=status,
                failure=failure if status == "failed" else None, start=start, end=end,
                predicted_ratio=max(w.strength_ratio for w in segment.waypoints),
                predicted_ratio_at_torque=max(predicted_at_torque[index]),
                predicted_ratio_low_friction=max(low_friction[index]),
                measured_ratio=max(ratios) if ratios else math.nan,
                measured_ratio_median=float(np.median(ratios)) if ratios else math.nan,
                max_joint_error=worst.joint_error if worst else 0.0,
                worst_joint=self.joints[int(np.argmax(worst.joint_errors))]
                if worst is not None and len(worst.joint_errors) else None,
                max_base_error=max((s.base_error for s in own), default=0.0),
            ))
        move_verdicts = []
        for k, (limb, first, last) in enumerate(self._move_list):
            parts = verdicts[first:last + 1]
            statuses = {v.status for v in parts}
            status = ("failed" if "failed" in statuses else
                      "not_run" if statuses == {"not_run"} else
                      "completed" if statuses == {"completed"} else "failed")
            measured = [v.measured_ratio for v in parts if not math.isnan(v.measured_ratio)]
            move_verdicts.append(MoveVerdict(
                index=k, limb=limb, segments=(first, last), status=status,
                failure=failure if status == "failed" else None,
                predicted_ratio=max(v.predicted_ratio for v in parts),
                predicted_ratio_at_torque=max(v.predicted_ratio_at_torque for v in parts),
                predicted_ratio_low_friction=max(v.predicted_ratio_low_friction for v in parts),
                measured_ratio=max(measured) if measured else math.nan,
            ))
        completed = failure is None and bool(samples) and (
            samples[-1].time >= self.timeline.duration - 1e-6)
        if completed:
            reason = (f"completed: {len(plan.segments)} segments of {len(move_verdicts)} "
                      f"moves and the final stance held {self.settings.final_hold:g} s")
        elif failure is not None:
            reason = f"{failure.kind.replace('_', ' ')}: {failure.reason}"
        else:
            reason = "stopped before the end of the plan"
        return ReplayResult(
            completed=completed, reason=reason, failure=failure, segments=tuple(verdicts),
            moves=tuple(move_verdicts), samples=tuple(samples), joints=self.joints,
            settings=self.settings, finger_torque=self.torque, grip=grip,
            friction=dict(getattr(self.simulation, "friction", {}) or {}),
            plan_duration=plan.duration, simulated_time=simulated, wall_time=wall,
            steps=steps,
        )


def _pace(wall_start: float, simulated: float) -> None:
    """Sleep until the wall clock has caught up with ``simulated`` seconds (GUI only)."""
    ahead = simulated - (time.perf_counter() - wall_start)
    if ahead > 0.002:
        time.sleep(ahead)


def _rotation_xyzw(quaternion: np.ndarray) -> np.ndarray:
    x, y, z, w = quaternion / np.linalg.norm(quaternion)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _chain_joints(scene, frame: str) -> list[str]:
    """Names of the joints from the base to ``frame``."""
    model = scene.model
    joint = int(model.frames[scene.frame_id(frame)].parentJoint)
    names = []
    while joint > 1:  # 0 is the universe, 1 the floating base
        names.append(model.names[joint])
        joint = int(model.parents[joint])
    return names


class _PadReader:
    """World position of a pad frame in the simulation: the PyBullet pose of the nearest
    link PyBullet has, times the fixed link-to-pad offset from pinocchio."""

    def __init__(self, scene, simulation, pad_frame: str) -> None:
        links = simulation.loaded.links
        link = pad_frame
        while link not in links:
            link = scene.model.frames[scene.model.frames[scene.frame_id(link)].parentFrame].name
        q0 = simulation.q0
        self.T_link_pad = np.linalg.inv(scene.frame_pose(q0, link)) @ scene.frame_pose(
            q0, pad_frame)
        self.link = link
        self.simulation = simulation

    def position(self) -> np.ndarray:
        import pybullet

        loaded = self.simulation.loaded
        state = pybullet.getLinkState(loaded.robot, loaded.links[self.link],
                                      computeForwardKinematics=True,
                                      physicsClientId=self.simulation.client)
        T_world_link = np.eye(4)
        T_world_link[:3, :3] = np.reshape(pybullet.getMatrixFromQuaternion(state[5]), (3, 3))
        T_world_link[:3, 3] = state[4]
        return (T_world_link @ self.T_link_pad)[:3, 3]
