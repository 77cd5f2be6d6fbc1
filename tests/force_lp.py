"""An independent force-limited support LP for checking sim's numbers (scipy's HiGHS, written
from the README's definitions, sharing no code with stability/ or sim/).

Variables: the weights lambda_ij >= 0 of every contact's friction-pyramid edges (edge
n + mu b_j, unit normal component) and one scale s >= 0. Newton-Euler balances the contact
forces against gravity and an external wrench; each scaled cap is multiplied by s.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linprog


def pyramid_edges(normal, mu: float, edges: int = 4) -> np.ndarray:
    """The README's pyramid convention: a = x unless |n_x| > 0.9 (then y); t1 = n x a,
    t2 = n x t1; edge j = n + mu (cos(2 pi j / r) t1 + sin(2 pi j / r) t2). Shape (r, 3)."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    a = np.array([0.0, 1.0, 0.0]) if abs(n[0]) > 0.9 else np.array([1.0, 0.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    angles = 2 * math.pi * np.arange(edges) / edges
    return n + mu * (np.cos(angles)[:, None] * t1 + np.sin(angles)[:, None] * t2)


def least_scale(contacts, limits, com, mass, gravity, wrench=None, scaled=None) -> float:
    """The least s at which the load is supported, with the caps that ``scaled(effector)``
    selects multiplied by s (default: every cap, which is the strength ratio); inf when no s
    suffices.

    Args:
        contacts: stability.Contact-like objects (position, normal, mu, max_force, effector).
        limits: Effector -> cap on its contacts' summed normal force [N].
        com: CoM, shape (3,) [m].
        mass: [kg].
        gravity: Gravity vector, shape (3,) [m/s^2].
        wrench: External (force, moment about the CoM), shape (6,) [N, N m], or None.
        scaled: Effector name -> True if its caps scale with s.
    """
    scaled = (lambda effector: True) if scaled is None else scaled
    com = np.asarray(com, dtype=float)
    columns = []
    owners = []
    for index, contact in enumerate(contacts):
        for edge in pyramid_edges(contact.normal, contact.mu):
            moment = np.cross(np.asarray(contact.position) - com, edge)
            columns.append(np.r_[edge, moment])
            owners.append(index)
    count = len(columns)
    A_eq = np.zeros((6, count + 1))
    A_eq[:, :count] = np.array(columns).T
    load = np.r_[mass * np.asarray(gravity, dtype=float), np.zeros(3)]
    if wrench is not None:
        load = load + np.asarray(wrench, dtype=float)
    b_eq = -load
    rows, bounds = [], []
    owners = np.array(owners)
    for index, contact in enumerate(contacts):  # per-contact cap on the normal force
        row = np.zeros(count + 1)
        row[:count] = owners == index
        if scaled(contact.effector):
            row[count] = -contact.max_force
            bounds.append(0.0)
        else:
            bounds.append(contact.max_force)
        rows.append(row)
    for effector, cap in limits.items():  # per-effector cap on the summed normal force
        members = [i for i, c in enumerate(contacts) if c.effector == effector]
        if not members:
            continue
        row = np.zeros(count + 1)
        row[:count] = np.isin(owners, members)
        if scaled(effector):
            row[count] = -cap
            bounds.append(0.0)
        else:
            bounds.append(cap)
        rows.append(row)
    objective = np.zeros(count + 1)
    objective[count] = 1.0
    result = linprog(
        objective,
        A_ub=np.array(rows),
        b_ub=np.array(bounds),
        A_eq=A_eq,
        b_eq=b_eq,
        bounds=[(0, None)] * (count + 1),
        method="highs",
    )
    if result.status == 2:
        return math.inf
    assert result.status == 0, result.message
    return float(result.x[count])
