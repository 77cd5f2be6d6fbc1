"""The exact force-limited support test: an LP over pyramid-edge weights, bracketed by daqp.

For contacts ``i`` with caps ``F_i`` [N] and effector caps ``L_e`` [N], write each contact
force as a non-negative combination of its pyramid's edges, ``f_i = P sum_j u_ij e_ij``, in
units of the load ``P`` [N] (``m |g|``; the edges have unit normal component, so
``n_i . f_i = P sum_j u_ij``). The strength ratio is the LP optimum

    s* = min s  subject to  G u = b  (Newton-Euler: the wrench divided by P),  u >= 0,
                            (P / F_i) sum_j u_ij <= s  (every contact),
                            (P / L_e) sum_{i in e} sum_j u_ij <= s  (every capped effector).

Every row is scaled by the load, not by the largest cap, so caps of any size leave the
problem well conditioned. A cap above :data:`UNBOUNDED_CAP` times the load is left out of the
solver's problem (it can bind only if the stance needs internal forces that large); the
reported ratio is still measured against every real cap.

daqp solves the LP's dual, ``max b . y`` over ``G_ij . y <= (P / F_i) z_i + sum_e (P / L_e)
z_e``, ``z >= 0``, ``sum z <= 1``, regularised by :data:`DUAL_REGULARIZATION`, in
6 + (number of caps) variables. From its output, every solve computes in plain arithmetic:

- a **lower bound** on ``s*``: the dual point, made exactly feasible, gives ``b . y <= s*``
  (weak duality);
- an **upper bound**: the multipliers are edge weights; clipped to ``u >= 0`` they give forces
  exactly inside their pyramids, whose Newton-Euler residual is checked against
  :data:`~stability.backend.FEASIBILITY_TOLERANCE` (1e-6 of the load), and the largest share
  of any cap they use is the reported ratio.

The fast answer is returned only when the residual passes, the bounds are consistent and
within :data:`RATIO_GAP` (1e-5) of each other, and both lie on one side of 1 by more than
:data:`DECISION_WINDOW` (1e-5); a lower bound above :data:`UNSUPPORTABLE_RATIO` certifies
``inf``. Everything else (ratios near 1, a residual above tolerance, an infeasibility the
bound does not certify, a daqp failure) is solved exactly by HiGHS
(:func:`stability.backend.solve_highs`), whose answer passes the same residual check or
raises :class:`~stability.errors.SolverError`. What the fast path delivers is therefore: forces
that balance the load to 1e-6 of it, inside every pyramid, using at most ``strength_ratio``
of every cap, with ``strength_ratio`` within 1e-5 of the optimum; ``stable`` decided by these
bounds only more than 1e-5 from 1.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from functools import lru_cache

import daqp
import numpy as np

from stability.backend import DAQP_SOLVED, FEASIBILITY_TOLERANCE, INF, LinearProgram, solve_highs
from stability.contact_set import ContactSet
from stability.errors import StabilityInputError

logger = logging.getLogger(__name__)

#: A cap above this multiple of the load is left out of the solver's problem [-].
UNBOUNDED_CAP = 1e4
#: Regularisation of the dual QP (on ``|y|^2 + |z|^2``); it makes the dual strictly convex
#: and perturbs the multipliers' Newton-Euler residual by about this much (scaled).
DUAL_REGULARIZATION = 1e-11
#: daqp's primal tolerance on the dual's rows: tight, since the lower bound repairs every
#: violation (daqp's default 1e-6 loosens the bound by about 1e-5 relative).
DUAL_PRIMAL_TOLERANCE = 1e-9
#: Both bounds must lie on one side of 1 by this much (relative) for the fast answer to
#: decide ``stable``; otherwise HiGHS decides. Wider than the residual tolerance.
DECISION_WINDOW = 1e-5
#: Largest relative gap between the bounds of a fast answer; the reported ratio (the upper
#: bound) is then within this of the optimum.
RATIO_GAP = 1e-5
#: Largest relative excess of the lower bound over the upper one that rounding and the
#: regularisation explain (measured: 3e-8); beyond it the fast answer is not trusted.
BOUND_CONSISTENCY = 1e-7
#: A lower bound above this certifies that the load cannot be supported at any practical
#: scale: reported as ``inf`` without an exact solve.
UNSUPPORTABLE_RATIO = 1e6
#: Relative singular value below which Newton-Euler rows count as dependent.
RANK_TOLERANCE = 1e-10


@dataclass(frozen=True, eq=False)
class Support:
    """How a method supports one wrench.

    Attributes:
        strength_ratio: Least uniform scale on all force limits at which the wrench is
            supported [-]; ``inf`` when no scale suffices.
        forces: Contact forces [N] that apply the wrench at that scale, shape (n, 3); None for
            methods that do not produce forces.
        exact: False when ``strength_ratio`` is the fast path's upper bound (the ratio its
            forces use, within :data:`RATIO_GAP` of the optimum) rather than an LP optimum.
        lower_bound: A certified lower bound on the optimum [-] (equal to
            ``strength_ratio`` for exact answers).
        residual: Largest Newton-Euler error of ``forces`` [N or N m]; None when not measured.
    """

    strength_ratio: float
    forces: np.ndarray | None
    exact: bool = True
    lower_bound: float | None = None
    residual: float | None = None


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


@lru_cache(maxsize=16)
def _circle(edges: int) -> tuple[np.ndarray, np.ndarray]:
    angles = 2.0 * np.pi * np.arange(edges) / edges
    cos, sin = np.cos(angles), np.sin(angles)
    cos.setflags(write=False)
    sin.setflags(write=False)
    return cos, sin


class ForceLimitedProblem:
    """The support problem of one contact set, set up once and solved for many wrenches.

    Holds a daqp workspace (mutable, not thread-safe): a planner keeps one per stance and calls
    :meth:`solve` (or :meth:`solve_many`) for each disturbance. With ``capped=False`` it is the
    classic unbounded cone test: ``strength_ratio`` is 0 when the wrench is in the cone of the
    contacts' pyramids, ``inf`` otherwise (internally each contact is bounded by
    :data:`UNSUPPORTABLE_RATIO` times the load, whatever its cap).

    Args:
        contact_set: The stance's contacts.
        capped: Whether force limits apply (the ``lp`` method) or not (``cone``).
        load: The load's scale [N] (``m |g|``), which every row is divided by; default: the
            force of the first wrench solved (its moment over the contacts' spread when the
            force is zero).
    """

    def __init__(
        self, contact_set: ContactSet, *, capped: bool = True, load: float | None = None
    ) -> None:
        self.contact_set = contact_set
        self.capped = capped
        #: Solves answered by HiGHS rather than by the fast path.
        self.fallbacks = 0
        cs = contact_set
        n, r = len(cs), cs.edges
        lever = cs.positions - cs.reference
        self._length_scale = max(float((lever * lever).sum(axis=1).max()) ** 0.5, 1e-2)
        # Each contact's frame (n, t1, t2) in the convention of stability.pyramid, and the
        # wrench of each frame axis about the reference: K (n, 3, 6).
        normals = cs.normals
        # t1 = n x a / |n x a| with a = x, or y when |n_x| > 0.9; t2 = n x t1, which is
        # (n (n . a) - a) / |n x a|.
        use_y = np.abs(normals[:, 0]) > 0.9
        nx, ny, nz = normals.T
        along = np.where(use_y, ny, nx)  # n . a
        inverse = 1.0 / np.sqrt(1.0 - along * along)  # 1 / |n x a|
        axes = np.empty((n, 3, 3))
        axes[:, 0] = normals
        axes[:, 1, 0] = np.where(use_y, -nz, 0.0)
        axes[:, 1, 1] = np.where(use_y, 0.0, nz)
        axes[:, 1, 2] = np.where(use_y, nx, -ny)
        axes[:, 2] = normals * along[:, None]
        axes[:, 2, 0] -= ~use_y
        axes[:, 2, 1] -= use_y
        axes[:, 1:] *= inverse[:, None, None]
        # lever x a = S a with S the lever's cross-product matrix, scaled by the spread.
        lx, ly, lz = (lever / self._length_scale).T
        S_t = np.zeros((n, 3, 3))  # S transposed
        S_t[:, 1, 0], S_t[:, 2, 0] = -lz, ly
        S_t[:, 0, 1], S_t[:, 2, 1] = lz, -lx
        S_t[:, 0, 2], S_t[:, 1, 2] = -ly, lx
        K = np.empty((n, 3, 6))
        K[:, :, :3] = axes
        np.matmul(axes, S_t, out=K[:, :, 3:])
        # Edge j of contact i is n + mu (cos_j t1 + sin_j t2): coefficients C (n, r, 3).
        cos, sin = _circle(r)
        C = np.empty((n, r, 3))
        C[:, :, 0] = 1.0
        np.multiply(cs.mu[:, None], cos, out=C[:, :, 1])
        np.multiply(cs.mu[:, None], sin, out=C[:, :, 2])
        columns = C @ K  # (n, r, 6): (edge, its moment over the spread) per edge
        owner = np.repeat(np.arange(n), r)
        if not cs.mu.all():  # a frictionless contact has one edge, its normal
            keep = np.ones((n, r), dtype=bool)
            keep[cs.mu == 0.0, 1:] = False
            columns = columns[keep]
            owner = owner[keep.ravel()]
        columns = columns.reshape(-1, 6)
        self._owner = owner
        self._n_edges = m = len(owner)
        self._columns = columns  # (m, 6): the dual's rows G_k (edge, moment / spread)
        self._G = columns.T  # (6, m) Newton-Euler over edge weights
        self._directions = columns[:, :3]
        # Every contact has r edges unless one is frictionless: then sums over a contact's
        # edges need the matrix ``owner[k] == i`` (n, m) instead of a reshape.
        self._uniform = m == n * r
        self._shape = (n, r)
        self._per_contact = None
        if not self._uniform:
            self._per_contact = np.zeros((n, m))
            self._per_contact[owner, np.arange(m)] = 1.0
        limits = cs.effector_limits
        self._effector_caps = np.array(list(limits.values()), dtype=float)
        limited = np.array([cs.effectors.index(name) for name in limits], dtype=int)
        #: Membership (e, n) of the capped effectors' contacts.
        self._per_effector = (cs.effector_index[None, :] == limited[:, None]).astype(float)
        self._load: float | None = None
        self._model: daqp.Model | None = None
        self._cover_cache: np.ndarray | None = None
        self._cap_rows_cache: np.ndarray | None = None
        self._repair_cache: np.ndarray | None = None
        if load is not None:
            self._prepare(float(load))

    # -- set-up ----------------------------------------------------------------------------

    @property
    def load(self) -> float | None:
        """The load scale [N] the rows are divided by; None before the first solve."""
        return self._load

    @property
    def wrench_scale(self) -> np.ndarray:
        """Divisors of the Newton-Euler rows, shape (6,): force [N] then moment [N m]."""
        if self._load is None:
            raise StabilityInputError("the problem has no load scale before its first solve")
        return self._scale.copy()

    def _prepare(self, load: float) -> None:
        if not (math.isfinite(load) and load > 0.0):
            raise StabilityInputError(f"load must be a finite number > 0 [N], got {load!r}")
        self._load = load
        self._scale = np.full(6, load)
        self._scale[3:] *= self._length_scale
        m = self._n_edges
        owner = self._owner
        # Caps the solver sees: (P / cap) * (edge sums) <= s, for caps below UNBOUNDED_CAP
        # loads, as dual rows G_k . y - sum_caps coef z_cap <= 0 (one z per kept cap).
        if self.capped:
            contact_coef = load / self.contact_set.max_force
        else:  # the cone ignores the caps: bound each contact by the load instead
            contact_coef = np.ones(len(self.contact_set))
        kept = contact_coef >= 1.0 / UNBOUNDED_CAP
        kc = int(kept.sum())
        self._kept_contacts = np.flatnonzero(kept)
        kept_effectors = np.zeros(0, dtype=int)
        if self.capped and len(self._effector_caps):
            effector_coef = load / self._effector_caps
            kept_effectors = np.flatnonzero(effector_coef >= 1.0 / UNBOUNDED_CAP)
        self._kept_effectors = kept_effectors
        k = kc + len(kept_effectors)
        n_dual = 6 + k
        A = np.zeros((m + (1 if k else 0), n_dual))
        A[:m, :6] = self._columns
        edges = np.arange(m)
        if kc == len(kept):  # every contact cap kept: column 6 + i for contact i
            A[edges, 6 + owner] = -contact_coef[owner]
        elif kc:
            column_of = np.full(len(kept), -1)
            column_of[self._kept_contacts] = np.arange(kc)
            columns = column_of[owner]
            covered = columns >= 0
            A[edges[covered], 6 + columns[covered]] = -contact_coef[owner[covered]]
        if len(kept_effectors):
            members = self._per_effector[kept_effectors][:, owner].T > 0.0  # (m, e)
            A[:m, 6 + kc :] = members * -effector_coef[kept_effectors]
        if k:
            A[m, 6:] = 1.0  # the budget: sum z <= 1
        self._dual_A = A
        self._edge_rows = A[:m]  # G_k . y - cover_k . z per edge
        self._cover_cache = None
        self._cap_rows_cache = None
        self._repair_cache = None
        self._cost = np.zeros(n_dual)
        self._n_dual = n_dual
        upper = np.full(n_dual + len(A), INF)
        upper[n_dual : n_dual + m] = 0.0
        lower = np.full(n_dual + len(A), -INF)
        lower[6:n_dual] = 0.0  # z >= 0
        if k:
            upper[-1] = 1.0
        self._model = daqp.Model()
        self._model.settings = {"primal_tol": DUAL_PRIMAL_TOLERANCE, "eps_prox": 0.0}
        exit_flag, _ = self._model.setup(
            np.eye(n_dual) * DUAL_REGULARIZATION,
            self._cost,
            A,
            upper,
            lower,
            np.zeros(len(upper), dtype=np.int32),
        )
        if exit_flag < 0:
            logger.info("daqp refused the support QP's set-up (flag %d); HiGHS will solve it",
                        exit_flag)
            self._model = None

    @property
    def _cover(self) -> np.ndarray:
        """(m, k): how much each kept cap's multiplier covers each edge's dual row."""
        if self._cover_cache is None:
            self._cover_cache = -self._dual_A[: self._n_edges, 6:]
        return self._cover_cache

    @property
    def _cap_rows(self) -> np.ndarray:
        """The primal's kept cap rows (k, m) over the edge weights (each ``<= s``)."""
        if self._cap_rows_cache is None:
            self._cap_rows_cache = np.ascontiguousarray(self._cover.T)
        return self._cap_rows_cache

    @property
    def _repair(self) -> np.ndarray:
        """For each edge, the kept cap whose multiplier repairs a violated dual row: its own
        contact's if kept, else an effector cap that covers it; -1 when none does."""
        if self._repair_cache is None:
            column_of = np.full(len(self.contact_set), -1)
            column_of[self._kept_contacts] = np.arange(len(self._kept_contacts))
            repair = column_of[self._owner]
            for column in range(self._cover.shape[1] - 1, len(self._kept_contacts) - 1, -1):
                repair[(repair < 0) & (self._cover[:, column] > 0.0)] = column
            self._repair_cache = repair
        return self._repair_cache

    def _scaled(self, wrench) -> np.ndarray:
        wrench = np.asarray(wrench, dtype=float)
        if wrench.shape != (6,) or not np.isfinite(wrench).all():
            raise StabilityInputError(
                f"wrench must be 6 finite numbers [N, N m], got {wrench.tolist()}"
            )
        if self._load is None:
            force = float(np.linalg.norm(wrench[:3]))
            moment = float(np.linalg.norm(wrench[3:])) / self._length_scale
            self._prepare(force if force > 0.0 else max(moment, 1.0))
        return wrench / self._scale

    # -- answers ---------------------------------------------------------------------------

    def _forces(self, u: np.ndarray) -> np.ndarray:
        weighted = u[:, None] * self._directions
        if self._uniform:
            return self._load * weighted.reshape(*self._shape, 3).sum(axis=1)
        return self._load * (self._per_contact @ weighted)

    def _upper_bound(self, u: np.ndarray) -> float:
        """The largest share of any real cap (kept or not) the edge weights ``u`` use."""
        if self._uniform:
            normal = self._load * u.reshape(self._shape).sum(axis=1)  # [N] per contact
        else:
            normal = self._load * (self._per_contact @ u)
        ratio = float((normal / self.contact_set.max_force).max())
        if len(self._effector_caps):
            ratio = max(ratio, float((self._per_effector @ normal / self._effector_caps).max()))
        return max(ratio, 0.0)

    def _answer(self, ratio: float, u: np.ndarray | None, residual: float | None, exact: bool,
                lower: float | None) -> Support:
        if not self.capped:
            ratio = 0.0 if math.isfinite(ratio) else math.inf
            lower = ratio
            exact = True
        forces = None if u is None else self._forces(u)
        if residual is not None:
            residual *= self._load
        return Support(ratio, forces, exact=exact, lower_bound=ratio if exact else lower,
                       residual=residual)

    def solve(self, wrench) -> Support:
        """Support ``wrench``, shape (6,) [N, N m].

        ``wrench`` is what the contacts must apply (``-w_d``), with moments about the contact
        set's reference point.
        """
        return self._solve_scaled(self._scaled(wrench))

    def _solve_scaled(self, b: np.ndarray) -> Support:
        if self._model is None:
            return self._exact(b)
        cost = self._cost
        np.negative(b, out=cost[:6])
        self._model.update(f=cost)
        x, _, flag, info = self._model.solve()
        if flag not in DAQP_SOLVED:
            logger.info("daqp returned exit flag %d; solving the exact LP instead", flag)
            return self._exact(b)
        u = info["lam"][self._n_dual : self._n_dual + self._n_edges].clip(min=0.0)
        residual = float(np.abs(self._G @ u - b).max())
        if residual <= FEASIBILITY_TOLERANCE:
            if not self.capped:  # forces in the cone: supported
                return self._answer(0.0, u, residual, True, 0.0)
            upper = self._upper_bound(u)
            lower = self._lower_bound(b, x)
            decided = upper <= 1.0 - DECISION_WINDOW or lower > 1.0 + DECISION_WINDOW
            # A lower bound above the upper one (beyond the regularisation's effect on the
            # multipliers, about 3e-8 relative) means the forces' residual, within tolerance,
            # hides an infeasibility: only the exact LP can tell.
            consistent_bounds = lower <= upper * (1.0 + BOUND_CONSISTENCY)
            if decided and consistent_bounds and upper <= lower * (1.0 + RATIO_GAP):
                return self._answer(upper, u, residual, False, lower)
        elif self._lower_bound(b, x) >= UNSUPPORTABLE_RATIO:
            # The contacts would need a million times their limits; the multipliers of an
            # infeasible LP are meaningless, and the dual bound alone is the certificate.
            return self._answer(math.inf, None, None, True, math.inf)
        return self._exact(b)

    def solve_many(self, wrenches) -> list[Support]:
        """:meth:`solve` for each row of ``wrenches``, shape (k, 6) [N, N m]: one stance,
        many loads. The set-up is done once and the wrenches are scaled together; each
        answer passes the same checks as :meth:`solve`."""
        wrenches = np.asarray(wrenches, dtype=float)
        if wrenches.ndim != 2 or wrenches.shape[1] != 6:
            raise StabilityInputError(
                f"wrenches must have shape (k, 6), got {wrenches.shape}"
            )
        if not len(wrenches):
            return []
        if not np.all(np.isfinite(wrenches)):
            raise StabilityInputError("wrenches must be finite")
        self._scaled(wrenches[0])  # sets the load scale from the first when none was given
        scaled = wrenches / self._scale
        return [self._solve_scaled(b) for b in scaled]

    def _lower_bound(self, b: np.ndarray, x: np.ndarray) -> float:
        """``s* >= b . y / sum z`` for the dual point ``(y, z)`` made exactly feasible."""
        y = x[:6]
        gain = float(b @ y)
        if gain <= 0.0:
            return 0.0
        z = x[6:].clip(min=0.0)
        # With the unclipped z the deficit can only be larger (cover >= 0): conservative.
        deficit = self._edge_rows @ x
        slack = 1e-12 * (1.0 + float(np.abs(y).max()))
        short = deficit > slack
        if short.any():
            columns = self._repair[short]
            if np.any(columns < 0):
                return 0.0  # an uncapped edge's row is violated: no certificate
            need = deficit[short] / self._cover[short, columns]
            np.maximum.at(z, columns, z[columns] + need)
        total = float(z.sum())
        return gain / total if total > 0.0 else math.inf

    def solve_exact(self, wrench) -> Support:
        """The same problem as an LP, solved by HiGHS through scipy: exact, ~100x slower."""
        return self._exact(self._scaled(wrench))

    def _exact(self, b: np.ndarray) -> Support:
        self.fallbacks += 1
        m = len(self._owner)
        k = len(self._cap_rows)
        A_ub = np.hstack([self._cap_rows, -np.ones((k, 1))])
        lp = LinearProgram(
            A_eq=np.hstack([self._G, np.zeros((6, 1))]),
            b_eq=b,
            A_ub=A_ub,
            b_ub=np.zeros(k),
            lower=np.zeros(m + 1),
            upper=np.full(m + 1, np.inf),
        )
        cost = np.zeros(m + 1)
        cost[-1] = 1.0
        solution = solve_highs(cost, lp, "support LP")
        if solution.infeasible:
            return self._answer(math.inf, None, None, True, math.inf)
        u = solution.x[:m]
        residual = float(np.max(np.abs(self._G @ u - b)))
        optimum = float(solution.x[-1])
        upper = self._upper_bound(u)
        # The forces use at least the LP's optimum; more only when a cap left out of the
        # solver's problem binds (then the optimum is bracketed).
        exact = upper <= optimum * (1.0 + 1e-9) + 1e-12
        return self._answer(upper, u, residual, exact, min(optimum, upper))

    # -- for other formulations (the CoM region) -------------------------------------------

    def primal_system(self, load: float):
        """``(G, cap_rows, wrench_scale)`` at load scale ``load`` [N]: Newton-Euler rows
        (6, m) over the edge weights ``u`` (force ``load * sum u e``), the rows (k, m) of the
        caps the solver keeps (each ``<= s``), and the divisors (6,) of the wrench."""
        if self._load is None or self._load != load:
            self._prepare(load)
        return self._G.copy(), self._cap_rows.copy(), self.wrench_scale

    def edge_forces(self, u: np.ndarray) -> np.ndarray:
        """Contact forces [N], shape (n, 3), of edge weights ``u`` at the current load."""
        return self._forces(np.asarray(u, dtype=float))
