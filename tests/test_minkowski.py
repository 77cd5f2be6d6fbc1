"""The paper's Minkowski sum with several contacts per effector, against an independent LP.

Each effector's set is the convex hull of {0} and its contacts' edge wrenches (edge ``j`` of
contact ``i`` is ``max_force_i (n_i + mu_i b_ij)`` at ``p_i``, the README's pyramid
convention); the sum over effectors supports the load at scale ``s`` when the required wrench
is ``sum_e sum_(i in e, j) lambda_ij w_ij`` with ``lambda >= 0`` and, per effector,
``sum lambda <= s``. The least such ``s`` is a small LP, solved here with scipy.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from stability import evaluate
from tests.stances import random_com, random_stance

G = 9.80665


def edge_wrenches(contact, com, edges=4):
    """(edges, 6) wrenches (force, moment about the CoM) of one contact's pyramid edges."""
    n = np.asarray(contact.normal, dtype=float)
    n = n / np.linalg.norm(n)
    helper = np.array([0.0, 1.0, 0.0]) if abs(n[0]) > 0.9 else np.array([1.0, 0.0, 0.0])
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    rows = []
    for j in range(edges):
        angle = 2.0 * np.pi * j / edges
        force = contact.max_force * (n + contact.mu * (np.cos(angle) * t1 + np.sin(angle) * t2))
        rows.append(np.r_[force, np.cross(np.asarray(contact.position) - com, force)])
    return np.array(rows)


def reference_ratio(contacts, com, mass, grouping):
    """Least scale s of the per-group hull sum that holds the robot up; inf if none."""
    columns, groups = [], []
    for contact in contacts:
        for wrench in edge_wrenches(contact, com):
            columns.append(wrench)
            groups.append(grouping(contact))
    W = np.array(columns).T  # (6, k)
    names = sorted(set(groups))
    k = W.shape[1]
    required = np.r_[0.0, 0.0, mass * G, 0.0, 0.0, 0.0]
    # variables (lambda_1..k, s): minimise s
    cost = np.r_[np.zeros(k), 1.0]
    A_eq = np.hstack([W, np.zeros((6, 1))])
    A_ub = np.zeros((len(names), k + 1))
    for row, name in enumerate(names):
        A_ub[row, [i for i, g in enumerate(groups) if g == name]] = 1.0
        A_ub[row, -1] = -1.0
    result = linprog(cost, A_ub=A_ub, b_ub=np.zeros(len(names)), A_eq=A_eq, b_eq=required,
                     bounds=[(0, None)] * (k + 1), method="highs")
    return result.x[-1] if result.status == 0 else np.inf


def stances(count=40):
    rng = np.random.default_rng(11)
    found = 0
    while found < count:
        contacts = random_stance(rng, 4, n_effectors=2)  # two contacts per effector
        com = random_com(rng)
        mass = float(rng.uniform(20.0, 60.0))
        yield contacts, com, mass
        found += 1


@pytest.mark.parametrize(("method", "grouping"), [
    ("minkowski", lambda contact: contact.effector),
    ("hull", lambda contact: "all"),
])
def test_sum_with_several_contacts_per_effector_matches_an_independent_lp(method, grouping):
    supported = 0
    for contacts, com, mass in stances():
        expected = reference_ratio(contacts, com, mass, grouping)
        got = evaluate(contacts, com, mass, method=method).strength_ratio
        if np.isinf(expected):
            assert np.isinf(got)
            continue
        supported += 1
        assert got == pytest.approx(expected, rel=1e-5, abs=1e-9)
    assert supported >= 10  # the sample exercises supported stances, not only refusals


def test_several_contacts_per_effector_separate_minkowski_from_lp():
    """With two contacts per effector, lp (a cap per contact) is below minkowski (one linear
    combination per effector), which is below the hull (one for all)."""
    strict = 0
    for contacts, com, mass in stances():
        ratios = {m: evaluate(contacts, com, mass, method=m).strength_ratio
                  for m in ("lp", "minkowski", "hull")}
        if np.isinf(ratios["hull"]):
            continue
        assert ratios["lp"] <= ratios["minkowski"] * (1 + 1e-6)
        assert ratios["minkowski"] <= ratios["hull"] * (1 + 1e-6)
        strict += ratios["lp"] < 0.99 * ratios["minkowski"]
    assert strict >= 5  # the methods really differ here
