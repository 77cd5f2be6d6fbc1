"""How much of its friction a plan relies on: each segment's friction need.

A plan's strength ratios scale force caps and never friction. The friction need of a segment
is the least share of every contact's friction coefficient with which the segment's supports
still hold at every waypoint (:func:`stability.least_friction_scale` of the waypoints' own
contacts and CoMs): 1 means the plan uses all of the friction somewhere in it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from stability import STANDARD_GRAVITY, Contact, least_friction_scale

#: Maps a waypoint's contacts and its segment's effector limits to the ones to check (for
#: example with the grip scaled to another finger torque).
LimitsTransform = Callable[[Sequence[Contact], Mapping[str, float]],
                           tuple[Sequence[Contact], Mapping[str, float]]]


def _same(a: Sequence[Contact], b: Sequence[Contact]) -> bool:
    return len(a) == len(b) and all(
        x.effector == y.effector and x.mu == y.mu and x.max_force == y.max_force
        and np.array_equal(x.position, y.position) and np.array_equal(x.normal, y.normal)
        for x, y in zip(a, b, strict=True))


def segment_friction_needs(plan, transform: LimitsTransform | None = None) -> list[float]:
    """Per segment of ``plan`` (a :class:`planner.Plan`): its friction need [-]; inf where a
    waypoint does not hold even with the full friction.

    Consecutive waypoints with the same contacts (a segment's holds do not move) are solved
    together, in one bisection.

    Args:
        plan: The plan.
        transform: Applied to each waypoint's contacts and the segment's effector limits
            before they are checked (None: as the plan has them).
    """
    result = []
    for segment in plan.segments:
        groups: list[tuple[Sequence[Contact], list]] = []
        for waypoint in segment.waypoints:
            if groups and _same(groups[-1][0], waypoint.contacts):
                groups[-1][1].append(waypoint.com)
            else:
                groups.append((waypoint.contacts, [waypoint.com]))
        need = 0.0
        for contacts, coms in groups:
            if not contacts:
                need = math.inf
                break
            limits: Mapping[str, float] = dict(segment.effector_limits)
            if transform is not None:
                contacts, limits = transform(contacts, limits)
            need = max(need, least_friction_scale(contacts, np.array(coms), plan.mass,
                                                  effector_limits=limits,
                                                  gravity=(0.0, 0.0, -STANDARD_GRAVITY),
                                                  allow_unused_limits=True))
        result.append(need)
    return result
