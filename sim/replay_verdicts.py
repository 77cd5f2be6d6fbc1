"""What a replay reports: its settings and thresholds, samples, and verdicts per segment,
move and plan (frozen dataclasses; see :mod:`sim.replay`)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from sim.contact_loads import LOAD_SHARINGS
from sim.errors import SimError, SimInputError
from sim.settings import SimSettings
from stability.errors import InputError

#: What a failed replay ran into, most specific first.
FAILURE_KINDS = ("lost_hold", "slipped", "fell", "tracking")
#: Phases of a segment's replay.
PHASES = ("pinned", "settle", "unload", "open", "track", "close", "load", "final")
#: How the replay drives the body joints (see :class:`ReplaySettings`).
CONTROLS = ("position", "force")
#: Largest start offset of a replay [m]: a draw of rounding, not a different start.
MAX_START_OFFSET = 1e-6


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
        grasp_gap: Holding fingers close by the paper's bisection, each finger joint until its
            phalanges are this far from the rung at the plan's hand pose [m] (0: touching,
            no preload; lp's model, each phalanx up to tau_f / L_f once loaded); None keeps
            the plan's finger values (the IK closes to 1 mm).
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
        guarded_place: A placing limb stops at touch-down: once it touches its new hold,
            its own joints keep the targets they had until the place ends, so servo sag
            under three-point support does not become a push that lifts the body off its
            other holds (measured: without it the planner's first move ended with both
            hands rocking off rung 4).
        place_blend: After a guarded place, that offset from the plan fades to zero over
            this long [s], so the placed limb takes its planned share of the load before
            the next limb lets go (measured: kept for good, the placed foot carried nothing
            and slipped when the other foot lifted).
        loaded_limb: A limb's friction use is measured when it presses with at least this
            share of the robot's weight [-]: a lightly touching limb's ratio is noise.
        control: "force" (default): the hips and shoulders (the joints heavy enough for a
            stiff torque loop at 1 ms) are torque-controlled to command the plan's contact
            forces, the other joints stay on their servos (:mod:`sim.force_control`);
            "position": every joint on PyBullet's stiff position servos, and the engine's
            solver shares the load between the holds (measured on the default climb: 8 of
            14 moves alone complete, 11 of 14 with "force").
        load_time: Force control only: where the supporting limbs change, the commanded
            load moves from the old support's share to the new one's over this long,
            while every limb of both holds [s].
        control_saturation: Force control only: a joint's PD alone reaches its torque limit
            at this tracking error [rad]. The PD also turns tracking errors into contact
            forces the plan did not ask for (at 0.05 rad a hip's 4000 N m/rad makes a few
            mrad tens of newtons at a foot). Measured with 0.2 and ``foot_servo_share``
            0.01 (docs/replay-log.md): on v5's seed-4 plan of ``rung bench replay`` the
            force gap's median per move fell from 10-40 N to 4-28 N and the climb completed,
            but over the bench's 16 climbs of plan seeds 1-2, 11 completed against 14 at
            0.05 and full servos (hands slid instead), so 0.05 stays.
        control_bandwidth: Force control only: highest natural frequency of a joint's PD on
            its own inertia [rad/s]; a joint that would be faster stays on its servo
            (measured at 1 ms steps: with 300 a released four-point stance stayed within
            0.5 mm; with 100 no joint of the humanoid qualifies, and the replay is position
            control).
        control_damping: Force control only: damping ratio of the joint PD [-].
        load_sharing: Force control only: how the commanded contact loads are shared
            between the supports (:mod:`sim.contact_loads`): "widest_floor" (default), the
            largest normal-force margin in newtons on every palm and sole; "least_friction",
            no contact above the stance's friction need (measured on the default climb:
            in a left-hand swing it left a foot 2 N from sliding, and the foot slid).
        support_servo_share: Force control only: the joints too light for the torque loop
            (the ankles and wrists; in some poses knees, elbows, a hip's yaw) of every limb
            with a commanded load also get the feedforward torque, and their servos are
            bounded to this share of their torque limit, so that beyond it the commanded
            wrench, not the engine's solver, loads the limb; a moving limb's keep full servos
            (:mod:`sim.force_control`). None (default): full servos, no feedforward (bounded
            wrists chattered: measured 0.2-0.36 rad off the plan).
        foot_servo_share: Force control only: the same for the feet alone (their light
            joints: the ankles' roll, in some poses their pitch), overriding
            ``support_servo_share`` there. A sole touches a rung along a line, which
            carries no moment about the rung's axis, so the ankle's torque sets the foot's
            tangential force (1 N m is about 12 N with the ankle 8 cm above the sole), and a
            full servo leaves that torque to the engine's solver. None (default): full
            servos, no feedforward. Measured (docs/replay-log.md): 0.01 (2 N m on the
            humanoid's 200 N m ankles) with ``control_saturation`` 0.2 completed v5's
            seed-4 and v2's seed-3 plans, which fail with the defaults, but 11 of the
            bench's 16 climbs of plan seeds 1-2 against 14 with the defaults.
        start_offset: The robot starts with its base moved from the plan's first waypoint
            by a seeded draw (``start_offset_seed``) uniform within this distance on each
            axis [m], at most :data:`MAX_START_OFFSET` (0, the default: the plan's pose
            exactly). Replays of one plan are bit for bit the same only on processors with
            the same vector instructions (measured: with glibc's, numpy's and OpenBLAS's
            FMA and AVX paths switched off, a replay parted at its first sample by 3e-16 m and
            failed 1 s later); a few nanometres stand for that rounding, so replays with
            several seeds tell a plan's outcome from one draw of it.
        start_offset_seed: Seed of the start offset's draw.
    """

    physics: SimSettings = field(default_factory=SimSettings)
    settle_time: float = 0.2
    finger_time: float = 0.3
    grasp_gap: float | None = 0.0
    grasp_squeeze: float = 0.0
    final_hold: float = 1.0
    joint_error_limit: float = 0.2
    base_angle_limit: float = 0.1
    tracking_after: float = 0.1
    after_failure: float = 0.5
    guarded_place: bool = True
    place_blend: float = 0.5
    loaded_limb: float = 0.05
    control: str = "force"
    load_time: float = 0.5
    control_saturation: float = 0.05
    control_bandwidth: float = 300.0
    control_damping: float = 1.0
    load_sharing: str = "widest_floor"
    support_servo_share: float | None = None
    foot_servo_share: float | None = None
    start_offset: float = 0.0
    start_offset_seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.physics, SimSettings):
            raise ReplayInputError.for_field("physics", self.physics, "a SimSettings")
        if self.control not in CONTROLS:
            raise ReplayInputError.for_field("ReplaySettings.control", self.control,
                                             f"one of {', '.join(CONTROLS)}")
        for name in ("control_saturation", "control_bandwidth", "control_damping"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(value) and value > 0
            ):
                raise ReplayInputError.for_field(f"ReplaySettings.{name}", value,
                                                 "a finite number > 0 [rad/s or -]")
        for name in ("settle_time", "finger_time", "final_hold", "tracking_after",
                     "after_failure", "grasp_squeeze", "place_blend", "load_time"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(value) and value >= 0
            ):
                raise ReplayInputError.for_field(f"ReplaySettings.{name}", value,
                                                 "a finite number >= 0 [s or rad]")
        if self.grasp_gap is not None and (
            isinstance(self.grasp_gap, bool) or not isinstance(self.grasp_gap, (int, float))
            or not (math.isfinite(self.grasp_gap) and 0 <= self.grasp_gap <= 0.02)
        ):
            raise ReplayInputError.for_field("ReplaySettings.grasp_gap", self.grasp_gap,
                                             "None or a gap in [0, 0.02] [m]")
        for name in ("support_servo_share", "foot_servo_share"):
            share = getattr(self, name)
            if share is not None and (
                isinstance(share, bool) or not isinstance(share, (int, float))
                or not (math.isfinite(share) and 0.0 < share <= 1.0)
            ):
                raise ReplayInputError.for_field(f"ReplaySettings.{name}", share,
                                                 "None or a share of the torque limit in (0, 1]")
        if self.load_sharing not in LOAD_SHARINGS:
            raise ReplayInputError.for_field("ReplaySettings.load_sharing", self.load_sharing,
                                             f"one of {', '.join(LOAD_SHARINGS)}")
        if not isinstance(self.guarded_place, bool):
            raise ReplayInputError.for_field("ReplaySettings.guarded_place",
                                             self.guarded_place, "true or false")
        if isinstance(self.loaded_limb, bool) or not isinstance(
            self.loaded_limb, (int, float)) or not 0.0 <= self.loaded_limb < 1.0:
            raise ReplayInputError.for_field("ReplaySettings.loaded_limb", self.loaded_limb,
                                             "a share of the weight in [0, 1) [-]")
        for name in ("joint_error_limit", "base_angle_limit"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ReplayInputError.for_field(f"ReplaySettings.{name}", value,
                                                 "a number > 0 [rad]")
        offset = self.start_offset
        if isinstance(offset, bool) or not isinstance(offset, (int, float)) or not (
                0.0 <= offset <= MAX_START_OFFSET):
            raise ReplayInputError.for_field("ReplaySettings.start_offset", offset,
                                             f"a distance in [0, {MAX_START_OFFSET:g}] [m]")
        seed = self.start_offset_seed
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ReplayInputError.for_field("ReplaySettings.start_offset_seed", seed,
                                             "an integer >= 0")

    def start_shift(self) -> np.ndarray:
        """The base's offset from the plan's first waypoint, shape (3,) [m] (zeros when
        :attr:`start_offset` is 0)."""
        if not self.start_offset:
            return np.zeros(3)
        rng = np.random.default_rng(self.start_offset_seed)
        return rng.uniform(-self.start_offset, self.start_offset, 3)

    def to_dict(self) -> dict:
        return {
            "physics": self.physics.to_dict(),
            "settle_time": self.settle_time,
            "finger_time": self.finger_time,
            "grasp_gap": self.grasp_gap,
            "grasp_squeeze": self.grasp_squeeze,
            "final_hold": self.final_hold,
            "joint_error_limit": self.joint_error_limit,
            "base_angle_limit": self.base_angle_limit,
            "tracking_after": self.tracking_after,
            "after_failure": self.after_failure,
            "guarded_place": self.guarded_place,
            "place_blend": self.place_blend,
            "loaded_limb": self.loaded_limb,
            "control": self.control,
            "load_time": self.load_time,
            "control_saturation": self.control_saturation,
            "control_bandwidth": self.control_bandwidth,
            "control_damping": self.control_damping,
            "load_sharing": self.load_sharing,
            "support_servo_share": self.support_servo_share,
            "foot_servo_share": self.foot_servo_share,
            "start_offset": self.start_offset,
            "start_offset_seed": self.start_offset_seed,
        }

    def describe(self) -> list[tuple[str, str, str]]:
        """(name, value with unit, reason) of every setting, for a report's table."""
        p = self.physics
        return [
            ("time_step", f"{p.time_step * 1e3:g} ms", "the paper's ODE setup used 1 ms"),
            ("solver_iterations", f"{p.solver_iterations}",
             "per-step budget (contact forces not fully converged: see the README)"),
            ("control_rate", "every step", "servo targets interpolated at every physics step"),
            ("control", self.control,
             "stiff position servos" if self.control == "position"
             else "torque control commanding the plan's contact forces"),
            ("pin_time", f"{p.pin_time:g} s", "servos and fingers settle while pinned"),
            ("settle_time", f"{self.settle_time:g} s",
             "contacts settle after release before the plan's clock starts"),
            ("finger_time", f"{self.finger_time:g} s",
             "fingers open or close while the arm holds still"),
            ("grasp_gap", "plan's" if self.grasp_gap is None else f"{self.grasp_gap * 1e3:g} mm",
             "fingers bisected to this gap from the rung (the paper's closing)"),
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
            ("guarded_place", "on" if self.guarded_place else "off",
             "a placing limb stops where it touches its hold"),
            ("place_blend", f"{self.place_blend:g} s",
             "then presses onto it as planned, the offset fading over this"),
            ("loaded_limb", f"{100 * self.loaded_limb:g} % of weight",
             "friction use is measured on limbs pressing at least this hard"),
            *([("load_time", f"{self.load_time:g} s",
                "the commanded load moves between supports over this"),
               ("control_saturation", f"{self.control_saturation:g} rad",
                "a joint's PD alone reaches its torque limit at this error"),
               ("control_bandwidth", f"{self.control_bandwidth:g} rad/s",
                "highest PD natural frequency on a joint's own inertia"),
               ("control_damping", f"{self.control_damping:g}", "joint PD damping ratio"),
               ("load_sharing", self.load_sharing,
                "widest newton margin on every palm and sole" if
                self.load_sharing == "widest_floor" else "no contact above the friction need"),
               ("support_servo_share", "off" if self.support_servo_share is None
                else f"{self.support_servo_share:g} of the limit",
                "full servos on the hands' light joints" if self.support_servo_share is None
                else "supporting limbs' light joints: feedforward, servos bounded to this"),
               ("foot_servo_share", "off" if self.foot_servo_share is None
                else f"{self.foot_servo_share:g} of the limit",
                "full servos on the ankles" if self.foot_servo_share is None
                else "supporting feet's light joints: feedforward, servos bounded to this")]
              if self.control == "force" else []),
            ("start_offset", "none" if not self.start_offset else
             f"{self.start_offset:g} m, seed {self.start_offset_seed}",
             "the plan's first pose exactly" if not self.start_offset
             else "the base starts this far off on each axis at most (a draw of rounding)"),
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
        slid_segment: For ``slipped``, the segment in which the pad moved furthest from its
            planned place (:func:`largest_slide`): a pad can creep past the slip distance
            long after it slid (None for the other kinds).
        slid_move: That segment's move (None when the plan has none for it).
        slid_distance: How far the pad moved from its planned place in that segment [m].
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
    slid_segment: int | None = None
    slid_move: int | None = None
    slid_distance: float | None = None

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
            "limit": self.limit, "slid_segment": self.slid_segment,
            "slid_move": self.slid_move, "slid_distance": self.slid_distance,
        }


def largest_slide(samples, limb: str) -> tuple[int, float] | None:
    """The segment in which ``limb``'s pad moved furthest from its planned place, and how far
    [m]: each segment gets the change of the pad's distance from the plan's between
    consecutive samples of the limb's support (a sample without the limb in the support ends
    a run; the next hold's first sample starts a new one), summed; the largest sum wins (the
    earliest among equals). None when no two consecutive samples have the limb."""
    growth: dict[int, float] = {}
    previous = None
    for sample in samples:
        error = sample.pad_errors.get(limb)
        if error is None:
            previous = None
            continue
        if previous is not None:
            growth[sample.segment] = growth.get(sample.segment, 0.0) + error - previous
        previous = error
    if not growth:
        return None
    segment = max(growth, key=growth.__getitem__)
    return segment, growth[segment]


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
        friction_use: Limb -> |summed friction| / (mu summed normal force) of its contact
            points, for a limb pressing with at least ``ReplaySettings.loaded_limb`` of the
            weight [-] (1: the limb slides).
        engine_forces: Limb -> the summed contact force the engine applied on its contact
            links (normal and friction), on the robot, world frame, shape (3,) [N].
        commanded_forces: Limb -> the contact force force control commanded it at the last
            control step, on the robot, world frame, shape (3,) [N] (empty under position
            control, and for a limb without a commanded load).
        com: The simulated whole-body CoM, shape (3,) [m] (None: not recorded).
        plan_com: The plan's CoM at :attr:`plan_time`, shape (3,) [m] (None: not recorded).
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
    com: np.ndarray | None = None
    plan_com: np.ndarray | None = None
    engine_forces: Mapping[str, np.ndarray] = field(default_factory=dict)
    commanded_forces: Mapping[str, np.ndarray] = field(default_factory=dict)

    @property
    def joint_error(self) -> float:
        """Largest body joint tracking error [rad]."""
        return float(np.max(self.joint_errors)) if len(self.joint_errors) else 0.0

    def force_gaps(self) -> dict[str, float]:
        """Supporting limb with a commanded force -> |engine force - commanded force| [N]
        (a limb the engine does not touch counts its whole command)."""
        gaps = {}
        for limb, commanded in self.commanded_forces.items():
            if limb in self.pad_errors:
                applied = self.engine_forces.get(limb, np.zeros(3))
                gaps[limb] = float(np.linalg.norm(applied - commanded))
        return gaps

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
            "com": None if self.com is None else self.com.tolist(),
            "plan_com": None if self.plan_com is None else self.plan_com.tolist(),
            "engine_forces": {limb: f.tolist() for limb, f in self.engine_forces.items()},
            "commanded_forces": {limb: f.tolist() for limb, f in self.commanded_forces.items()},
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
        friction_need: Largest least share of its friction a waypoint's support needs
            (:func:`stability.least_friction_scale` of the plan's contacts at the replay's
            finger torque) [-]: 1 means the plan uses all of it, inf that it does not hold.
        torque_need: Largest least share of the body joints' torque limits with which a
            waypoint's support holds it statically (:func:`planner.torque.torque_need` of
            the plan's contacts at the replay's finger torque, every fifth waypoint and the
            last) [-]: above 1 the joints cannot hold the posture however the load is shared;
            ``torque_joint`` names the joint.
        measured_ratio: Largest online ``lp`` ratio of the engine's contacts during it [-]
            (NaN when none was sampled).
        friction_used: Largest friction use of a supporting limb in the engine during it
            (:attr:`ReplaySample.friction_use`) [-] (NaN when none was sampled).
        measured_ratio_median: Median of those [-].
        max_joint_error: Largest body joint tracking error [rad] and ``worst_joint`` its name.
        max_base_error: Largest base position error [m].
        force_gap: Largest distance between the contact force the engine applied on a
            supporting limb and the one force control commanded it
            (:meth:`ReplaySample.force_gaps`) [N], ``force_gap_limb`` that limb (NaN and None
            under position control, which commands no force); the peak, touch-downs included.
        force_gap_median: Median over its samples of their largest force gap [N] (NaN under
            position control).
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
    friction_need: float
    measured_ratio: float
    measured_ratio_median: float
    friction_used: float
    max_joint_error: float
    worst_joint: str | None
    max_base_error: float
    torque_need: float = math.nan
    torque_joint: str | None = None
    force_gap: float = math.nan
    force_gap_limb: str | None = None
    force_gap_median: float = math.nan

    def to_dict(self) -> dict:
        return {
            "index": self.index, "kind": self.kind, "moving_limb": self.moving_limb,
            "move": self.move, "status": self.status,
            "failure": None if self.failure is None else self.failure.to_dict(),
            "start": self.start, "end": self.end,
            "predicted_ratio": _ratio_json(self.predicted_ratio),
            "predicted_ratio_at_torque": _ratio_json(self.predicted_ratio_at_torque),
            "friction_need": _ratio_json(self.friction_need),
            "measured_ratio": _ratio_json(self.measured_ratio),
            "measured_ratio_median": _ratio_json(self.measured_ratio_median),
            "friction_used": _ratio_json(self.friction_used),
            "max_joint_error": self.max_joint_error, "worst_joint": self.worst_joint,
            "max_base_error": self.max_base_error,
            "torque_need": _ratio_json(self.torque_need), "torque_joint": self.torque_joint,
            "force_gap": _ratio_json(self.force_gap), "force_gap_limb": self.force_gap_limb,
            "force_gap_median": _ratio_json(self.force_gap_median),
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
        friction_need: Largest least share of its friction the plan's supports need [-].
        measured_ratio: Largest online ``lp`` ratio of the engine's contacts [-].
        friction_used: Largest friction use of a supporting limb in the engine [-].
        torque_need: Largest torque need of its segments [-], ``torque_joint`` its joint.
        force_gap: Largest force gap of its segments (:attr:`SegmentVerdict.force_gap`) [N],
            ``force_gap_limb`` its limb.
        force_gap_median: Median over its samples of their largest force gap [N].
    """

    index: int
    limb: str | None
    segments: tuple[int, int]
    status: str
    failure: ReplayFailure | None
    predicted_ratio: float
    predicted_ratio_at_torque: float
    friction_need: float
    measured_ratio: float
    friction_used: float
    torque_need: float = math.nan
    torque_joint: str | None = None
    force_gap: float = math.nan
    force_gap_limb: str | None = None
    force_gap_median: float = math.nan

    def to_dict(self) -> dict:
        return {
            "index": self.index, "limb": self.limb, "segments": list(self.segments),
            "status": self.status,
            "failure": None if self.failure is None else self.failure.to_dict(),
            "predicted_ratio": _ratio_json(self.predicted_ratio),
            "predicted_ratio_at_torque": _ratio_json(self.predicted_ratio_at_torque),
            "friction_need": _ratio_json(self.friction_need),
            "measured_ratio": _ratio_json(self.measured_ratio),
            "friction_used": _ratio_json(self.friction_used),
            "torque_need": _ratio_json(self.torque_need), "torque_joint": self.torque_joint,
            "force_gap": _ratio_json(self.force_gap), "force_gap_limb": self.force_gap_limb,
            "force_gap_median": _ratio_json(self.force_gap_median),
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
        gain_share: Force control only: the least share of its joint PD gains force control
            used, scaled down to keep the joints' coupled frequency within
            ``control_bandwidth`` [-] (1: never scaled; None: position control).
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
    gain_share: float | None = None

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
            "gain_share": self.gain_share,
        }
        if samples:
            data["samples"] = [s.to_dict() for s in self.samples]
        return data


def _ratio_json(ratio: float):
    if ratio is None or math.isnan(ratio):
        return None
    return ratio if math.isfinite(ratio) else "inf"
