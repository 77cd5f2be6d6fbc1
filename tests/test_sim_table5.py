import pytest

from sim.table5 import TABLE_V_PAPER, enumerated_sum_points, run_table5
from stability import cumulative_minkowski_counts


def test_table5_report_shows_eq8_and_the_correct_bound():
    report = run_table5(quick=True)
    data = report.data
    four = data["eq8"][3]
    assert (four["edges_4"], four["edges_4_bound"]) == (191, 624)
    assert (four["mu_0"], four["mu_0_bound"]) == (15, 15)
    table_v = data["table_v"]
    assert table_v["sum_over_links"] == TABLE_V_PAPER
    # Built sums of random generic generators, not the formula.
    assert table_v["enumerated_first_rows"] == TABLE_V_PAPER[:3]
    stance = data["stance"]
    assert stance["eq8_prediction"] < stance["minkowski_hull_vertices"] <= stance["correct_bound"]
    # One contact per limb: the explicit Minkowski sum decides like the exact LP.
    timings = data["timings"]
    assert timings["minkowski"]["strength_ratio"] == pytest.approx(
        timings["lp"]["strength_ratio"], rel=1e-5
    )
    assert timings["hull"]["strength_ratio"] >= timings["lp"]["strength_ratio"]
    assert "Table V" in report.markdown and "(r+1)^n - 1" in report.markdown


def test_built_sum_counts_distinct_points():
    assert enumerated_sum_points([3, 2]) == cumulative_minkowski_counts([3, 2])[-1] == 11
