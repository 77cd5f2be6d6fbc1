"""stability.backend: HiGHS answers are checked, retried with tighter tolerances, or refused."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import OptimizeResult, linprog

import stability.backend as backend
from stability import SolverError


def small_lp() -> backend.LinearProgram:
    """min x0 + x1 subject to x0 + 2 x1 = 1, x0 - x1 <= 0.5, 0 <= x <= 1: optimum (0, 1/2)."""
    return backend.LinearProgram(
        A_eq=np.array([[1.0, 2.0]]),
        b_eq=np.array([1.0]),
        A_ub=np.array([[1.0, -1.0]]),
        b_ub=np.array([0.5]),
        lower=np.zeros(2),
        upper=np.ones(2),
    )


def perturbed_linprog(bad_calls: int, error: float):
    """linprog whose first ``bad_calls`` answers are pushed ``error`` off the equality."""
    calls = []

    def fake(cost, *, method, options=None, **problem):
        calls.append((method, dict(options or {})))
        result = linprog(cost, method=method, options=options, **problem)
        if len(calls) <= bad_calls:
            x = result.x.copy()
            x[1] += error
            return OptimizeResult(x=x, status=0, message="perturbed")
        return result

    return fake, calls


def test_an_answer_within_tolerance_is_taken_at_once(monkeypatch):
    fake, calls = perturbed_linprog(0, 0.0)
    monkeypatch.setattr(backend, "linprog", fake)
    solution = backend.solve_highs(np.ones(2), small_lp(), "test LP")
    assert np.allclose(solution.x, [0.0, 0.5], atol=1e-9)
    assert len(calls) == 1


def test_an_answer_outside_tolerance_is_solved_again_tighter(monkeypatch):
    fake, calls = perturbed_linprog(2, 3e-6)  # both default-tolerance attempts miss by 6e-6
    monkeypatch.setattr(backend, "linprog", fake)
    solution = backend.solve_highs(np.ones(2), small_lp(), "test LP")
    assert backend.violation(small_lp(), solution.x) <= backend.FEASIBILITY_TOLERANCE
    assert [options for _, options in calls][2]["primal_feasibility_tolerance"] == 1e-10


def test_an_answer_that_never_meets_the_tolerance_is_refused(monkeypatch):
    fake, _ = perturbed_linprog(len(backend._HIGHS_ATTEMPTS), 3e-6)
    monkeypatch.setattr(backend, "linprog", fake)
    with pytest.raises(SolverError, match=r"test LP violates a constraint by 6e-06"):
        backend.solve_highs(np.ones(2), small_lp(), "test LP")
