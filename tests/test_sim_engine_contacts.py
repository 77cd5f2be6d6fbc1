"""Engine contact points turned into stability contacts, against the scene's own."""

import numpy as np
import pytest

from sim.engine_contacts import to_contacts
from sim.physics import Simulation
from sim.poses import tilt_pose
from stability import evaluate


def test_engine_contacts_match_scene_contacts_on_a_resting_pose(flat_scene):
    q = tilt_pose(flat_scene, 0.1, 0.3)
    stance = flat_scene.parse_stance("left_foot=ground,right_foot=ground")
    expected = flat_scene.contacts(q, stance)
    with Simulation(flat_scene, q) as simulation:
        simulation.step(200)  # pinned: the feet settle onto the ground
        engine = to_contacts(flat_scene, simulation.contacts())
        com = simulation.center_of_mass()
    assert len(engine) == len(expected)
    for contact in expected:
        distances = [np.linalg.norm(c.position - contact.position) for c in engine]
        match = engine[int(np.argmin(distances))]
        assert min(distances) < 2e-3
        np.testing.assert_allclose(match.normal, contact.normal, atol=1e-6)
        assert match.max_force == pytest.approx(contact.max_force)
        assert match.effector == contact.effector
        assert match.mu == pytest.approx(contact.mu)
    assert flat_scene.contact_limits(engine) == flat_scene.effector_limits(stance)
    # Both sets give the same verdict for the CoM PyBullet reports.
    np.testing.assert_allclose(com, flat_scene.center_of_mass(q), atol=2e-3)
    a = evaluate(
        engine,
        com,
        flat_scene.robot.mass,
        effector_limits=flat_scene.contact_limits(engine),
        gravity=(0, 0, -9.80665),
    )
    b = evaluate(
        expected,
        com,
        flat_scene.robot.mass,
        effector_limits=flat_scene.effector_limits(stance),
        gravity=(0, 0, -9.80665),
    )
    assert a.strength_ratio == pytest.approx(b.strength_ratio, rel=2e-2)


def test_pybullet_com_matches_pinocchio(flat_scene):
    q = tilt_pose(flat_scene, 0.15, 0.9)
    with Simulation(flat_scene, q) as simulation:
        np.testing.assert_allclose(
            simulation.center_of_mass(), flat_scene.center_of_mass(q), atol=1e-6
        )
