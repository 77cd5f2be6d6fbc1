"""Wrenches: the disturbance a stance must resist and the wrenches its contacts can apply.

A wrench is a 6-vector ``(force [N], moment [N m])``; the moment is taken about a reference
point ``o`` given in the world frame [m]. The stance is supported when the contacts can apply
``-w_d`` (paper Eq 2-3).
"""

from __future__ import annotations

import numpy as np

from stability.validation import point, robot_mass, vector

#: Standard gravity, the one value of g in the whole project (CGPM 1901) [m/s^2].
STANDARD_GRAVITY = 9.80665

#: Standard gravity as a world-frame vector, pointing along -z [m/s^2].
DEFAULT_GRAVITY = (0.0, 0.0, -STANDARD_GRAVITY)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis (3) with broadcasting; several times faster than
    ``np.cross`` on the small arrays used here."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def skew(vectors: np.ndarray) -> np.ndarray:
    """Cross-product matrices ``[v]x`` for vectors of shape (n, 3); result (n, 3, 3)."""
    v = np.asarray(vectors, dtype=float).reshape(-1, 3)
    out = np.zeros((v.shape[0], 3, 3))
    out[:, 0, 1], out[:, 0, 2] = -v[:, 2], v[:, 1]
    out[:, 1, 0], out[:, 1, 2] = v[:, 2], -v[:, 0]
    out[:, 2, 0], out[:, 2, 1] = -v[:, 1], v[:, 0]
    return out


def disturbance_wrench(
    com,
    mass,
    *,
    reference,
    gravity=DEFAULT_GRAVITY,
    com_acceleration=None,
    angular_momentum_rate=None,
    external_wrench=None,
) -> np.ndarray:
    """The disturbance wrench ``w_d`` about ``reference``, shape (6,) [N, N m].

    ``w_d`` sums every non-contact wrench on the robot: gravity ``m g`` and the inertial
    wrench ``(-m a, -dL/dt)`` at the CoM, plus ``external_wrench`` = (force [N], moment about the
    CoM [N m]). Newton-Euler then asks the contacts for exactly ``-w_d``.

    Args:
        com: Centre of mass in the world frame, shape (3,) [m].
        mass: Total mass [kg], > 0.
        reference: Point the moments are taken about, shape (3,) [m].
        gravity: Gravity vector [m/s^2].
        com_acceleration: CoM acceleration, shape (3,) [m/s^2]; None for zero.
        angular_momentum_rate: Rate of the angular momentum about the CoM, shape (3,) [N m].
        external_wrench: External (force, moment about the CoM), shape (6,) [N, N m].
    """
    com = point("com", com)
    mass = robot_mass("mass", mass)
    reference = vector("reference", reference)
    force = mass * vector("gravity", gravity)
    moment = np.zeros(3)
    if com_acceleration is not None:
        force = force - mass * vector("com_acceleration", com_acceleration)
    if angular_momentum_rate is not None:
        moment = moment - vector("angular_momentum_rate", angular_momentum_rate)
    if external_wrench is not None:
        external = vector("external_wrench", external_wrench, size=6)
        force = force + external[:3]
        moment = moment + external[3:]
    moment = moment + cross(com - reference, force)
    return np.concatenate([force, moment])


def edge_wrenches(
    positions: np.ndarray, edge_forces: np.ndarray, reference: np.ndarray
) -> np.ndarray:
    """Wrenches of edge forces about ``reference`` (paper Eq 1).

    Args:
        positions: Contact points, shape (n, 3) [m].
        edge_forces: Edge forces per contact, shape (n, r, 3) [N].
        reference: Moment reference point, shape (3,) [m].

    Returns:
        Array of shape (n, r, 6): ``(f, (p - o) x f)`` for every edge.
    """
    lever = np.asarray(positions, dtype=float) - np.asarray(reference, dtype=float)
    moments = cross(lever[:, None, :], edge_forces)
    return np.concatenate([edge_forces, moments], axis=2)
