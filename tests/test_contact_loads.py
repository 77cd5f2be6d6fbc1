"""sim.contact_loads: the per-limb loads force control commands, checked by writing the
balance out anew (the limb wrenches against gravity at the CoM), by the margins and friction
each sharing promises, and on stances that cannot hold."""

from __future__ import annotations

import numpy as np
import pytest

from sim.contact_loads import LOAD_SHARINGS, friction_need, limb_loads
from stability import least_friction_scale
from stability.distribution import distribute_forces, widest_floor
from stability.examples import G, ladder_stance

MASS = 48.0
LIMBS = {name: name for name in ("left_hand", "right_hand", "left_foot", "right_foot")}
MU = 0.4  # ladder_stance's


def _stance():
    contacts = ladder_stance(2, mass=MASS, hand_limit=300.0)
    return contacts, {"left_hand": 300.0, "right_hand": 300.0}


def _foot_slack(loads) -> float:
    """The least mu N - |T| of a foot's summed force [N] (feet press on a horizontal rung:
    their contacts' normals are vertical)."""
    return min(MU * loads[limb][2] - np.linalg.norm(loads[limb][:2])
               for limb in ("left_foot", "right_foot"))


@pytest.mark.parametrize("sharing", LOAD_SHARINGS)
@pytest.mark.parametrize("com", [(-0.2, 0.0, 0.6), (-0.15, 0.05, 0.7), (-0.25, -0.04, 0.5)])
def test_the_limb_wrenches_balance_gravity_at_the_com(com, sharing):
    contacts, limits = _stance()
    loads = limb_loads(contacts, com, MASS, limits, LIMBS, sharing=sharing)
    assert set(loads) == set(LIMBS)
    weight = MASS * np.array([0.0, 0.0, -G])
    total = sum(loads.values())
    # forces cancel the weight; moments about the origin cancel the weight's at the CoM
    np.testing.assert_allclose(total[:3], -weight, atol=1e-6 * MASS * G)
    np.testing.assert_allclose(total[3:], -np.cross(com, weight), atol=1e-6 * MASS * G)


def test_least_friction_keeps_every_foot_within_the_need():
    contacts, limits = _stance()
    com = (-0.2, 0.0, 0.6)
    need = friction_need(contacts, com, MASS, limits)
    # an independent call with the arguments written out: the same bisection
    assert need == pytest.approx(least_friction_scale(
        contacts, com, MASS, effector_limits=limits, gravity=(0.0, 0.0, -G)), abs=1e-9)
    assert 0.0 < need < 1.0
    loads = limb_loads(contacts, com, MASS, limits, LIMBS, sharing="least_friction")
    for limb in ("left_foot", "right_foot"):
        force = loads[limb][:3]
        assert np.linalg.norm(force[:2]) <= MU * need * force[2] + 1e-6 * MASS * G


@pytest.mark.parametrize("com", [(-0.2, 0.0, 0.6), (-0.12, 0.08, 0.6)])
def test_the_widest_floor_is_kept_on_every_palm_and_sole(com):
    contacts, limits = _stance()
    loads = limb_loads(contacts, com, MASS, limits, LIMBS, sharing="widest_floor")
    floor = widest_floor(contacts, com, MASS, sorted(LIMBS), effector_limits=limits)
    assert floor > 1.0
    found = distribute_forces(contacts, com, MASS, effector_limits=limits,
                              floors=dict.fromkeys(LIMBS, floor * (1 - 1e-4)))
    for limb, wrench in loads.items():
        members = [i for i, c in enumerate(contacts) if c.effector == limb]
        np.testing.assert_allclose(wrench[:3], found.forces[members].sum(axis=0),
                                   atol=1e-3 * MASS * G)
    # the sharing keeps the floor: each contact less 4 x floor newtons along its normal
    # still in its pyramid (recomputed from the limb sums of the feet, whose normals agree)
    assert _foot_slack(loads) >= 2 * 4 * floor * MU * (1 - 1e-3) - 1e-6


def test_a_stance_that_cannot_hold_gets_no_loads():
    contacts, limits = _stance()
    com = (-1.5, 0.0, 0.6)  # far behind the ladder: no force distribution balances it
    assert friction_need(contacts, com, MASS, limits) == float("inf")
    for sharing in LOAD_SHARINGS:
        assert limb_loads(contacts, com, MASS, limits, LIMBS, sharing=sharing) == {}


def test_bad_input_is_named():
    contacts, limits = _stance()
    with pytest.raises(KeyError, match="left_foot"):
        limb_loads(contacts, (-0.2, 0.0, 0.6), MASS, limits,
                   {k: v for k, v in LIMBS.items() if k != "left_foot"})
    with pytest.raises(ValueError, match="least_frictoin"):
        limb_loads(contacts, (-0.2, 0.0, 0.6), MASS, limits, LIMBS, sharing="least_frictoin")
