import json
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
    verdicts = json.loads(capsys.readouterr().out)["verdicts"]
    assert "common normal" in verdicts["zmp"]["error"]
    assert verdicts["hull"]["stable"] is False  # the paper's estimator under-estimates


def test_bad_input_exits_2_with_the_field(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"mass": 48, "com": [0, 0, 1], "contacts": [{"position": [0, 0]}]}))
    assert main(["check", str(bad)]) == 2
    assert "contacts[0] is missing normal" in capsys.readouterr().err


def test_single_inapplicable_method_is_an_error(capsys):
    assert main(["check", EXAMPLE, "--method", "zmp"]) == 2
    assert "ZMP needs flat contacts" in capsys.readouterr().err


def test_unknown_method_is_rejected_by_the_parser(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["check", EXAMPLE, "--method", "qhull"])
    assert exit_info.value.code == 2
    assert "invalid choice: 'qhull'" in capsys.readouterr().err


def test_unknown_benchmark_lists_the_valid_names(capsys):
    assert main(["bench", "nothing"]) == 2
    assert "valid names: stability" in capsys.readouterr().err
