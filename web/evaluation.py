"""What the viewer shows about one pose: every estimator's verdict, the supporting forces of
``lp``, the CoM and the stance's feasible CoM region, computed from plain data (contacts, CoM,
mass, effector limits) with stability's public API only.

A :class:`SupportModel` is prepared once per contact set (the CoM region, the effector limits)
and evaluated for many CoMs, so dragging the CoM costs one solve per estimator. The explicit
``minkowski`` sum can take seconds to build or to refuse, so it is built on demand, once per
contact set, and a caller that must stay responsive asks for it separately
(:meth:`SupportModel.build_minkowski`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from stability import (
    METHODS,
    CoMRegion,
    Contact,
    ContactSet,
    NotApplicableError,
    StabilityError,
    TooManyVerticesError,
    com_region,
    disturbance_wrench,
    evaluate,
    minkowski_hull,
)

#: Verdict states shown in the panel.
STATUSES = ("stable", "unstable", "not applicable", "refused", "pending", "failed")

#: Estimators the viewer evaluates at every update (``minkowski`` is built separately).
LIVE_METHODS = tuple(name for name in METHODS if name != "minkowski")

#: Default budget of the explicit Minkowski sum [points]: above it the method refuses. A
#: ladder stance's sum passes 1,000 candidate points at its third effector and 12,000 at its
#: fourth; refusing at 1,000 costs about 0.06 s of qhull, at 2,000 about 1-1.5 s.
MINKOWSKI_BUDGET = 1000


@dataclass(frozen=True)
class MethodVerdict:
    """One estimator's answer for one pose, ready to display.

    Attributes:
        method: Estimator name (a key of :data:`stability.METHODS`).
        status: One of :data:`STATUSES`.
        strength_ratio: The verdict's strength ratio [-] (``inf`` when unsupportable), or None
            when the method gave no verdict (not applicable, refused, pending, failed).
        detail: Why there is no verdict ("" when there is one).
        solve_time: Wall time of the solve [s].
    """

    method: str
    status: str
    strength_ratio: float | None = None
    detail: str = ""
    solve_time: float = 0.0

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(
                f"MethodVerdict.status = {self.status!r}: expected one of {', '.join(STATUSES)}"
            )
        has_ratio = self.strength_ratio is not None
        if has_ratio != (self.status in ("stable", "unstable")):
            raise ValueError(
                f"MethodVerdict for {self.method}: status {self.status!r} with strength_ratio "
                f"{self.strength_ratio!r} (a ratio goes with stable or unstable only)"
            )
        if has_ratio and (self.strength_ratio <= 1.0) != (self.status == "stable"):
            raise ValueError(
                f"MethodVerdict for {self.method}: status {self.status!r} contradicts "
                f"strength_ratio {self.strength_ratio}"
            )

    @property
    def text(self) -> str:
        """``stable 0.206``, ``unstable inf``, ``refused: ...`` (the panel's wording)."""
        if self.strength_ratio is None:
            return f"{self.status}: {self.detail}" if self.detail else self.status
        ratio = self.strength_ratio
        return f"{self.status} {ratio:.3f}" if math.isfinite(ratio) else f"{self.status} inf"


@dataclass(frozen=True, eq=False)
class PoseEvaluation:
    """Everything the viewer draws and lists for one pose.

    Attributes:
        com: The CoM evaluated, shape (3,) [m].
        contacts: The supporting contacts.
        forces: ``lp``'s supporting contact forces, shape (n, 3) [N], in ``contacts`` order;
            None when ``lp`` finds no support.
        verdicts: Method name -> verdict, in :data:`stability.METHODS` order.
        region_polygon: Vertices of the feasible CoM polygon lifted to the CoM's height, shape
            (k, 3) [m]; None when the stance can hold no CoM.
        com_in_region: Whether the CoM's vertical projection lies in that polygon.
        compute_time: Wall time of the evaluation [s].
    """

    com: np.ndarray
    contacts: tuple[Contact, ...]
    forces: np.ndarray | None
    verdicts: dict[str, MethodVerdict]
    region_polygon: np.ndarray | None
    com_in_region: bool
    compute_time: float

    @property
    def lp(self) -> MethodVerdict:
        return self.verdicts["lp"]


class SupportModel:
    """One stance's contacts with their limits, prepared for many CoMs.

    Args:
        contacts: The contacts (at least one).
        mass: Robot mass [kg].
        effector_limits: Effector -> cap on its summed normal force [N]; caps of effectors
            without a contact are dropped.
        gravity: Gravity vector, shape (3,) [m/s^2].
        edges: Sides of each friction pyramid.
        minkowski_budget: ``max_vertices`` of the explicit Minkowski sum [points].
    """

    def __init__(
        self,
        contacts: Sequence[Contact],
        mass: float,
        effector_limits: Mapping[str, float] | None,
        *,
        gravity,
        edges: int = 4,
        minkowski_budget: int = MINKOWSKI_BUDGET,
    ) -> None:
        self.contacts = tuple(contacts)
        self.mass = float(mass)
        # Limits of the effectors that touch (a limb that lost its hold has nothing to cap).
        present = {contact.effector for contact in self.contacts}
        self.effector_limits = {name: float(cap) for name, cap in (effector_limits or {}).items()
                                if name in present}
        self.gravity = np.asarray(gravity, dtype=float)
        self.edges = int(edges)
        self.minkowski_budget = int(minkowski_budget)
        self.contact_set = ContactSet.build(self.contacts, self.effector_limits, self.edges)
        self.region: CoMRegion = com_region(
            self.contacts, self.mass, effector_limits=self.effector_limits, edges=self.edges,
            gravity=self.gravity,
        )
        self._minkowski = None  # SpanHull once built, or the MethodVerdict of its refusal

    # -- the explicit Minkowski sum (slow) ---------------------------------------------------

    @property
    def minkowski_ready(self) -> bool:
        return self._minkowski is not None

    def build_minkowski(self) -> None:
        """Build the explicit Minkowski sum (or record why it was refused); seconds at worst."""
        if self._minkowski is not None:
            return
        start = time.perf_counter()
        try:
            hull = minkowski_hull(self.contact_set, self.minkowski_budget)
        except TooManyVerticesError as error:
            hull = MethodVerdict("minkowski", "refused", detail=str(error).split(";")[0],
                                 solve_time=time.perf_counter() - start)
        except StabilityError as error:
            hull = MethodVerdict("minkowski", "failed", detail=str(error),
                                 solve_time=time.perf_counter() - start)
        self._minkowski = hull

    def _minkowski_verdict(self, com: np.ndarray) -> MethodVerdict:
        if self._minkowski is None:
            return MethodVerdict("minkowski", "pending", detail="building the explicit sum")
        if isinstance(self._minkowski, MethodVerdict):
            return self._minkowski
        start = time.perf_counter()
        wrench = -disturbance_wrench(com, self.mass, reference=self.contact_set.reference,
                                     gravity=self.gravity)
        ratio = float(self._minkowski.gauge(wrench))
        return MethodVerdict("minkowski", "stable" if ratio <= 1.0 else "unstable", ratio,
                             solve_time=time.perf_counter() - start)

    # -- one CoM ------------------------------------------------------------------------------

    def verdict(self, method: str, com: np.ndarray) -> tuple[MethodVerdict, np.ndarray | None]:
        """One live method's verdict at ``com`` and its forces (n, 3) [N] (None if none)."""
        start = time.perf_counter()
        try:
            verdict = evaluate(self.contacts, com, self.mass, method=method,
                               effector_limits=self.effector_limits, edges=self.edges,
                               gravity=self.gravity)
        except NotApplicableError as error:
            return MethodVerdict(method, "not applicable", detail=str(error),
                                 solve_time=time.perf_counter() - start), None
        except StabilityError as error:
            return MethodVerdict(method, "failed", detail=str(error),
                                 solve_time=time.perf_counter() - start), None
        status = "stable" if verdict.stable else "unstable"
        return (MethodVerdict(method, status, float(verdict.strength_ratio),
                              solve_time=verdict.solve_time), verdict.forces)

    def evaluate(self, com) -> PoseEvaluation:
        """Every method's verdict at ``com`` (shape (3,) [m]), lp's forces and the region."""
        start = time.perf_counter()
        com = np.array(com, dtype=float).reshape(3)
        verdicts: dict[str, MethodVerdict] = {}
        forces = None
        for method in METHODS:
            if method == "minkowski":
                verdicts[method] = self._minkowski_verdict(com)
                continue
            verdicts[method], method_forces = self.verdict(method, com)
            if method == "lp":
                forces = method_forces
        polygon = None
        inside = False
        if self.region.polygon is not None:
            vertices = self.region.frame.lift(self.region.polygon.vertices)
            # The region is a prism along gravity: show its section through the CoM.
            down = self.region.frame.normal
            vertices = vertices + np.outer((com - vertices) @ down, down)
            polygon = vertices
            inside = bool(self.region.contains(com)[0])
        return PoseEvaluation(
            com=com, contacts=self.contacts, forces=forces, verdicts=verdicts,
            region_polygon=polygon, com_in_region=inside,
            compute_time=time.perf_counter() - start,
        )
