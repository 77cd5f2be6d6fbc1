"""One contact force distribution that holds a stance: what a force controller commands.

``lp`` decides whether some distribution of contact forces within the friction pyramids and
the force caps balances the disturbance; it does not say which one a controller should
command, and its optimum sits on a boundary (a cap or a pyramid face) by construction. A
controller wants the opposite: forces well inside the pyramids, so that an error in the
commanded forces does not make a contact slide.

:func:`distribute_forces` answers with the least-norm edge weights: contact ``i``'s force is
``f_i = sum_j w_ij (n_i + mu_i b_ij)`` with ``w_ij >= 0`` (the pyramid's edges, as in
:mod:`stability.pyramid`), subject to the balance ``sum_i (f_i, (p_i - o) x f_i) = -w_d``, each
contact's normal force within its cap and each effector's summed normal force within its
limit, minimising ``sum w_ij^2``. For a given force the least edge norm costs a tangential
newton ``2 / mu^2`` times what a normal newton costs (four edges), so the answer leans on
normal forces and spreads the load: friction use stays low wherever the balance allows.
It is a small quadratic program, solved by daqp (dense, warm-started by nothing) and checked
before it is returned.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import daqp
import numpy as np

from stability.backend import EQUALITY, INF, LinearProgram, solve_highs
from stability.contact import Contact
from stability.contact_set import ContactSet
from stability.errors import SolverError, StabilityInputError
from stability.pyramid import edge_directions
from stability.validation import robot_mass
from stability.wrench import DEFAULT_GRAVITY, disturbance_wrench, edge_wrenches

#: Largest balance residual accepted, as a share of the load m g [-].
BALANCE_TOLERANCE = 1e-6
#: daqp exit flags of a solved problem.
_SOLVED = (1, 2)
#: daqp's exit flag of an infeasible problem.
_INFEASIBLE = -1


@dataclass(frozen=True, eq=False)
class ForceDistribution:
    """Contact forces that hold a stance (:func:`distribute_forces`).

    Attributes:
        contacts: The contacts, in input order.
        forces: Force on the robot at each contact, world frame, shape (n, 3) [N].
        friction_use: Each contact's |tangential force| / (mu normal force), shape (n,) [-]
            (0 for an unloaded contact).
        residual: Largest balance error, |sum of contact wrenches + w_d| [N, N m].
    """

    contacts: tuple[Contact, ...]
    forces: np.ndarray
    friction_use: np.ndarray
    residual: float

    def effector_wrench(self, effector: str, point) -> np.ndarray:
        """Summed (force [N], moment about ``point`` [N m]) of ``effector``'s contacts,
        shape (6,) (zeros when it has none)."""
        point = np.asarray(point, dtype=float)
        wrench = np.zeros(6)
        for contact, force in zip(self.contacts, self.forces, strict=True):
            if contact.effector == effector:
                wrench[:3] += force
                wrench[3:] += np.cross(contact.position - point, force)
        return wrench


def distribute_forces(
    contacts: Sequence[Contact],
    com,
    mass: float,
    *,
    effector_limits: Mapping[str, float] | None = None,
    gravity=DEFAULT_GRAVITY,
    external_wrench=None,
    edges: int = 4,
    allow_unused_limits: bool = False,
    floors: Mapping[str, float] | None = None,
) -> ForceDistribution | None:
    """The least-edge-norm contact forces that balance gravity (and ``external_wrench``).

    Args:
        contacts: The stance's contacts.
        com: Centre of mass in the world frame, shape (3,) [m].
        mass: Total mass [kg].
        effector_limits: Cap on each named effector's summed normal force [N] (as
            :func:`stability.evaluate`).
        gravity: Gravity vector [m/s^2].
        external_wrench: External (force [N], moment about the CoM [N m]), shape (6,).
        edges: Sides of each friction pyramid.
        allow_unused_limits: As :func:`stability.evaluate`.
        floors: Effector -> the least weight of every pyramid edge of its contacts [N]: each
            such contact's force minus ``edges x floor`` newtons along its normal is still
            inside its pyramid, so it holds even if its normal force dropped by that much
            (:func:`widest_floor` finds the largest a stance allows).

    Returns:
        The distribution, or None when no distribution within the pyramids, caps and floors
        holds the stance (without floors: ``lp``'s strength ratio above 1).

    Raises:
        StabilityInputError: an input is invalid (the message names it).
        SolverError: daqp's answer fails its check.
    """
    contact_set, w_d, load = _stance(contacts, com, mass, effector_limits, gravity,
                                     external_wrench, edges, allow_unused_limits)
    n, r = len(contact_set), contact_set.edges
    problem = _Problem.build(contact_set, w_d, load)
    directions, wrenches, balance = problem.directions, problem.wrenches, problem.balance
    A = np.vstack([balance, problem.cap_rows])
    least = np.zeros(n * r)
    for name, floor in _floors(contact_set, floors).items():
        for i in contact_set.members(name):
            least[i * r:(i + 1) * r] = floor / load
    bupper = np.concatenate([np.full(n * r, INF), -w_d / load, problem.cap_upper])
    blower = np.concatenate([least, -w_d / load, np.full(len(problem.cap_upper), -INF)])
    sense = np.zeros(n * r + len(A), dtype=np.int32)
    sense[n * r:n * r + 6] = EQUALITY
    try:
        x, _, flag, _ = daqp.solve(np.eye(n * r), np.zeros(n * r), A, bupper, blower, sense)
    except RuntimeError as error:  # dependent balance rows (e.g. collinear contacts)
        x, flag = _least_squares_fallback(balance, -w_d / load, A, bupper, blower, n * r,
                                          error)
    if flag == _INFEASIBLE:
        return None
    if flag not in _SOLVED:
        raise SolverError(f"daqp could not distribute the contact forces (exit flag {flag})")
    weights = np.maximum(np.asarray(x), least).reshape(n, r) * load
    forces = np.einsum("nr,nrk->nk", weights, directions)
    total = np.einsum("nr,nrk->k", weights, wrenches)
    residual = float(np.abs(total + w_d).max())
    if residual > BALANCE_TOLERANCE * load * 10.0 or _over_caps(contact_set, weights):
        raise SolverError(f"daqp's contact force distribution misses the balance by "
                          f"{residual:.3g} (load {load:.3g} N)")
    normal = np.einsum("nk,nk->n", forces, contact_set.normals)
    tangential = np.linalg.norm(forces - normal[:, None] * contact_set.normals, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        use = np.where(normal > 1e-9 * load, tangential / (contact_set.mu * normal), 0.0)
    forces.setflags(write=False)
    use.setflags(write=False)
    return ForceDistribution(contacts=contact_set.contacts, forces=forces,
                             friction_use=use, residual=residual)


def widest_floor(
    contacts: Sequence[Contact],
    com,
    mass: float,
    effectors: Sequence[str],
    *,
    effector_limits: Mapping[str, float] | None = None,
    gravity=DEFAULT_GRAVITY,
    external_wrench=None,
    edges: int = 4,
    allow_unused_limits: bool = False,
) -> float | None:
    """The largest edge floor [N] that every contact of ``effectors`` can keep while the
    stance holds: the largest ``t`` for which :func:`distribute_forces` with
    ``floors={e: t for e in effectors}`` finds a distribution (an exact LP, HiGHS).

    A floor ``t`` means each of those contacts would still hold if its normal force dropped by
    ``edges x t`` newtons: it is a margin in newtons, where a friction share is relative to
    the load a contact happens to carry (a lightly loaded foot at 0.9 of its friction slides
    under a few newtons of disturbance).

    Args:
        contacts, com, mass, effector_limits, gravity, external_wrench, edges,
            allow_unused_limits: As :func:`distribute_forces`.
        effectors: The effectors whose contacts keep the floor (each must have contacts).

    Returns:
        The floor [N] (0 when the stance holds only with some of those edges unloaded), or
        None when the stance does not hold at all.

    Raises:
        StabilityInputError: an input is invalid (the message names it).
        SolverError: HiGHS could not decide the LP.
    """
    contact_set, w_d, load = _stance(contacts, com, mass, effector_limits, gravity,
                                     external_wrench, edges, allow_unused_limits)
    floored = _floor_members(contact_set, effectors)
    n, r = len(contact_set), contact_set.edges
    problem = _Problem.build(contact_set, w_d, load)
    # unknowns: the edge weights over the load, then the floor t over the load; maximise t
    size = n * r + 1
    A_eq = np.hstack([problem.balance, np.zeros((6, 1))])
    floor_rows = np.zeros((len(floored) * r, size))
    for k, edge in enumerate(i * r + j for i in floored for j in range(r)):
        floor_rows[k, edge] = -1.0
        floor_rows[k, -1] = 1.0  # t - w_edge <= 0
    A_ub = np.vstack([np.hstack([problem.cap_rows, np.zeros((len(problem.cap_rows), 1))]),
                      floor_rows])
    b_ub = np.concatenate([problem.cap_upper, np.zeros(len(floor_rows))])
    program = LinearProgram(A_eq=A_eq, b_eq=-w_d / load, A_ub=A_ub, b_ub=b_ub,
                            lower=np.zeros(size), upper=np.full(size, np.inf))
    cost = np.zeros(size)
    cost[-1] = -1.0
    solution = solve_highs(cost, program, "widest edge floor")
    if solution.infeasible:
        return None
    return float(solution.x[-1]) * load


@dataclass(frozen=True, eq=False)
class _Problem:
    """The rows shared by :func:`distribute_forces` and :func:`widest_floor`, over the edge
    weights divided by the load (so the solvers' tolerances are relative to it)."""

    directions: np.ndarray  # (n, r, 3) edge directions, normal component 1
    wrenches: np.ndarray  # (n, r, 6) their wrenches about the contact set's reference
    balance: np.ndarray  # (6, n r): sum of edge wrenches = -w_d / load
    cap_rows: np.ndarray  # (k, n r): contact and effector normal-force sums
    cap_upper: np.ndarray  # (k,): their caps over the load

    @staticmethod
    def build(contact_set: ContactSet, w_d: np.ndarray, load: float) -> _Problem:
        n, r = len(contact_set), contact_set.edges
        directions = edge_directions(contact_set.normals, contact_set.mu, r)
        wrenches = edge_wrenches(contact_set.positions, directions, contact_set.reference)
        rows, upper = [], []
        caps = contact_set.max_force / load
        for i in np.flatnonzero(caps < INF):
            row = np.zeros(n * r)
            row[i * r:(i + 1) * r] = 1.0
            rows.append(row)
            upper.append(caps[i])
        for name, cap in contact_set.effector_limits.items():
            row = np.zeros(n * r)
            for i in contact_set.members(name):
                row[i * r:(i + 1) * r] = 1.0
            rows.append(row)
            upper.append(min(cap / load, INF))
        return _Problem(directions=directions, wrenches=wrenches,
                        balance=wrenches.reshape(n * r, 6).T,
                        cap_rows=np.array(rows).reshape(len(rows), n * r),
                        cap_upper=np.array(upper, dtype=float))


def _stance(contacts, com, mass, effector_limits, gravity, external_wrench, edges,
            allow_unused_limits) -> tuple[ContactSet, np.ndarray, float]:
    """The checked contact set, the disturbance wrench about its reference and the load
    |force of the disturbance| [N] shared by :func:`distribute_forces` and
    :func:`widest_floor`."""
    contact_set = ContactSet.build(contacts, effector_limits, edges,
                                   allow_unused_limits=allow_unused_limits)
    mass = robot_mass("mass", mass)
    w_d = disturbance_wrench(com, mass, reference=contact_set.reference, gravity=gravity,
                             external_wrench=external_wrench)
    load = float(np.linalg.norm(w_d[:3]))
    if not load > 0.0:
        raise StabilityInputError.for_field("gravity", gravity,
                                            "a disturbance with a force (a gravity > 0)")
    return contact_set, w_d, load


def _floor_members(contact_set: ContactSet, effectors) -> list[int]:
    """Indices of the contacts of ``effectors`` (a non-empty list), each of which must have
    contacts."""
    if (isinstance(effectors, str) or not all(isinstance(e, str) for e in effectors)
            or not list(effectors)):
        raise StabilityInputError.for_field("effectors", effectors,
                                            "a non-empty list of effector names")
    members: list[int] = []
    for name in effectors:
        found = list(contact_set.members(name)) if name in contact_set.effectors else []
        if not found:
            raise StabilityInputError.for_field(
                "effectors", name, "an effector of the contacts "
                f"({', '.join(sorted({c.effector for c in contact_set.contacts}))})")
        members.extend(found)
    return members


def _floors(contact_set: ContactSet, floors) -> dict[str, float]:
    """``floors`` checked: names of the contacts' effectors, finite values >= 0 [N]."""
    if floors is None or (isinstance(floors, Mapping) and not floors):
        return {}
    if not isinstance(floors, Mapping):
        raise StabilityInputError.for_field("floors", floors, "a mapping effector -> newtons")
    _floor_members(contact_set, list(floors))
    checked = {}
    for name, value in floors.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                np.isfinite(value) and value >= 0.0):
            raise StabilityInputError.for_field(f"floors[{name!r}]", value,
                                                "a finite number >= 0 [N]")
        checked[name] = float(value)
    return checked


def _over_caps(contact_set: ContactSet, weights: np.ndarray) -> bool:
    normal = weights.sum(axis=1)  # each edge's normal component is 1
    slack = BALANCE_TOLERANCE * 10.0 * max(1.0, float(normal.max(initial=0.0)))
    if np.any(normal > contact_set.max_force + slack):
        return True
    return any(normal[contact_set.members(name)].sum() > cap + slack
               for name, cap in contact_set.effector_limits.items())


def _least_squares_fallback(balance, target, A, bupper, blower, size, error):
    """daqp refuses linearly dependent equalities: keep independent balance rows only."""
    _, r_factor = np.linalg.qr(balance.T)
    keep = np.flatnonzero(np.abs(np.diag(r_factor)) > 1e-9 * max(1.0, np.abs(r_factor).max()))
    if len(keep) == 6:
        raise SolverError(f"daqp refused the force distribution: {error}") from error
    rows = np.vstack([balance[keep], A[6:]])
    upper = np.concatenate([bupper[:size], target[keep], bupper[size + 6:]])
    lower = np.concatenate([blower[:size], target[keep], blower[size + 6:]])
    sense = np.zeros(size + len(rows), dtype=np.int32)
    sense[size:size + len(keep)] = EQUALITY
    x, _, flag, _ = daqp.solve(np.eye(size), np.zeros(size), rows, upper, lower, sense)
    if flag in _SOLVED and np.abs(balance @ np.maximum(x, 0.0) - target).max() > 1e-6:
        return x, _INFEASIBLE  # the dropped rows cannot be met
    return x, flag
