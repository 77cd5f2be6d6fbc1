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

from stability.backend import EQUALITY, INF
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

    Returns:
        The distribution, or None when no distribution within the pyramids and caps holds
        the stance (``lp``'s strength ratio above 1).

    Raises:
        StabilityInputError: an input is invalid (the message names it).
        SolverError: daqp's answer fails its check.
    """
    contact_set = ContactSet.build(contacts, effector_limits, edges,
                                   allow_unused_limits=allow_unused_limits)
    mass = robot_mass("mass", mass)
    reference = contact_set.reference
    w_d = disturbance_wrench(com, mass, reference=reference, gravity=gravity,
                             external_wrench=external_wrench)
    load = float(np.linalg.norm(w_d[:3]))
    if not load > 0.0:
        raise StabilityInputError.for_field("gravity", gravity,
                                            "a disturbance with a force (a gravity > 0)")
    n, r = len(contact_set), contact_set.edges
    directions = edge_directions(contact_set.normals, contact_set.mu, r)  # (n, r, 3)
    wrenches = edge_wrenches(contact_set.positions, directions, reference)  # (n, r, 6)
    # unknowns: edge weights over the load (so the solver's tolerances are relative)
    balance = wrenches.reshape(n * r, 6).T
    rows = [balance]
    upper = [-w_d / load]
    lower = [-w_d / load]
    caps = contact_set.max_force / load
    finite = np.flatnonzero(caps < INF)
    if len(finite):
        cap_rows = np.zeros((len(finite), n * r))
        for k, i in enumerate(finite):
            cap_rows[k, i * r:(i + 1) * r] = 1.0
        rows.append(cap_rows)
        upper.append(caps[finite])
        lower.append(np.full(len(finite), -INF))
    for name, cap in contact_set.effector_limits.items():
        row = np.zeros((1, n * r))
        for i in contact_set.members(name):
            row[0, i * r:(i + 1) * r] = 1.0
        rows.append(row)
        upper.append([min(cap / load, INF)])
        lower.append([-INF])
    A = np.vstack(rows)
    bupper = np.concatenate([np.full(n * r, INF), *map(np.asarray, upper)])
    blower = np.concatenate([np.zeros(n * r), *map(np.asarray, lower)])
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
    weights = np.maximum(np.asarray(x), 0.0).reshape(n, r) * load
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
