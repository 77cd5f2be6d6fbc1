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
    return np.array(
        disturbance_values(
            com, mass, reference, gravity_values(gravity),
            com_acceleration, angular_momentum_rate, external_wrench,
        )
    )


#: :data:`DEFAULT_GRAVITY`, validated once: the gravity of almost every call.
_DEFAULT_GRAVITY_VALUES = vector("gravity", DEFAULT_GRAVITY).tolist()


def gravity_values(gravity) -> list[float]:
    """``gravity`` [m/s^2] validated as a vector, as three floats."""
    if gravity is DEFAULT_GRAVITY:
        return list(_DEFAULT_GRAVITY_VALUES)
    return vector("gravity", gravity).tolist()


def disturbance_values(
    com: np.ndarray,
    mass: float,
    reference: np.ndarray,
    gravity: list[float],
    com_acceleration=None,
    angular_momentum_rate=None,
    external_wrench=None,
) -> list[float]:
    """:func:`disturbance_wrench` as six floats, for a validated ``com`` [m], ``mass`` [kg],
    ``reference`` [m] and ``gravity`` (from :func:`gravity_values`); the optional terms are
    validated here. Plain float arithmetic: a few numpy calls would cost more than all of it.
    """
    fx, fy, fz = (mass * g for g in gravity)
    mx = my = mz = 0.0
    if com_acceleration is not None:
        ax, ay, az = vector("com_acceleration", com_acceleration).tolist()
        fx, fy, fz = fx - mass * ax, fy - mass * ay, fz - mass * az
    if angular_momentum_rate is not None:
        lx, ly, lz = vector("angular_momentum_rate", angular_momentum_rate).tolist()
        mx, my, mz = mx - lx, my - ly, mz - lz
    if external_wrench is not None:
        ex, ey, ez, tx, ty, tz = vector("external_wrench", external_wrench, size=6).tolist()
        fx, fy, fz = fx + ex, fy + ey, fz + ez
        mx, my, mz = mx + tx, my + ty, mz + tz
    (cx, cy, cz), (ox, oy, oz) = com.tolist(), reference.tolist()
    dx, dy, dz = cx - ox, cy - oy, cz - oz  # the moment of the force at the CoM
    return [fx, fy, fz, mx + (dy * fz - dz * fy), my + (dz * fx - dx * fz),
            mz + (dx * fy - dy * fx)]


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
