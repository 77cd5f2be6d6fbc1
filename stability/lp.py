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

- a **lower bound** on ``s*``: the dual point, made exactly feasible (each cap multiplier
  raised by the rows' largest violation over its coefficient, or by its own rows' need when
  that is not enough), gives ``b . y / sum z <= s*`` (weak duality), reduced by
  :data:`BOUND_ROUNDING` (1e-12) for its own rounding;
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

Set-up and checks are written for few numpy calls (each costs about a microsecond, as much
as twenty float operations): per-contact quantities in float arithmetic, the edge columns in
three matrix products, and one product giving the residual, every cap's share and the
forces. :func:`solve_once` (the one-shot path of :func:`stability.evaluate`) borrows a daqp
workspace of its size from the thread's shared ones instead of setting up its own, and reuses
the set-up of a recent call with the same contacts (:class:`_RecentSetUps`). A prepared
problem warm-starts daqp from the working set of the earlier load nearest in direction
(:class:`_StartLibrary`).
"""

from __future__ import annotations

import logging
import math
import operator
import threading
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import daqp
import numpy as np

from stability.backend import DAQP_SOLVED, FEASIBILITY_TOLERANCE, INF, LinearProgram, solve_highs
from stability.contact_set import ContactSet
from stability.errors import StabilityInputError
from stability.pyramid import edge_circle, scaled_frames
from stability.validation import whole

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
#: The lower bound is reduced by this share of itself, to cover the rounding of the float
#: arithmetic that computes it (rows of a few dozen products: about 1e-15).
BOUND_ROUNDING = 1e-12
#: A lower bound above this certifies that the load cannot be supported at any practical
#: scale: reported as ``inf`` without an exact solve.
UNSUPPORTABLE_RATIO = 1e6
#: Relative singular value below which Newton-Euler rows count as dependent.
RANK_TOLERANCE = 1e-10
#: Working sets a prepared problem keeps by default (:class:`_StartLibrary`): those of the
#: most recent solves that needed more than :data:`START_ITERATIONS` daqp iterations.
START_LIBRARY = 64
#: A solve that needs more daqp iterations than this adds its final working set to the
#: library (a start that nearly fitted adds nothing new).
START_ITERATIONS = 4
#: By default the library is kept only when the solver's problem has at least this many caps
#: (a dual of 6 + this many variables). Measured, prepared solves of scattered loads with and
#: without it in one process: 4 contacts 20.3 / 18.9 us, 8 contacts 27.1 / 27.0 us,
#: 12 contacts 33.7 / 42.3 us, 20 contacts 51.6 / 82.4 us; below about 10 caps daqp's
#: iterations are too cheap for the search to pay.
START_LIBRARY_MIN_CAPS = 10
#: Most working sets a problem may keep (each costs a row of ints per dual row and variable).
MAX_WARM_STARTS = 4096
#: A load within this angle of the last one [deg] starts from daqp's own working set, the
#: last solve's exact one: a kept working set is rebuilt from its multipliers' signs, which
#: miss the degenerate active rows, and from near loads it costs more iterations than it
#: saves (measured on a planner's validity checks, consecutive loads 0.1-0.4 deg apart:
#: 19.3 against 12.9 iterations a solve; scattered loads lie 1-60 deg apart).
NEAR_START = 1.0
_COS_NEAR_START = math.cos(math.radians(NEAR_START))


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


#: Moment template: for ``h = (1, l / L)`` (a contact's lever over the length scale), the
#: (3, 6) matrix ``(h @ _LEVER).reshape(3, 6)`` maps a force row ``f`` to ``(f, l x f / L)``;
#: computed as ``l / L @ _LEVER[1:] + _LEVER[0]`` for every contact at once.
_LEVER = np.zeros((4, 18))
_LEVER[0, [0, 7, 14]] = 1.0  # the force itself
_LEVER[3, 4], _LEVER[2, 5] = 1.0, -1.0  # x: (0, lz, -ly)
_LEVER[3, 9], _LEVER[1, 11] = -1.0, 1.0  # y: (-lz, 0, lx)
_LEVER[2, 15], _LEVER[1, 16] = 1.0, -1.0  # z: (ly, -lx, 0)
_LEVER.setflags(write=False)
#: Its lever rows and its force row, sliced once.
_LEVER_ROWS, _LEVER_FORCE = _LEVER[1:], _LEVER[0]
#: No indices.
_NONE = np.zeros(0, dtype=int)
_NONE.setflags(write=False)
#: No effector caps [N].
_NO_CAPS = np.zeros(0)
_NO_CAPS.setflags(write=False)


#: Whether a float is positive (``0.0 < x``), as a C-level predicate for ``filter``.
_POSITIVE = (0.0).__lt__


def _largest_error(values: list[float], target: list[float]) -> float:
    """``max |values - target|`` over equally long lists, or ``inf`` when any difference is
    not finite."""
    errors = list(map(abs, map(operator.sub, values, target)))
    # (A sum of absolute values is finite exactly when every entry is.)
    return max(errors) if math.isfinite(sum(errors)) else math.inf


class _Layout(NamedTuple):
    """Index arrays of ``n`` contacts of ``r`` edges each (read-only, shared by every problem
    of that layout)."""

    owner: np.ndarray  #: (m,) the contact of each edge
    membership: np.ndarray  #: (n, m) 1 where edge k belongs to contact i
    contacts: np.ndarray  #: (n,) 0 .. n - 1


@lru_cache(maxsize=64)
def _layout(n: int, r: int) -> _Layout:
    """The :class:`_Layout` of ``n`` contacts with ``r`` edges each."""
    layout = _Layout(np.repeat(np.arange(n), r), np.repeat(np.eye(n), r, axis=1), np.arange(n))
    for array in layout:
        array.setflags(write=False)
    return layout


def _frictionless(layout: _Layout, mu: np.ndarray, columns: np.ndarray, r: int):
    """``(layout, columns)`` with a frictionless contact's (``mu = 0``) ``r`` edges reduced
    to its first, its normal."""
    keep = np.ones((len(mu), r), dtype=bool)
    keep[mu == 0.0, 1:] = False
    keep = keep.ravel()
    return _Layout(layout.owner[keep], layout.membership[:, keep], layout.contacts), columns[keep]


@lru_cache(maxsize=64)
def _dual_template(n_dual: int, rows: int, budget: bool):
    """daqp's fixed data of a dual of ``n_dual`` variables and ``rows`` rows: ``(H, upper,
    lower, sense)``. Shared by every problem of that size and never written to (daqp copies
    what it changes)."""
    H = np.eye(n_dual) * DUAL_REGULARIZATION
    upper = np.full(n_dual + rows, INF)
    upper[n_dual : n_dual + rows - budget] = 0.0  # G_k . y - cover_k . z <= 0
    if budget:
        upper[-1] = 1.0  # sum z <= 1
    lower = np.full(n_dual + rows, -INF)
    lower[6:n_dual] = 0.0  # z >= 0
    sense = np.zeros(n_dual + rows, dtype=np.int32)
    return H, upper, lower, sense


def _new_dual_model(n_dual: int, A: np.ndarray, cost: np.ndarray, budget: bool):
    """A daqp workspace for the dual with rows ``A``, or None when daqp refuses it."""
    H, upper, lower, sense = _dual_template(n_dual, len(A), budget)
    model = daqp.Model()
    model.settings = {"primal_tol": DUAL_PRIMAL_TOLERANCE, "eps_prox": 0.0}
    exit_flag, _ = model.setup(H, cost, A, upper, lower, sense)
    if exit_flag < 0:
        logger.info("daqp refused the support QP's set-up (flag %d); HiGHS will solve it",
                    exit_flag)
        return None
    return model


class _SharedWorkspaces(threading.local):
    """Per thread, one daqp workspace per dual size, lent to one-shot solves
    (:func:`solve_once`): daqp's set-up allocates and converts about as long as a small
    solve takes, and a workspace whose rows, cost and working set are all replaced solves
    exactly as a new one (tested)."""

    #: Most sizes kept per thread.
    LIMIT = 32

    def __init__(self) -> None:
        self.models: dict[tuple[int, int, bool], daqp.Model] = {}

    def model(self, n_dual: int, A: np.ndarray, cost: np.ndarray, budget: bool):
        key = (n_dual, len(A), budget)
        model = self.models.get(key)
        if model is not None:
            # New rows, cost and an empty working set: nothing of the last problem remains.
            if model.update(A=A, f=cost, sense=_dual_template(*key)[3]) >= 0:
                return model
            del self.models[key]
        model = _new_dual_model(n_dual, A, cost, budget)
        if model is not None:
            if len(self.models) >= self.LIMIT:
                self.models.clear()
            self.models[key] = model
        return model

    def discard(self, model) -> None:
        """Forget ``model`` (it ended badly: the next one-shot solve sets up afresh)."""
        for key, kept in list(self.models.items()):
            if kept is model:
                del self.models[key]


_SHARED = _SharedWorkspaces()


class _StartLibrary:
    """Final working sets of a prepared problem's earlier solves, by their load's direction.

    The dual's feasible set is the same for every load, and its optimum depends only on the
    load's direction (the ratio scales with the load), so the working set of the solved load
    nearest in direction is a good first guess for a new one. daqp starts from the working
    set it is given and corrects it, so a poor guess costs iterations, never the answer.
    Along a smooth sequence of loads the last solve is the nearest (or within
    :data:`NEAR_START`) and daqp's own hot start is kept; for scattered loads the library
    halves daqp's iterations at 20 contacts (``rung bench stability``: 64 -> 32 a solve).

    The dual's sense template is all zeros (no equality rows), so a working set is fully
    described by its multipliers' signs.
    """

    def __init__(self, size: int, size_of_sense: int) -> None:
        # Row 0: the last solve's unit direction (first, so that it wins ties); rows 1 ..
        # size: the library's.
        self._directions = np.zeros((size + 1, 6))
        self._senses = np.zeros((size, size_of_sense), dtype=np.int32)
        self.size = size
        self._count = 0
        self._next = 0

    def start(self, b: np.ndarray, norm: float) -> np.ndarray | None:
        """The sense array (working set) to start the solve of load ``b`` (of norm ``norm``)
        from, or None to keep daqp's own (the last solve's): when the last load lies within
        :data:`NEAR_START` of ``b`` in direction, or nearer than every kept one."""
        if not self._count:
            return None
        similarity = self._directions @ b  # |b| cos(angle)
        if similarity[0] >= _COS_NEAR_START * norm:
            return None
        best = int(similarity.argmax())
        return None if best == 0 else self._senses[best - 1]

    def record(self, b: np.ndarray, norm: float, lam: np.ndarray, iterations: int) -> None:
        """Remember the solve of load ``b`` (norm ``norm`` > 0) that ended with multipliers
        ``lam`` after ``iterations``; only a solve that needed more than
        :data:`START_ITERATIONS` adds its working set."""
        last = self._directions[0]
        np.multiply(b, 1.0 / norm, out=last)
        if iterations <= START_ITERATIONS:
            return
        # The first entry fills every row (the library is never partly empty); later ones
        # replace the oldest.
        rows = slice(None) if not self._count else self._next
        self._directions[1:][rows] = last
        # sign s of each multiplier -> s (2 s - 1): 1 (active) for s = 1, 3 (active at the
        # lower bound) for s = -1, 0 (inactive) for s = 0.
        sign = np.sign(lam)
        self._senses[rows] = sign * (2.0 * sign - 1.0)
        self._next = (self._next + 1) % self.size
        self._count += 1


class ForceLimitedProblem:
    """The support problem of one contact set, set up once and solved for many wrenches.

    Holds a daqp workspace (mutable, not thread-safe): a planner keeps one per stance and calls
    :meth:`solve` (or :meth:`solve_many`) for each disturbance; each solve starts from the
    working set of the last one, so nearby loads solve in few iterations. With
    ``capped=False`` it is the classic unbounded cone test: ``strength_ratio`` is 0 when the
    wrench is in the cone of the contacts' pyramids, ``inf`` otherwise (internally each
    contact is bounded by the load, whatever its cap).

    Scattered loads (a sampling planner's) start from the working set of the earlier load
    nearest in direction instead, out of the last ``warm_starts`` that needed more than a few
    iterations: the answers are the same (each passes the same checks), only faster.

    Args:
        contact_set: The stance's contacts.
        capped: Whether force limits apply (the ``lp`` method) or not (``cone``).
        load: The load's scale [N] (``m |g|``), which every row is divided by; default: the
            force of the first wrench solved (its moment over the contacts' spread when the
            force is zero).
        warm_starts: How many earlier working sets to keep (0: only daqp's own start from the
            last solve); default :data:`START_LIBRARY` when the solver keeps at least
            :data:`START_LIBRARY_MIN_CAPS` caps, else 0.
    """

    #: Whether the daqp workspace is borrowed from the thread's shared ones at every solve
    #: (one-shot solves).
    _shared_workspace = False

    def __init__(
        self,
        contact_set: ContactSet,
        *,
        capped: bool = True,
        load: float | None = None,
        warm_starts: int | None = None,
    ) -> None:
        self.contact_set = contact_set
        self.capped = capped
        if warm_starts is not None:
            warm_starts = whole("warm_starts", warm_starts, minimum=0, maximum=MAX_WARM_STARTS)
        self._warm_starts = warm_starts
        #: Solves answered by HiGHS rather than by the fast path.
        self.fallbacks = 0
        #: daqp iterations of every solve so far (a measure of the work that does not depend
        #: on the machine's speed).
        self.iterations = 0
        cs = contact_set
        n, r = len(cs.contacts), cs.edges
        levers = cs.positions - cs.reference  # (n, 3) [m]
        # (Float arithmetic on the spread: a numpy call per step would cost more.)
        spread = math.sqrt(max(x * x + y * y + z * z for x, y, z in levers.tolist()))
        self._length_scale = max(spread, 1e-2)
        # Edge j of contact i is circle_j @ frame_i; its column of the Newton-Euler rows is
        # (e, l x e / L) = circle_j @ frame_i @ [I | S(l_i)^T / L], built for all at once.
        lever_maps = np.multiply(levers, 1.0 / self._length_scale) @ _LEVER_ROWS + _LEVER_FORCE
        wrench_rows = scaled_frames(cs.normals, cs.mu) @ lever_maps.reshape(n, 3, 6)
        columns = (edge_circle(r) @ wrench_rows).reshape(n * r, 6)
        layout = _layout(n, r)
        if min(cs.mu.tolist()) == 0.0:  # a frictionless contact has one edge, its normal
            layout, columns = _frictionless(layout, cs.mu, columns, r)
        self._owner = layout.owner  # (m,) the contact of each edge
        self._membership = layout.membership  # (n, m)
        self._contacts = layout.contacts
        self._n_edges = len(layout.owner)
        self._columns = columns  # (m, 6): the dual's rows G_k (edge, moment / spread)
        self._G = columns.T  # (6, m) Newton-Euler over edge weights
        limits = cs.effector_limits
        self._effector_caps = _NO_CAPS  # (e,) [N]
        self._per_effector = None  # (e, n) membership of the capped effectors' contacts
        self._effector_membership = None  # (e, m)
        if limits:
            self._effector_caps = np.array(list(limits.values()), dtype=float)
            limited = np.array([cs.effectors.index(name) for name in limits], dtype=int)
            self._per_effector = (cs.effector_index[None, :] == limited[:, None]).astype(float)
            self._effector_membership = self._per_effector @ self._membership
        self._load: float | None = None
        self._model = None
        self._starts: _StartLibrary | None = None
        self._repair_cache: np.ndarray | None = None
        if load is not None:
            self._prepare(float(load))

    # -- set-up ----------------------------------------------------------------------------

    @property
    def warm_starts(self) -> int:
        """How many earlier working sets the problem keeps (0: none; see the class)."""
        return 0 if self._starts is None else self._starts.size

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
            raise StabilityInputError.for_field("load", load, "a finite number > 0 [N]")
        self._load = load
        moment_scale = load * self._length_scale
        self._scale = np.array([load, load, load, moment_scale, moment_scale, moment_scale])
        # Each contact's share of its cap per unit of its edge weights' sum [-].
        shares = load / self.contact_set.max_force
        A = self._dual_rows(load, shares)
        self._dual_A = A
        self._edge_rows = A[: self._n_edges]  # G_k . y - cover_k . z per edge
        self._repair_cache = None
        self._checks = self._check_rows(load, shares)
        n_dual = A.shape[1]
        self._n_dual = n_dual
        self._cost = np.zeros(n_dual)
        self._cost_head = self._cost[:6]
        budget = n_dual > 6
        self._starts = None
        if self._shared_workspace:  # borrowed at each solve, with its cost in one update
            self._model = None
        else:
            self._model = _new_dual_model(n_dual, A, self._cost, budget)
            size = self._warm_starts
            if size is None:
                size = START_LIBRARY if n_dual - 6 >= START_LIBRARY_MIN_CAPS else 0
            if self._model is not None and size:
                self._starts = _StartLibrary(size, n_dual + len(A))

    def _dual_rows(self, load: float, shares: np.ndarray) -> np.ndarray:
        """The dual's rows ``(m + 1, 6 + k)``: ``G_k . y - sum_caps coef z_cap <= 0`` per edge,
        one ``z`` per cap the solver keeps (those below :data:`UNBOUNDED_CAP` loads), then the
        budget ``sum z <= 1`` (no budget row when no cap is kept). Sets which caps are kept and
        the loose repair's weight."""
        cs = self.contact_set
        n, m = len(cs.contacts), self._n_edges
        caps = cs.max_force.tolist()
        if self.capped:
            contact_coef = shares
            all_kept = load / max(caps) >= 1.0 / UNBOUNDED_CAP
        else:  # the cone ignores the caps: bound each contact by the load instead
            contact_coef = np.ones(n)
            all_kept = True
        if all_kept:
            self._kept_contacts = self._contacts
            cover = self._membership
        else:
            self._kept_contacts = np.flatnonzero(contact_coef >= 1.0 / UNBOUNDED_CAP)
            contact_coef = contact_coef[self._kept_contacts]
            cover = self._membership[self._kept_contacts]
        kc = len(self._kept_contacts)
        kept_effectors: list[int] = []
        effector_coef: list[float] = []
        if self.capped and len(self._effector_caps):
            effector_coef = [load / cap for cap in self._effector_caps.tolist()]
            kept_effectors = [e for e, coef in enumerate(effector_coef)
                              if coef >= 1.0 / UNBOUNDED_CAP]
        self._kept_effectors = np.array(kept_effectors, dtype=int) if kept_effectors else _NONE
        k = kc + len(kept_effectors)
        A = np.zeros((m + (1 if k else 0), 6 + k))
        A[:m, :6] = self._columns
        if kc:  # column 6 + j for the j-th kept contact
            np.multiply(cover.T, np.negative(contact_coef), out=A[:m, 6 : 6 + kc])
        if kept_effectors:
            coef = np.array([effector_coef[e] for e in kept_effectors])
            A[:m, 6 + kc :] = self._effector_membership[kept_effectors].T * -coef
        if k:
            A[m, 6:] = 1.0  # the budget: sum z <= 1
        # The loose repair of the lower bound (every kept cap's multiplier raised by the
        # largest row violation over its coefficient) needs every edge covered by its own
        # contact's cap; then the raise costs sum(1 / coef) in total.
        if not all_kept:
            self._repair_weight = None
        elif self.capped:
            self._repair_weight = sum(caps) / load  # sum of cap / load
        else:
            self._repair_weight = float(n)
        return A

    def _check_rows(self, load: float, shares: np.ndarray) -> np.ndarray:
        """``(6 + n_caps + 3 n, m)``: one product with the edge weights gives the Newton-Euler
        rows (scaled), every real cap's share (kept or not) and the contact forces [N]."""
        n, m = len(self.contact_set.contacts), self._n_edges
        n_caps = n + len(self._effector_caps)
        self._n_caps = n_caps
        checks = np.empty((6 + n_caps + 3 * n, m))
        checks[:6] = self._G
        np.multiply(self._membership, shares[:, None], out=checks[6 : 6 + n])
        if len(self._effector_caps):
            np.multiply(self._effector_membership, (load / self._effector_caps)[:, None],
                        out=checks[6 + n : 6 + n_caps])
        # Row 3 i + a: axis a of the force of contact i, summed over its edges [N].
        forces = checks[6 + n_caps :].reshape(n, 3, m)
        np.multiply(self._membership[:, None, :], (self._G[:3] * load)[None], out=forces)
        return checks

    @property
    def _cover(self) -> np.ndarray:
        """(m, k): how much each kept cap's multiplier covers each edge's dual row."""
        return -self._dual_A[: self._n_edges, 6:]

    @property
    def _cap_rows(self) -> np.ndarray:
        """The primal's kept cap rows (k, m) over the edge weights (each ``<= s``)."""
        return np.ascontiguousarray(self._cover.T)

    @property
    def _repair(self) -> np.ndarray:
        """For each edge, the kept cap whose multiplier repairs a violated dual row: its own
        contact's if kept, else an effector cap that covers it; -1 when none does."""
        if self._repair_cache is None:
            cover = self._cover
            column_of = np.full(len(self.contact_set), -1)
            column_of[self._kept_contacts] = np.arange(len(self._kept_contacts))
            repair = column_of[self._owner]
            for column in range(cover.shape[1] - 1, len(self._kept_contacts) - 1, -1):
                repair[(repair < 0) & (cover[:, column] > 0.0)] = column
            self._repair_cache = repair
        return self._repair_cache

    def _scaled(self, wrench) -> np.ndarray:
        wrench = np.asarray(wrench, dtype=float)
        if wrench.shape != (6,) or not all(map(math.isfinite, wrench.tolist())):
            raise StabilityInputError.for_field("wrench", wrench.tolist(),
                                                "6 finite numbers [N, N m]")
        if self._load is None:
            force = float(np.linalg.norm(wrench[:3]))
            moment = float(np.linalg.norm(wrench[3:])) / self._length_scale
            self._prepare(force if force > 0.0 else max(moment, 1.0))
        return wrench / self._scale

    # -- answers ---------------------------------------------------------------------------

    def _forces(self, u: np.ndarray) -> np.ndarray:
        return (self._checks[6 + self._n_caps :] @ u).reshape(-1, 3)

    def _upper_bound(self, u: np.ndarray) -> float:
        """The largest share of any real cap (kept or not) the edge weights ``u`` use."""
        return max(float((self._checks[6 : 6 + self._n_caps] @ u).max()), 0.0)

    def _answer(self, ratio: float, forces: np.ndarray | None, residual: float | None,
                exact: bool, lower: float | None) -> Support:
        if not self.capped:
            ratio = 0.0 if math.isfinite(ratio) else math.inf
            lower = ratio
            exact = True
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
        starts = self._starts  # None for a one-shot problem
        target = b.tolist()
        norm = math.hypot(*target) if starts is not None else 0.0
        np.negative(b, out=self._cost_head)
        if self._shared_workspace:  # every solve borrows: rows, cost and working set anew
            self._model = _SHARED.model(self._n_dual, self._dual_A, self._cost,
                                        self._n_dual > 6)
        elif self._model is not None:
            start = starts.start(b, norm) if norm > 0.0 else None
            if start is None:
                self._model.update(f=self._cost)
            else:
                self._model.update(f=self._cost, sense=start)
        if self._model is None:
            return self._exact(b)
        x, _, flag, info = self._model.solve()
        if flag not in DAQP_SOLVED:
            logger.info("daqp returned exit flag %d; solving the exact LP instead", flag)
            return self._exact(b)
        lam = info["lam"]
        iterations = info["iterations"]
        self.iterations += iterations
        if norm > 0.0:
            starts.record(b, norm, lam, iterations)
        u = np.maximum(lam[self._n_dual : self._n_dual + self._n_edges], 0.0)
        values = self._checks @ u
        checked = values[: 6 + self._n_caps].tolist()  # Newton-Euler rows, then cap shares
        residual = _largest_error(checked[:6], target)
        if residual <= FEASIBILITY_TOLERANCE:
            forces = values[6 + self._n_caps :].reshape(-1, 3)
            if not self.capped:  # forces in the cone: supported
                return self._answer(0.0, forces, residual, True, 0.0)
            upper = max(max(checked[6:]), 0.0)
            lower = self._lower_bound(target, x, tight=False)
            if not self._accepted(upper, lower):
                lower = self._lower_bound(b, x, tight=True)
            if self._accepted(upper, lower):
                return self._answer(upper, forces, residual, False, lower)
        elif self._lower_bound(b, x, tight=True) >= UNSUPPORTABLE_RATIO:
            # The contacts would need a million times their limits; the multipliers of an
            # infeasible LP are meaningless, and the dual bound alone is the certificate.
            return self._answer(math.inf, None, None, True, math.inf)
        return self._exact(b)

    @staticmethod
    def _accepted(upper: float, lower: float) -> bool:
        """Whether bounds ``lower <= s* <= upper`` decide the answer without an exact LP."""
        decided = upper <= 1.0 - DECISION_WINDOW or lower > 1.0 + DECISION_WINDOW
        # A lower bound above the upper one (beyond the regularisation's effect on the
        # multipliers, about 3e-8 relative) means the forces' residual, within tolerance,
        # hides an infeasibility: only the exact LP can tell.
        consistent_bounds = lower <= upper * (1.0 + BOUND_CONSISTENCY)
        return decided and consistent_bounds and upper <= lower * (1.0 + RATIO_GAP)

    def solve_many(self, wrenches) -> list[Support]:
        """:meth:`solve` for each row of ``wrenches``, shape (k, 6) [N, N m]: one stance,
        many loads. The set-up is done once and the wrenches are scaled together; each
        answer passes the same checks as :meth:`solve`."""
        wrenches = np.asarray(wrenches, dtype=float)
        if wrenches.ndim != 2 or wrenches.shape[1] != 6:
            raise StabilityInputError.for_field("wrenches.shape", wrenches.shape,
                                                "(k, 6) [N, N m]")
        if not len(wrenches):
            return []
        if not np.all(np.isfinite(wrenches)):
            raise StabilityInputError.for_field("wrenches", wrenches.tolist(),
                                                "finite numbers [N, N m]")
        self._scaled(wrenches[0])  # sets the load scale from the first when none was given
        scaled = wrenches / self._scale
        return [self._solve_scaled(b) for b in scaled]

    def _lower_bound(self, b, x: np.ndarray, *, tight: bool) -> float:
        """``s* >= b . y / sum z`` for the scaled wrench ``b`` (6 numbers) and the dual point
        ``x = (y, z)`` made exactly feasible.

        The loose repair (``tight=False``) raises every kept contact cap's multiplier by the
        largest row violation over that cap's coefficient, which covers every row; the tight
        one raises each multiplier by what its own rows need (and handles caps left out of
        the solver's problem). With the unclipped ``z`` the violations can only be larger
        (cover >= 0): both are conservative.
        """
        dual = x.tolist()
        gain = sum(map(operator.mul, b, dual[:6]))
        if not gain > 0.0:  # (NaN included)
            return 0.0
        deficit = self._edge_rows @ x
        if not tight:
            if self._repair_weight is None:
                return 0.0
            total = sum(filter(_POSITIVE, dual[6:]))
            worst = float(deficit.max())
            if worst > 0.0:
                total += worst * self._repair_weight
            elif not worst <= 0.0:  # NaN: no certificate
                return 0.0
            return gain / total * (1.0 - BOUND_ROUNDING) if total > 0.0 else math.inf
        if not np.isfinite(deficit).all():
            return 0.0
        z = x[6:].clip(min=0.0)
        slack = 1e-12 * (1.0 + max(map(abs, dual[:6])))
        short = deficit > slack
        if short.any():
            columns = self._repair[short]
            if np.any(columns < 0):
                return 0.0  # an uncapped edge's row is violated: no certificate
            need = deficit[short] / self._cover[short, columns]
            np.maximum.at(z, columns, z[columns] + need)
        total = float(z.sum())
        return gain / total * (1.0 - BOUND_ROUNDING) if total > 0.0 else math.inf

    def solve_exact(self, wrench) -> Support:
        """The same problem as an LP, solved by HiGHS through scipy: exact, ~100x slower."""
        return self._exact(self._scaled(wrench))

    def _exact(self, b: np.ndarray) -> Support:
        self.fallbacks += 1
        m = len(self._owner)
        cap_rows = self._cap_rows
        k = len(cap_rows)
        A_ub = np.hstack([cap_rows, -np.ones((k, 1))])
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
        return self._answer(upper, self._forces(u), residual, exact, min(optimum, upper))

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
        if self._load is None:
            raise StabilityInputError("the problem has no load scale before its first solve")
        return self._forces(np.asarray(u, dtype=float))


class _OneShotProblem(ForceLimitedProblem):
    """A problem solved once: its daqp workspace is the thread's shared one of its size."""

    _shared_workspace = True


class _RecentSetUps(threading.local):
    """Per thread, the set-ups (rows, checks, scales) of the last few one-shot problems, by
    the exact values of their contacts, effectors, caps, pyramid, method and load. A planner
    that calls :func:`stability.evaluate` for many states of one stance sends the same
    contacts every time with only the load changed; the set-up is a pure function of that
    key, and each solve borrows a workspace whose rows, cost and working set are all
    replaced, so an answer is the same whether its set-up was reused or not (tested)."""

    #: Set-ups kept per thread.
    LIMIT = 8
    #: Largest set-up kept [bytes] (its rows; about 75 contacts of 4 edges): the kept ones
    #: then hold at most 8 MB per thread.
    MAX_BYTES = 1 << 20

    def __init__(self) -> None:
        self.problems: dict[tuple, _OneShotProblem] = {}

    def problem(self, contact_set: ContactSet, capped: bool, load: float | None):
        cs = contact_set
        key = (cs.positions.tobytes(), cs.normals.tobytes(), cs.mu.tobytes(),
               cs.max_force.tobytes(), cs.effector_index.tobytes(), cs.effectors,
               tuple(cs.effector_limits.items()), cs.edges, capped, load)
        problem = self.problems.get(key)
        if problem is None or load is None:
            problem = _OneShotProblem(contact_set, capped=capped, load=load)
            if load is not None and (  # (without a load the scale comes from the wrench)
                    problem._checks.nbytes + problem._dual_A.nbytes <= self.MAX_BYTES):
                if len(self.problems) >= self.LIMIT:
                    del self.problems[next(iter(self.problems))]  # the oldest
                self.problems[key] = problem
        return problem


_RECENT = _RecentSetUps()


def solve_once(contact_set: ContactSet, wrench, *, capped: bool = True,
               load: float | None = None) -> Support:
    """:meth:`ForceLimitedProblem.solve` for a single wrench, without a workspace of its own
    (the one-shot path of :func:`stability.evaluate`); same checks, same answer. The set-up
    of a recent call with the same contacts, caps and load is reused
    (:class:`_RecentSetUps`)."""
    problem = _RECENT.problem(contact_set, capped, load)
    fallbacks = problem.fallbacks
    answer = problem.solve(wrench)
    if problem.fallbacks > fallbacks and problem._model is not None:
        _SHARED.discard(problem._model)  # it ended undecided: the next one starts afresh
    return answer
