"""The estimators against analytic answers and against independent LPs (scipy/HiGHS)."""

import importlib

import numpy as np
import pytest
from scipy.optimize import linprog

from stability import (
    Contact,
    ContactSet,
    StabilityInputError,
    TooManyVerticesError,
    UnknownEffectorError,
    UnknownMethodError,
    disturbance_wrench,
    evaluate,
    support_polygon,
)
from stability.examples import G, ladder_stance
from stability.pyramid import edge_directions
from tests.stances import balanced_stance, random_com, random_stance

MASS = 48.0


def edge_matrix(contacts, limits, reference):
    """Columns: wrench of every pyramid edge at the given per-contact limit."""
    columns = []
    for contact, limit in zip(contacts, limits, strict=True):
        for edge in edge_directions(contact.normal[None], [contact.mu], 4)[0]:
            force = limit * edge
            lever = contact.position - reference
            columns.append(np.r_[force, np.cross(lever, force)])
    return np.array(columns).T


def reference_strength_ratio(contacts, com, mass, effector_limits=None):
    """The strength ratio as an LP over pyramid-edge weights (a second formulation, solved by
    HiGHS): min s  s.t.  W lambda = -w_d, lambda >= 0, sum_j lambda_ij <= s, effector caps."""
    reference = np.zeros(3)
    wrench = -disturbance_wrench(com, mass, reference=reference)
    limits = [c.max_force for c in contacts]
    W = edge_matrix(contacts, limits, reference)
    n_edges = W.shape[1]
    rows = []
    for i in range(len(contacts)):
        row = np.zeros(n_edges + 1)
        row[4 * i : 4 * i + 4] = 1.0
        row[-1] = -1.0
        rows.append(row)
    for name, cap in (effector_limits or {}).items():
        row = np.zeros(n_edges + 1)
        for i, contact in enumerate(contacts):
            if contact.effector == name:
                row[4 * i : 4 * i + 4] = contact.max_force / cap
        row[-1] = -1.0
        rows.append(row)
    result = linprog(
        np.r_[np.zeros(n_edges), 1.0],
        A_ub=np.array(rows),
        b_ub=np.zeros(len(rows)),
        A_eq=np.hstack([W, np.zeros((6, 1))]),
        b_eq=wrench,
        bounds=[(0, None)] * (n_edges + 1),
    )
    return result.fun if result.status == 0 else np.inf


def reference_hull_gauge(contacts, com, mass, limits):
    """Gauge of -w_d in conv({0} U generators): min sum(alpha), W alpha = -w_d, alpha >= 0."""
    reference = np.zeros(3)
    wrench = -disturbance_wrench(com, mass, reference=reference)
    W = edge_matrix(contacts, limits, reference)
    result = linprog(np.ones(W.shape[1]), A_eq=W, b_eq=wrench, bounds=[(0, None)] * W.shape[1])
    return result.fun if result.status == 0 else np.inf


def close(a, b, rel=1e-5):
    if np.isinf(a) or np.isinf(b):
        return np.isinf(a) and np.isinf(b)
    return abs(a - b) <= rel * max(1.0, abs(b))


# --- analytic cases -------------------------------------------------------------------------


def test_planar_grip_model_eq5():
    """Feet on a rung, hands 1 m above pulling horizontally, CoM 0.3 m behind: the hands'
    total normal force must reach m g d / h = 14.4 kgF (paper Eq 5)."""
    need = MASS * G * 0.3 / 1.0
    assert need / G == pytest.approx(14.4)
    contacts = ladder_stance(1, mass=MASS, hand_height=1.0, rung_radius=0.0, hand_limit=1e4)
    com = [-0.3, 0.0, 0.8]
    for factor, stable in ((1.001, True), (0.999, False)):
        cap = factor * need / 2  # two hands
        limits = {"left_hand": cap, "right_hand": cap}
        verdict = evaluate(contacts, com, MASS, effector_limits=limits)
        assert verdict.stable is stable
        assert verdict.strength_ratio == pytest.approx(1.0 / factor, rel=1e-6)
        hands = [i for i, c in enumerate(contacts) if c.effector.endswith("hand")]
        pull = sum(verdict.forces[i] @ contacts[i].normal for i in hands)
        assert pull == pytest.approx(need, rel=1e-6)


@pytest.mark.parametrize("method", ["lp", "minkowski", "hull", "cone", "zmp"])
def test_flat_ground_matches_the_support_polygon(method):
    """Strong feet with high friction on flat ground: stable exactly when the CoM projects
    inside the support polygon (ZMP equivalence)."""
    corners = [(x, y) for x in (-0.08, 0.14) for y in (0.06, 0.16)]
    contacts = [Contact([x, y, 0], [0, 0, 1], 1.0, 1e5, "left_foot") for x, y in corners]
    contacts += [Contact([x, -y, 0], [0, 0, 1], 1.0, 1e5, "right_foot") for x, y in corners]
    polygon = support_polygon(contacts)
    rng = np.random.default_rng(4)
    coms = np.column_stack(
        [rng.uniform(-0.2, 0.3, 40), rng.uniform(-0.3, 0.3, 40), np.full(40, 0.9)]
    )
    distance = polygon.polygon.signed_distance(polygon.frame.project(coms))
    coms = coms[np.abs(distance) > 1e-3]
    for com in coms:
        inside = bool(polygon.contains(com[None])[0])
        assert evaluate(contacts, com, MASS, method=method).stable is inside, com


def test_force_reproduces_the_wrench_and_respects_every_cap():
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(60):
        contacts, com = balanced_stance(rng, int(rng.integers(3, 9)), n_effectors=3)
        effectors = sorted({c.effector for c in contacts})
        limits = {name: float(rng.uniform(100.0, 600.0)) for name in effectors[:2]}
        verdict = evaluate(contacts, com, MASS, effector_limits=limits)
        if verdict.forces is None:
            continue
        checked += 1
        s = verdict.strength_ratio
        # Forces are checked to 1e-6 of the load (rows are scaled by m g).
        tol = 1e-6 * MASS * G
        wrench = np.zeros(6)
        for contact, force in zip(contacts, verdict.forces, strict=True):
            wrench += np.r_[force, np.cross(contact.position - com, force)]
            normal = force @ contact.normal
            assert -tol <= normal <= s * contact.max_force + tol
            tangential = np.linalg.norm(force - normal * contact.normal)
            assert tangential <= contact.mu * normal + tol
        np.testing.assert_allclose(
            wrench, np.r_[-MASS * np.array([0, 0, -G]), 0, 0, 0], atol=1e-4
        )
        for name, cap in limits.items():
            total = sum(
                f @ c.normal
                for c, f in zip(contacts, verdict.forces, strict=True)
                if c.effector == name
            )
            assert total <= s * cap + tol
    assert checked > 20


def test_lp_equals_an_independent_edge_weight_lp():
    rng = np.random.default_rng(5)
    decided = {True: 0, False: 0}
    for trial in range(80):
        if trial % 4 == 0:  # plain random stances: many cannot be supported at all
            contacts, com = (
                random_stance(rng, int(rng.integers(1, 9)), n_effectors=3),
                random_com(rng),
            )
        else:
            contacts, com = balanced_stance(rng, int(rng.integers(3, 9)), n_effectors=3)
        effectors = sorted({c.effector for c in contacts})
        limits = {name: float(rng.uniform(50.0, 500.0)) for name in effectors[:2]}
        verdict = evaluate(contacts, com, MASS, effector_limits=limits)
        expected = reference_strength_ratio(contacts, com, MASS, limits)
        assert close(verdict.strength_ratio, expected), (verdict.strength_ratio, expected)
        assert verdict.stable == (expected <= 1.0)
        decided[verdict.stable] += 1
    assert min(decided.values()) >= 15


def test_hull_gauge_equals_an_independent_lp():
    """qhull facets (Eq 6) against the gauge as a linear program over the same generators."""
    rng = np.random.default_rng(6)
    for n in (1, 2, 3, 5):
        for _ in range(8):
            contacts = random_stance(rng, n)
            com = random_com(rng)
            verdict = evaluate(contacts, com, MASS, method="hull")
            expected = reference_hull_gauge(contacts, com, MASS, [c.max_force for c in contacts])
            assert close(verdict.strength_ratio, expected, rel=1e-6)


def test_hull_handles_lower_dimensional_generators():
    # Frictionless coplanar feet: all edge wrenches lie in a 3D subspace.
    contacts = [
        Contact([x, y, 0], [0, 0, 1], 0.0, 2000.0, "feet") for x in (-0.1, 0.1) for y in (-0.1, 0.1)
    ]
    verdict = evaluate(contacts, [0.01, 0.02, 0.9], MASS, method="hull")
    expected = reference_hull_gauge(contacts, [0.01, 0.02, 0.9], MASS, [2000.0] * 4)
    assert close(verdict.strength_ratio, expected, rel=1e-6)
    assert verdict.stable
    # One contact: only a CoM straight above it can be held.
    single = [Contact([0, 0, 0], [0, 0, 1], 0.5, 2000.0, "foot")]
    assert evaluate(single, [0, 0, 1], MASS, method="hull").stable
    assert evaluate(single, [0.01, 0, 1], MASS, method="hull").strength_ratio == np.inf


def test_lp_equals_minkowski_with_one_contact_per_effector():
    rng = np.random.default_rng(7)
    stable = 0
    for n in (3, 4):
        for _ in range(8):
            contacts, com = balanced_stance(rng, n)
            lp = evaluate(contacts, com, MASS)
            minkowski = evaluate(contacts, com, MASS, method="minkowski")
            assert close(lp.strength_ratio, minkowski.strength_ratio)
            stable += lp.stable
    assert 3 <= stable <= 13
    # One or two contacts: both say no (or both yes) on random CoMs.
    for n in (1, 2):
        contacts, com = random_stance(rng, n), random_com(rng)
        lp = evaluate(contacts, com, MASS)
        minkowski = evaluate(contacts, com, MASS, method="minkowski")
        assert close(lp.strength_ratio, minkowski.strength_ratio)


def test_estimators_nest_hull_minkowski_lp_cone():
    """hull stable => minkowski stable => lp stable => cone stable (their sets nest)."""
    rng = np.random.default_rng(8)
    counts = {"hull": 0, "minkowski": 0, "lp": 0, "cone": 0}
    for _ in range(25):
        contacts, com = balanced_stance(rng, int(rng.integers(3, 5)), n_effectors=2)
        ratios = {m: evaluate(contacts, com, MASS, method=m).strength_ratio for m in counts}
        assert ratios["hull"] >= ratios["minkowski"] * (1 - 1e-6)
        assert ratios["minkowski"] >= ratios["lp"] * (1 - 1e-5)
        assert (ratios["cone"] == 0.0) == np.isfinite(ratios["lp"])
        for method, ratio in ratios.items():
            counts[method] += ratio <= 1.0
    assert counts["hull"] <= counts["minkowski"] <= counts["lp"] <= counts["cone"]
    assert counts["lp"] >= 8 and counts["cone"] == 25


def test_strength_ratio_scales_with_the_load():
    contacts = ladder_stance(2, mass=MASS, hand_limit=100.0)
    base = evaluate(contacts, [-0.25, 0.02, 0.8], MASS).strength_ratio
    assert 0 < base < np.inf
    heavier = evaluate(contacts, [-0.25, 0.02, 0.8], 2 * MASS).strength_ratio
    assert heavier == pytest.approx(2 * base, rel=1e-5)
    # Scaling mass and every limit together changes nothing.
    doubled = [Contact(c.position, c.normal, c.mu, 2 * c.max_force, c.effector) for c in contacts]
    assert evaluate(doubled, [-0.25, 0.02, 0.8], 2 * MASS).strength_ratio == pytest.approx(
        base, rel=1e-5
    )


def test_cone_matches_lp_feasibility():
    rng = np.random.default_rng(9)
    for _ in range(30):
        contacts = random_stance(rng, int(rng.integers(1, 6)))
        com = random_com(rng)
        cone = evaluate(contacts, com, MASS, method="cone")
        expected = reference_strength_ratio(contacts, com, MASS)
        assert cone.stable == np.isfinite(expected)


def test_dynamic_terms_enter_the_disturbance():
    contacts = ladder_stance(1, mass=MASS, hand_limit=1e4)
    com = np.array([-0.2, 0.0, 0.8])
    static = disturbance_wrench(com, MASS, reference=np.zeros(3))
    pushed = disturbance_wrench(
        com,
        MASS,
        reference=np.zeros(3),
        com_acceleration=[0, 0, 1.0],
        external_wrench=[10, 0, 0, 0, 0, 0],
        angular_momentum_rate=[0, 1.0, 0],
    )
    np.testing.assert_allclose(pushed[:3] - static[:3], [10, 0, -MASS])
    moment = np.cross(com, [10, 0, -MASS]) - np.array([0, 1.0, 0])
    np.testing.assert_allclose(pushed[3:] - static[3:], moment)
    # Accelerating upwards needs more force than standing still.
    still = evaluate(contacts, com, MASS)
    lifting = evaluate(contacts, com, MASS, com_acceleration=[0, 0, 3.0])
    assert lifting.strength_ratio > still.strength_ratio


def test_minkowski_refuses_large_sums_and_points_to_lp():
    contacts = ladder_stance(3, mass=MASS)
    with pytest.raises(TooManyVerticesError, match="use method='lp'"):
        evaluate(contacts, [-0.2, 0, 0.8], MASS, method="minkowski", max_vertices=500)


def test_unknown_method_lists_the_valid_ones():
    with pytest.raises(UnknownMethodError, match="valid methods: lp, minkowski, hull, cone, zmp"):
        evaluate(ladder_stance(1), [0, 0, 1], MASS, method="qhull")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"mass": 0.0}, r"mass.*0\.0.*> 0"),
        ({"mass": float("nan")}, "mass.*finite"),
        ({"com": [0, 0]}, r"com.*shape \(3,\)"),
        ({"gravity": [0, 0, float("inf")]}, "gravity.*finite"),
        ({"edges": 2}, r"edges = 2: expected an integer in \[3, 64\]"),
        ({"effector_limits": {"left_hand": -1.0}}, r"effector_limits\['left_hand'\].*> 0"),
        ({"effector_limits": [1.0]},
         r"effector_limits = \[1.0\]: expected a mapping of effector names"),
        ({"effector_limits": {"left_hnd": 50.0}}, "did you mean 'left_hand'"),
        ({"external_wrench": [0, 0, 0]}, r"external_wrench.*shape \(6,\)"),
        ({"contacts": []}, r"contacts = \[\]: expected at least one Contact"),
        ({"contacts": ["foot"]}, r"contacts\[0\] = 'foot': expected a stability.Contact"),
    ],
)
def test_bad_inputs_are_named(kwargs, message):
    arguments = {"contacts": ladder_stance(1), "com": [0, 0, 1], "mass": MASS}
    arguments.update(kwargs)
    with pytest.raises(StabilityInputError, match=message):
        evaluate(**arguments)


def test_limits_of_effectors_without_contacts_are_ignored_when_allowed():
    contacts = ladder_stance(1, limbs=("left_hand", "left_foot", "right_foot"))
    table = {"right_hand": 1.0, "left_hand": 500.0}
    with pytest.raises(StabilityInputError, match="'right_hand'"):
        evaluate(contacts, [-0.1, 0.05, 0.8], MASS, effector_limits=table)
    with_swing = evaluate(
        contacts, [-0.1, 0.05, 0.8], MASS, effector_limits=table, allow_unused_limits=True
    )
    without = evaluate(contacts, [-0.1, 0.05, 0.8], MASS, effector_limits={"left_hand": 500.0})
    assert with_swing.strength_ratio == pytest.approx(without.strength_ratio)


def test_contact_set_reference_is_the_mean_contact():
    contacts = ladder_stance(1)
    contact_set = ContactSet.build(contacts)
    np.testing.assert_allclose(contact_set.reference, np.mean([c.position for c in contacts], 0))


# --- the last call's contact set, reused for the same contacts ------------------------------


def test_the_same_contacts_reuse_the_last_contact_set_and_answer_as_new():
    evaluate_module = importlib.import_module("stability.evaluate")  # (the package's
    # ``evaluate`` attribute is the function)
    contacts = ladder_stance(2, mass=48.0, hand_limit=150.0)
    com = [-0.2, 0.0, 0.7]
    first = evaluate(contacts, com, 48.0)
    kept = evaluate_module._LAST.value
    again = evaluate(contacts, com, 48.0)
    assert evaluate_module._LAST.value is kept  # not built again
    assert again.strength_ratio == first.strength_ratio
    np.testing.assert_array_equal(again.forces, first.forces)
    # A contact replaced in the same list is seen: the answer is that of the new stance.
    weaker = [Contact(c.position, c.normal, c.mu, c.max_force / 4, c.effector)
              if c.effector.endswith("hand") else c for c in contacts]
    contacts[:] = weaker
    changed = evaluate(contacts, com, 48.0)
    assert evaluate_module._LAST.value is not kept
    evaluate_module._LAST.key = None
    assert changed.strength_ratio == evaluate(list(weaker), com, 48.0).strength_ratio
    assert changed.strength_ratio > first.strength_ratio


def test_reused_contacts_still_check_limits_and_edges():
    contacts = ladder_stance(1, mass=48.0)
    evaluate(contacts, [-0.2, 0.0, 0.7], 48.0, effector_limits={"left_hand": 100.0})
    with pytest.raises(UnknownEffectorError, match="left_hnad"):
        evaluate(contacts, [-0.2, 0.0, 0.7], 48.0, effector_limits={"left_hnad": 100.0})
    evaluate(contacts, [-0.2, 0.0, 0.7], 48.0, edges=4)
    with pytest.raises(StabilityInputError, match="edges"):
        evaluate(contacts, [-0.2, 0.0, 0.7], 48.0, edges=4.0)
    limits = {"left_hand": 100.0}
    capped = evaluate(contacts, [-0.2, 0.0, 0.7], 48.0, effector_limits=limits)
    limits["left_hand"] = 10.0  # the caller's mapping changed in place: seen
    tighter = evaluate(contacts, [-0.2, 0.0, 0.7], 48.0, effector_limits=limits)
    assert tighter.strength_ratio > capped.strength_ratio


def test_reused_contacts_with_unusable_limits_get_the_named_error():
    contacts = ladder_stance(1, mass=48.0)
    evaluate(contacts, [-0.2, 0.0, 0.7], 48.0, effector_limits={"left_hand": 100.0})
    with pytest.raises(StabilityInputError, match="left_hand"):
        evaluate(contacts, [-0.2, 0.0, 0.7], 48.0,
                 effector_limits={"left_hand": np.array([1.0, 2.0])})
