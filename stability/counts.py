"""How large explicit Minkowski sums get (paper Eq 8 and Table V)."""

from __future__ import annotations

from collections.abc import Sequence
from itertools import combinations, combinations_with_replacement
from math import comb, prod

from stability.validation import whole


def minkowski_vertex_count(n_contacts: int, edges: int) -> int:
    """Points of the complete Minkowski-sum CWS for ``n_contacts`` contacts (paper Eq 8).

    ``V = sum_{k=1..n} C(k + r - 1, k) C(n, k)`` with ``r = edges`` generators per contact:
    191 for 4 contacts with 4-sided pyramids, 15 for 4 frictionless contacts (``edges = 1``).
    """
    n = whole("n_contacts", n_contacts, minimum=1)
    r = whole("edges", edges, minimum=1)
    return sum(comb(k + r - 1, k) * comb(n, k) for k in range(1, n + 1))


def cumulative_minkowski_counts(generators: Sequence[int]) -> list[int]:
    """Running point counts of a Minkowski sum over bodies (paper Table V).

    Body ``i`` contributes the origin and ``generators[i]`` points, so after ``j`` bodies the
    sum has ``prod_{i<=j} (k_i + 1) - 1`` points besides the origin: for the paper's feet and
    palms (16, 16, 8, 8 generators) that is 16, 288, 2600, 23408.
    """
    counts = [whole(f"generators[{i}]", k, minimum=0) for i, k in enumerate(generators)]
    return [prod(k + 1 for k in counts[: j + 1]) - 1 for j in range(len(counts))]


def enumerated_vertex_count(n_contacts: int, edges: int) -> int:
    """Eq 8 by enumeration rather than by formula: every non-empty set of contacts, times
    every multiset of as many edges. Slow (exponential); for checking small cases."""
    n = whole("n_contacts", n_contacts, minimum=1)
    r = whole("edges", edges, minimum=1)
    total = 0
    for k in range(1, n + 1):
        subsets = sum(1 for _ in combinations(range(n), k))
        multisets = sum(1 for _ in combinations_with_replacement(range(r), k))
        total += subsets * multisets
    return total
