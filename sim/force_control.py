"""Contact-force control: the replay's alternative to stiff position servos.

Position servos hold a multi-contact stance rigidly, and then the engine's solver, not the
plan, decides how the load is shared between the holds (a four-point stance is statically
indeterminate): a hand about to let go still carries what the solver gave it, and the load
jumps to the others when it leaves. Here the joints that carry the load sharing are
torque-controlled::

    tau = g_a(q) - (sum_limbs J_pad^T W_limb)_a + Kp (q_plan - q) + Kd (v_plan - v)

``g_a`` is the gravity torque of the actuated joints at the measured state (pinocchio, the
same model PyBullet loads), ``W_limb`` the wrench the plan's contacts of that limb should
carry (the caller's distribution, e.g. :func:`stability.distribution.distribute_forces`), so
that at rest the engine's contact forces are the commanded ones; the PD terms track the plan.
A joint's PD reaches its torque limit at a declared error (``Kp = tau_max / saturation``) and
is damped at a declared ratio on the joint's own inertia ``1 / (M^-1)_ii`` at the start pose
(every other joint and the base free). PyBullet applies a commanded torque explicitly, so a
joint whose ``Kp`` on that inertia would ring faster than a declared natural frequency is
left on its position servo (which PyBullet integrates implicitly): on the humanoid at 1 ms
steps, 0.05 rad and 300 rad/s keep 9-13 joints torque-controlled in the climbing poses
measured (the hips' roll and pitch, the waist, the shoulders' pitch and roll, in some poses
the knees and elbows) and leave the ankles and wrists on their servos (measured:
torque-controlled, the wrists chattered and left the plan by 0.3-0.6 rad at 150-300 rad/s);
0.2 rad keeps 17 in the first pose of a climb (the ankles' pitch and the elbows join them),
leaving the ankles' roll, the shoulders' yaw and the wrists.
Torques are clipped to the joints' limits. The fingers stay position-servoed (the grip is
theirs).

That test is per joint and at the start pose; the torque-controlled joints act together, on
inertias that change with the pose. At every step the PD stiffness K (and the damping, by its
square root) is therefore scaled down, when needed, until the joints' coupled frequency
sqrt(lambda_max(K^1/2 (M^-1)_SS K^1/2)) at the measured state, every other joint and the
base free, is at most that natural frequency. Measured without it, in a climb's left-foot
lift: the hips' and the waist's yaw coupled at 593 rad/s (dt lambda_max(M^-1 D) = 2.96, past
the explicit integration's limit of 2); while the unloading foot's contact held that mode
nothing showed, and once the foot carried less than about 25 N the base's yaw rate changed
sign every step, growing 1.4-1.5x a step, until the other foot slid.

With ``servo_shares`` (limb -> share), the light joints of every supporting limb named there
(a limb with a commanded load) get the same feedforward torque, and their servos are bounded
to that share of their torque limit: PyBullet adds a commanded torque to a servo's, so the
servo still corrects tracking errors (implicitly, stable on any inertia), but beyond its share
the feedforward, not the engine's solver, sets the torque, and with it the limb's wrench. A
limb without a commanded load (lifted, swinging, placed), or not named, keeps full servos and
no feedforward. This matters most for the feet: a sole on a rung touches it along a line
across the sole, which carries no moment about the rung's axis, so the ankle's torque decides
where along the sole the foot's force acts and with it the foot's tangential force (with the
ankle 8 cm above the sole, 1 N m is about 12 N of friction); on a full servo the engine's
solver chooses that torque (``sim.replay_verdicts.ReplaySettings.foot_servo_share``).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping

import numpy as np
import pinocchio as pin
import pybullet

from stability.wrench import cross

logger = logging.getLogger(__name__)


class ContactForceControl:
    """Torque control of the ``joints`` of a :class:`sim.physics.Simulation` that are heavy
    enough for it (:attr:`joints`); the others (:attr:`light`) are left to the caller's
    position servos.

    Args:
        scene: The scene.
        simulation: The running simulation (its servos on :attr:`joints` are switched off by
            the first :meth:`apply`).
        joints: Names of the joints to torque-control where they are heavy enough.
        saturation: Tracking error at which a joint's PD alone reaches its torque limit [rad].
        omega: Highest natural frequency of a joint's PD on its own inertia [rad/s].
        damping: Damping ratio of the joint PD [-].
        servo_shares: Limb -> the share of their torque limit the light joints' servos
            keep while that limb supports, its light joints then also getting the
            feedforward torque [-] (a joint on several named supporting limbs' chains takes
            the smallest share); limbs not named, and every limb without a commanded load,
            keep full servos without feedforward.
    """

    def __init__(self, scene, simulation, joints, *, saturation: float, omega: float,
                 damping: float, servo_shares: Mapping[str, float] | None = None) -> None:
        self.scene = scene
        self.simulation = simulation
        model = scene.model
        self.model = model
        self.data = model.createData()
        robot = scene.robot
        self.all_joints = tuple(robot.joint_names)
        self.all_indices = [simulation.loaded.joints[n] for n in self.all_joints]
        self.all_q_index = np.array([robot.joint_q_index(n) for n in self.all_joints])
        joints = tuple(joints)
        v_index = np.array([model.joints[model.getJointId(n)].idx_v for n in joints])
        limit = np.array([simulation.torque_limits[n] for n in joints])
        # the inertia a joint moves on its own with every other joint and the base free:
        # 1 / (M^-1)_ii (the diagonal M_ii, everything else locked, overstates it); crba
        # fills the upper triangle only
        mass_matrix = pin.crba(model, self.data, simulation.q0)
        mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
        inertia = 1.0 / np.diag(np.linalg.inv(mass_matrix))[v_index]
        stiffness = limit / saturation
        heavy = stiffness <= inertia * omega ** 2
        #: Joints too light for that stiffness at ``omega``: left on their position servos.
        self.light = tuple(n for n, keep in zip(joints, heavy, strict=True) if not keep)
        #: The torque-controlled joints, the order of :meth:`torques`.
        self.joints = tuple(n for n, keep in zip(joints, heavy, strict=True) if keep)
        self.indices = [simulation.loaded.joints[n] for n in self.joints]
        self.v_index = v_index[heavy]
        self.q_index = np.array([model.joints[model.getJointId(n)].idx_q
                                 for n in self.joints], dtype=int)
        self.limit = limit[heavy]
        #: where each torque-controlled joint sits among :attr:`all_joints`
        self._state_slots = [self.all_joints.index(n) for n in self.joints]
        #: PD gains [N m/rad, N m s/rad].
        self.kp = stiffness[heavy]
        self.kd = 2.0 * damping * np.sqrt(self.kp * inertia[heavy])
        self.omega = omega
        self._root_kp = np.sqrt(self.kp)
        #: The least share of the PD gains :meth:`torques` has used so far [-].
        self.least_gain_scale = 1.0
        self.pad_frames = {name: scene.frame_id(limb.pad_frame)
                           for name, limb in robot.limbs.items()}
        self.last_torque = np.zeros(len(self.joints))
        self._engaged = False
        #: limb -> the share its supporting light joints' servos keep (see the class)
        self.servo_shares = dict(servo_shares or {})
        self._light_indices = [simulation.loaded.joints[n] for n in self.light]
        self._light_v = np.array([model.joints[model.getJointId(n)].idx_v
                                  for n in self.light], dtype=int)
        self._light_limit = np.array([simulation.torque_limits[n] for n in self.light])
        chains = _limb_chains(robot)
        #: The limbs whose chain (base to pad) each light joint is on (a waist joint is on
        #: both arms'); it is a supporting limb's while any of them carries a load.
        self.light_limbs = tuple(chains.get(n, frozenset()) for n in self.light)
        self._light_feedforward = np.zeros(len(self.light))
        #: the supporting limbs the light joints' servo limits were last set for
        self._light_support: frozenset[str] | None = None
        self._light_on = np.zeros(len(self.light), dtype=bool)  # bounded, with feedforward

    def engage(self) -> None:
        """Switch the joints' velocity motors off: from now on only :meth:`apply` drives
        them."""
        pybullet.setJointMotorControlArray(
            self.simulation.loaded.robot, self.indices, pybullet.VELOCITY_CONTROL,
            forces=[0.0] * len(self.indices), physicsClientId=self.simulation.client)
        self._engaged = True

    def measured_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q in the scene's pinocchio layout, shape (nq,); velocities of :attr:`joints`
        [rad/s])."""
        sim = self.simulation
        states = pybullet.getJointStates(sim.loaded.robot, self.all_indices,
                                         physicsClientId=sim.client)
        q = np.array(sim.q0, dtype=float)
        q[self.all_q_index] = [s[0] for s in states]
        T = sim.base_pose()
        q[:3] = T[:3, 3]
        q[3:7] = pin.Quaternion(T[:3, :3]).coeffs()
        return q, np.array([states[i][1] for i in self._state_slots])

    def coupled_frequency(self, q: np.ndarray) -> float:
        """The highest natural frequency of the torque-controlled joints' PD stiffness,
        coupled through the robot's inverse mass matrix at ``q`` (every other joint and the
        base free, no contact) [rad/s]: sqrt(lambda_max(K^1/2 (M^-1)_SS K^1/2)) over the
        torque-controlled joints S."""
        minv = pin.computeMinverse(self.model, self.data, q)  # its upper triangle
        block = np.triu(minv[np.ix_(self.v_index, self.v_index)])
        block = block + np.triu(block, 1).T
        root = self._root_kp
        return math.sqrt(np.linalg.eigvalsh(root[:, None] * block * root[None, :])[-1])

    def gain_scale(self, q: np.ndarray) -> float:
        """The share of the PD stiffness used at ``q`` [-]: 1 while the coupled frequency
        (:meth:`coupled_frequency`) is at most ``omega``, else (omega / that frequency)^2,
        which brings it to ``omega`` (the damping is scaled by its square root, so the
        damping ratio stays)."""
        fastest = self.coupled_frequency(q)
        return 1.0 if fastest <= self.omega else (self.omega / fastest) ** 2

    def torques(self, targets: np.ndarray, velocities: np.ndarray,
                wrenches: Mapping[str, np.ndarray]) -> np.ndarray:
        """Joint torques [N m], :attr:`joints` order, for position ``targets`` [rad] and
        velocity ``velocities`` [rad/s] of those joints and the limbs' contact wrenches
        ``wrenches``, shape (6,) each: force on the robot [N] and its moment about the world
        origin [N m] (world axes)."""
        q, v = self.measured_state()
        model, data = self.model, self.data
        tau = pin.computeGeneralizedGravity(model, data, q).copy()
        if wrenches:
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            for limb, wrench in wrenches.items():
                frame = self.pad_frames[limb]
                J = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
                force = wrench[:3]
                moment = wrench[3:] - cross(data.oMf[frame].translation, force)
                tau -= J[:3].T @ force + J[3:].T @ moment
        if self.servo_shares:
            self._light_feedforward = np.clip(tau[self._light_v], -self._light_limit,
                                              self._light_limit)
        feedforward = tau[self.v_index]
        current = q[self.q_index]
        scale = self.gain_scale(q)
        self.least_gain_scale = min(self.least_gain_scale, scale)
        command = (feedforward + scale * self.kp * (targets - current)
                   + math.sqrt(scale) * self.kd * (velocities - v))
        return np.clip(command, -self.limit, self.limit)

    def apply(self, targets: np.ndarray, velocities: np.ndarray,
              wrenches: Mapping[str, np.ndarray]) -> None:
        """Command :meth:`torques` for the next physics step (PyBullet clears them after
        every step)."""
        if not self._engaged:
            self.engage()
        torque = self.torques(targets, velocities, wrenches)
        self.last_torque = torque
        sim = self.simulation
        pybullet.setJointMotorControlArray(
            sim.loaded.robot, self.indices, pybullet.TORQUE_CONTROL,
            forces=torque.tolist(), physicsClientId=sim.client)
        if not self.servo_shares or not self.light:
            return
        supporting = frozenset(limb for limb, wrench in wrenches.items() if np.any(wrench))
        if supporting != self._light_support:  # the shares are a function of the support
            share = self.light_shares(supporting)
            self._light_on = ~np.isnan(share)
            # the servo limits apply from the next track() on, the torques to the next step
            limits = np.where(self._light_on, share, 1.0) * self._light_limit
            sim.set_servo_limits(dict(zip(self.light, limits, strict=True)))
            self._light_support = supporting
        pybullet.setJointMotorControlArray(
            sim.loaded.robot, self._light_indices, pybullet.TORQUE_CONTROL,
            forces=np.where(self._light_on, self._light_feedforward, 0.0).tolist(),
            physicsClientId=sim.client)

    def light_shares(self, supporting) -> np.ndarray:
        """Per light joint (:attr:`light` order), the share of its torque limit its servo
        keeps while the limbs ``supporting`` carry loads: the smallest of
        :attr:`servo_shares` over those of its limbs, NaN (its full servo, no feedforward)
        when none is named."""
        return np.array([min((self.servo_shares[limb] for limb in limbs
                              if limb in supporting and limb in self.servo_shares),
                             default=math.nan) for limbs in self.light_limbs])


def _limb_chains(robot) -> dict[str, frozenset[str]]:
    """Joint name -> the limbs whose chains from the base to their pads the joint is on."""
    chains: dict[str, set[str]] = {}
    for name, limb in robot.limbs.items():
        for joint in robot.chain_joints(limb.pad_frame):
            chains.setdefault(joint, set()).add(name)
    return {joint: frozenset(limbs) for joint, limbs in chains.items()}

