import json
import math
from pathlib import Path

import pytest

from rung.cli import main

EXAMPLE = str(Path(__file__).resolve().parents[1] / "examples" / "ladder_four_point.json")


def test_check_prints_every_method(capsys):
    assert main(["check", EXAMPLE]) == 0
    out = capsys.readouterr().out
    for method in ("lp", "minkowski", "hull", "cone", "zmp"):
        assert method in out


def test_check_json_for_one_method(capsys):
    assert main(["check", EXAMPLE, "--method", "lp", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    verdict = result["verdicts"]["lp"]
    assert verdict["stable"] is True and 0 < verdict["strength_ratio"] < 1
    assert len(verdict["forces"]) == 10


def test_check_all_reports_inapplicable_methods_without_failing(capsys):
    assert main(["check", EXAMPLE, "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    verdicts = printed["verdicts"]
    assert verdicts["zmp"]["status"] == "not applicable"
    assert verdicts["zmp"]["stable"] is None
    assert "common normal" in verdicts["zmp"]["reason"]
    assert verdicts["hull"]["stable"] is False  # the paper's estimator under-estimates
    assert printed["decided_by"] == "lp" and printed["stable"] is True


def test_bad_input_exits_2_with_the_field(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"mass": 48, "com": [0, 0, 1], "contacts": [{"position": [0, 0]}]}))
    assert main(["check", str(bad)]) == 2
    assert "contacts[0] is missing normal" in capsys.readouterr().err


def test_single_inapplicable_method_is_no_verdict_not_bad_input(capsys):
    assert main(["check", EXAMPLE, "--method", "zmp"]) == 1
    captured = capsys.readouterr()
    assert "not applicable: ZMP needs flat contacts" in captured.out
    assert "zmp: no verdict (exit status 1)" in captured.out
    assert captured.err == ""


def test_minkowski_over_budget_is_refused_not_bad_input(capsys):
    # 10 contacts of 4 edges: the explicit sum exceeds its 5000-point budget
    assert main(["check", EXAMPLE, "--method", "minkowski", "--json"]) == 1
    verdict = json.loads(capsys.readouterr().out)["verdicts"]["minkowski"]
    assert verdict["status"] == "refused" and verdict["stable"] is None
    assert "use method='lp'" in verdict["reason"]


def test_unknown_method_is_rejected_by_the_parser(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["check", EXAMPLE, "--method", "qhull"])
    assert exit_info.value.code == 2
    assert "invalid choice: 'qhull'" in capsys.readouterr().err


def test_unknown_benchmark_lists_the_valid_names(capsys):
    from rung.cli.bench import BENCHMARKS

    assert main(["bench", "nothing"]) == 2
    assert capsys.readouterr().err == (
        f"rung bench: error: unknown benchmark 'nothing'; valid names: {', '.join(BENCHMARKS)}\n"
    )
    assert list(BENCHMARKS)[:3] == ["stability", "scene", "ik"]


def test_check_exits_1_when_the_deciding_method_says_unstable(tmp_path, capsys):
    data = json.loads(Path(EXAMPLE).read_text())
    data["mass"] = 480.0  # ten times the example: beyond what the capped grips hold
    # independent of any solver: every contact's largest force (normal cap times
    # sqrt(1 + mu^2), a hand's normal forces capped by its effector limit) cannot carry m g
    limits = data["effector_limits"]
    largest = sum(c["max_force"] * math.hypot(1.0, c["mu"])
                  for c in data["contacts"] if c["effector"] not in limits)
    largest += sum(cap * math.hypot(1.0, 0.4) for cap in limits.values())
    assert largest < data["mass"] * 9.80665
    path = tmp_path / "heavy.json"
    path.write_text(json.dumps(data))
    assert main(["check", str(path), "--method", "lp", "--json"]) == 1
    printed = json.loads(capsys.readouterr().out)
    verdict = printed["verdicts"]["lp"]
    assert printed["stable"] is False and verdict["stable"] is False
    assert verdict["strength_ratio"] == "inf" or verdict["strength_ratio"] > 1.0
    assert main(["check", str(path)]) == 1
    assert capsys.readouterr().out.rstrip().endswith("lp: unstable (exit status 1)")
