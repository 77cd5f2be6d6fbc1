"""The exact force-limited support test, solved as a small dense QP with daqp.

For contacts ``i`` with caps ``F_i`` [N], write each contact force as ``f_i = F_i g_i`` with
``g_i`` inside the contact's friction pyramid. The strength ratio is the LP optimum

    s* = min s  subject to  sum_i w_i(F_i g_i) = -w_d,  g_i in pyramid_i,
                            n_i . g_i <= s  (every contact),
                            sum_{i in e} F_i n_i . g_i <= s L_e  (every capped effector e).

daqp is a dual active-set solver for strictly convex QPs; it solves the LP's equivalent

    min 1/2 s^2 + 1/2 eps |g|^2

over the same constraints. Its ``s`` is feasible, so it is an upper bound on ``s*``; and since
every pyramid edge satisfies ``|g_i|^2 <= (1 + mu_i^2)(n_i . g_i)^2``, the QP optimum also gives
the lower bound ``s* >= s / sqrt(1 + eps K)`` with ``K = sum_i (1 + mu_i^2)``. Choosing
``eps = 1e-5 / K`` keeps the two bounds within 5e-6 relative for any number of contacts;
when they straddle 1 the stance is decided by an exact HiGHS LP instead, so ``stable`` is never
decided by the regularisation.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import daqp
import numpy as np
from scipy.optimize import linprog

from stability.contact_set import ContactSet
from stability.errors import StabilityError
from stability.pyramid import face_normals, tangent_basis
from stability.wrench import skew

logger = logging.getLogger(__name__)

#: Budget of the force regularisation: ``eps = REGULARIZATION / K`` (module docstring), so
#: the QP's ratio is within ``REGULARIZATION / 2`` relative of the LP optimum.
REGULARIZATION = 1e-5
#: Relative singular value below which Newton-Euler rows count as dependent.
RANK_TOLERANCE = 1e-10
_INF = 1e30
_EQUALITY = 5
_SOLVED = (1, 2)
_INFEASIBLE = -1


@dataclass(frozen=True, eq=False)
class Support:
    """How a method supports one wrench.

    Attributes:
        strength_ratio: Least uniform scale on all force limits at which the wrench is
            supported [-]; ``inf`` when no scale suffices.
        forces: Contact forces [N] that apply the wrench at that scale, shape (n, 3); None for
            methods that do not produce forces.
        exact: False when ``strength_ratio`` is the QP's upper bound (within 5e-6 relative of
            the LP optimum) rather than an exact LP optimum.
    """

    strength_ratio: float
    forces: np.ndarray | None
    exact: bool = True


def independent_rows(rows: np.ndarray) -> np.ndarray:
    """An orthonormal ``T`` (r, k) such that ``T @ rows`` has full row rank ``r``."""
    u, singular, _ = np.linalg.svd(rows, full_matrices=False)
    if singular.size == 0 or singular[0] == 0.0:
        return np.zeros((0, rows.shape[0]))
    rank = int(np.sum(singular > RANK_TOLERANCE * singular[0]))
    return u[:, :rank].T


def consistent(reduction: np.ndarray, target: np.ndarray) -> bool:
    """Whether ``target`` lies in the range kept by ``reduction`` (up to rounding)."""
    residual = target - reduction.T @ (reduction @ target)
    return float(np.linalg.norm(residual)) <= 1e-9 * max(1.0, float(np.linalg.norm(target)))


class ForceLimitedProblem:
    """The support problem of one contact set, set up once and solved for many wrenches.

    Holds a daqp workspace (mutable, not thread-safe): a planner keeps one per stance and calls
    :meth:`solve` for each disturbance. With ``capped=False`` it is the classic unbounded
    cone test (no force limits).

    Args:
        contact_set: The stance's contacts.
        capped: Whether force limits apply (the ``lp`` method) or not (``cone``).
    """

    def __init__(self, contact_set: ContactSet, *, capped: bool = True) -> None:
        self.contact_set = contact_set
        self.capped = capped
        n = len(contact_set)
        self._force_scale = float(np.max(contact_set.max_force))
        lever = contact_set.positions - contact_set.reference
        self._length_scale = max(float(np.max(np.linalg.norm(lever, axis=1))), 1e-2)
        self._n_vars = 3 * n + (1 if capped else 0)
        self._wrench_rows, rows, upper, lower, sense = self._constraints(lever)
        # Few contacts make Newton-Euler rank-deficient (two contacts cannot resist a moment
        # about the line through them); keep an independent set of its rows for daqp.
        self._reduction = independent_rows(self._wrench_rows)
        n_eq = len(self._reduction)
        self._A = np.vstack([self._reduction @ self._wrench_rows, rows])
        self._upper = np.concatenate([np.zeros(n_eq), upper])
        self._lower = np.concatenate([np.zeros(n_eq), lower])
        self._sense = np.concatenate([np.full(n_eq, _EQUALITY, dtype=np.int32), sense])
        self._n_eq = n_eq
        #: Divisors of the Newton-Euler rows: force [N] then moment [N m].
        self.wrench_scale = np.full(6, self._force_scale)
        self.wrench_scale[3:] *= self._length_scale
        self.wrench_scale.setflags(write=False)
        mu_sum = float(np.sum(1.0 + contact_set.mu**2))  # K in the module docstring
        eps = REGULARIZATION / mu_sum
        diagonal = np.full(self._n_vars, eps if capped else 1.0)
        if capped:
            diagonal[-1] = 1.0
        self._H = np.diag(diagonal)
        self._f = np.zeros(self._n_vars)
        #: The QP's ratio over the LP optimum is at most this factor (about 1 + 5e-6).
        self.certified_factor = float(np.sqrt(1.0 + eps * mu_sum))
        # Every wrench is producible when Newton-Euler keeps all 6 rows: skip the range check.
        self._full_rank = self._n_eq == 6
        # One daqp workspace per problem: set up once, then only the bounds change.
        self._model = daqp.Model()
        self._model.setup(self._H, self._f, self._A, self._upper, self._lower, self._sense)

    def _constraints(self, lever: np.ndarray):
        """Newton-Euler rows (6, n_vars), then the other rows over ``x = (g_1 .. g_n[, s])``
        with their bounds and daqp senses."""
        cs = self.contact_set
        n = len(cs)
        blocks = []  # (rows, upper, lower, sense)

        def rows_on_contacts(per_contact: np.ndarray, contacts: np.ndarray) -> np.ndarray:
            """Rows (k, m, 3) acting on contacts ``contacts`` -> a (k * m, n_vars) matrix."""
            out = np.zeros((len(contacts), per_contact.shape[1], n, 3))
            out[np.arange(len(contacts)), :, contacts, :] = per_contact
            flat = out.reshape(-1, 3 * n)
            return np.hstack([flat, np.zeros((len(flat), self._n_vars - 3 * n))])

        # Newton-Euler: 3 force rows and 3 moment rows, in units of the largest cap. Bounds are
        # set per query.
        scaled = cs.max_force / self._force_scale
        per_contact = np.concatenate(
            [
                scaled[:, None, None] * np.eye(3),
                skew(lever) * (scaled / self._length_scale)[:, None, None],
            ],
            axis=1,
        )  # (n, 6, 3)
        wrench_rows = np.zeros((6, self._n_vars))
        wrench_rows[:, : 3 * n] = per_contact.transpose(1, 0, 2).reshape(6, 3 * n)
        # Friction pyramids: a_ij . g_i >= 0; a frictionless contact pushes along n_i only.
        rough = np.flatnonzero(cs.mu > 0.0)
        smooth = np.flatnonzero(cs.mu == 0.0)
        if len(rough):
            faces = face_normals(cs.normals[rough], cs.mu[rough], cs.edges)
            blocks.append((rows_on_contacts(faces, rough), _INF, 0.0, 0))
        if len(smooth):
            t1, t2 = tangent_basis(cs.normals[smooth])
            blocks.append((rows_on_contacts(np.stack([t1, t2], 1), smooth), 0.0, 0.0, _EQUALITY))
            normal_rows = rows_on_contacts(cs.normals[smooth][:, None, :], smooth)
            blocks.append((normal_rows, _INF, 0.0, 0))
        if self.capped:
            # Per-contact caps: n_i . g_i - s <= 0.
            cap_rows = rows_on_contacts(cs.normals[:, None, :], np.arange(n))
            cap_rows[:, -1] = -1.0
            blocks.append((cap_rows, 0.0, -_INF, 0))
            # Per-effector caps: sum_i (F_i / L_e) n_i . g_i - s <= 0.
            for name, cap in cs.effector_limits.items():
                members = cs.members(name)
                weighted = (cs.max_force[members] / cap)[:, None] * cs.normals[members]
                row = rows_on_contacts(weighted[:, None, :], members).sum(axis=0, keepdims=True)
                row[0, -1] = -1.0
                blocks.append((row, 0.0, -_INF, 0))
        rows = np.vstack([block[0] for block in blocks])
        sizes = [len(block[0]) for block in blocks]
        upper = np.repeat([block[1] for block in blocks], sizes)
        lower = np.repeat([block[2] for block in blocks], sizes)
        sense = np.repeat([block[3] for block in blocks], sizes).astype(np.int32)
        return wrench_rows, rows, upper, lower, sense

    def _bounds(self, wrench: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Constraint bounds with the Newton-Euler rows set to ``wrench`` (scaled); None when
        ``wrench`` lies outside what the contacts can produce at all."""
        target = np.asarray(wrench, dtype=float) / self.wrench_scale
        if not (self._full_rank or consistent(self._reduction, target)):
            return None
        upper = self._upper.copy()
        lower = self._lower.copy()
        upper[: self._n_eq] = lower[: self._n_eq] = self._reduction @ target
        return upper, lower

    def constraint_system(self):
        """``(wrench_rows, rows, upper, lower, sense)`` over ``x = (g_1 .. g_n[, s])``.

        ``wrench_rows`` (6, n_vars) are Newton-Euler, to equal the wrench divided by
        :attr:`wrench_scale`; the other ``rows`` hold ``lower <= rows x <= upper`` in daqp's
        form (``sense`` 5 for equalities, 0 for inequalities). Returns copies.
        """
        return (
            self._wrench_rows.copy(),
            self._A[self._n_eq :].copy(),
            self._upper[self._n_eq :].copy(),
            self._lower[self._n_eq :].copy(),
            self._sense[self._n_eq :].copy(),
        )

    def _forces(self, x: np.ndarray) -> np.ndarray:
        n = len(self.contact_set)
        return x[: 3 * n].reshape(n, 3) * self.contact_set.max_force[:, None]

    def solve(self, wrench: np.ndarray) -> Support:
        """Support ``wrench``, shape (6,) [N, N m].

        ``wrench`` is what the contacts must apply (``-w_d``), with moments about the contact
        set's reference point.
        """
        bounds = self._bounds(wrench)
        if bounds is None:
            return Support(float("inf"), None)
        upper, lower = bounds
        self._model.update(bupper=upper, blower=lower)
        x, _, flag, _ = self._model.solve()
        if flag == _INFEASIBLE:
            return Support(float("inf"), None)
        if flag not in _SOLVED:
            logger.info("daqp returned exit flag %d; solving the exact LP instead", flag)
            return self.solve_exact(wrench)
        if not self.capped:
            return Support(0.0, self._forces(x))
        ratio = max(float(x[-1]), 0.0)
        if ratio / self.certified_factor <= 1.0 < ratio:
            return self.solve_exact(wrench)
        return Support(ratio, self._forces(x), exact=False)

    def solve_exact(self, wrench: np.ndarray) -> Support:
        """The same problem as an LP, solved by HiGHS through scipy: exact, ~100x slower."""
        bounds = self._bounds(wrench)
        if bounds is None:
            return Support(float("inf"), None)
        upper, lower = bounds
        cost = np.zeros(self._n_vars)
        if self.capped:
            cost[-1] = 1.0
        equality = self._sense == _EQUALITY
        has_upper = ~equality & (upper < _INF / 2)
        has_lower = ~equality & (lower > -_INF / 2)
        problem = {
            "A_ub": np.vstack([self._A[has_upper], -self._A[has_lower]]),
            "b_ub": np.concatenate([upper[has_upper], -lower[has_lower]]),
            "A_eq": self._A[equality],
            "b_eq": upper[equality],
            "bounds": [(None, None)] * self._n_vars,
        }
        # HiGHS's simplex can end undecided on nearly infeasible problems (statuses other than
        # optimal and infeasible); its interior-point method then settles them.
        for method in ("highs", "highs-ipm"):
            result = linprog(cost, method=method, **problem)
            if result.status in (0, 2):
                break
            logger.info("HiGHS (%s) did not decide the support LP: %s", method,
                           result.message)
        if result.status == 2:
            return Support(float("inf"), None)
        if result.status != 0:
            raise StabilityError(f"HiGHS could not solve the support LP: {result.message}")
        ratio = max(float(result.x[-1]), 0.0) if self.capped else 0.0
        return Support(ratio, self._forces(result.x))
