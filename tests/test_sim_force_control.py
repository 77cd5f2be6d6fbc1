"""Force control of the replay (sim.force_control): gravity compensation checked against the
engine holding the robot still, the commanded contact forces against the forces PyBullet's
contact solver applies, and a planned hand move replayed under force control. All physics:
slow."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from scenes import GRAVITY, Scene
from sim.errors import SimInputError
from sim.force_control import ContactForceControl
from sim.physics import Simulation
from stability.distribution import distribute_forces

pytestmark = pytest.mark.slow


def _body_joints(scene: Scene, simulation: Simulation) -> list[str]:
    fingers = {j for limb in scene.robot.limbs.values() for f in limb.fingers for j in f}
    return [n for n in simulation.servo_joints if n not in fingers]


def _hold(scene, q, *, gravity_term: bool, release: bool, wrenches=None, steps=500,
          shares=None, motor_torques=None):
    """Run force control at ``q`` for ``steps`` ms (``shares``: its ``servo_shares``);
    (largest joint error [rad] at the end, base drift [m], controller, simulation readings of
    the engine's contact forces). ``motor_torques``, a dict, collects per light joint the
    largest servo torque the engine applied over the last half of the run [N m]."""
    with Simulation(scene, q) as sim:
        servo = sim.servo_joints
        targets = np.array([q[scene.robot.joint_q_index(n)] for n in servo])
        sim.track(targets)
        sim.step(300)
        control = ContactForceControl(scene, sim, _body_joints(scene, sim), saturation=0.05,
                                      omega=300.0, damping=1.0, servo_shares=shares)
        if not gravity_term:
            control.model = control.model.copy()
            control.model.gravity.linear[:] = 0.0
            control.data = control.model.createData()
        torqued = [servo.index(n) for n in control.joints]
        positioned = np.array([i for i in range(len(servo)) if i not in torqued])
        if release:
            sim.release()
        base = sim.base_pose()[:3, 3].copy()
        light = [sim.loaded.joints[n] for n in control.light]
        for step in range(steps):
            sim.track(targets, slots=positioned)
            control.apply(targets[torqued], np.zeros(len(torqued)), wrenches or {})
            sim.step()
            if motor_torques is not None and step >= steps // 2:
                states = pybullet.getJointStates(sim.loaded.robot, light,
                                                 physicsClientId=sim.client)
                for name, state in zip(control.light, states, strict=True):
                    motor_torques[name] = max(motor_torques.get(name, 0.0), abs(state[3]))
        error = np.abs(sim.joint_positions()[torqued] - targets[torqued]).max()
        drift = float(np.linalg.norm(sim.base_pose()[:3, 3] - base))
        forces: dict[str, np.ndarray] = {}
        from sim.engine_contacts import owners

        owner = owners(scene)
        for contact in sim.contacts():
            limb = owner.get(contact.link)
            if limb is not None:
                total = contact.normal_force * contact.normal + contact.friction_force
                forces[limb[0]] = forces.get(limb[0], np.zeros(3)) + total
        return error, drift, control, forces


def _solved(text: str):
    """(scene, stance, q): the default ladder's first IK candidate for the stance ``text``."""
    from ik import StanceSolver

    scene = Scene.load("ladder_caged")
    stance = scene.parse_stance(text)
    solution = StanceSolver(scene).candidates(stance, 4)[0]
    assert solution.success, solution.reason
    return scene, stance, solution.q


@pytest.fixture(scope="module")
def ladder_stance():
    return _solved("left_hand=5,right_hand=5,left_foot=1,right_foot=1")


def test_gravity_compensation_holds_a_pinned_robot_still(ladder_stance):
    """In a climbing posture far from the ladder, base pinned, the gravity torques alone
    hold every torque-controlled joint within 0.5 mrad; without them the PD sags (a test
    that fails if the gravity term is wrong, or not there)."""
    scene, _, q = ladder_stance
    q = q.copy()
    q[1] += 5.0  # nothing to touch
    error, _, control, _ = _hold(scene, q, gravity_term=True, release=False)
    assert error < 5e-4
    # the hips and shoulders carry the load sharing; fingers stay on their servos
    assert {"left_hip_pitch", "right_hip_pitch", "left_shoulder_pitch",
            "right_shoulder_pitch"} <= set(control.joints)
    assert all("finger" not in n for n in control.joints + control.light)
    sagging, _, _, _ = _hold(scene, q, gravity_term=False, release=False)
    assert sagging > 4 * error and sagging > 2e-3, (sagging, error)


@pytest.mark.parametrize(("limbs", "share"), [((), None), (("hand", "foot"), 0.2),
                                              (("foot",), 0.01)])
def test_engine_contact_forces_are_the_commanded_ones(ladder_stance, limbs, share):
    """Released on four holds, the engine's contact solver applies per limb the force the
    controller commands (the least-norm distribution of the stance's contacts), within 5 %
    of the weight, and the base stays within 5 mm; with servo shares on some limbs (every
    limb, or the feet alone as ``foot_servo_share`` does) the engine's servo torque on every light
    joint of those supporting limbs (read back from PyBullet) stays within that share of the
    joint's limit, the feedforward doing the rest."""
    scene, stance, q = ladder_stance
    contacts = scene.contacts(q, stance)
    com = scene.center_of_mass(q)
    mass = scene.robot.mass
    found = distribute_forces(contacts, com, mass,
                              effector_limits=scene.effector_limits(stance),
                              gravity=(0.0, 0.0, -GRAVITY))
    assert found is not None
    commanded: dict[str, np.ndarray] = {}
    wrenches: dict[str, np.ndarray] = {}
    for contact, force in zip(found.contacts, found.forces, strict=True):
        limb = next(n for n in scene.robot.limbs if contact.effector in scene.limb_effectors(n))
        commanded[limb] = commanded.get(limb, np.zeros(3)) + force
        wrench = wrenches.setdefault(limb, np.zeros(6))
        wrench[:3] += force
        wrench[3:] += np.cross(contact.position, force)
    shares = {n: share for n in scene.robot.limbs if n.split("_")[1] in limbs}
    motor: dict[str, float] = {}
    _, drift, control, engine = _hold(scene, q, gravity_term=True, release=True,
                                      wrenches=wrenches, steps=1000, shares=shares,
                                      motor_torques=motor)
    assert drift < 5e-3
    weight = mass * GRAVITY
    for limb, force in commanded.items():
        measured = engine.get(limb, np.zeros(3))
        assert np.linalg.norm(measured - force) < 0.05 * weight, (limb, measured, force)
    if share is not None:
        on_limbs = [n for n, chain in zip(control.light, control.light_limbs, strict=True)
                    if chain & set(shares) & set(wrenches)]
        assert any("ankle" in n for n in on_limbs)
        assert any("wrist" in n for n in on_limbs) == ("hand" in limbs)
        for name in on_limbs:
            limit = control.simulation.torque_limits[name]
            assert motor[name] <= share * limit * (1.0 + 1e-6), (name, motor[name], limit)


def test_servo_limits_refuse_unknown_joints_and_bad_torques(ladder_stance):
    scene, _, q = ladder_stance
    with Simulation(scene, q) as sim:
        with pytest.raises(SimInputError, match="left_knee_typo"):
            sim.set_servo_limits({"left_knee_typo": 1.0})
        with pytest.raises(SimInputError, match="left_knee"):
            sim.set_servo_limits({"left_knee": -1.0})
        sim.set_servo_limits({"left_knee": 3.0})
        sim.track(np.zeros(len(sim.servo_joints)))
        index = sim.loaded.joints["left_knee"]
        # PyBullet keeps the motor's limit as an impulse per step: read it back
        sim.step()
        assert abs(pybullet.getJointState(sim.loaded.robot, index,
                                          physicsClientId=sim.client)[3]) <= 3.0 + 1e-9


def test_a_planned_hand_move_completes_under_force_control():
    """The planner's first right-hand move of the default climb (seed 1, as rung plan's
    default) completes in physics under force control (measured with stiff position servos
    on rung plan's plan: that move fails, the left foot sliding 16 mm before the base drifts
    5 cm)."""
    from planner import ClimbPlanner, seed_ompl
    from planner.assemble import build_plan
    from sim.replay import move_plan, replay

    seed_ompl(1)
    scene = Scene.load("ladder_caged")
    planner = ClimbPlanner(scene)
    start, _ = planner.start()
    hand = start.hold_of("right_hand").index

    def right_hand_up(stance) -> bool:
        return getattr(stance.hold_of("right_hand"), "index", None) == hand + 1

    climb = planner.plan(right_hand_up)
    assert climb.success, climb.failure_text()
    plan = build_plan(scene, climb, scene_name="ladder_caged")
    index = next(i for i, m in enumerate(plan.moves) if m.limb == "right_hand")
    forced = replay(scene, move_plan(plan, index))
    assert forced.settings.control == "force"
    assert forced.completed, forced.reason
    assert forced.moves[0].predicted_ratio < 1.0


def _effective_mass(model, q, v_index: np.ndarray) -> np.ndarray:
    """The mass matrix the joints ``v_index`` see with every other joint and the base free:
    the Schur complement M_SS - M_SO M_OO^-1 M_OS of the full mass matrix (crba), computed
    without pinocchio's inverse."""
    import pinocchio as pin

    mass = pin.crba(model, model.createData(), q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    other = np.setdiff1d(np.arange(model.nv), v_index)
    return (mass[np.ix_(v_index, v_index)] - mass[np.ix_(v_index, other)]
            @ np.linalg.solve(mass[np.ix_(other, other)], mass[np.ix_(other, v_index)]))


@pytest.fixture(scope="module")
def ground_pose():
    """A climb's start: feet on the ground, hands on rung 4, knees bent."""
    scene, _, q = _solved("left_hand=4,right_hand=4,left_foot=ground,right_foot=ground")
    return scene, q


@pytest.mark.parametrize("coupled", [True, False])
def test_joint_gains_stay_within_the_bandwidth_coupled_and_in_a_new_pose(ground_pose,
                                                                         coupled):
    """Chosen in a climbing pose (knees bent), the torque-controlled joints' gains, coupled
    through the mass matrix, ring at 300 rad/s at most in a straight-legged pose too (checked
    against the generalized eigenvalues of K and the effective mass, an independent
    computation): there the per-joint gains alone give 600 rad/s and an explicit damping
    past its stability limit. Released in the air without gravity and asked for a 1 mrad step
    of one hip's yaw, the joints settle on their targets with the scaling; without it
    (``coupled`` False, a test that fails if the scaling is gone) their error grows."""
    import scipy.linalg

    scene, q = ground_pose
    q = q.copy()
    q[1] += 5.0  # nothing to touch
    straight = q.copy()
    for side in ("left", "right"):
        for joint in ("hip_pitch", "knee", "ankle_pitch"):
            straight[scene.robot.joint_q_index(f"{side}_{joint}")] = 0.0
    with Simulation(scene, q) as sim:
        control = ContactForceControl(scene, sim, _body_joints(scene, sim), saturation=0.05,
                                      omega=300.0, damping=1.0)
        assert {"left_hip_yaw", "right_hip_yaw", "waist_yaw"} <= set(control.joints)
        mass = _effective_mass(control.model, straight, control.v_index)
        per_joint = np.sqrt(scipy.linalg.eigh(np.diag(control.kp), mass, eigvals_only=True)[-1])
        assert per_joint > 500.0  # the gains chosen at q, unscaled, in the straight pose
        scale = control.gain_scale(straight)
        assert scale < 0.3
        scaled = scipy.linalg.eigh(np.diag(scale * control.kp), mass, eigvals_only=True)[-1]
        assert np.sqrt(scaled) == pytest.approx(300.0, rel=1e-6)
        assert control.gain_scale(q) == pytest.approx(min(1.0, (300.0 / np.sqrt(
            scipy.linalg.eigh(np.diag(control.kp), _effective_mass(control.model, q,
                                                                   control.v_index),
                              eigvals_only=True)[-1])) ** 2), rel=1e-6)
        if not coupled:
            control.gain_scale = lambda _q: 1.0
        # the straight pose, at rest, in the air, without gravity
        for name in sim.servo_joints:
            pybullet.resetJointState(sim.loaded.robot, sim.loaded.joints[name],
                                     straight[scene.robot.joint_q_index(name)],
                                     physicsClientId=sim.client)
        pybullet.setGravity(0.0, 0.0, 0.0, physicsClientId=sim.client)
        control.model = control.model.copy()
        control.model.gravity.linear[:] = 0.0
        control.data = control.model.createData()
        servo = sim.servo_joints
        targets = np.array([straight[scene.robot.joint_q_index(n)] for n in servo])
        targets[servo.index("right_hip_yaw")] += 1e-3  # a step to follow
        torqued = [servo.index(n) for n in control.joints]
        positioned = np.array([i for i in range(len(servo)) if i not in torqued])
        sim.release()
        errors = []
        for _ in range(300):
            sim.track(targets, slots=positioned)
            control.apply(targets[torqued], np.zeros(len(torqued)), {})
            sim.step()
            errors.append(np.abs(sim.joint_positions()[torqued] - targets[torqued]).max())
    settled = max(errors[-100:])
    if coupled:
        assert settled < 1e-4, settled
    else:
        assert settled > 1e-2, settled
