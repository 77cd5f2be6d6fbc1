"""sim.solver_convergence: one step from a saved state at several solver budgets, the state
restored afterwards. Physics: slow."""

from __future__ import annotations

import numpy as np
import pybullet
import pytest

from ik import StanceSolver
from sim.physics import Simulation
from sim.solver_convergence import limb_forces, solver_convergence

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def held(caged_scene):
    stance = caged_scene.parse_stance("left_hand=5,right_hand=5,left_foot=1,right_foot=1")
    return StanceSolver(caged_scene).candidates(stance, 4)[0].q


def _state(simulation):
    base = pybullet.getBasePositionAndOrientation(simulation.loaded.robot,
                                                  physicsClientId=simulation.client)
    return np.concatenate([base[0], base[1], simulation.joint_positions()])


def test_the_reference_budget_agrees_with_itself_and_the_state_is_restored(caged_scene, held):
    with Simulation(caged_scene, held) as simulation:
        simulation.step(300)
        simulation.release()
        simulation.step(200)
        before = _state(simulation)
        found = solver_convergence(simulation, (10, 100), reference=400)
        assert found[400] == 0.0
        assert set(found) == {10, 100, 400}
        assert all(0.0 <= value < 10.0 for value in found.values())
        # nothing moved, and the iteration budget is the simulation's again
        np.testing.assert_array_equal(_state(simulation), before)
        assert pybullet.getPhysicsEngineParameters(
            physicsClientId=simulation.client)["numSolverIterations"] == \
            simulation.settings.solver_iterations
        # the next step is the one an unprobed run takes: replayed from a saved copy
        copy = pybullet.saveState(physicsClientId=simulation.client)
        simulation.step()
        probed = (_state(simulation), limb_forces(simulation))
        pybullet.restoreState(stateId=copy, physicsClientId=simulation.client)
        simulation.step()
        np.testing.assert_array_equal(_state(simulation), probed[0])
        for limb, force in limb_forces(simulation).items():
            np.testing.assert_array_equal(force, probed[1][limb])


def test_limb_forces_carry_the_weight_of_a_released_stance(caged_scene, held):
    with Simulation(caged_scene, held) as simulation:
        simulation.step(300)
        simulation.release()
        simulation.step(500)
        total = sum(limb_forces(simulation).values())
        weight = caged_scene.robot.mass * 9.80665
        # at rest the contacts carry the weight (the base is no longer pinned)
        assert total[2] == pytest.approx(weight, rel=0.05)
        assert np.hypot(*total[:2]) < 0.05 * weight
