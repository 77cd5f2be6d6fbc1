"""The paper's proposed estimator: a Minkowski sum of per-effector wrench hulls (section V).

Each effector ``e`` contributes ``conv({0} U {edge wrenches of its contacts at their limit})``,
a contact's limit being its own cap or its effector's, whichever is lower. The CWS is the
Minkowski sum of these sets, built explicitly (sum every pair of vertices, keep
the hull's vertices) and tested by facet hyperplanes as in Eq 6.

Per effector this is still a linear combination: an effector's total normal force is bounded
by one contact's limit, so the set lies inside the exact force-limited set of ``lp`` (an
under-estimate for effectors with several contacts) and contains the paper's ``hull``. With
one contact per effector and no effector caps it equals the ``lp`` set.
"""

from __future__ import annotations

import numpy as np

from stability.contact_set import ContactSet
from stability.errors import TooManyVerticesError
from stability.gauge import SpanHull

#: Default budget on the candidate points of one Minkowski addition (before pruning).
DEFAULT_MAX_VERTICES = 5_000


def effector_generators(contact_set: ContactSet) -> list[np.ndarray]:
    """Per effector, its edge wrenches at the limit about the reference, each (k_e, 6)."""
    return [
        contact_set.edge_wrenches(contact_set.members(name)).reshape(-1, 6)
        for name in contact_set.effectors
    ]


def minkowski_sum_vertices(
    generator_sets: list[np.ndarray], max_vertices: int = DEFAULT_MAX_VERTICES
) -> np.ndarray:
    """Vertices of ``sum_e conv({0} U G_e)``, shape (v, d) (the origin included if a vertex).

    Raises:
        TooManyVerticesError: when one addition would form more than ``max_vertices`` points.
    """
    dimension = generator_sets[0].shape[1]
    total = np.zeros((1, dimension))
    for index, generators in enumerate(generator_sets):
        own = SpanHull.build(generators).vertices()
        candidates = len(total) * len(own)
        if candidates > max_vertices:
            raise TooManyVerticesError(
                f"the Minkowski sum would form {candidates} candidate points at effector "
                f"{index + 1} of {len(generator_sets)}, above max_vertices={max_vertices}; "
                "use method='lp', which tests the same force-limited set exactly without "
                "building it, or raise max_vertices"
            )
        summed = (total[:, None, :] + own[None, :, :]).reshape(-1, dimension)
        total = SpanHull.build(summed).vertices()
    return total


def minkowski_hull(contact_set: ContactSet, max_vertices: int = DEFAULT_MAX_VERTICES) -> SpanHull:
    """The Minkowski-sum CWS of ``contact_set`` as a hull (moments about its reference)."""
    return SpanHull.build(minkowski_sum_vertices(effector_generators(contact_set), max_vertices))
