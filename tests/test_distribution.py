"""stability.distribute_forces: the least-norm contact forces that hold a stance, checked
against an independent solve (scipy's SLSQP on the same quadratic program written in force
coordinates) and against lp's verdict on whether any distribution exists."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from stability import Contact, StabilityInputError, evaluate
from stability.distribution import distribute_forces, widest_floor
from stability.examples import G, ladder_stance
from stability.pyramid import face_normals

MASS = 48.0


def _balance_error(contacts, forces, com, mass):
    """|sum of contact wrenches + gravity's| about the world origin, written out anew."""
    force = forces.sum(axis=0) + mass * np.array([0.0, 0.0, -G])
    moment = sum(np.cross(c.position, f) for c, f in zip(contacts, forces, strict=True))
    moment = moment + np.cross(com, mass * np.array([0.0, 0.0, -G]))
    return max(np.abs(force).max(), np.abs(moment).max())


def _slsqp_forces(contacts, com, mass, limits):
    """The same problem by another route: edge weights from SLSQP (not daqp, not the
    module's matrices), the pyramid edges rebuilt from the face normals' neighbours."""
    edges = []
    for c in contacts:
        faces = face_normals(c.normal[None], np.array([c.mu]))[0]
        # an edge is where neighbouring faces meet: their cross product, scaled to normal 1
        rays = [np.cross(faces[j - 1], faces[j]) for j in range(len(faces))]
        edges.append([r / (r @ c.normal) for r in rays])
    edges = np.array(edges)  # (n, 4, 3)
    n, r = edges.shape[:2]
    load = mass * G
    gravity = np.array([0.0, 0.0, -1.0])  # in units of the weight: SLSQP's tolerances

    def forces(w):
        return np.einsum("nr,nrk->nk", w.reshape(n, r), edges)

    def balance(w):
        f = forces(w)
        moment = sum(np.cross(c.position, fi) for c, fi in zip(contacts, f, strict=True))
        return np.concatenate([f.sum(axis=0) + gravity, moment + np.cross(com, gravity)])

    constraints = [{"type": "eq", "fun": balance}]
    for name, cap in limits.items():
        members = [i for i, c in enumerate(contacts) if c.effector == name]
        constraints.append({"type": "ineq", "fun": lambda w, m=members, cap=cap:
                            cap / load - w.reshape(n, r)[m].sum()})
    start = np.full(n * r, 1.0 / (n * r))
    result = minimize(lambda w: w @ w, start, jac=lambda w: 2 * w, method="SLSQP",
                      bounds=[(0, None)] * (n * r), constraints=constraints,
                      options={"ftol": 1e-12, "maxiter": 1000})
    assert result.success, result.message
    return load * forces(result.x)


@pytest.mark.parametrize("limits", [{}, {"left_hand": 250.0, "right_hand": 250.0}])
@pytest.mark.parametrize("com_x", [-0.25, -0.1])
def test_least_norm_forces_match_an_independent_solve(limits, com_x):
    contacts = ladder_stance(2)
    com = np.array([com_x, 0.02, 0.6])
    found = distribute_forces(contacts, com, MASS, effector_limits=limits)
    assert found is not None
    assert _balance_error(contacts, found.forces, com, MASS) < 1e-6 * MASS * G
    reference = _slsqp_forces(contacts, com, MASS, limits)
    np.testing.assert_allclose(found.forces, reference, atol=2e-3 * MASS * G)
    # every force lies in its pyramid and every cap holds
    for contact, force in zip(contacts, found.forces, strict=True):
        faces = face_normals(contact.normal[None], np.array([contact.mu]))[0]
        assert (faces @ force >= -1e-6 * MASS * G).all()
    for name, cap in limits.items():
        normal = sum(f @ c.normal for c, f in zip(contacts, found.forces, strict=True)
                     if c.effector == name)
        assert normal <= cap * (1 + 1e-6)


def test_friction_use_is_recomputed_from_the_forces():
    contacts = ladder_stance(1)
    found = distribute_forces(contacts, [-0.15, 0.0, 0.6], MASS)
    for contact, force, use in zip(contacts, found.forces, found.friction_use, strict=True):
        normal = force @ contact.normal
        tangential = np.linalg.norm(force - normal * contact.normal)
        assert use == pytest.approx(tangential / (contact.mu * normal), rel=1e-9)
        assert use <= 1.0 + 1e-6  # four edges lie inside the cone


@pytest.mark.parametrize("com_x", [-0.1, -0.6, -1.5])
def test_a_distribution_exists_exactly_when_lp_says_the_stance_holds(com_x):
    contacts = ladder_stance(1, hand_limit=150.0)
    com = [com_x, 0.0, 0.6]
    verdict = evaluate(contacts, com, MASS, method="lp")
    found = distribute_forces(contacts, com, MASS)
    if verdict.strength_ratio <= 1.0 - 1e-6:
        assert found is not None
        assert _balance_error(contacts, found.forces, com, MASS) < 1e-6 * MASS * G
    elif verdict.strength_ratio > 1.0 + 1e-6:
        assert found is None


def test_effector_wrench_sums_its_contacts():
    contacts = ladder_stance(2)
    found = distribute_forces(contacts, [-0.1, 0.0, 0.6], MASS)
    point = np.array([0.1, -0.2, 0.3])
    wrench = found.effector_wrench("left_foot", point)
    members = [i for i, c in enumerate(contacts) if c.effector == "left_foot"]
    force = found.forces[members].sum(axis=0)
    moment = sum(np.cross(contacts[i].position - point, found.forces[i]) for i in members)
    np.testing.assert_allclose(wrench, np.concatenate([force, moment]), atol=1e-9)
    assert not found.effector_wrench("no_such_limb", point).any()


def test_bad_input_names_the_field():
    contacts = ladder_stance(1)
    with pytest.raises(StabilityInputError, match="mass"):
        distribute_forces(contacts, [0, 0, 0.6], -1.0)
    with pytest.raises(StabilityInputError, match="gravity"):
        distribute_forces(contacts, [0, 0, 0.6], MASS, gravity=(0.0, 0.0, 0.0))
    with pytest.raises(StabilityInputError, match="left_hnad"):
        distribute_forces(contacts, [0, 0, 0.6], MASS, effector_limits={"left_hnad": 1.0})
    with pytest.raises(StabilityInputError, match="contacts"):
        distribute_forces([], [0, 0, 0.6], MASS)


def test_one_flat_foot_under_its_com_carries_the_weight_without_friction():
    square = [(0.1, 0.05), (0.1, -0.05), (-0.1, 0.05), (-0.1, -0.05)]
    contacts = [Contact([x, y, 0.0], [0, 0, 1], 0.5, 1e4, "foot") for x, y in square]
    found = distribute_forces(contacts, [0.0, 0.0, 0.9], MASS)
    np.testing.assert_allclose(found.forces[:, 2], MASS * G / 4, rtol=1e-6)
    np.testing.assert_allclose(found.forces[:, :2], 0.0, atol=1e-6 * MASS * G)
    np.testing.assert_allclose(found.friction_use, 0.0, atol=1e-6)


FLOORED = ("left_hand", "right_hand", "left_foot", "right_foot")


def _widest_floor_by_faces(contacts, com, mass, limits, floored, edges=4):
    """The widest floor written another way: forces f_i as unknowns (not edge weights), a
    floored contact's force less ``edges t`` newtons along its normal inside its pyramid by
    the face inequalities, maximise t (scipy's HiGHS on a separate formulation)."""
    n = len(contacts)
    size = 3 * n + 1
    weight = mass * np.array([0.0, 0.0, -G])
    A_eq = np.zeros((6, size))
    for i, c in enumerate(contacts):
        A_eq[:3, 3 * i:3 * i + 3] = np.eye(3)
        x, y, z = c.position
        A_eq[3:, 3 * i:3 * i + 3] = [[0, -z, y], [z, 0, -x], [-y, x, 0]]  # p x f
    b_eq = -np.concatenate([weight, np.cross(com, weight)])
    rows, upper = [], []
    for i, c in enumerate(contacts):
        faces = face_normals(c.normal[None], np.array([c.mu]), edges)[0]  # inward: a.f >= 0
        for a in faces:
            row = np.zeros(size)
            row[3 * i:3 * i + 3] = -a
            if c.effector in floored:  # a . (f - edges t n) >= 0
                row[-1] = edges * (a @ c.normal)
            rows.append(row)
            upper.append(0.0)
    for name, cap in limits.items():
        row = np.zeros(size)
        for i, c in enumerate(contacts):
            if c.effector == name:
                row[3 * i:3 * i + 3] = c.normal
        rows.append(row)
        upper.append(cap)
    cost = np.zeros(size)
    cost[-1] = -1.0
    bounds = [(None, None)] * (3 * n) + [(0, None)]
    result = linprog(cost, A_ub=np.array(rows), b_ub=upper, A_eq=A_eq, b_eq=b_eq,
                     bounds=bounds, method="highs")
    return None if result.status == 2 else result.x[-1]


@pytest.mark.parametrize("com", [(-0.2, 0.0, 0.6), (-0.1, 0.05, 0.7), (-0.3, -0.03, 0.5)])
@pytest.mark.parametrize("floored", [FLOORED, ("left_foot", "right_foot")])
def test_the_widest_floor_matches_a_face_formulation(com, floored):
    contacts = ladder_stance(2, hand_limit=300.0)
    limits = {"left_hand": 300.0, "right_hand": 300.0}
    floor = widest_floor(contacts, com, MASS, floored, effector_limits=limits)
    reference = _widest_floor_by_faces(contacts, com, MASS, limits, floored)
    assert floor == pytest.approx(reference, abs=1e-6 * MASS * G)
    assert floor > 0.0


def test_a_distribution_keeps_its_floors():
    contacts = ladder_stance(2, hand_limit=300.0)
    com = np.array([-0.2, 0.0, 0.6])
    floor = widest_floor(contacts, com, MASS, FLOORED)
    kept = 0.999 * floor
    found = distribute_forces(contacts, com, MASS, floors=dict.fromkeys(FLOORED, kept))
    assert found is not None
    assert _balance_error(contacts, found.forces, com, MASS) < 1e-6 * MASS * G
    for contact, force in zip(contacts, found.forces, strict=True):
        faces = face_normals(contact.normal[None], np.array([contact.mu]))[0]
        # less 4 x floor newtons along its normal, the force is still in its pyramid
        assert (faces @ (force - 4 * kept * contact.normal) >= -1e-6 * MASS * G).all()
    # a floor wider than the widest leaves no distribution
    assert distribute_forces(contacts, com, MASS,
                             floors=dict.fromkeys(FLOORED, 1.01 * floor)) is None
    # the floored least-norm answer has a larger smallest margin than the unfloored one
    plain = distribute_forces(contacts, com, MASS)

    def margin(distribution):  # the least newtons any contact could lose along its normal
        result = np.inf
        for contact, force in zip(contacts, distribution.forces, strict=True):
            faces = face_normals(contact.normal[None], np.array([contact.mu]))[0]
            result = min(result, min((faces @ force) / (faces @ contact.normal)))
        return result

    assert margin(found) > margin(plain) + 1.0


def test_a_stance_that_cannot_hold_has_no_floor():
    contacts = ladder_stance(1, hand_limit=150.0)
    assert widest_floor(contacts, [-1.5, 0.0, 0.6], MASS, FLOORED) is None


def test_bad_floors_are_named():
    contacts = ladder_stance(1)
    com = [-0.1, 0.0, 0.6]
    with pytest.raises(StabilityInputError, match="left_fot"):
        widest_floor(contacts, com, MASS, ["left_fot"])
    with pytest.raises(StabilityInputError, match="effectors"):
        widest_floor(contacts, com, MASS, "left_foot")
    with pytest.raises(StabilityInputError, match="effectors"):
        widest_floor(contacts, com, MASS, [])
    with pytest.raises(StabilityInputError, match="left_fot"):
        distribute_forces(contacts, com, MASS, floors={"left_fot": 1.0})
    with pytest.raises(StabilityInputError, match="floors"):
        distribute_forces(contacts, com, MASS, floors={"left_foot": -1.0})
