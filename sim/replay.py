"""Replay a planned climb (``rung.plan/1``) in PyBullet, with a verdict per segment and move.

The plan meets a world it was not planned in. The robot starts pinned in the plan's first
waypoint (servos and the holding hands' fingers settle), the pin is released, and the joints
track the plan's time-parameterised waypoints, linearly interpolated at every physics step.
The base is not actuated: only the contacts hold and move it. By default
(``ReplaySettings.control = "force"``) the hips and shoulders are torque-controlled
(:mod:`sim.force_control`): gravity compensation, minus the Jacobian-transposed wrenches of
the plan's contact forces in the distribution that needs the least friction, plus a joint
PD; where the support changes, that commanded load moves from the old support's share to
the new one's over ``load_time`` before the limb lets go (and after it arrives). The other
joints, and every joint with ``control = "position"``, are torque-limited position servos
with velocity feed-forward (``foot_servo_share`` bounds a supporting foot's, off by default).

Fingers: a hand that leaves its hold opens its fingers (to their lower limits) first, while
the arm holds the segment's first waypoint for ``finger_time``; a hand that arrives closes
them for ``finger_time`` before the next segment loads it. A holding hand's fingers close by
the paper's bisection, each joint until its phalanges touch the rung (``grasp_gap``) at the
plan's hand pose, and hold there: no preload, each phalanx resisting up to its torque limit
once loaded, as ``lp`` models the grip (``grasp_squeeze`` presses past it instead). Those
pauses are inserted into the plan's clock; the plan's ``t`` is kept beside the replay's.

Placing: a placing limb stops where it touches its new hold (``guarded_place``), and that
offset from the plan fades over ``place_blend`` once the place ends, so servo sag under
three-point support neither lifts the body off its other holds nor leaves the placed limb
unloaded when the next one lets go.

At every sample (``sample_every`` physics steps) the replay reads the engine's contacts,
turns them into ``stability.Contact``s and evaluates them with ``lp`` at the simulated CoM
(as ``hold_pose`` does), and measures the tracking error of every body joint and of the
base, which limbs touch which world objects, and how far every supporting pad is from where
the plan has it. The first of these failures ends the segment, its move and the replay:

- ``lost_hold``: a supporting limb touched nothing of its hold for ``lost_after`` (except the
  limb an unload phase releases: once its load is off it may float clear of the rung, and
  the lift after it is planned on the support without it);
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
from pathlib import Path

import numpy as np

from sim.replay_timeline import FINAL_STANCE, Phase, Timeline, hold_name, plan_moves
from sim.replay_verdicts import (
    FAILURE_KINDS,
    PHASES,
    MoveVerdict,
    ReplayFailure,
    ReplayInputError,
    ReplayResult,
    ReplaySample,
    ReplaySettings,
    SegmentVerdict,
    largest_slide,
)

__all__ = [
    "FAILURE_KINDS",
    "PHASES",
    "MoveVerdict",
    "Progress",
    "ReplayFailure",
    "ReplayInputError",
    "ReplayResult",
    "ReplaySample",
    "ReplaySettings",
    "SegmentVerdict",
    "check_plan_scene",
    "move_plan",
    "predicted_ratios",
    "replay",
    "scene_of_plan",
]

logger = logging.getLogger(__name__)

#: Progress callback: (simulated time done [s], simulated time planned [s]).
Progress = Callable[[float, float], None]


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


def move_plan(plan, index: int):
    """The plan of move ``index`` alone (its segments, the same stances and scene), to replay
    each move of a climb from its own start, whatever happened to the moves before it.

    Raises:
        ReplayInputError: ``index`` is not a move of the plan.
    """
    from dataclasses import replace

    moves = plan_moves(plan)
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(moves):
        raise ReplayInputError.for_field("move", index, f"a move index 0..{len(moves) - 1}")
    _, first, last = moves[index]
    segments = plan.segments[first:last + 1]
    summary = ()
    if plan.moves and len(plan.moves) == len(moves):
        summary = (replace(plan.moves[index], segments=(0, last - first)),)
    return replace(plan, segments=segments, moves=summary, complete=True, failure=None)


# -- predictions ----------------------------------------------------------------------------


def predicted_ratios(plan, grip: float) -> list[list[float]]:
    """Per segment, per waypoint: ``lp`` strength ratio of the plan's own contacts at the
    plan's CoM, with the grip limits scaled by ``grip`` (Eq 7) and the segment's effector
    limits [-]."""
    from scenes import GRAVITY
    from stability import evaluate

    transform = _at_grip(grip)
    result = []
    for segment in plan.segments:
        ratios = []
        for waypoint in segment.waypoints:
            if not waypoint.contacts:
                ratios.append(math.inf)
                continue
            contacts, limits = transform(waypoint.contacts, segment.effector_limits)
            verdict = evaluate(contacts, waypoint.com, plan.mass, method="lp",
                               effector_limits=limits, gravity=(0.0, 0.0, -GRAVITY),
                               allow_unused_limits=True)
            ratios.append(verdict.strength_ratio)
        result.append(ratios)
    return result


def _at_grip(grip: float):
    """The contacts-and-limits transform that scales the grip limits by ``grip`` (Eq 7)."""
    from sim.limits import scale_limits

    return lambda contacts, limits: scale_limits(contacts, limits, finger=grip)


def friction_needs(plan, grip: float) -> list[float]:
    """Per segment: its friction need (:func:`planner.segment_friction_needs`) with the grip
    limits scaled by ``grip`` (Eq 7) [-]."""
    from planner import segment_friction_needs

    return segment_friction_needs(plan, _at_grip(grip))


def torque_needs(plan, scene, grip: float):
    """Per segment: its torque need (:func:`planner.torque.segment_torque_needs`, a
    :class:`planner.torque.TorqueNeed`) with the grip limits scaled by ``grip`` (Eq 7)."""
    from planner.torque import segment_torque_needs

    return segment_torque_needs(plan, scene, _at_grip(grip))


def _gap_peaks(samples) -> list[tuple[float, str]]:
    """Per sample with a commanded force: its largest force gap
    (:meth:`ReplaySample.force_gaps`) [N] and that limb."""
    return [max((gap, limb) for limb, gap in gaps.items())
            for gaps in map(ReplaySample.force_gaps, samples) if gaps]


def _largest_gap(peaks) -> tuple[float, str | None, float]:
    """The largest of the samples' gap ``peaks`` (:func:`_gap_peaks`) [N], its limb, and
    their median [N]; (NaN, None, NaN) when no sample has a commanded force."""
    if not peaks:
        return math.nan, None, math.nan
    gap, limb = max(peaks)
    return gap, limb, float(np.median([gap for gap, _ in peaks]))


def _friction_used(samples) -> float:
    """Largest friction use of a supporting limb over ``samples`` [-] (NaN: none loaded)."""
    values = [use for sample in samples for limb, use in sample.friction_use.items()
              if limb in sample.pad_errors]
    return max(values) if values else math.nan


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
    friction_need = friction_needs(plan, grip)
    torque_need = torque_needs(plan, scene, grip)
    runner = _Runner(scene, plan, settings, torque, gui, progress, video, video_fps,
                     video_size)
    try:
        return runner.run((predicted_at_torque, friction_need, torque_need), grip)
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
        self.timeline = Timeline(scene, plan, settings)
        robot = scene.robot
        self.hands = [name for name, limb in robot.limbs.items() if limb.is_hand]
        q0 = plan.segments[0].waypoints[0].q.copy()
        q0[:3] += settings.start_shift()  # the base's position; zeros by default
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
            chains = {limb.name: set(robot.chain_joints(limb.pad_frame))
                      for limb in robot.limbs.values()}
            for limb in robot.limbs.values():
                for joint in robot.chain_joints(limb.pad_frame):
                    self.joint_limb.setdefault(joint, limb.name)
            #: per limb: servo slots of the joints only its chain has (no waist, no fingers)
            self.limb_slots = {}
            for name, chain in chains.items():
                shared = set().union(*(c for other, c in chains.items() if other != name))
                self.limb_slots[name] = np.array(
                    [i for i, n in enumerate(servo) if n in chain and n not in shared
                     and n not in fingers], dtype=int)
            self._grasps: dict[tuple[str, int], np.ndarray] = {}
            self._closers: dict = {}
            #: guarded place: limb -> its chain's targets frozen at touch-down
            self.frozen: dict[str, np.ndarray] = {}
            #: ... and after the place, the offset from the plan they keep until it moves
            self.offsets: dict[str, tuple[np.ndarray, float]] = {}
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
            from scenes import GRAVITY

            #: A limb pressing with this much is loaded: its friction use is measured [N].
            self.loaded_force = settings.loaded_limb * robot.mass * GRAVITY
            self.links_of = {name: set(limb.contact_links) for name, limb in robot.limbs.items()}
            #: limb -> the wrench force control commanded at the last control step (force on
            #: the robot [N], world frame, then its moment [N m]); read by the samples
            self.commanded: dict[str, np.ndarray] = {}
            self.control = None
            if settings.control == "force":
                from sim.force_control import ContactForceControl

                self.control = ContactForceControl(
                    scene, sim, self.joints, saturation=settings.control_saturation,
                    omega=settings.control_bandwidth, damping=settings.control_damping,
                    servo_shares=_servo_shares(robot, settings))
                torqued = set(self.control.joints)
                #: servo slots still position-controlled: the fingers and the light joints
                self.position_slots = np.array(
                    [i for i, n in enumerate(servo) if n not in torqued], dtype=int)
                self.torque_slots = np.array(
                    [servo.index(n) for n in self.control.joints], dtype=int)
                logger.info("force control: %d joints torque-controlled, position servos "
                            "on %s", len(torqued), ", ".join(self.control.light) or "none")
                #: effector name -> its limb (the palm or sole, and a hand's fingers)
                self.limb_of_effector = {effector: limb for limb in robot.limbs
                                         for effector in scene.limb_effectors(limb)}
                self._loads: dict[tuple[int, int], dict[str, np.ndarray]] = {}
                self.grip = 1.0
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

    def _targets(self, t: float, phase: Phase) -> tuple[np.ndarray, np.ndarray, np.ndarray,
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
                grasp = self._grasp(hand, t)
                targets[slots] = np.minimum(grasp + squeeze, self.upper[slots])
                velocities[slots] = 0.0
            elif mode == "open":
                targets[slots] = self.lower[slots]
                velocities[slots] = 0.0
        blend = self.settings.place_blend
        for limb, (offset, since) in self.offsets.items():
            weight = 0.0 if blend <= 0 else max(0.0, 1.0 - (t - since) / blend)
            targets[self.limb_slots[limb]] += weight * offset
        for limb, frozen in self.frozen.items():
            targets[self.limb_slots[limb]] = frozen
            velocities[self.limb_slots[limb]] = 0.0
        return q, targets, velocities, plan_t

    def _grasp(self, hand: str, t: float) -> np.ndarray:
        """Finger targets of a holding hand, its servo slots' order [rad]: the plan's grasp,
        or with ``grasp_gap`` set, the paper's bisection of each finger to that gap from the
        rung at the plan's hand pose (cached per grasp)."""
        index, q, rung = self.timeline.grasp_entry(hand, t)
        slots = self.finger_slots[hand]
        gap = self.settings.grasp_gap
        if gap is None or rung is None:
            return q[self.servo_plan[slots]]
        key = (hand, index)
        if key not in self._grasps:
            import pinocchio as pin

            from ik.fingers import FingerCloser

            scene = self.scene
            closer = self._closers.setdefault(hand, FingerCloser(scene, hand))
            pin.forwardKinematics(scene.model, self.data, q[self.to_scene])
            T_world_hand = self.data.oMi[closer.hand_joint].homogeneous
            angles = closer.close(T_world_hand, scene.rung(rung), gap)
            servo = self.simulation.servo_joints
            self._grasps[key] = np.array([angles.get(servo[i], q[self.servo_plan[i]])
                                          for i in slots])
            logger.debug("grasp of %s on rung %d: %s", hand, rung,
                         np.round(self._grasps[key], 3))
        return self._grasps[key]

    def _guard(self, t: float, previous: Phase, phase: Phase) -> None:
        """Guarded place at a phase change: a limb frozen at touch-down starts from that
        offset from the plan once its place ends, and presses onto its hold as the offset
        fades over ``place_blend``."""
        if previous is phase:
            return
        for limb in list(self.frozen):
            if phase.segment != previous.segment or phase.name != "track":
                end = self.plan.segments[previous.segment].waypoints[-1].q
                planned = end[self.servo_plan[self.limb_slots[limb]]]
                self.offsets[limb] = (self.frozen.pop(limb) - planned, t)
                logger.debug("guarded place: %s starts %s rad from the plan", limb,
                             np.round(self.offsets[limb][0], 4))
        moving = self.plan.segments[phase.segment].moving_limb
        if phase.name in ("open", "track") and moving in self.offsets and (
            self.plan.segments[phase.segment].kind != "place"
        ):
            del self.offsets[moving]

    def _touch_down(self, t: float, phase: Phase, sample: ReplaySample) -> None:
        """Freeze a placing limb's chain at the targets it has when it touches its hold."""
        if not self.settings.guarded_place or phase.name != "track":
            return
        segment = self.plan.segments[phase.segment]
        limb = segment.moving_limb
        if segment.kind != "place" or limb is None or limb in self.frozen:
            return
        hold = segment.whitelist.holds.get(limb)
        if hold is None or hold_name(self.scene, hold) not in sample.touching.get(limb, ()):
            return
        _, targets, _, _ = self._targets(t, phase)
        self.frozen[limb] = targets[self.limb_slots[limb]].copy()
        logger.debug("guarded place: %s touched down at %.3f s", limb, t)

    def _command(self, t: float, targets: np.ndarray, velocities: np.ndarray) -> None:
        """Drive the joints towards ``targets``: every servo (position control), or the
        fingers' servos and the body's torques (force control)."""
        if self.control is None:
            self.simulation.track(targets, velocities)
            return
        self.simulation.track(targets, velocities, slots=self.position_slots)
        first, second, weight = self.timeline.knot_weights(t)
        a, b = self._load(first), self._load(second)
        wrenches = {}
        # in the limbs' order, never a set's: force control sums the limbs' J^T W in this
        # order, and a set's order changes with the process's string hash seed (measured: a
        # whole climb replayed in seven processes stopped in move 3 once and in move 11 six
        # times, a foot sliding in five of those and a hand in one)
        for limb in [*a, *(limb for limb in b if limb not in a)]:
            wrenches[limb] = ((1.0 - weight) * a.get(limb, np.zeros(6))
                              + weight * b.get(limb, np.zeros(6)))
        self.commanded = wrenches  # a new dict every step: the samples read its forces
        self.control.apply(targets[self.torque_slots], velocities[self.torque_slots],
                           wrenches)

    def _load(self, knot: tuple[int, int]) -> dict[str, np.ndarray]:
        """Per limb: the wrench (force [N], moment about the world origin [N m]) the plan's
        contacts of waypoint ``knot`` should carry at the plan's CoM, shared as
        ``ReplaySettings.load_sharing`` says (:func:`sim.contact_loads.limb_loads`;
        cached). For :data:`~sim.replay_timeline.FINAL_STANCE` the contacts are the scene's,
        of the final stance at the plan's last configuration."""
        if knot not in self._loads:
            from sim.contact_loads import limb_loads
            from sim.limits import scale_limits

            segment = self.plan.segments[knot[0]]
            waypoint = segment.waypoints[knot[1]]
            contacts, limits = waypoint.contacts, segment.effector_limits
            if knot == FINAL_STANCE:
                # the last configuration's contacts with every limb of the final stance
                from planner import PlanStance
                from planner.convert import scene_stance

                stance = scene_stance(PlanStance(self.timeline.final_holds))
                contacts = self.scene.contacts(waypoint.q[self.to_scene], stance)
                limits = self.scene.contact_limits(contacts)
            loads: dict[str, np.ndarray] = {}
            if contacts:
                contacts, limits = scale_limits(contacts, limits, finger=self.grip)
                try:
                    loads = limb_loads(contacts, waypoint.com, self.plan.mass, limits,
                                       self.limb_of_effector,
                                       sharing=self.settings.load_sharing)
                except KeyError as error:
                    raise ReplayInputError.for_field(
                        f"segments[{knot[0]}].waypoints[{knot[1]}].contacts.effector",
                        error.args[0],
                        f"an effector of a limb ({', '.join(self.limb_of_effector)})",
                    ) from None
                if not loads:
                    logger.info("force control: no force distribution holds segment %d "
                                "waypoint %d; commanding gravity compensation only", *knot)
            self._loads[knot] = loads
        return self._loads[knot]

    # -- the loop --------------------------------------------------------------------------

    def run(self, predictions, grip: float) -> ReplayResult:
        from sim.hold import online_strength_ratio

        self.grip = grip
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
                previous = timeline.phases[phase_index]
                phase_index = timeline.phase_at(t, phase_index)
                self._guard(t, previous, timeline.phases[phase_index])
                _, targets, velocities, _ = self._targets(t, timeline.phases[phase_index])
                self._command(t, targets, velocities)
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
            # the phase the sample falls in, without advancing ``phase_index``: only the
            # control step above advances it, so that ``_guard`` sees every phase change (a
            # sample that advanced it hid a change in its step from the next control step:
            # a limb placed then stayed frozen through the next segment, and was dragged)
            phase = timeline.phases[timeline.phase_at(t_after, phase_index)]
            sample = self._sample(t_after, phase, online_strength_ratio)
            samples.append(sample)
            self._touch_down(t_after, phase, sample)
            if failure is None:
                failure, away_since, tracking_since = self._check(
                    sample, phase, away_since, tracking_since, samples)
                if failure is not None:
                    logger.info("replay: %s", failure.reason)
                    stop_at = t_after + self.settings.after_failure
            if t_after >= stop_at - 1e-12 or sample.base_error > physics.fall_limit:
                break
        wall = time.perf_counter() - wall_start
        simulated = max(0.0, (steps - pin_steps) * dt)
        return self._result(samples, failure, predictions, grip, wall, simulated,
                            steps)

    def _sample(self, t: float, phase: Phase, online_strength_ratio) -> ReplaySample:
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
        plan_com = pin.centerOfMass(scene.model, self.data, q_plan[self.to_scene], False).copy()
        pad_errors = {}
        for limb in phase.support:
            planned = self.data.oMf[self.pad_ids[limb]].translation
            pad_errors[limb] = float(np.linalg.norm(self.pads[limb].position() - planned))
        ratio = online_strength_ratio(scene, sim, points)
        forces, friction_use, engine_forces = self._forces()
        return ReplaySample(
            time=round(t, 9), plan_time=plan_t, segment=phase.segment, phase=phase.name,
            base_error=base_error, base_angle_error=base_angle, joint_errors=errors,
            strength_ratio=ratio,
            touching={limb: tuple(sorted(v)) for limb, v in touching.items()},
            body_contacts=tuple(sorted(body)), pad_errors=pad_errors, forces=forces,
            friction_use=friction_use, com=sim.center_of_mass(), plan_com=plan_com,
            engine_forces=engine_forces,
            commanded_forces={limb: w[:3].copy() for limb, w in self.commanded.items()},
        )

    def _forces(self) -> tuple[dict[str, tuple[float, float]], dict[str, float],
                               dict[str, np.ndarray]]:
        """Per limb: the engine's summed normal and friction forces on its contact links
        [N], its friction use |sum f_t| / (mu sum f_n) when loaded [-], and the summed
        contact force on the robot, world frame [N]."""
        import pybullet

        sim = self.simulation
        friction = self.scene.config.friction
        normal: dict[str, float] = {}
        tangential: dict[str, np.ndarray] = {}
        capacity: dict[str, float] = {}  # sum of mu f_n [N]
        total: dict[str, np.ndarray] = {}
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
            # the normal on the world object points at the robot (bodyA)
            total[limb] = total.get(limb, np.zeros(3)) + point[9] * np.asarray(point[7]) + f_t
            mu = friction.ground if world == "ground" else friction.rungs
            capacity[limb] = capacity.get(limb, 0.0) + mu * float(point[9])
        forces = {limb: (normal[limb], float(np.linalg.norm(tangential[limb])))
                  for limb in normal}
        use = {limb: forces[limb][1] / capacity[limb] for limb in forces
               if forces[limb][0] >= self.loaded_force and capacity[limb] > 0.0}
        return forces, use, total

    def _check(self, sample: ReplaySample, phase: Phase, away_since, tracking_since,
               samples=()):
        """The first failure ``sample`` shows, if any; ``samples``: every sample so far
        (``sample`` last), for where a slipped pad slid."""
        physics = self.settings.physics
        t = sample.time
        moves = self._move_of_segment()

        def failed(kind, limb, reason, value, limit, **slide) -> ReplayFailure:
            return ReplayFailure(kind=kind, time=t, plan_time=sample.plan_time,
                                 segment=phase.segment, move=moves.get(phase.segment),
                                 phase=phase.name, limb=limb, reason=reason,
                                 value=float(value), limit=float(limit), **slide)

        where = self._where(phase)
        away = {limb: since for limb, since in away_since.items() if limb in phase.support}
        for limb, hold in phase.support.items():
            if limb == phase.releasing or hold in sample.touching.get(limb, ()):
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
                reason = (f"{limb} slipped {error * 100:.1f} cm from its planned place "
                          f"on {phase.support[limb]} at {t:.3f} s ({where})")
                slide = largest_slide(samples or (sample,), limb)
                slid = {}
                if slide is not None:
                    segment, distance = slide
                    slid = {"slid_segment": segment, "slid_move": moves.get(segment),
                            "slid_distance": distance}
                    if segment != phase.segment:
                        reason += (f"; it slid furthest, {distance * 1000:.1f} mm, in "
                                   f"{self._where_segment(segment)}")
                return failed("slipped", limb, reason, error, physics.slip_distance,
                              **slid), away, tracking_since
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
            self._move_list = plan_moves(self.plan)
            self._move_table = {i: k for k, (_, a, b) in enumerate(self._move_list)
                                for i in range(a, b + 1)}
        return self._move_table

    def _where(self, phase: Phase) -> str:
        text = self._where_segment(phase.segment)
        return text if phase.name == "track" else f"{text}, {phase.name} phase"

    def _where_segment(self, index: int) -> str:
        segment = self.plan.segments[index]
        move = self._move_of_segment().get(index)
        limb = segment.moving_limb or "no limb"
        # numbered from 1, as rung plan and the viewer number them
        text = f"segment {index + 1} ({segment.kind} of {limb}"
        return text + (f", move {move + 1})" if move is not None else ")")

    def _result(self, samples, failure, predictions, grip, wall, simulated, steps):
        predicted_at_torque, friction_need, torque_need = predictions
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
        gap_peaks: dict[int, list[tuple[float, str]]] = {}  # per segment: each sample's peak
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
            gap_peaks[index] = _gap_peaks(own)
            gap, gap_limb, gap_median = _largest_gap(gap_peaks[index])
            verdicts.append(SegmentVerdict(
                index=index, kind=segment.kind, moving_limb=segment.moving_limb,
                move=moves_table.get(index), status=status,
                failure=failure if status == "failed" else None, start=start, end=end,
                predicted_ratio=max(w.strength_ratio for w in segment.waypoints),
                predicted_ratio_at_torque=max(predicted_at_torque[index]),
                friction_need=friction_need[index],
                measured_ratio=max(ratios) if ratios else math.nan,
                measured_ratio_median=float(np.median(ratios)) if ratios else math.nan,
                friction_used=_friction_used(own),
                max_joint_error=worst.joint_error if worst else 0.0,
                worst_joint=self.joints[int(np.argmax(worst.joint_errors))]
                if worst is not None and len(worst.joint_errors) else None,
                max_base_error=max((s.base_error for s in own), default=0.0),
                torque_need=torque_need[index].share, torque_joint=torque_need[index].joint,
                force_gap=gap, force_gap_limb=gap_limb, force_gap_median=gap_median,
            ))
        move_verdicts = []
        for k, (limb, first, last) in enumerate(self._move_list):
            parts = verdicts[first:last + 1]
            statuses = {v.status for v in parts}
            status = ("failed" if "failed" in statuses else
                      "not_run" if statuses == {"not_run"} else
                      "completed" if statuses == {"completed"} else "failed")
            measured = [v.measured_ratio for v in parts if not math.isnan(v.measured_ratio)]
            used = [v.friction_used for v in parts if not math.isnan(v.friction_used)]
            heaviest = max(parts, key=lambda v: v.torque_need)
            gap, gap_limb, gap_median = _largest_gap(
                [peak for index in range(first, last + 1) for peak in gap_peaks[index]])
            move_verdicts.append(MoveVerdict(
                index=k, limb=limb, segments=(first, last), status=status,
                failure=failure if status == "failed" else None,
                predicted_ratio=max(v.predicted_ratio for v in parts),
                predicted_ratio_at_torque=max(v.predicted_ratio_at_torque for v in parts),
                friction_need=max(v.friction_need for v in parts),
                measured_ratio=max(measured) if measured else math.nan,
                friction_used=max(used) if used else math.nan,
                torque_need=heaviest.torque_need, torque_joint=heaviest.torque_joint,
                force_gap=gap, force_gap_limb=gap_limb, force_gap_median=gap_median,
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
            gain_share=None if self.control is None else self.control.least_gain_scale,
        )


def _servo_shares(robot, settings: ReplaySettings) -> dict[str, float]:
    """Limb -> the share of their torque limit its light joints' servos keep while it
    supports (``support_servo_share`` for every limb, ``foot_servo_share`` for the feet)."""
    shares: dict[str, float] = {}
    for name in robot.limbs:
        share = settings.support_servo_share
        if name.endswith("_foot") and settings.foot_servo_share is not None:
            share = settings.foot_servo_share
        if share is not None:
            shares[name] = share
    return shares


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
