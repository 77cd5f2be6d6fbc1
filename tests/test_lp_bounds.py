"""The fast path's certificates, checked exactly; the one-shot path's shared daqp workspaces.

The lower bound is checked in rational arithmetic: daqp's dual point ``y`` with the least
multipliers that make it exactly feasible is the best bound that ``y`` certifies, and the
reported bound must not exceed it. The upper bound, the forces and their residual are
recomputed here from the contacts alone.
"""

import math
import threading
from fractions import Fraction

import numpy as np
import pytest
from scipy.optimize import nnls

import stability.lp as lp_module
from stability import (
    STANDARD_GRAVITY,
    Contact,
    ContactSet,
    ForceLimitedProblem,
    disturbance_wrench,
)
from stability.examples import ladder_stance
from stability.pyramid import edge_circle, edge_directions, scaled_frames, tangent_basis
from tests.force_lp import least_scale, pyramid_edges
from tests.stances import balanced_stance, random_com, random_stance

MASS = 48.0
LOAD = MASS * STANDARD_GRAVITY


class _Recording:
    """Wraps a daqp model and keeps the last dual point it returned."""

    def __init__(self, model):
        self.model = model
        self.x = None

    def update(self, **kwargs):
        return self.model.update(**kwargs)

    def solve(self):
        x, fval, flag, info = self.model.solve()
        self.x = x
        return x, fval, flag, info


def _best_bound(problem, b, x) -> Fraction:
    """``b . y / sum_i z_i`` with ``z_i = max(0, max_j G_ij . y) / c_i``: the least exactly
    feasible multipliers for ``y`` (contact caps only), in rational arithmetic on the
    problem's own rows."""
    y = [Fraction(v) for v in x[:6]]
    gain = sum(Fraction(float(v)) * w for v, w in zip(b, y, strict=True))
    columns = problem._columns
    need: dict[int, Fraction] = {}
    for k, owner in enumerate(problem._owner.tolist()):
        row = sum(Fraction(float(g)) * w for g, w in zip(columns[k], y, strict=True))
        need[owner] = max(need.get(owner, Fraction(0)), row)
    coef = problem.load / problem.contact_set.max_force
    total = sum(value / Fraction(float(coef[i])) for i, value in need.items())
    return gain / total


def _independent_columns(contacts, reference, length):
    """Edge wrenches (e, (p - o) x e / length), from numpy's cross and the pyramid's own
    tangent basis."""
    rows = []
    for contact in contacts:
        t1, t2 = tangent_basis(contact.normal[None])
        for j in range(4):
            angle = 2 * np.pi * j / 4
            edge = contact.normal + contact.mu * (np.cos(angle) * t1[0] + np.sin(angle) * t2[0])
            rows.append(np.r_[edge, np.cross(contact.position - reference, edge) / length])
    return np.array(rows)


def _cases():
    rng = np.random.default_rng(21)
    cases = []
    for _ in range(30):
        contacts, com = balanced_stance(rng, int(rng.integers(3, 9)))
        cases.append((contacts, com))
    for per_limb in (1, 2, 5):
        contacts = ladder_stance(per_limb, hand_limit=120.0)
        for _ in range(4):
            cases.append((contacts, rng.uniform([-0.45, -0.1, 0.5], [0.0, 0.1, 1.0])))
    return cases


def test_fast_bounds_are_certified_exactly():
    fast = 0
    for contacts, com in _cases():
        contact_set = ContactSet.build(contacts)
        problem = ForceLimitedProblem(contact_set, load=LOAD)
        recording = _Recording(problem._model)
        problem._model = recording
        wrench = -disturbance_wrench(com, MASS, reference=contact_set.reference)
        answer = problem.solve(wrench)
        if answer.exact:
            continue
        fast += 1
        # The rows the certificate is about are the contacts' edge wrenches.
        length = float(problem.wrench_scale[3] / LOAD)
        expected = _independent_columns(contacts, contact_set.reference, length)
        assert np.abs(problem._columns - expected).max() <= 1e-13
        # Lower bound: no more than the best bound daqp's y certifies exactly.
        b = wrench / problem.wrench_scale
        assert Fraction(answer.lower_bound) <= _best_bound(problem, b, recording.x)
        # Upper bound: the forces' largest share of a cap, from the forces themselves.
        forces = answer.forces
        shares = [float(c.normal @ f) / c.max_force for c, f in zip(contacts, forces,
                                                                        strict=True)]
        assert answer.strength_ratio == pytest.approx(max(shares), rel=1e-12, abs=1e-15)
        # Each force inside its pyramid: a non-negative combination of its edges.
        for contact, force in zip(contacts, forces, strict=True):
            edges = edge_directions(contact.normal[None], [contact.mu], 4)[0]
            _, distance = nnls(edges.T, force)
            assert distance <= 1e-9 * LOAD
        # Newton-Euler: the forces apply the wrench to 1e-6 of the load.
        total = np.zeros(6)
        for contact, force in zip(contacts, forces, strict=True):
            total += np.r_[force, np.cross(contact.position - contact_set.reference, force)]
        assert np.abs(total - wrench).max() <= 1e-6 * LOAD * 1.01
        assert answer.residual <= 1e-6 * LOAD
    assert fast >= 30


def test_loose_repair_never_exceeds_the_tight_one():
    for contacts, com in _cases()[:20]:
        contact_set = ContactSet.build(contacts)
        problem = ForceLimitedProblem(contact_set, load=LOAD)
        recording = _Recording(problem._model)
        problem._model = recording
        wrench = -disturbance_wrench(com, MASS, reference=contact_set.reference)
        problem.solve(wrench)
        b = wrench / problem.wrench_scale
        x = recording.x.copy()
        x[6:] -= 1e-7  # every row short by about 1e-7: both repairs must act
        loose = problem._lower_bound(b, x, tight=False)
        tight = problem._lower_bound(b, x, tight=True)
        assert loose <= tight * (1 + 1e-15)
        assert Fraction(loose) <= _best_bound(problem, b, x)


def _wrench_cases(seed: int, count: int):
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(count):
        n = int(rng.integers(3, 7))
        contacts, com = balanced_stance(rng, n, n_effectors=2)
        limits = {"effector_0": 300.0} if rng.uniform() < 0.5 else None
        contact_set = ContactSet.build(contacts, limits)
        wrench = -disturbance_wrench(random_com(rng) if rng.uniform() < 0.3 else com, MASS,
                                     reference=contact_set.reference)
        cases.append((contact_set, wrench))
    return cases


def _same(a, b) -> bool:
    if a.forces is None or b.forces is None:
        forces_equal = a.forces is None and b.forces is None
    else:
        forces_equal = np.array_equal(a.forces, b.forces)
    return (a.strength_ratio == b.strength_ratio and a.lower_bound == b.lower_bound
            and a.exact == b.exact and forces_equal)


@pytest.mark.parametrize("capped", [True, False])
def test_one_shot_workspace_solves_as_a_new_one(capped):
    """Shared workspaces of equal sizes, reused across stances and loads, answer exactly as
    a problem with its own workspace."""
    for contact_set, wrench in _wrench_cases(5, 40):
        own = ForceLimitedProblem(contact_set, capped=capped, load=LOAD).solve(wrench)
        once = lp_module.solve_once(contact_set, wrench, capped=capped, load=LOAD)
        assert _same(own, once)


@pytest.mark.parametrize("capped", [True, False])
def test_a_reused_one_shot_set_up_answers_as_a_new_one(capped):
    """Many loads on one stance, as a planner's states: the set-up is built once and reused,
    and every answer is the answer of a set-up built afresh for it."""
    rng = np.random.default_rng(21)
    for n in (4, 12):
        contacts, com = balanced_stance(rng, n, n_effectors=2)
        wrenches = [-disturbance_wrench(np.asarray(com) + rng.normal(scale=0.05, size=3),
                                        MASS, reference=ContactSet.build(contacts).reference)
                    for _ in range(15)]
        lp_module._RECENT.problems.clear()
        reused = [lp_module.solve_once(ContactSet.build(contacts), w, capped=capped, load=LOAD)
                  for w in wrenches]
        assert len(lp_module._RECENT.problems) == 1  # one set-up for every load
        for wrench, answer in zip(wrenches, reused, strict=True):
            lp_module._RECENT.problems.clear()
            fresh = lp_module.solve_once(ContactSet.build(contacts), wrench, capped=capped,
                                         load=LOAD)
            assert _same(answer, fresh)


def test_one_shot_set_ups_are_kept_by_exact_values():
    """A contact moved by one unit in the last place, another load scale or method, another
    cap, or the effectors' names swapped is a new set-up; the set-ups kept are bounded."""
    contacts, com = balanced_stance(np.random.default_rng(4), 5)
    contact_set = ContactSet.build(contacts)
    wrench = -disturbance_wrench(com, MASS, reference=contact_set.reference)
    lp_module._RECENT.problems.clear()
    first = lp_module.solve_once(contact_set, wrench, load=LOAD)
    moved = list(contacts)
    c = moved[0]
    moved[0] = Contact(np.nextafter(c.position, np.inf), c.normal, c.mu, c.max_force,
                       c.effector)
    lp_module.solve_once(ContactSet.build(moved), wrench, load=LOAD)
    lp_module.solve_once(contact_set, wrench, load=2 * LOAD)
    lp_module.solve_once(contact_set, wrench, capped=False, load=LOAD)
    recapped = [Contact(c.position, c.normal, c.mu, c.max_force * 2, c.effector)
                for c in contacts]
    lp_module.solve_once(ContactSet.build(recapped), wrench, load=LOAD)
    # The same arrays with the effectors' names swapped: the cap is another contact's.
    swap = {"effector_0": "effector_1", "effector_1": "effector_0"}
    renamed = [Contact(c.position, c.normal, c.mu, c.max_force, swap.get(c.effector,
                                                                         c.effector))
               for c in contacts]
    limits = {"effector_0": 0.1 * LOAD}
    swapped = ContactSet.build(renamed, limits)
    lp_module._RECENT.problems.clear()
    expected = ForceLimitedProblem(swapped, load=LOAD).solve(wrench)
    original = lp_module.solve_once(ContactSet.build(contacts, limits), wrench, load=LOAD)
    assert original.strength_ratio != pytest.approx(expected.strength_ratio, rel=1e-3)
    assert _same(lp_module.solve_once(swapped, wrench, load=LOAD), expected)
    lp_module._RECENT.problems.clear()
    first = lp_module.solve_once(contact_set, wrench, load=LOAD)
    lp_module.solve_once(ContactSet.build(moved), wrench, load=LOAD)
    lp_module.solve_once(contact_set, wrench, load=2 * LOAD)
    lp_module.solve_once(contact_set, wrench, capped=False, load=LOAD)
    lp_module.solve_once(ContactSet.build(recapped), wrench, load=LOAD)
    assert len(lp_module._RECENT.problems) == 5
    assert _same(lp_module.solve_once(contact_set, wrench, load=LOAD), first)
    for scale in np.linspace(1.1, 2.0, 2 * lp_module._RecentSetUps.LIMIT):
        lp_module.solve_once(contact_set, wrench, load=scale * LOAD)
    assert len(lp_module._RECENT.problems) == lp_module._RecentSetUps.LIMIT
    # A set-up larger than MAX_BYTES (here 100 contacts) is solved but not kept.
    lp_module._RECENT.problems.clear()
    large = ContactSet.build(ladder_stance(25))
    lp_module.solve_once(large, -disturbance_wrench([-0.2, 0, 0.7], MASS,
                                                    reference=large.reference), load=LOAD)
    assert not lp_module._RECENT.problems


def test_one_shot_workspaces_are_per_thread():
    cases = _wrench_cases(6, 30)
    expected = [ForceLimitedProblem(cs, load=LOAD).solve(w) for cs, w in cases]
    failures = []

    def work(offset):
        for index in range(len(cases)):
            i = (index + offset) % len(cases)
            answer = lp_module.solve_once(cases[i][0], cases[i][1], load=LOAD)
            if not _same(answer, expected[i]):
                failures.append(i)

    threads = [threading.Thread(target=work, args=(k * 7,)) for k in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not failures


@pytest.mark.parametrize("count", [5, 24, 25, 60])
def test_scaled_frames_follow_the_pyramid_convention(count):
    """Both the float loop (<= 24 contacts) and the array path give rows n, mu t1, mu t2."""
    rng = np.random.default_rng(count)
    normals = rng.normal(size=(count, 3))
    normals[0] = [0.95, 0.2, 0.0]  # |n_x| > 0.9: the helper axis is y
    normals[1] = [0.0, 0.0, 1.0]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    mu = rng.uniform(0.0, 1.0, count)
    mu[2] = 0.0
    frames = scaled_frames(normals, mu)
    t1, t2 = tangent_basis(normals)
    assert np.abs(frames[:, 0] - normals).max() <= 1e-15
    assert np.abs(frames[:, 1] - mu[:, None] * t1).max() <= 1e-15
    assert np.abs(frames[:, 2] - mu[:, None] * t2).max() <= 1e-15
    for edges in (3, 4, 8):
        assert np.abs(edge_circle(edges) @ frames - edge_directions(normals, mu, edges)).max() \
            <= 1e-15


def _mixed_stances():
    """Seeded stances with every kind of row: effector caps, a frictionless contact and a
    cap beyond ``UNBOUNDED_CAP`` loads (left out of the solver's problem)."""
    rng = np.random.default_rng(31)
    stances = []
    for index in range(12):
        contacts = random_stance(rng, int(rng.integers(3, 8)), n_effectors=2)
        if index % 3 == 1:  # a frictionless contact: one edge, its normal
            c = contacts[0]
            contacts[0] = Contact(c.position, c.normal, 0.0, c.max_force, c.effector)
        if index % 3 == 2:  # a cap the solver leaves out
            c = contacts[-1]
            contacts[-1] = Contact(c.position, c.normal, c.mu, 1e9 * LOAD, c.effector)
        limits = {"effector_0": float(rng.uniform(200.0, 600.0))} if index % 2 else {}
        stances.append((contacts, limits, random_com(rng)))
    return stances


@pytest.mark.parametrize("capped", [True, False])
def test_check_and_dual_rows_match_an_independent_construction(capped):
    """The rows every answer is checked with (Newton-Euler, cap shares, forces) and the
    dual's rows, against the pyramid edges built here with numpy's cross product."""
    rng = np.random.default_rng(32)
    for contacts, limits, _ in _mixed_stances():
        contact_set = ContactSet.build(contacts, limits)
        problem = ForceLimitedProblem(contact_set, capped=capped, load=LOAD)
        length = float(problem.wrench_scale[3] / LOAD)
        edges = [pyramid_edges(c.normal, c.mu)[: 1 if c.mu == 0.0 else 4] for c in contacts]
        owner = np.concatenate([np.full(len(e), i) for i, e in enumerate(edges)])
        u = rng.uniform(0.0, 1.0, len(owner))
        forces = np.array([LOAD * (u[owner == i] @ e) for i, e in enumerate(edges)])
        wrench = sum(np.r_[f, np.cross(c.position - contact_set.reference, f) / length]
                     for c, f in zip(contacts, forces, strict=True)) / LOAD
        normal_sums = np.array([u[owner == i].sum() for i in range(len(contacts))])
        shares = normal_sums * LOAD / contact_set.max_force
        effector_shares = [normal_sums[contact_set.members(name)].sum() * LOAD / cap
                           for name, cap in limits.items()]
        values = problem._checks @ u
        n_caps = len(contacts) + len(limits)
        assert np.abs(values[:6] - wrench).max() <= 1e-12
        np.testing.assert_allclose(values[6 : 6 + n_caps], np.r_[shares, effector_shares],
                                   rtol=1e-12)
        np.testing.assert_allclose(problem.edge_forces(u), forces, rtol=1e-12, atol=1e-9)
        # Dual rows: G_k . y - sum_caps coef z_cap, one z per kept cap, then the budget.
        y = rng.normal(size=6)
        z = rng.uniform(0.0, 1.0, problem._dual_A.shape[1] - 6)
        coef = LOAD / contact_set.max_force if capped else np.ones(len(contacts))
        kept = [i for i in range(len(contacts)) if coef[i] >= 1.0 / lp_module.UNBOUNDED_CAP]
        cover = np.zeros((len(owner), len(z)))
        for column, i in enumerate(kept):
            cover[owner == i, column] = coef[i]
        if capped:
            for column, (name, cap) in enumerate(limits.items(), start=len(kept)):
                cover[np.isin(owner, contact_set.members(name)), column] = LOAD / cap
        rows = problem._columns @ y - cover @ z
        assert np.abs(problem._dual_A[: len(owner)] @ np.r_[y, z] - rows).max() <= 1e-12
        np.testing.assert_array_equal(problem._dual_A[len(owner)], np.r_[np.zeros(6),
                                                                          np.ones(len(z))])


def test_ratios_of_mixed_stances_match_an_independent_lp():
    """Every kind of row solved: the strength ratio agrees with an LP written from the
    README's definitions (HiGHS), and the one-shot path agrees with the prepared one."""
    for contacts, limits, com in _mixed_stances():
        expected = least_scale(contacts, limits, com, MASS, (0.0, 0.0, -STANDARD_GRAVITY))
        contact_set = ContactSet.build(contacts, limits)
        wrench = -disturbance_wrench(com, MASS, reference=contact_set.reference)
        prepared = ForceLimitedProblem(contact_set, load=LOAD).solve(wrench)
        once = lp_module.solve_once(contact_set, wrench, load=LOAD)
        assert _same(prepared, once)
        if math.isinf(expected):
            assert math.isinf(prepared.strength_ratio)
        else:
            assert prepared.strength_ratio == pytest.approx(expected, rel=1e-5)
