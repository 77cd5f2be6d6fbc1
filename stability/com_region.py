"""The feasible CoM region of a fixed stance under gravity, by iterative projection.

With gravity the only load, the CoM enters the equilibrium only through ``c x m g``, so the set
of CoMs a stance can hold (with every force limit) is a prism along gravity over a convex
polygon. Bretl and Lall's iterative projection builds that polygon with one LP per direction:
it keeps an inner polygon (hull of LP-optimal points, all feasible) and refines the edge whose
normal has not yet been checked, until every edge is within ``tolerance`` of the true boundary.
A planner builds the region once per stance and then tests many CoMs at once.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import daqp
import numpy as np
from scipy.optimize import linprog

from stability.contact import Contact
from stability.contact_set import ContactSet
from stability.errors import StabilityError, StabilityInputError
from stability.lp import ForceLimitedProblem, consistent, independent_rows
from stability.polygon import GEOMETRY_TOLERANCE, ConvexPolygon, PlaneFrame
from stability.validation import positive, vector, whole
from stability.wrench import DEFAULT_GRAVITY, skew

logger = logging.getLogger(__name__)

_INF = 1e30
_EQUALITY = 5


@dataclass(frozen=True, eq=False)
class CoMRegion:
    """CoMs a fixed stance can hold statically: a prism along gravity over ``polygon``.

    Attributes:
        frame: Plane through the contacts' mean point, normal to gravity.
        polygon: Inner approximation in ``frame`` coordinates [m]; every point of it is
            feasible, and no feasible point lies beyond an edge by more than ``tolerance``.
            None when the stance can hold no CoM at all.
        tolerance: Refinement tolerance [m].
        lp_count: LPs solved to build it.
        build_time: Wall time of the build [s].
    """

    frame: PlaneFrame
    polygon: ConvexPolygon | None
    tolerance: float
    lp_count: int
    build_time: float

    @property
    def empty(self) -> bool:
        """True when no CoM position is feasible."""
        return self.polygon is None

    def contains(self, com: np.ndarray) -> np.ndarray:
        """Whether each CoM, shape (n, 3) or (3,) [m], is in the region; bool array (n,)."""
        points = np.atleast_2d(np.asarray(com, dtype=float))
        if points.shape[1] != 3:
            raise StabilityInputError(f"com must have shape (n, 3), got {points.shape}")
        if self.polygon is None:
            return np.zeros(len(points), dtype=bool)
        return self.polygon.contains(self.frame.project(points))


class _DirectionalLP:
    """max d . u over the stance's equilibrium constraints, with the CoM at o + axes^T u."""

    def __init__(self, contact_set: ContactSet, mass: float, gravity: np.ndarray, axes):
        problem = ForceLimitedProblem(contact_set)
        wrench_rows, rows, upper, lower, sense = problem.constraint_system()
        scale = problem.wrench_scale
        # Contacts must apply (-m g, m g x (axes^T u)) about the reference: move the u terms
        # to the left, so the equality reads [W | C] (g, s, u) = (-m g, 0) / scale.
        com_columns = np.zeros((6, 2))
        com_columns[3:] = -(mass * skew(gravity)[0] @ axes.T) / scale[3:, None]
        equality = np.hstack([wrench_rows, com_columns])
        target = np.r_[-mass * gravity, np.zeros(3)] / scale
        reduction = independent_rows(equality)
        #: False when no CoM can be held (the load is outside the contacts' wrench span).
        self.possible = consistent(reduction, target)
        n_eq = len(reduction)
        fix_s = np.zeros((1, equality.shape[1]))
        fix_s[0, wrench_rows.shape[1] - 1] = 1.0  # s = 1: every limit at its physical value
        self.A = np.vstack(
            [reduction @ equality, np.hstack([rows, np.zeros((len(rows), 2))]), fix_s]
        )
        self.upper = np.r_[reduction @ target, upper, 1.0]
        self.lower = np.r_[reduction @ target, lower, 1.0]
        self.sense = np.r_[np.full(n_eq, _EQUALITY), sense, _EQUALITY].astype(np.int32)
        self.n = self.A.shape[1]
        self.count = 0
        self._model = None

    def support(self, direction: np.ndarray) -> np.ndarray | None:
        """The feasible u maximising ``direction . u``, or None when the stance holds no CoM."""
        self.count += 1
        if not self.possible:
            return None
        cost = np.zeros(self.n)
        cost[-2:] = -direction
        try:
            if self._model is None:  # one workspace for every direction: only the cost changes
                self._model = daqp.Model()
                self._model.settings = {"eps_prox": 1e-3}  # proximal iterations: H is zero
                self._model.setup(np.zeros((self.n, self.n)), cost, self.A, self.upper,
                                  self.lower, self.sense)
            else:
                self._model.update(f=cost)
            x, _, flag, _ = self._model.solve()
        except RuntimeError as error:  # daqp refused the set-up (e.g. dependent equalities)
            logger.debug("daqp LP failed (%s); using HiGHS for direction %s", error, direction)
            return self._support_exact(cost)
        if flag in (1, 2):
            return x[-2:].copy()
        if flag == -1:
            return None
        logger.debug("daqp LP flag %d; using HiGHS for direction %s", flag, direction)
        return self._support_exact(cost)

    def _support_exact(self, cost: np.ndarray) -> np.ndarray | None:
        equality = self.sense == _EQUALITY
        has_upper = ~equality & (self.upper < _INF / 2)
        has_lower = ~equality & (self.lower > -_INF / 2)
        result = linprog(
            cost,
            A_ub=np.vstack([self.A[has_upper], -self.A[has_lower]]),
            b_ub=np.concatenate([self.upper[has_upper], -self.lower[has_lower]]),
            A_eq=self.A[equality],
            b_eq=self.upper[equality],
            bounds=[(None, None)] * self.n,
            method="highs",
        )
        if result.status == 2:
            return None
        if result.status != 0:
            raise StabilityError(f"HiGHS failed on a CoM-region LP: {result.message}")
        return result.x[-2:].copy()


def com_region(
    contacts: Sequence[Contact],
    mass: float,
    *,
    effector_limits: Mapping[str, float] | None = None,
    edges: int = 4,
    gravity=DEFAULT_GRAVITY,
    tolerance: float = 1e-3,
    max_lps: int = 200,
) -> CoMRegion:
    """Build the feasible CoM region of a fixed stance under gravity alone.

    Args:
        contacts: The stance's contacts (force limits apply).
        mass: Total mass [kg].
        effector_limits: Caps on effectors' summed normal forces [N].
        edges: Sides of each friction pyramid.
        gravity: Gravity vector [m/s^2], non-zero.
        tolerance: Largest distance of the true boundary beyond any edge [m].
        max_lps: Refinement budget; exceeding it raises :class:`StabilityError`.
    """
    start = time.perf_counter()
    contact_set = ContactSet.build(contacts, effector_limits, edges)
    mass = positive("mass", mass)
    gravity = vector("gravity", gravity)
    if np.linalg.norm(gravity) == 0.0:
        raise StabilityInputError("gravity must be non-zero to define a CoM region, got 0")
    tolerance = positive("tolerance", tolerance)
    max_lps = whole("max_lps", max_lps, minimum=3)
    down = gravity / np.linalg.norm(gravity)
    axes = _horizontal_axes(down)
    frame = PlaneFrame(contact_set.reference, down, axes)
    lp = _DirectionalLP(contact_set, mass, gravity, axes)

    points = [lp.support(np.array([np.cos(a), np.sin(a)])) for a in (0.0, 2.1, 4.2)]
    if any(point is None for point in points):
        return CoMRegion(frame, None, tolerance, lp.count, time.perf_counter() - start)
    initial = ConvexPolygon.hull_of(np.array(points))
    if len(initial.vertices) < 3:
        # Two first directions met at one sharp vertex, or the region is a point or a
        # segment: sample more directions; refine as usual unless it stays degenerate.
        for angle in np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False):
            points.append(lp.support(np.array([np.cos(angle), np.sin(angle)])))
        initial = ConvexPolygon.hull_of(np.array(points))
        if len(initial.vertices) < 3:
            return CoMRegion(frame, initial, tolerance, lp.count, time.perf_counter() - start)

    # Each pending edge (a, b) of the counter-clockwise inner polygon is checked once along
    # its outward normal; a point found beyond it by more than the tolerance splits it in two.
    points = list(initial.vertices)
    pending = [(points[i], points[(i + 1) % len(points)]) for i in range(len(points))]
    while pending:
        a, b = pending.pop()
        edge = b - a
        length = float(np.linalg.norm(edge))
        if length <= GEOMETRY_TOLERANCE:  # coincident points: no normal to test along
            continue
        if lp.count >= max_lps:
            raise StabilityError(
                f"CoM region did not converge to tolerance={tolerance} m within "
                f"max_lps={max_lps} LPs"
            )
        normal = np.array([edge[1], -edge[0]]) / length
        point = lp.support(normal)
        if point is not None and float(normal @ (point - a)) > tolerance:
            points.append(point)
            pending.extend([(a, point), (point, b)])
    polygon = ConvexPolygon.hull_of(np.array(points))
    return CoMRegion(frame, polygon, tolerance, lp.count, time.perf_counter() - start)


def _horizontal_axes(down: np.ndarray) -> np.ndarray:
    """Axes (2, 3) of the plane normal to gravity: world x projected, then up x that, so that
    for gravity along -z they are world x and y."""
    seed = np.array([1.0, 0.0, 0.0]) if abs(down[0]) <= 0.9 else np.array([0.0, 1.0, 0.0])
    first = seed - (seed @ down) * down
    first /= np.linalg.norm(first)
    return np.vstack([first, np.cross(-down, first)])
