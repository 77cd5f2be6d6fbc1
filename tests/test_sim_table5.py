from sim.table5 import TABLE_V_PAPER, enumerated_sum_points, run_table5
from stability import cumulative_minkowski_counts


def test_table5_numbers_are_consistent():
    report = run_table5(quick=True)
    data = report.data
    for row in data["eq8"]:
        if "edges_4_enumerated" in row:
            assert row["edges_4"] == row["edges_4_enumerated"]
            assert row["mu_0"] == row["mu_0_enumerated"]
    assert data["eq8"][3]["edges_4"] == 191 and data["eq8"][3]["mu_0"] == 15
    table_v = data["table_v"]
    assert table_v["sum_over_links"] == TABLE_V_PAPER
    assert table_v["enumerated_first_rows"] == TABLE_V_PAPER[:3]
    # One contact per limb: the explicit Minkowski sum decides like the exact LP.
    timings = data["timings"]
    assert timings["minkowski"]["strength_ratio"] == __import__("pytest").approx(
        timings["lp"]["strength_ratio"], rel=1e-5
    )
    assert timings["hull"]["strength_ratio"] >= timings["lp"]["strength_ratio"]
    assert "Table V" in report.markdown


def test_enumeration_helpers_match_the_formulas():
    assert enumerated_sum_points([3, 2]) == cumulative_minkowski_counts([3, 2])[-1]
