"""The LP backend shared by :mod:`stability.lp` and :mod:`stability.com_region`.

One canonical form, ``min c . x`` subject to ``A_eq x = b_eq``, ``A_ub x <= b_ub`` and
``lower <= x <= upper``, with three operations on it: the exact solve by HiGHS (through scipy,
its simplex first and its interior-point method when the simplex ends undecided), a fast solve
by daqp (a dual active-set solver; for LPs it runs proximal-point iterations), and
:func:`violation`, the check every answer passes before it is trusted. An answer of daqp that
fails the check is solved again by HiGHS; an answer of HiGHS that fails it raises
:class:`~stability.errors.SolverError`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import daqp
import numpy as np
from scipy.optimize import linprog

from stability.errors import SolverError

logger = logging.getLogger(__name__)

#: daqp's "infinite" bound.
INF = 1e30
#: daqp's sense code of an equality row.
EQUALITY = 5
#: daqp exit flags of a solved problem (optimal, or optimal within its soft tolerance).
DAQP_SOLVED = (1, 2)
#: daqp's exit flag of a primal-infeasible problem.
DAQP_INFEASIBLE = -1
#: Largest constraint violation accepted from any solver, in the problem's scaled units (the
#: rows are scaled so that the load is 1): daqp's default primal tolerance is 1e-6.
FEASIBILITY_TOLERANCE = 1e-6
#: HiGHS methods and options tried in turn: HiGHS's own choice and its interior point method at
#: their default tolerances (1e-7), then the dual simplex and the interior point at 1e-10.
_TIGHT = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
_HIGHS_ATTEMPTS = (
    ("highs", {}),
    ("highs-ipm", {}),
    ("highs-ds", _TIGHT),
    ("highs-ipm", _TIGHT),
)


@dataclass(frozen=True, eq=False)
class LinearProgram:
    """Constraints of an LP: ``A_eq x = b_eq``, ``A_ub x <= b_ub``, ``lower <= x <= upper``.

    Bounds may be ``-inf`` / ``inf``; ``A_ub`` may have no rows.
    """

    A_eq: np.ndarray
    b_eq: np.ndarray
    A_ub: np.ndarray
    b_ub: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @property
    def size(self) -> int:
        """Number of variables."""
        return self.A_eq.shape[1]


@dataclass(frozen=True, eq=False)
class Solution:
    """An LP answer: ``x`` is None when the LP is infeasible."""

    x: np.ndarray | None
    solver: str

    @property
    def infeasible(self) -> bool:
        return self.x is None


def violation(lp: LinearProgram, x: np.ndarray) -> float:
    """Largest violation of any constraint of ``lp`` at ``x`` (0 when ``x`` is feasible)."""
    worst = float(np.max(np.abs(lp.A_eq @ x - lp.b_eq), initial=0.0))
    if len(lp.b_ub):
        worst = max(worst, float(np.max(lp.A_ub @ x - lp.b_ub, initial=0.0)))
    worst = max(worst, float(np.max(lp.lower - x, initial=0.0)))
    return max(worst, float(np.max(x - lp.upper, initial=0.0)))


def solve_highs(cost: np.ndarray, lp: LinearProgram, what: str) -> Solution:
    """The exact solve of ``min cost . x`` over ``lp`` by HiGHS; ``what`` names the LP in
    messages.

    Raises:
        SolverError: HiGHS could not decide the LP, or its answer violates a constraint by
            more than :data:`FEASIBILITY_TOLERANCE`.
    """
    bounds = np.column_stack([lp.lower, lp.upper])
    bounds = [(None if np.isinf(a) else a, None if np.isinf(b) else b) for a, b in bounds]
    problem = {"A_eq": lp.A_eq, "b_eq": lp.b_eq, "bounds": bounds}
    if len(lp.b_ub):
        problem.update(A_ub=lp.A_ub, b_ub=lp.b_ub)
    # HiGHS's simplex can end undecided on nearly infeasible problems; its interior-point
    # method then settles them. HiGHS's tolerances apply to its own internal scaling, so an
    # answer can miss ours on badly conditioned contact sets (coincident engine points): it is
    # then solved again with tolerances a thousand times tighter before being refused.
    worst = float("inf")
    for method, options in _HIGHS_ATTEMPTS:
        result = linprog(cost, method=method, options=options, **problem)
        if result.status == 2:
            return Solution(None, "highs")
        if result.status != 0:
            logger.info("HiGHS (%s) did not decide the %s: %s", method, what, result.message)
            continue
        x = np.clip(result.x, lp.lower, lp.upper)
        worst = violation(lp, x)
        if worst <= FEASIBILITY_TOLERANCE:
            return Solution(x, "highs")
        logger.info("HiGHS (%s) answered the %s %.3g outside a constraint; retrying", method,
                    what, worst)
    if not np.isfinite(worst):
        raise SolverError(f"HiGHS could not solve the {what}: {result.message}")
    raise SolverError(
        f"HiGHS's answer to the {what} violates a constraint by {worst:.3g} (scaled), more "
        f"than the {FEASIBILITY_TOLERANCE:g} accepted"
    )


class DaqpLinearProgram:
    """A daqp workspace for one :class:`LinearProgram` whose cost changes between solves.

    Each :meth:`solve` checks daqp's answer with :func:`violation` and falls back to
    :func:`solve_highs` when daqp fails, exceeds the tolerance, or reports the LP infeasible
    (an infeasible answer is always confirmed by HiGHS: they are rare and decide an empty
    result).
    """

    def __init__(self, lp: LinearProgram, what: str) -> None:
        self.lp = lp
        self.what = what
        self.fallbacks = 0
        n = lp.size
        n_eq = len(lp.b_eq)
        self._A = np.vstack([lp.A_eq, lp.A_ub])
        self._upper = np.concatenate(
            [np.minimum(lp.upper, INF), lp.b_eq, np.minimum(lp.b_ub, INF)]
        )
        self._lower = np.concatenate(
            [np.maximum(lp.lower, -INF), lp.b_eq, np.full(len(lp.b_ub), -INF)]
        )
        self._sense = np.zeros(n + len(self._A), dtype=np.int32)
        self._sense[n : n + n_eq] = EQUALITY
        self._model: daqp.Model | None = None

    def solve(self, cost: np.ndarray) -> Solution:
        """``min cost . x``, checked; HiGHS when daqp's answer is not trusted."""
        try:
            if self._model is None:  # one workspace for every cost: only ``f`` changes
                self._model = daqp.Model()
                self._model.settings = {"eps_prox": 1e-3}  # proximal iterations: H is zero
                n = self.lp.size
                self._model.setup(np.zeros((n, n)), cost, self._A, self._upper, self._lower,
                                  self._sense)
            else:
                self._model.update(f=cost)
            x, _, flag, _ = self._model.solve()
        except RuntimeError as error:  # daqp refused the set-up (e.g. dependent equalities)
            logger.debug("daqp failed on the %s (%s); using HiGHS", self.what, error)
            return self._fallback(cost)
        if flag in DAQP_SOLVED and violation(self.lp, x) <= FEASIBILITY_TOLERANCE:
            return Solution(np.array(x), "daqp")
        logger.debug("daqp flag %d on the %s; confirming with HiGHS", flag, self.what)
        return self._fallback(cost)

    def _fallback(self, cost: np.ndarray) -> Solution:
        self.fallbacks += 1
        return solve_highs(cost, self.lp, self.what)
