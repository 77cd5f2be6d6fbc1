from itertools import product
from math import prod

import pytest

from stability import (
    StabilityInputError,
    cumulative_minkowski_counts,
    enumerated_vertex_count,
    minkowski_vertex_count,
)


def test_paper_counts():
    assert minkowski_vertex_count(4, 4) == 191
    assert minkowski_vertex_count(4, 1) == 15  # mu = 0: one generator per contact


@pytest.mark.parametrize(("n", "r"), [(1, 4), (2, 3), (3, 4), (5, 2), (6, 6)])
def test_eq8_matches_enumeration(n, r):
    assert minkowski_vertex_count(n, r) == enumerated_vertex_count(n, r)


def test_table_v_cumulative_column():
    generators = [16, 16, 8, 8] + [1] * 12
    expected = [
        16,
        288,
        2600,
        23408,
        46817,
        93635,
        187271,
        374543,
        749087,
        1498175,
        2996351,
        5992703,
        11985407,
        23970815,
        47941631,
        95883263,
    ]
    assert cumulative_minkowski_counts(generators) == expected


def test_cumulative_counts_match_enumeration():
    generators = [3, 2, 4]
    counted = []
    for j in range(1, len(generators) + 1):
        choices = product(*[range(k + 1) for k in generators[:j]])  # 0 = the origin
        counted.append(sum(1 for choice in choices if any(choice)))
    assert cumulative_minkowski_counts(generators) == counted
    assert counted[-1] == prod(k + 1 for k in generators) - 1


def test_bad_counts():
    with pytest.raises(StabilityInputError, match="n_contacts must be >= 1"):
        minkowski_vertex_count(0, 4)
    with pytest.raises(StabilityInputError, match=r"generators\[1\] must be an integer"):
        cumulative_minkowski_counts([4, 2.5])
