"""How large explicit Minkowski sums get (paper Eq 8 and Table V)."""

from __future__ import annotations

from collections.abc import Sequence
from math import comb, prod

from stability.validation import whole


def minkowski_vertex_count(n_contacts: int, edges: int) -> int:
    """The paper's formula (Eq 8) for the points of a complete Minkowski-sum CWS.

    ``V = sum_{k=1..n} C(k + r - 1, k) C(n, k)`` with ``r = edges`` generators per contact:
    191 for 4 contacts with 4-sided pyramids, 15 for 4 frictionless contacts (``edges = 1``).
    It undercounts: it counts multisets of edges, but one contact contributes at most one of
    its edges to a point of the sum. See :func:`minkowski_point_bound` for the correct bound
    (rung's own four-contact ladder sum has 384 hull vertices, above Eq 8's 191).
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


def minkowski_point_bound(n_contacts: int, edges: int) -> int:
    """Upper bound on the points (hence hull vertices) of a complete Minkowski-sum CWS.

    Each contact contributes ``{0, e_1 .. e_r}`` to the sum, so the sum has at most
    ``(r + 1)^n - 1`` points besides the origin: 624 for 4 contacts with 4 edges (Eq 8 says
    191), and ``2^n - 1 = 15`` for 4 frictionless contacts (``edges = 1``, where Eq 8 agrees).
    """
    n = whole("n_contacts", n_contacts, minimum=1)
    r = whole("edges", edges, minimum=1)
    return (r + 1) ** n - 1
