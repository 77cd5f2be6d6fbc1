"""Hold a pose in PyBullet and report whether the robot stays put, and why not.

The robot starts pinned in the pose; the joint servos (torque-limited, fingers at the scene's
finger torque) take up the pose and the holding hands' fingers close on their rungs; then the
pin is released and only the contacts hold the robot. Each sample converts the engine's
contact points into ``stability.Contact`` and evaluates them online with ``lp``, so the
strength ratio can be read against what the physics does.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from scenes import GRAVITY, Ground, Scene, Stance
from sim.engine_contacts import to_contacts
from sim.limits import nominal_finger_torque, scaled_contacts
from sim.physics import Simulation
from sim.predict import ratio_json
from sim.settings import SimSettings
from stability import StabilityInputError, evaluate

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class HoldSample:
    """One sample of a hold run.

    Attributes:
        time: Time since the start (pinned phase included) [s].
        drift: Base displacement from the start pose [m].
        strength_ratio: ``lp`` strength ratio of the engine's contacts at this instant [-];
            NaN when not evaluated.
        touching: Limbs of the stance in contact with their hold.
        normal_force: Engine normal force per limb (body contacts included) [N].
        contact_points: Number of engine contact points with the world.
    """

    time: float
    drift: float
    strength_ratio: float
    touching: tuple[str, ...]
    normal_force: dict[str, float]
    contact_points: int


@dataclass(frozen=True)
class HoldResult:
    """What happened to a held pose.

    Attributes:
        held: True when the base ended within ``drift_limit`` of its start, no hold was lost
            and no holding limb's pad moved more than ``slip_distance``.
        reason: One sentence a person can act on.
        fell_at: First time the base passed ``drift_limit`` [s] (None if it never did; a pose
            that swayed past it and came back within the limit still ``held``).
        lost_holds: Limbs that lost their hold, with the time it happened [s].
        slipped: Limbs whose pad moved more than ``slip_distance``, with the distance [m].
        final_drift: Base displacement at the end [m].
        samples: The time series.
        settings: The physics settings used.
        finger_torque: Finger joint torque limit used [N m].
        friction: The engine's combined robot/world friction, read back from PyBullet:
            {"ground": mu, "rungs": mu} (rungs and cage; absent kinds left out) [-].
        max_friction_ratio: Largest |friction force| / normal force over the sampled engine
            contact points with a normal force above 1 N (None if there was none) [-]; it
            cannot exceed the engine's mu.
        torque_usage: Largest |motor torque| / limit of each non-finger joint after release
            [-], the five largest (1.0: that servo saturated, its joint gave way).
        released_ratio: ``lp`` strength ratio of the engine's own contact points at the first
            sample after release (NaN when not evaluated) [-].
    """

    held: bool
    reason: str
    fell_at: float | None
    lost_holds: dict[str, float]
    slipped: dict[str, float]
    final_drift: float
    samples: tuple[HoldSample, ...]
    settings: SimSettings
    finger_torque: float
    friction: dict
    max_friction_ratio: float | None
    torque_usage: dict
    released_ratio: float

    def to_dict(self) -> dict:
        return {
            "held": self.held,
            "reason": self.reason,
            "fell_at": self.fell_at,
            "lost_holds": self.lost_holds,
            "slipped": self.slipped,
            "final_drift": self.final_drift,
            "finger_torque": self.finger_torque,
            "friction": self.friction,
            "max_friction_ratio": self.max_friction_ratio,
            "torque_usage": self.torque_usage,
            "released_ratio": ratio_json(self.released_ratio),
            "settings": self.settings.to_dict(),
            "samples": [
                {
                    "time": s.time,
                    "drift": s.drift,
                    "strength_ratio": ratio_json(s.strength_ratio),
                    "touching": list(s.touching),
                    "normal_force": s.normal_force,
                    "contact_points": s.contact_points,
                }
                for s in self.samples
            ],
        }


def _hold_objects(scene: Scene, stance: Stance) -> dict[str, str]:
    objects = {}
    for limb, hold in stance.items():
        target = scene.hold(hold)
        objects[limb] = "ground" if isinstance(target, Ground) else target.name
    return objects


def external_wrench(force, application: np.ndarray, com: np.ndarray) -> np.ndarray | None:
    """(force, moment about the CoM) of a force applied at ``application``, shape (6,)
    [N, N m]; None without a force."""
    if force is None:
        return None
    force = np.asarray(force, dtype=float)
    return np.r_[force, np.cross(np.asarray(application) - com, force)]


def online_strength_ratio(scene: Scene, simulation: Simulation, points) -> float:
    """``lp`` strength ratio of the engine's contact points at the simulated CoM, with the
    grip the simulation's finger torque gives (Eq 7)."""
    contacts = to_contacts(scene, points)
    if not contacts:
        return float("inf")
    contacts, limits = scaled_contacts(scene.force_limits, contacts, finger=simulation.grip)
    com = simulation.center_of_mass()
    try:
        verdict = evaluate(
            contacts,
            com,
            scene.robot.mass,
            effector_limits=limits,
            gravity=(0.0, 0.0, -GRAVITY),
            external_wrench=external_wrench(
                simulation.external_force, simulation.base_pose()[:3, 3], com
            ),
        )
    except StabilityInputError as error:  # e.g. coincident engine points
        logger.debug("online evaluation skipped: %s", error)
        return float("nan")
    return verdict.strength_ratio


def hold_pose(
    scene: Scene,
    q: np.ndarray,
    stance: Stance,
    *,
    settings: SimSettings | None = None,
    client: int | None = None,
    gui: bool = False,
    finger_torque: float | None = None,
    evaluate_online: bool = True,
    external_force=None,
) -> HoldResult:
    """Simulate holding ``q`` with the limbs of ``stance`` on their holds.

    Args:
        scene: The scene.
        q: The pose, shape (nq,).
        stance: Which limb holds what (hands on rungs close their fingers first).
        settings: Physics settings (defaults: 1 ms steps, 0.3 s pinned, 2 s held).
        client: PyBullet client id; None connects (and closes) a DIRECT client.
        gui: Watch in a PyBullet GUI window (with ``client`` None).
        finger_torque: Finger joint torque limit [N m]; default the robot file's.
        evaluate_online: Evaluate the engine contacts with ``lp`` at every sample.
        external_force: Constant force on the base link at its origin, world frame, shape
            (3,) [N]; applied from the start (the pin carries it while pinned).
    """
    settings = SimSettings() if settings is None else settings
    scene.check_stance(stance)
    holds = _hold_objects(scene, stance)
    hands = tuple(
        limb for limb in holds if scene.robot.limbs[limb].is_hand and holds[limb] != "ground"
    )
    torque = (
        nominal_finger_torque(scene.force_limits)
        if finger_torque is None
        else float(finger_torque)
    )
    simulation = Simulation(
        scene,
        q,
        settings=settings,
        client=client,
        gui=gui,
        finger_torque=torque,
        closing_limbs=hands,
        external_force=external_force,
    )
    try:
        return _run(scene, simulation, stance, holds, settings, torque, evaluate_online)
    finally:
        simulation.close()


def _run(scene, simulation, stance, holds, settings, torque, evaluate_online) -> HoldResult:
    start = simulation.base_pose()[:3, 3].copy()
    pads = {limb: scene.robot.limbs[limb].pad_frame for limb in holds}
    pad_start = {
        limb: scene.frame_pose(simulation.q0, frame)[:3, 3] for limb, frame in pads.items()
    }
    samples = []
    away_since: dict[str, float] = {}
    lost: dict[str, float] = {}
    fell_at = None
    friction_ratio = None
    usage: dict[str, float] = {}
    released_ratio = math.nan
    total = settings.pin_time + settings.hold_time
    while simulation.time < total - 1e-12:
        if simulation.pinned and simulation.time >= settings.pin_time - 1e-12:
            simulation.release()
        simulation.step(settings.sample_every)
        points = simulation.contacts()
        drift = float(np.linalg.norm(simulation.base_pose()[:3, 3] - start))
        touching = tuple(
            sorted(
                {
                    limb
                    for limb, name in holds.items()
                    for p in points
                    if p.world_object == name and p.link in scene.robot.limbs[limb].contact_links
                }
            )
        )
        forces: dict[str, float] = {}
        for limb in holds:
            links = scene.robot.limbs[limb].contact_links
            forces[limb] = float(sum(p.normal_force for p in points if p.link in links))
        for p in points:
            if p.normal_force > 1.0:
                used = float(np.linalg.norm(p.friction_force)) / p.normal_force
                friction_ratio = used if friction_ratio is None else max(friction_ratio, used)
        ratio = online_strength_ratio(scene, simulation, points) if evaluate_online else math.nan
        samples.append(HoldSample(simulation.time, drift, ratio, touching, forces, len(points)))
        if not simulation.pinned:
            if math.isnan(released_ratio) and not math.isnan(ratio):
                released_ratio = ratio
            for joint, used in simulation.torque_usage().items():
                usage[joint] = max(usage.get(joint, 0.0), used)
            for limb in holds:
                if limb in touching:
                    away_since.pop(limb, None)
                else:
                    away_since.setdefault(limb, simulation.time)
                    gone = simulation.time - away_since[limb]
                    if gone >= settings.lost_after and limb not in lost:
                        lost[limb] = round(away_since[limb], 4)
            if fell_at is None and drift > settings.drift_limit:
                fell_at = simulation.time
            if drift > settings.fall_limit:
                break
    final_pose = {limb: _pad_position(scene, simulation, pads[limb]) for limb in holds}
    slipped = {limb: float(np.linalg.norm(final_pose[limb] - pad_start[limb])) for limb in holds}
    slipped = {
        limb: round(d, 4) for limb, d in slipped.items() if d > settings.slip_distance
    }
    final_drift = samples[-1].drift if samples else 0.0
    held = final_drift <= settings.drift_limit and not lost and not slipped
    reason = _reason(held, final_drift, fell_at, lost, slipped, settings)
    logger.info("hold: %s", reason)
    return HoldResult(
        held,
        reason,
        fell_at,
        lost,
        slipped,
        final_drift,
        tuple(samples),
        settings,
        torque,
        simulation.friction,
        friction_ratio,
        {j: round(u, 4) for j, u in sorted(usage.items(), key=lambda item: -item[1])[:5]},
        released_ratio,
    )


def _pad_position(scene: Scene, simulation: Simulation, pad_frame: str) -> np.ndarray:
    """World position of a pad frame in the simulation: its link's PyBullet pose times the
    link-to-pad offset from pinocchio."""
    links = simulation.loaded.links
    link = pad_frame
    while link not in links:  # walk up to the nearest frame PyBullet has as a link
        link = scene.model.frames[scene.model.frames[scene.frame_id(link)].parentFrame].name
    q0 = simulation.q0
    T_link_pad = np.linalg.inv(scene.frame_pose(q0, link)) @ scene.frame_pose(q0, pad_frame)
    return (simulation.link_pose(link) @ T_link_pad)[:3, 3]


def _reason(held, drift, fell_at, lost, slipped, settings) -> str:
    if held:
        return f"held: base within {drift * 100:.1f} cm of its start after {settings.hold_time:g} s"
    parts = []
    if lost:
        parts.append("lost hold: " + ", ".join(f"{limb} at {t:.2f} s" for limb, t in lost.items()))
    if slipped:
        parts.append(
            "slipped: "
            + ", ".join(f"{limb} {d * 100:.1f} cm" for limb, d in slipped.items())
            + f" (more than {settings.slip_distance * 100:g} cm)"
        )
    if fell_at is not None:
        parts.append(f"base passed {settings.drift_limit * 100:.0f} cm at {fell_at:.2f} s")
    parts.append(f"final drift {drift * 100:.1f} cm")
    verdict = "fell" if fell_at is not None or lost or drift > settings.drift_limit else "slipped"
    return f"{verdict}: " + "; ".join(parts)
