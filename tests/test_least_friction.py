"""stability.least_friction_scale: the least share of its friction a stance needs, checked
against a closed form (a pad on an incline needs tan(slope) of friction) and against an
independent edge-weight LP in scipy at the answer and just below it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from stability import STANDARD_GRAVITY, Contact, StabilityInputError, least_friction_scale
from stability.examples import ladder_stance

TOLERANCE = 1e-3


def _pad_on_incline(slope: float, mu: float) -> list[Contact]:
    """Four corners of a 0.2 x 0.1 m pad on a plane rising along x by ``slope`` [rad]."""
    normal = np.array([-math.sin(slope), 0.0, math.cos(slope)])
    along = np.array([math.cos(slope), 0.0, math.sin(slope)])
    side = np.array([0.0, 1.0, 0.0])
    return [Contact(0.1 * a * along + 0.05 * b * side, normal, mu, 1e4, "foot")
            for a in (-1, 1) for b in (-1, 1)]


def _holds_by_linprog(contacts, com, mass, scale: float, limits=None, edges: int = 4) -> bool:
    """Feasibility of static balance with every mu times ``scale``: forces as non-negative
    weights of the pyramid edges (the documented convention of stability.pyramid), each
    contact's and each limited effector's normal force within its cap."""
    columns, caps_rows, effector_rows = [], [], {}
    for i, c in enumerate(contacts):
        n = np.asarray(c.normal, float)
        a = np.array([0.0, 1.0, 0.0]) if abs(n[0]) > 0.9 else np.array([1.0, 0.0, 0.0])
        t1 = np.cross(n, a)
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        for j in range(edges):
            angle = 2 * math.pi * j / edges
            e = n + c.mu * scale * (math.cos(angle) * t1 + math.sin(angle) * t2)
            lever = np.asarray(c.position, float) - com
            columns.append(np.concatenate([e, np.cross(lever, e)]))
            caps_rows.append(i)
    A_eq = np.array(columns).T
    b_eq = np.array([0.0, 0.0, mass * STANDARD_GRAVITY, 0.0, 0.0, 0.0])
    m = A_eq.shape[1]
    A_ub, b_ub = [], []
    for i, c in enumerate(contacts):
        A_ub.append([1.0 if caps_rows[k] == i else 0.0 for k in range(m)])
        b_ub.append(c.max_force)
        effector_rows.setdefault(c.effector, []).append(i)
    for name, cap in (limits or {}).items():
        members = set(effector_rows[name])
        A_ub.append([1.0 if caps_rows[k] in members else 0.0 for k in range(m)])
        b_ub.append(cap)
    result = linprog(np.zeros(m), A_ub=np.array(A_ub), b_ub=np.array(b_ub), A_eq=A_eq,
                     b_eq=b_eq, bounds=(0, None), method="highs")
    return result.status == 0


@pytest.mark.parametrize(("slope_tan", "mu"), [(0.3, 0.8), (0.2, 0.4), (0.05, 1.0)])
def test_a_pad_on_an_incline_needs_the_tangent_of_its_slope(slope_tan, mu):
    contacts = _pad_on_incline(math.atan(slope_tan), mu)
    needed = least_friction_scale(contacts, [0.0, 0.0, 0.05], 10.0)
    assert needed == pytest.approx(slope_tan / mu, abs=TOLERANCE)
    assert needed >= slope_tan / mu - 1e-9  # what is returned holds


def test_level_ground_needs_no_friction_and_too_steep_an_incline_cannot_hold():
    assert least_friction_scale(_pad_on_incline(0.0, 0.5), [0.0, 0.0, 0.05], 10.0) == 0.0
    steep = _pad_on_incline(math.atan(0.9), 0.6)
    assert least_friction_scale(steep, [0.0, 0.0, 0.05], 10.0) == math.inf
    assert not _holds_by_linprog(steep, np.array([0.0, 0.0, 0.05]), 10.0, 1.0)


def test_a_solver_failure_at_little_friction_counts_as_not_holding(monkeypatch):
    """With (almost) no friction the LP can be too degenerate for HiGHS (measured on planned
    ladder stances: 'model_status is Unknown'). Such a failure below the full friction counts
    as not holding: the answer still holds and stays within the tolerance of the true one;
    a failure at the full friction is raised."""
    import stability.friction as friction
    from stability import SolverError

    real = friction.ForceLimitedProblem

    class FailsBelow(real):
        """The LP solver, failing whenever a contact's mu is below 0.01."""

        def solve_many(self, wrenches):
            if float(np.min(self.contact_set.mu)) < 0.01:
                raise SolverError("HiGHS could not solve the support LP (test)")
            return super().solve_many(wrenches)

    contacts = _pad_on_incline(math.atan(0.2), 0.4)
    monkeypatch.setattr(friction, "ForceLimitedProblem", FailsBelow)
    needed = least_friction_scale(contacts, [0.0, 0.0, 0.05], 10.0)
    assert needed == pytest.approx(0.5, abs=TOLERANCE)
    level = least_friction_scale(_pad_on_incline(0.0, 0.5), [0.0, 0.0, 0.05], 10.0)
    assert 0.0 < level <= 0.02 + TOLERANCE  # needs none; returned: a share that holds

    class AlwaysFails(real):
        def solve_many(self, wrenches):
            raise SolverError("HiGHS could not solve the support LP (test)")

    monkeypatch.setattr(friction, "ForceLimitedProblem", AlwaysFails)
    with pytest.raises(SolverError):
        least_friction_scale(contacts, [0.0, 0.0, 0.05], 10.0)


@pytest.mark.parametrize("seed", range(6))
def test_a_ladder_stance_agrees_with_an_independent_lp(seed):
    """Random CoMs behind a ladder, with capped hands: the answer holds by linprog and
    ``2 * TOLERANCE`` less friction does not."""
    rng = np.random.default_rng(seed)
    contacts = ladder_stance(1, mass=48.0, hand_limit=200.0)
    limits = {"left_hand": 150.0, "right_hand": 150.0}
    checked = 0
    for _ in range(40):
        com = np.array([rng.uniform(-0.4, 0.0), rng.uniform(-0.1, 0.1), rng.uniform(0.5, 1.0)])
        needed = least_friction_scale(contacts, com, 48.0, effector_limits=limits)
        if not 2 * TOLERANCE < needed <= 1.0:
            continue
        assert _holds_by_linprog(contacts, com, 48.0, needed + 1e-6, limits)
        assert not _holds_by_linprog(contacts, com, 48.0, needed - 2 * TOLERANCE, limits)
        checked += 1
    assert checked >= 5  # the draw must exercise friction-limited stances


def test_several_coms_need_the_most_any_one_of_them_needs():
    contacts = ladder_stance(1, mass=48.0, hand_limit=200.0)
    limits = {"left_hand": 150.0, "right_hand": 150.0}
    rng = np.random.default_rng(7)
    coms = np.column_stack([rng.uniform(-0.3, 0.0, 8), rng.uniform(-0.1, 0.1, 8),
                            rng.uniform(0.6, 0.9, 8)])
    each = [least_friction_scale(contacts, c, 48.0, effector_limits=limits) for c in coms]
    together = least_friction_scale(contacts, coms, 48.0, effector_limits=limits)
    assert together == pytest.approx(max(each), abs=TOLERANCE)
    with pytest.raises(StabilityInputError, match="com"):
        least_friction_scale(contacts, np.zeros((2, 2)), 48.0)


@pytest.mark.parametrize("tolerance", [0.0, -1e-3, 0.5, float("nan"), True])
def test_bad_tolerance(tolerance):
    with pytest.raises(StabilityInputError, match="tolerance"):
        least_friction_scale(_pad_on_incline(0.1, 0.5), [0.0, 0.0, 0.05], 10.0,
                             tolerance=tolerance)
