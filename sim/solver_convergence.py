"""How far PyBullet's contact forces are from converged at a given solver budget.

PyBullet's constraint solver (projected Gauss-Seidel) stops after ``numSolverIterations``
sweeps whether or not the contact impulses have converged. :func:`solver_convergence` takes
one physics step from the same saved state at several iteration counts and compares every
limb's summed contact force with a reference count's: the load sharing the engine would
settle on against the one a budget stops at. The simulation is left exactly as it was.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pybullet

from scenes import GRAVITY
from sim.engine_contacts import owners


def limb_forces(simulation) -> dict[str, np.ndarray]:
    """Limb -> the summed contact force the world applies on its contact links, shape (3,)
    [N] (normal and friction)."""
    owner = owners(simulation.scene)
    forces: dict[str, np.ndarray] = {}
    for point in simulation.contacts():
        limb = owner.get(point.link)
        if limb is not None:
            force = point.normal_force * point.normal + point.friction_force
            forces[limb[0]] = forces.get(limb[0], np.zeros(3)) + force
    return forces


def solver_convergence(simulation, iterations: Sequence[int], *,
                       reference: int = 1000) -> dict[int, float]:
    """Per iteration count: the largest difference of a limb's summed contact force after one
    step at that count from the same step at ``reference`` iterations, over the robot's
    weight [-]. Motor and servo commands in force stay as they are; the state, the time and
    the iteration setting are restored afterwards.

    Args:
        simulation: A :class:`sim.physics.Simulation`.
        iterations: The counts to compare (each >= 1).
        reference: The count taken as converged.
    """
    counts = sorted({int(n) for n in iterations} | {int(reference)})
    if counts[0] < 1:
        raise ValueError(f"iterations: expected counts >= 1, got {counts[0]}")
    client = simulation.client
    weight = simulation.scene.robot.mass * GRAVITY
    budget = simulation.settings.solver_iterations
    state = pybullet.saveState(physicsClientId=client)
    try:
        forces = {}
        for count in counts:
            pybullet.restoreState(stateId=state, physicsClientId=client)
            pybullet.setPhysicsEngineParameter(numSolverIterations=count,
                                               physicsClientId=client)
            pybullet.stepSimulation(physicsClientId=client)
            forces[count] = limb_forces(simulation)
    finally:
        pybullet.restoreState(stateId=state, physicsClientId=client)
        pybullet.setPhysicsEngineParameter(numSolverIterations=budget,
                                           physicsClientId=client)
        pybullet.removeState(state, physicsClientId=client)
    converged = forces[reference]
    result = {}
    for count in counts:
        limbs = set(converged) | set(forces[count])
        result[count] = max((float(np.linalg.norm(forces[count].get(limb, np.zeros(3))
                                                  - converged.get(limb, np.zeros(3))))
                             for limb in limbs), default=0.0) / weight
    return result
