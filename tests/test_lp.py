"""The lp method's solver path (stability.lp, stability.backend) against independent LPs.

The independent LPs are written here over pyramid-edge weights in newtons, scaled by hand,
and solved by scipy's HiGHS: they share no code with the package.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

import stability.lp as lp_module
from stability import (
    STANDARD_GRAVITY,
    Contact,
    ContactSet,
    ForceLimitedProblem,
    StabilityInputError,
    UnknownEffectorError,
    disturbance_wrench,
    evaluate,
)
from stability.stance_file import load_stance_file
from tests.stances import balanced_stance

MASS = 48.0
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ladder_four_point.json"


def unit_edges(normal, mu, edges):
    """Pyramid edges n + mu b_j, with an independent tangent basis (any basis spans the
    same pyramid when the edges are rotated; rung's convention is only needed for equality
    of the edge list, not of the pyramid, so this test uses its own)."""
    normal = np.asarray(normal, float) / np.linalg.norm(normal)
    helper = np.array([1.0, 0, 0]) if abs(normal[0]) <= 0.9 else np.array([0, 1.0, 0])
    t1 = np.cross(normal, helper)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(normal, t1)
    angles = 2 * np.pi * np.arange(edges) / edges
    return normal + mu * (np.cos(angles)[:, None] * t1 + np.sin(angles)[:, None] * t2)


def reference_ratio(contacts, com, mass, effector_limits=None, edges=4):
    """min s over edge weights in [N]: sum w_k (e_k, p x e_k) = -w_d, w >= 0, normal force of
    every contact <= s F_i, of every effector <= s L_e. Rows are divided by m g by hand."""
    load = mass * STANDARD_GRAVITY
    wrench = -disturbance_wrench(com, mass, reference=np.zeros(3)) / load
    columns, owner = [], []
    for i, contact in enumerate(contacts):
        for e in unit_edges(contact.normal, contact.mu, edges):
            columns.append(np.r_[e, np.cross(contact.position, e)])
            owner.append(i)
    W = np.array(columns).T  # in units of the load: weights are forces / load
    owner = np.array(owner)
    rows = []
    for i, contact in enumerate(contacts):
        if contact.max_force < 1e4 * load:  # far larger caps cannot bind here
            rows.append(np.r_[(owner == i) * load / contact.max_force, -1.0])
    for name, cap in (effector_limits or {}).items():
        members = [i for i, c in enumerate(contacts) if c.effector == name]
        rows.append(np.r_[np.isin(owner, members) * load / cap, -1.0])
    if not rows:  # every cap far above the load: only feasibility matters
        rows.append(np.r_[np.zeros(len(owner)), -1.0])
    result = linprog(
        np.r_[np.zeros(len(owner)), 1.0],
        A_ub=np.array(rows),
        b_ub=np.zeros(len(rows)),
        A_eq=np.hstack([W, np.zeros((6, 1))]),
        b_eq=wrench,
        bounds=[(0, None)] * (len(owner) + 1),
    )
    return result.fun if result.status == 0 else np.inf


def flat_feet(cap, mu=1.0):
    corners = [(x, y) for x in (-0.08, 0.14) for y in (0.06, 0.16)]
    feet = [Contact([x, y, 0], [0, 0, 1], mu, cap, "left_foot") for x, y in corners]
    return feet + [Contact([x, -y, 0], [0, 0, 1], mu, cap, "right_foot") for x, y in corners]


def check_forces(verdict, contacts, com, mass, effector_limits=None, tol=1e-6):
    """The returned forces balance the load, lie in their pyramids and use at most the
    reported ratio of every cap (tolerances relative to the load)."""
    load = mass * STANDARD_GRAVITY
    total = np.zeros(6)
    for contact, force in zip(contacts, verdict.forces, strict=True):
        total += np.r_[force, np.cross(contact.position - com, force)]
        normal = force @ contact.normal
        assert normal >= -tol * load
        assert np.linalg.norm(force - normal * contact.normal) <= contact.mu * normal + tol * load
        assert normal <= verdict.strength_ratio * contact.max_force * (1 + 1e-9) + tol * load
    np.testing.assert_allclose(total[:3], [0, 0, mass * STANDARD_GRAVITY], atol=tol * load)
    np.testing.assert_allclose(total[3:], 0.0, atol=tol * load)
    for name, cap in (effector_limits or {}).items():
        pushed = sum(f @ c.normal for c, f in zip(contacts, verdict.forces, strict=True)
                     if c.effector == name)
        assert pushed <= verdict.strength_ratio * cap * (1 + 1e-9) + tol * load


# --- scaling: caps of very different sizes (issue 8 measurements) ---------------------------


def feet_or_refusal(cap):
    """flat_feet(cap), or None when Contact refuses the cap as bad input (a named error, an
    acceptable answer for caps beyond any robot's)."""
    try:
        return flat_feet(cap)
    except StabilityInputError as error:
        assert "max_force" in str(error)
        return None


@pytest.mark.parametrize("cap", [1e8, 1e9, 1e12, 1e100, 1e308])
def test_huge_caps_past_the_toes_are_unsupportable(cap):
    """Flat feet, CoM 0.2 m past the toes: no force distribution holds it, at any cap."""
    feet = feet_or_refusal(cap)
    if feet is None:
        return
    com = [0.34, 0.0, 0.9]
    assert reference_ratio(feet, com, MASS) == np.inf
    for method in ("lp", "cone"):
        verdict = evaluate(feet, com, MASS, method=method)
        assert not verdict.stable and verdict.strength_ratio == np.inf, (method, cap)


@pytest.mark.parametrize("cap", [1e8, 1e9, 1e12, 1e100, 1e308])
def test_huge_caps_over_the_feet_balance_the_load(cap):
    feet = feet_or_refusal(cap)
    if feet is None:
        return
    com = [0.02, 0.01, 0.9]
    verdict = evaluate(feet, com, MASS)
    assert verdict.stable
    # The ratio the forces use is measured against the real caps: tiny, never 0 with forces
    # out of balance.
    assert 0.0 < verdict.strength_ratio < 1e-5
    check_forces(verdict, feet, com, MASS)


def test_one_hand_contact_capped_at_5e5_newtons():
    stance = load_stance_file(EXAMPLE)
    contacts = list(stance.contacts)
    first = contacts[0]
    contacts[0] = Contact(first.position, first.normal, first.mu, 5e5, first.effector)
    verdict = evaluate(contacts, stance.com, stance.mass, effector_limits=stance.effector_limits)
    expected = reference_ratio(contacts, stance.com, stance.mass, stance.effector_limits)
    assert verdict.strength_ratio == pytest.approx(expected, rel=1e-6)
    assert verdict.strength_ratio == pytest.approx(0.5786, abs=1e-3)  # issue 8: 0.5788 at 9.81
    check_forces(verdict, contacts, stance.com, stance.mass, stance.effector_limits)


def test_caps_of_mixed_sizes_match_the_reference():
    rng = np.random.default_rng(21)
    for _ in range(30):
        contacts, com = balanced_stance(rng, int(rng.integers(3, 7)), n_effectors=3)
        # Some caps far above the load, some ordinary.
        contacts = [
            Contact(c.position, c.normal, c.mu, c.max_force * (1e7 if i % 3 == 0 else 1.0),
                    c.effector)
            for i, c in enumerate(contacts)
        ]
        verdict = evaluate(contacts, com, MASS)
        expected = reference_ratio(contacts, com, MASS)
        if np.isinf(expected):
            assert verdict.strength_ratio == np.inf
            continue
        # The reference leaves out caps above 1e4 loads; lp's ratio counts every cap, so it
        # may only be larger, and by no more than those caps' share.
        assert verdict.strength_ratio >= expected * (1 - 1e-6)
        assert verdict.strength_ratio <= expected * (1 + 1e-5) + 1e-6
        assert verdict.stable == (expected <= 1.0)


# --- the bounds and the fallbacks ------------------------------------------------------------


def test_bounds_bracket_the_exact_optimum():
    """Every fast answer: lower bound <= HiGHS optimum <= reported ratio (up to rounding),
    and the gap is within RATIO_GAP."""
    rng = np.random.default_rng(3)
    fast = 0
    for _ in range(80):
        contacts, com = balanced_stance(rng, int(rng.integers(3, 9)), n_effectors=3)
        contact_set = ContactSet.build(contacts)
        problem = ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY)
        wrench = -disturbance_wrench(com, MASS, reference=contact_set.reference)
        answer = problem.solve(wrench)
        exact = problem.solve_exact(wrench)
        assert exact.exact
        if answer.exact:
            continue
        fast += 1
        # HiGHS's optimum is exact to its own tolerance: its forces miss the load by ~1e-12
        # (scaled), which moves its ratio by |y| times that (measured: a dual bound proven
        # feasible in rational arithmetic sat 5e-12 above it); test_lp_bounds proves the
        # bound itself exactly.
        assert answer.lower_bound <= exact.strength_ratio * (1 + 1e-9)
        assert answer.strength_ratio >= exact.strength_ratio * (1 - 1e-7)
        assert answer.strength_ratio <= answer.lower_bound * (1 + lp_module.RATIO_GAP)
        assert answer.residual <= 1e-6 * MASS * STANDARD_GRAVITY
    assert fast >= 60


def test_residual_is_measured_and_bounded():
    rng = np.random.default_rng(4)
    for _ in range(20):
        contacts, com = balanced_stance(rng, 5, n_effectors=2)
        verdict = evaluate(contacts, com, MASS)
        # The verdict's residual is the forces' real Newton-Euler error.
        total = np.zeros(6)
        for contact, force in zip(contacts, verdict.forces, strict=True):
            total += np.r_[force, np.cross(contact.position - com, force)]
        error = np.abs(total - np.r_[0, 0, MASS * STANDARD_GRAVITY, 0, 0, 0])
        assert error.max() <= 1e-6 * MASS * STANDARD_GRAVITY * 4  # moments about another point
        assert verdict.residual <= 1e-6 * MASS * STANDARD_GRAVITY


class _BadModel:
    """Wraps a daqp model and perturbs its multipliers (a solver answering outside its
    tolerance)."""

    def __init__(self, model, shift):
        self.model = model
        self.shift = shift

    def update(self, **kwargs):
        return self.model.update(**kwargs)

    def solve(self):
        x, fval, flag, info = self.model.solve()
        info = dict(info)
        info["lam"] = info["lam"] + self.shift
        return x, fval, flag, info


def test_forced_fallback_when_the_residual_is_too_large():
    contacts, com = balanced_stance(np.random.default_rng(8), 4)
    contact_set = ContactSet.build(contacts)
    problem = ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY)
    wrench = -disturbance_wrench(com, MASS, reference=contact_set.reference)
    honest = problem.solve(wrench)
    assert not honest.exact and problem.fallbacks == 0
    problem._model = _BadModel(problem._model, 1e-3)  # edge weights off by 1e-3 loads
    answer = problem.solve(wrench)
    assert answer.exact and problem.fallbacks == 1
    assert answer.strength_ratio == pytest.approx(honest.strength_ratio, rel=1e-5)
    assert answer.residual <= 1e-6 * MASS * STANDARD_GRAVITY


def test_forced_fallback_when_daqp_fails():
    contacts, com = balanced_stance(np.random.default_rng(9), 4)
    contact_set = ContactSet.build(contacts)
    problem = ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY)
    wrench = -disturbance_wrench(com, MASS, reference=contact_set.reference)

    class Failing(_BadModel):
        def solve(self):
            x, fval, _, info = self.model.solve()
            return x, fval, -6, info  # daqp's "iteration limit" style failure

    problem._model = Failing(problem._model, 0.0)
    answer = problem.solve(wrench)
    assert answer.exact
    assert answer.strength_ratio == pytest.approx(reference_ratio(contacts, com, MASS), rel=1e-6)


def test_ratios_near_one_are_decided_by_the_exact_lp():
    """Scale every cap so the exact ratio is 1 +- 1e-7: the fast bounds straddle the decision
    window, so HiGHS decides; the verdict agrees with the reference either side."""
    rng = np.random.default_rng(10)
    contacts, com = balanced_stance(rng, 5)
    base = reference_ratio(contacts, com, MASS)
    for offset in (-1e-7, 1e-7):
        scale = base / (1.0 + offset)
        scaled = [Contact(c.position, c.normal, c.mu, c.max_force * scale, c.effector)
                  for c in contacts]
        contact_set = ContactSet.build(scaled)
        problem = ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY)
        wrench = -disturbance_wrench(com, MASS, reference=contact_set.reference)
        answer = problem.solve(wrench)
        assert answer.exact and problem.fallbacks == 1
        assert (answer.strength_ratio <= 1.0) == (offset < 0)


@pytest.mark.parametrize(("beyond", "supported"), [(1e-2, False), (1e-4, False), (1e-6, False),
                                                  (-1e-6, True), (-1e-3, True)])
def test_infeasible_answers_near_the_boundary_are_confirmed(beyond, supported):
    """Flat feet, CoM ``beyond`` [m] past the toe edge (0.14 m): unsupportable past it. Far
    out, the dual bound certifies it; near the edge, HiGHS confirms."""
    feet = flat_feet(1000.0)
    contact_set = ContactSet.build(feet)
    problem = ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY)
    com = [0.14 + beyond, 0.0, 0.9]
    answer = problem.solve(-disturbance_wrench(com, MASS, reference=contact_set.reference))
    assert np.isfinite(answer.strength_ratio) == supported
    assert np.isfinite(reference_ratio(feet, com, MASS)) == supported
    if not supported and beyond < 1e-3:
        assert problem.fallbacks == 1  # decided by the exact LP


def test_batch_solve_matches_single_solves():
    contacts, com = balanced_stance(np.random.default_rng(12), 6, n_effectors=3)
    contact_set = ContactSet.build(contacts)
    problem = ForceLimitedProblem(contact_set)
    coms = np.asarray(com) + np.random.default_rng(1).normal(scale=0.05, size=(25, 3))
    wrenches = np.array([-disturbance_wrench(c, MASS, reference=contact_set.reference)
                         for c in coms])
    batch = problem.solve_many(wrenches)
    for c, answer in zip(coms, batch, strict=True):
        expected = reference_ratio(contacts, c, MASS)
        if np.isinf(expected):
            assert answer.strength_ratio == np.inf
        else:
            assert answer.strength_ratio == pytest.approx(expected, rel=1e-5)


# --- warm starts: the library of earlier working sets ----------------------------------------


def scattered_loads(count, seed=0):
    """A 20-contact ladder stance and CoMs scattered in front of it (a sampling planner's
    loads)."""
    from stability.examples import ladder_stance

    contacts = ladder_stance(5, mass=MASS, hand_limit=120.0)
    rng = np.random.default_rng(seed)
    coms = np.column_stack([rng.uniform(-0.45, 0.0, count), rng.uniform(-0.1, 0.1, count),
                            rng.uniform(0.5, 1.0, count)])
    return contacts, coms


def test_warm_starts_give_the_exact_answers_of_scattered_loads():
    contacts, coms = scattered_loads(120)
    contact_set = ContactSet.build(contacts)
    problem = ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY)
    assert problem.warm_starts == lp_module.START_LIBRARY  # 20 caps: kept by default
    for com in coms:
        wrench = -disturbance_wrench(com, MASS, reference=contact_set.reference)
        answer = problem.solve(wrench)
        expected = reference_ratio(contacts, com, MASS)
        if np.isinf(expected):
            assert answer.strength_ratio == np.inf
        else:
            assert answer.strength_ratio == pytest.approx(expected, rel=1e-5)
            assert answer.lower_bound <= expected * (1 + 1e-9)


def test_warm_starts_cut_the_iterations_of_scattered_loads():
    """The same loads, in the same order, with and without the library: the answers agree
    and the library needs at most 60 % of daqp's iterations (measured: 49 %)."""
    contacts, coms = scattered_loads(300, seed=1)
    contact_set = ContactSet.build(contacts)
    wrenches = [-disturbance_wrench(c, MASS, reference=contact_set.reference) for c in coms]
    with_library = ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY)
    without = ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY, warm_starts=0)
    assert without.warm_starts == 0
    for wrench in wrenches:
        a, b = with_library.solve(wrench), without.solve(wrench)
        assert a.strength_ratio == pytest.approx(b.strength_ratio, rel=2e-5)
        assert (a.strength_ratio <= 1.0) == (b.strength_ratio <= 1.0)
    assert with_library.iterations <= 0.6 * without.iterations


def test_the_library_starts_from_the_nearest_earlier_direction():
    library = lp_module._StartLibrary(4, 5)

    def start(b):
        b = np.asarray(b, dtype=float)
        return library.start(b, float(np.linalg.norm(b)))

    assert start(np.ones(6)) is None  # empty: daqp's own start
    x, y = np.eye(6)[0], np.eye(6)[1]
    library.record(3.0 * x, 3.0, np.array([0.5, -0.2, 0.0, 0.0, 1e-3]), iterations=9)
    library.record(2.0 * y, 2.0, np.array([0.0, 0.0, -1.0, 0.7, 0.0]), iterations=9)
    # Multipliers > 0: active (1); < 0: active at the lower bound (3); 0: inactive.
    np.testing.assert_array_equal(start(x + 0.1 * y), [1, 3, 0, 0, 1])
    assert start(y + 0.1 * x) is None  # the last solve is the nearest: daqp's own
    library.record(5.0 * x, 5.0, np.zeros(5), iterations=lp_module.START_ITERATIONS)
    # A solve that needed few iterations is not kept, but it is the last one now.
    assert start(x) is None
    np.testing.assert_array_equal(start(y + 0.2 * x), [0, 0, 3, 1, 0])
    # A load within NEAR_START of the last one keeps daqp's own start, even when a kept
    # one is nearer still.
    d = (y + 0.05 * x) / np.linalg.norm(y + 0.05 * x)
    library.record(d, 1.0, np.array([0.0, 1.0, 0.0, 0.0, 0.0]), iterations=9)
    side = np.eye(6)[2]  # turned away from d about an axis of its own
    for turn, expected in ((0.5, None), (2.0, [0, 1, 0, 0, 0])):
        angle = math.radians(turn * lp_module.NEAR_START)
        library.record(np.cos(angle) * d + np.sin(angle) * side, 1.0, np.zeros(5),
                       iterations=1)
        if expected is None:
            assert start(d) is None
        else:
            np.testing.assert_array_equal(start(d), expected)


@pytest.mark.parametrize("value", [-1, 1.5, True, "64", lp_module.MAX_WARM_STARTS + 1])
def test_bad_warm_starts_are_refused(value):
    contact_set = ContactSet.build(scattered_loads(1)[0])
    with pytest.raises(StabilityInputError, match="warm_starts"):
        ForceLimitedProblem(contact_set, warm_starts=value)


def test_few_caps_keep_only_daqps_own_start():
    contact_set = ContactSet.build(balanced_stance(np.random.default_rng(3), 4)[0])
    assert ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY).warm_starts == 0
    assert ForceLimitedProblem(contact_set, load=MASS * STANDARD_GRAVITY,
                               warm_starts=8).warm_starts == 8


# --- pyramids and friction -------------------------------------------------------------------


@pytest.mark.parametrize("edges", [3, 6, 8])
def test_pyramids_with_other_edge_counts(edges):
    rng = np.random.default_rng(edges)
    checked = 0
    for _ in range(12):
        contacts, com = balanced_stance(rng, int(rng.integers(3, 7)), n_effectors=2)
        verdict = evaluate(contacts, com, MASS, edges=edges)
        expected = reference_ratio(contacts, com, MASS, edges=edges)
        if np.isinf(expected):
            assert verdict.strength_ratio == np.inf
            continue
        checked += 1
        assert verdict.strength_ratio == pytest.approx(expected, rel=1e-5)
        check_forces(verdict, contacts, com, MASS)
    assert checked >= 6


def test_frictionless_contacts():
    """mu = 0: each contact pushes along its normal only. Four frictionless feet hold a CoM
    over them (ratio = the largest share of one cap); a sideways load is unsupportable."""
    feet = [Contact([x, y, 0], [0, 0, 1], 0.0, 300.0, f"foot{i}")
            for i, (x, y) in enumerate([(-0.1, -0.1), (0.1, -0.1), (-0.1, 0.1), (0.1, 0.1)])]
    com = [0.0, 0.0, 0.9]
    verdict = evaluate(feet, com, MASS)
    expected = reference_ratio(feet, com, MASS, edges=4)
    # By symmetry each foot carries a quarter of the weight (the minimax spreads it evenly).
    assert expected == pytest.approx(MASS * STANDARD_GRAVITY / 4 / 300.0, rel=1e-9)
    assert verdict.strength_ratio == pytest.approx(expected, rel=1e-6)
    np.testing.assert_allclose(verdict.forces[:, :2], 0.0, atol=1e-9)
    pushed = evaluate(feet, com, MASS, external_wrench=[5.0, 0, 0, 0, 0, 0])
    assert pushed.strength_ratio == np.inf
    # Mixed: one rough contact among frictionless ones matches the reference too.
    mixed = feet[:3] + [Contact([0.1, 0.1, 0], [0, 0, 1], 0.5, 300.0, "foot3")]
    for load in ([2.0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]):
        verdict = evaluate(mixed, com, MASS, external_wrench=load)
        reference = reference_ratio_with_external(mixed, com, MASS, load)
        assert verdict.strength_ratio == pytest.approx(reference, rel=1e-6)


def reference_ratio_with_external(contacts, com, mass, external):
    """reference_ratio with an external force at the CoM (edges = 4)."""
    load = mass * STANDARD_GRAVITY
    wrench = -disturbance_wrench(com, mass, reference=np.zeros(3),
                                 external_wrench=external) / load
    columns, owner = [], []
    for i, contact in enumerate(contacts):
        for e in unit_edges(contact.normal, contact.mu, 4):
            columns.append(np.r_[e, np.cross(contact.position, e)])
            owner.append(i)
    owner = np.array(owner)
    rows = [np.r_[(owner == i) * load / c.max_force, -1.0] for i, c in enumerate(contacts)]
    result = linprog(np.r_[np.zeros(len(owner)), 1.0], A_ub=np.array(rows),
                     b_ub=np.zeros(len(rows)),
                     A_eq=np.hstack([np.array(columns).T, np.zeros((6, 1))]), b_eq=wrench,
                     bounds=[(0, None)] * (len(owner) + 1))
    return result.fun if result.status == 0 else np.inf


# --- misspelt effector limits ----------------------------------------------------------------


def test_misspelt_limits_raise_instead_of_removing_a_cap():
    """Issue 8: the example with hand caps at 0.3x has ratio 1.93; misspelt limit names used
    to drop the caps silently (ratio 0.197, "stable"). Now they raise, naming the name."""
    data = json.loads(EXAMPLE.read_text())
    stance = load_stance_file(EXAMPLE)
    contacts = [
        Contact(c.position, c.normal, c.mu, c.max_force * (0.3 if "hand" in c.effector else 1),
                c.effector)
        for c in stance.contacts
    ]
    limits = {name: 0.3 * cap for name, cap in data["effector_limits"].items()}
    capped = evaluate(contacts, stance.com, stance.mass, effector_limits=limits)
    assert capped.strength_ratio == pytest.approx(
        reference_ratio(contacts, stance.com, stance.mass, limits), rel=1e-6
    )
    assert capped.strength_ratio == pytest.approx(1.93, abs=0.01)
    misspelt = {"left_hnd": limits["left_hand"], "right_hand": limits["right_hand"]}
    with pytest.raises(UnknownEffectorError, match=r"'left_hnd'.*did you mean 'left_hand'") as info:
        evaluate(contacts, stance.com, stance.mass, effector_limits=misspelt)
    assert info.value.name == "left_hnd" and info.value.suggestion == "left_hand"
    assert set(info.value.known) == {"left_hand", "right_hand", "left_foot", "right_foot"}


def test_unused_limits_need_an_explicit_opt_in():
    contacts = [Contact([0, 0, 0], [0, 0, 1], 0.5, 800.0, "left_foot"),
                Contact([0, 0.2, 0], [0, 0, 1], 0.5, 800.0, "right_foot")]
    table = {"left_foot": 600.0, "right_hand": 50.0}  # one table for every stance
    with pytest.raises(UnknownEffectorError, match="allow_unused_limits=True"):
        evaluate(contacts, [0, 0.1, 0.9], MASS, effector_limits=table)
    allowed = evaluate(contacts, [0, 0.1, 0.9], MASS, effector_limits=table,
                       allow_unused_limits=True)
    used = evaluate(contacts, [0, 0.1, 0.9], MASS, effector_limits={"left_foot": 600.0})
    assert allowed.strength_ratio == pytest.approx(used.strength_ratio, rel=1e-9)


def test_cone_ignores_the_caps():
    """The cone answers the same whatever the caps (1 mN to 1e7 N), as the reference's
    feasibility does; lp's ratio scales inversely with them."""
    rng = np.random.default_rng(31)
    for _ in range(10):
        contacts, com = balanced_stance(rng, 4)
        supported = np.isfinite(reference_ratio(contacts, com, MASS))
        ratios = []
        for scale in (1e-5, 1.0, 1e5):
            scaled = [Contact(c.position, c.normal, c.mu, c.max_force * scale, c.effector)
                      for c in contacts]
            assert evaluate(scaled, com, MASS, method="cone").stable == supported
            ratios.append(evaluate(scaled, com, MASS).strength_ratio)
        if supported:
            assert ratios[0] == pytest.approx(ratios[1] * 1e5, rel=1e-5)
