"""PyBullet runs at the scene's friction: read back from the engine, and measured on an incline.

Bullet multiplies two bodies' friction coefficients. At its default link friction (0.5) the
robot's contacts ran at half the scene's mu; both tests here fail at that setting.
"""

import math

import numpy as np
import pybullet
import pytest

from scenes import GRAVITY, Scene
from scenes.pybullet_loader import contact_friction, load_pybullet


def _dynamics(client, body, link):
    info = pybullet.getDynamicsInfo(body, link, physicsClientId=client)
    return {"lateral": info[1], "restitution": info[5], "rolling": info[6], "spinning": info[7]}


@pytest.mark.parametrize("preset", ["ladder_caged", "flat_ground"])
def test_every_robot_world_pair_has_the_scenes_friction(preset, request):
    scene = request.getfixturevalue({"ladder_caged": "caged_scene", "flat_ground": "flat_scene"}[
        preset
    ])
    loaded = load_pybullet(scene)
    try:
        friction = scene.config.friction
        for name, body in loaded.world.items():
            world = _dynamics(loaded.client, body, -1)
            mu = friction.ground if name == "ground" else friction.rungs
            for link, index in loaded.links.items():
                robot = _dynamics(loaded.client, loaded.robot, index)
                # Bullet's combination rules, computed from the two bodies' own values
                assert robot["lateral"] * world["lateral"] == pytest.approx(mu, abs=1e-12), (
                    link,
                    name,
                )
                rolling = robot["rolling"] * world["lateral"] + world["rolling"] * robot["lateral"]
                spinning = (
                    robot["spinning"] * world["lateral"] + world["spinning"] * robot["lateral"]
                )
                assert rolling == 0.0 and spinning == 0.0
                assert robot["restitution"] * world["restitution"] == 0.0
        combined = contact_friction(loaded)
        assert set(combined) == set(loaded.world)
        for name, values in combined.items():
            mu = friction.ground if name == "ground" else friction.rungs
            assert values["lateral"] == pytest.approx(mu, abs=1e-12)
    finally:
        loaded.disconnect()


def _slides(scene: Scene, slope: float, seconds: float = 1.0) -> float:
    """Distance [m] a box shaped and weighted like the robot's foot, with the friction PyBullet
    gives the robot's sole link, travels in ``seconds`` on the scene's ground tilted by
    ``slope`` [rad] (gravity tilted instead of the ground: the same mechanics)."""
    loaded = load_pybullet(scene)
    client = loaded.client
    try:
        sole = loaded.links["left_sole"]
        foot = loaded.links["left_foot"]
        lateral = _dynamics(client, loaded.robot, sole)["lateral"]
        mass = pybullet.getDynamicsInfo(loaded.robot, foot, physicsClientId=client)[0]
        half = np.asarray(
            pybullet.getCollisionShapeData(loaded.robot, foot, physicsClientId=client)[0][3]
        ) / 2
        pybullet.removeBody(loaded.robot, physicsClientId=client)  # only the ground stays
        shape = pybullet.createCollisionShape(
            pybullet.GEOM_BOX, halfExtents=half.tolist(), physicsClientId=client
        )
        block = pybullet.createMultiBody(
            baseMass=mass,
            baseCollisionShapeIndex=shape,
            basePosition=[0.0, 0.0, half[2] + 1e-4],
            physicsClientId=client,
        )
        pybullet.changeDynamics(
            block, -1, lateralFriction=lateral, rollingFriction=0.0, spinningFriction=0.0,
            restitution=0.0, physicsClientId=client,
        )
        pybullet.setTimeStep(1e-3, physicsClientId=client)
        pybullet.setPhysicsEngineParameter(numSolverIterations=100, physicsClientId=client)
        pybullet.setGravity(0, 0, -GRAVITY, physicsClientId=client)
        for _ in range(200):  # settle on level ground
            pybullet.stepSimulation(physicsClientId=client)
        start = np.asarray(pybullet.getBasePositionAndOrientation(block, physicsClientId=client)[0])
        pybullet.setGravity(
            GRAVITY * math.sin(slope), 0.0, -GRAVITY * math.cos(slope), physicsClientId=client
        )
        for _ in range(int(seconds / 1e-3)):
            pybullet.stepSimulation(physicsClientId=client)
        end = np.asarray(pybullet.getBasePositionAndOrientation(block, physicsClientId=client)[0])
        return float(np.linalg.norm(end - start))
    finally:
        loaded.disconnect()


@pytest.mark.parametrize("mu", [0.4, 0.6])
def test_a_foot_starts_sliding_at_atan_mu(mu):
    """Bisect the slope at which the foot slides more than 1 cm in 1 s; the analytic onset is
    atan(mu) (statics of a block on an incline)."""
    scene = Scene.load(
        "flat_ground", overrides=[("friction.ground", mu), ("friction.rungs", mu)]
    )
    onset = math.atan(mu)
    low, high = onset - math.radians(5), onset + math.radians(5)
    assert _slides(scene, low) < 0.01 and _slides(scene, high) > 0.01
    while high - low > math.radians(0.1):
        middle = 0.5 * (low + high)
        if _slides(scene, middle) > 0.01:
            high = middle
        else:
            low = middle
    assert math.degrees(onset) - 1.0 <= math.degrees(low) <= math.degrees(onset) + 1.0
    # one degree either side of the onset: it holds below and slides well above
    assert _slides(scene, onset - math.radians(1)) < 0.01
    assert _slides(scene, onset + math.radians(1)) > 0.05
