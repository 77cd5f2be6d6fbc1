"""``rung pose`` end to end, and the climb the ``rung bench ik`` script solves."""

from __future__ import annotations

import json

from rung.bench.ik import climb_stances
from rung.cli import main
from scenes import OnRung

FOUR_POINT = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"


def test_pose_json_and_out_file_feed_rung_check(tmp_path, capsys):
    out = tmp_path / "best.json"
    status = main(["pose", "--stance", FOUR_POINT, "--candidates", "1", "--json",
                   "--out", str(out)])
    printed = json.loads(capsys.readouterr().out)
    assert status == 0
    assert printed["stance"] == FOUR_POINT and len(printed["candidates"]) == 1
    candidate = printed["candidates"][0]
    assert candidate["success"] and candidate["reason"] == ""
    for key in ("q", "joint_names", "com", "mass", "contacts", "effector_limits", "verdicts",
                "limb_errors", "clearance"):
        assert key in candidate
    assert len(candidate["q"]) == 7 + len(candidate["joint_names"])
    assert json.loads(out.read_text()) == candidate
    assert main(["check", str(out), "--method", "lp", "--json"]) == 0
    checked = json.loads(capsys.readouterr().out)
    ratio = checked["verdicts"]["lp"]["strength_ratio"]
    assert abs(ratio - candidate["verdicts"]["lp"]["strength_ratio"]) <= 1e-6


def test_pose_reports_an_unstable_stance_with_status_1(capsys):
    status = main(["pose", "--set", "limits.hand_max_force=5",
                   "--set", "limits.palm_weight_factor=0.01", "--stance", FOUR_POINT,
                   "--candidates", "1"])
    output = capsys.readouterr().out
    assert status == 1
    assert "reachable but unstable" in output


def test_pose_bad_stance_is_bad_input(capsys):
    status = main(["pose", "--stance", "left_hand=6,right_hnd=6"])
    error = capsys.readouterr().err
    assert status == 2
    assert "unknown limb 'right_hnd'" in error


def test_climb_moves_one_limb_one_rung_at_a_time():
    stances = climb_stances(6, feet=1, hands=5)
    assert len(stances) == 1 + 6 * 4 * 2
    first, last = stances[0], stances[-1]
    assert first.left_foot == OnRung(1) and first.right_hand == OnRung(5)
    assert last.left_foot == OnRung(7) and last.right_hand == OnRung(11)
    for before, after in zip(stances[:-1:2], stances[2::2], strict=True):
        moved = [limb for limb, hold in before.items() if after.hold_of(limb) != hold]
        assert len(moved) == 1
        assert after.hold_of(moved[0]).index == before.hold_of(moved[0]).index + 1
    for swing in stances[1::2]:
        assert len(swing.items()) == 3
