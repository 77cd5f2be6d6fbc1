"""The engine's parameters are the model's: read back from PyBullet, not from rung's code."""

import pybullet
import pytest

from scenes import GRAVITY
from sim.physics import Simulation
from sim.settings import SimSettings


def test_gravity_step_and_solver_read_back(flat_scene):
    settings = SimSettings(time_step=2e-3, solver_iterations=60)
    with Simulation(flat_scene, flat_scene.standing_configuration(), settings=settings) as sim:
        params = pybullet.getPhysicsEngineParameters(physicsClientId=sim.client)
    assert params["gravityAccelerationX"] == 0.0 and params["gravityAccelerationY"] == 0.0
    assert params["gravityAccelerationZ"] == pytest.approx(-GRAVITY)
    assert params["fixedTimeStep"] == pytest.approx(2e-3)
    assert params["numSolverIterations"] == 60


def test_servo_torque_limits_are_the_urdf_efforts(caged_scene):
    """Non-finger servos run at the URDF's effort limit as PyBullet parsed it from the file
    (getJointInfo's maxForce); finger joints at the finger torque asked for."""
    stance_q = caged_scene.standing_configuration()
    with Simulation(caged_scene, stance_q, finger_torque=0.7) as sim:
        fingers = {
            joint
            for limb in caged_scene.robot.limbs.values()
            for finger in limb.fingers
            for joint in finger
        }
        assert fingers
        for name, limit in sim.torque_limits.items():
            info = pybullet.getJointInfo(
                sim.loaded.robot, sim.loaded.joints[name], physicsClientId=sim.client
            )
            if name in fingers:
                assert limit == pytest.approx(0.7)
            else:
                assert limit == pytest.approx(info[10]), name
                assert limit > 0
        assert sim.grip == pytest.approx(0.7 / caged_scene.robot.limbs["left_hand"].finger_torque)
