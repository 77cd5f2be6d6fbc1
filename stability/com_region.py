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

import numpy as np

from stability.backend import DaqpLinearProgram, LinearProgram
from stability.contact import Contact
from stability.contact_set import ContactSet
from stability.errors import StabilityError, StabilityInputError
from stability.lp import ForceLimitedProblem, consistent, independent_rows
from stability.polygon import GEOMETRY_TOLERANCE, ConvexPolygon, PlaneFrame
from stability.validation import positive, robot_mass, vector, whole
from stability.wrench import DEFAULT_GRAVITY, skew

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class CoMRegion:
    """CoMs a fixed stance can hold statically: a prism along gravity over ``polygon``.

    Attributes:
        frame: Plane through the contacts' mean point, normal to gravity.
        polygon: Inner approximation in ``frame`` coordinates [m]; every vertex is an LP
            answer checked feasible (forces within the pyramids and caps, Newton-Euler to
            1e-6 of the load), so every point of it is, and no feasible point lies beyond an
            edge by more than ``tolerance``.
            None when the stance can hold no CoM at all.
        tolerance: Refinement tolerance [m].
        lp_count: LPs solved to build it.
        build_time: Wall time of the build [s].
        fallback_lps: LPs that HiGHS answered because daqp's answer failed its feasibility
            check (:data:`stability.backend.FEASIBILITY_TOLERANCE`) or said infeasible.
    """

    frame: PlaneFrame
    polygon: ConvexPolygon | None
    tolerance: float
    lp_count: int
    build_time: float
    fallback_lps: int = 0

    @property
    def empty(self) -> bool:
        """True when no CoM position is feasible."""
        return self.polygon is None

    def contains(self, com: np.ndarray) -> np.ndarray:
        """Whether each CoM, shape (n, 3) or (3,) [m], is in the region; bool array (n,)."""
        points = np.atleast_2d(np.asarray(com, dtype=float))
        if points.shape[1] != 3:
            raise StabilityInputError.for_field("com", points.tolist(),
                                                "an array of shape (3,) or (n, 3)")
        if self.polygon is None:
            return np.zeros(len(points), dtype=bool)
        return self.polygon.contains(self.frame.project(points))


class _DirectionalLP:
    """max d . u over the stance's equilibrium constraints, with the CoM at o + axes^T u.

    The variables are the support LP's edge weights (:meth:`ForceLimitedProblem.primal_system`,
    every cap at its physical value, ``s = 1``) and the CoM's two in-plane coordinates; the
    LP is solved and checked by :class:`stability.backend.DaqpLinearProgram`.
    """

    def __init__(self, contact_set: ContactSet, mass: float, gravity: np.ndarray, axes):
        load = mass * float(np.linalg.norm(gravity))
        G, cap_rows, scale = ForceLimitedProblem(contact_set).primal_system(load)
        m = G.shape[1]
        # Contacts must apply (-m g, m g x (axes^T c)) about the reference: move the c terms
        # to the left, so the equality reads [G | C] (u, c) = (-m g, 0) / scale.
        com_columns = np.zeros((6, 2))
        com_columns[3:] = -(mass * skew(gravity)[0] @ axes.T) / scale[3:, None]
        equality = np.hstack([G, com_columns])
        target = np.r_[-mass * gravity, np.zeros(3)] / scale
        # Few contacts make Newton-Euler rank-deficient: keep an independent set of rows.
        reduction = independent_rows(equality)
        #: False when no CoM can be held (the load is outside the contacts' wrench span).
        self.possible = consistent(reduction, target)
        lp = LinearProgram(
            A_eq=reduction @ equality,
            b_eq=reduction @ target,
            A_ub=np.hstack([cap_rows, np.zeros((len(cap_rows), 2))]),
            b_ub=np.ones(len(cap_rows)),
            lower=np.r_[np.zeros(m), -np.inf, -np.inf],
            upper=np.full(m + 2, np.inf),
        )
        self._solver = DaqpLinearProgram(lp, "CoM-region LP")
        self.n = lp.size
        self.count = 0

    @property
    def fallbacks(self) -> int:
        """LPs answered by HiGHS (daqp's answer failed its check, or said infeasible)."""
        return self._solver.fallbacks

    def support(self, direction: np.ndarray) -> np.ndarray | None:
        """The feasible u maximising ``direction . u``, or None when the stance holds no CoM."""
        self.count += 1
        if not self.possible:
            return None
        cost = np.zeros(self.n)
        cost[-2:] = -direction
        solution = self._solver.solve(cost)
        return None if solution.infeasible else solution.x[-2:].copy()


def com_region(
    contacts: Sequence[Contact],
    mass: float,
    *,
    effector_limits: Mapping[str, float] | None = None,
    edges: int = 4,
    gravity=DEFAULT_GRAVITY,
    tolerance: float = 1e-3,
    max_lps: int = 200,
    allow_unused_limits: bool = False,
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
        allow_unused_limits: Accept limits of effectors that have no contact (one limit table
            for many stances); by default such a limit is an error (a misspelt name).
    """
    start = time.perf_counter()
    contact_set = ContactSet.build(
        contacts, effector_limits, edges, allow_unused_limits=allow_unused_limits
    )
    mass = robot_mass("mass", mass)
    gravity = vector("gravity", gravity)
    if np.linalg.norm(gravity) == 0.0:
        raise StabilityInputError.for_field(
            "gravity", gravity.tolist(), "a non-zero vector (it defines the CoM region's plane)"
        )
    tolerance = positive("tolerance", tolerance)
    max_lps = whole("max_lps", max_lps, minimum=3)
    down = gravity / np.linalg.norm(gravity)
    axes = _horizontal_axes(down)
    frame = PlaneFrame(contact_set.reference, down, axes)
    lp = _DirectionalLP(contact_set, mass, gravity, axes)

    points = [lp.support(np.array([np.cos(a), np.sin(a)])) for a in (0.0, 2.1, 4.2)]
    if any(point is None for point in points):
        return CoMRegion(frame, None, tolerance, lp.count, time.perf_counter() - start,
                         lp.fallbacks)
    initial = ConvexPolygon.hull_of(np.array(points))
    if len(initial.vertices) < 3:
        # Two first directions met at one sharp vertex, or the region is a point or a
        # segment: sample more directions; refine as usual unless it stays degenerate.
        for angle in np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False):
            points.append(lp.support(np.array([np.cos(angle), np.sin(angle)])))
        initial = ConvexPolygon.hull_of(np.array(points))
        if len(initial.vertices) < 3:
            return CoMRegion(frame, initial, tolerance, lp.count, time.perf_counter() - start,
                             lp.fallbacks)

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
    return CoMRegion(frame, polygon, tolerance, lp.count, time.perf_counter() - start,
                     lp.fallbacks)


def _horizontal_axes(down: np.ndarray) -> np.ndarray:
    """Axes (2, 3) of the plane normal to gravity: world x projected, then up x that, so that
    for gravity along -z they are world x and y."""
    seed = np.array([1.0, 0.0, 0.0]) if abs(down[0]) <= 0.9 else np.array([0.0, 1.0, 0.0])
    first = seed - (seed @ down) * down
    first /= np.linalg.norm(first)
    return np.vstack([first, np.cross(-down, first)])
