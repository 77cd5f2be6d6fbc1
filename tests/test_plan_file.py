"""The rung.plan/1 file: round trip, and errors that name the field's path."""

from __future__ import annotations

import copy
import json
import pickle
import subprocess
import sys

import numpy as np
import pytest

from planner import (
    FORMAT,
    Plan,
    PlanFileError,
    PlanHold,
    PlanMove,
    PlanStance,
    Segment,
    UnreadablePlanFileError,
    Waypoint,
    load_plan,
    save_plan,
)
from stability import Contact

JOINTS = ("a", "b")


def _waypoint(t: float, x: float = 0.0) -> Waypoint:
    contact = Contact([x, 0.0, 0.0], [0.0, 0.0, 1.0], 0.4, 500.0, "left_foot")
    return Waypoint(t=t, q=[x, 0, 1, 0, 0, 0, 1, 0.1, -0.2], com=[x, 0, 0.9],
                    strength_ratio=0.5, clearance=0.01, contacts=(contact,))


def _plan() -> Plan:
    start = PlanStance({"left_hand": PlanHold(3), "right_hand": PlanHold(3, 0.05),
                        "left_foot": PlanHold(), "right_foot": PlanHold()})
    end = PlanStance({**start.holds, "left_foot": PlanHold(1)})
    support = PlanStance({**start.holds, "left_foot": None})
    segment = Segment(kind="lift", moving_limb="left_foot", stance=0, support=support,
                      whitelist=PlanStance({"left_foot": PlanHold()}),
                      effector_limits={"left_foot": 1141.5},
                      waypoints=(_waypoint(0.0), _waypoint(0.5, 0.01)))
    move = PlanMove(limb="left_foot", from_stance=0, to_stance=1, segments=(0, 0),
                    planning_time=0.3, max_strength_ratio=0.5, min_clearance=0.01)
    return Plan(scene="ladder_caged", overrides=("ladder.rung_spacing=0.3",),
                parameters={"ladder": {"rung_spacing": 0.3}}, mass=58.2, joint_names=JOINTS,
                stances=(start, end), segments=(segment,), moves=(move,))


def test_round_trip(tmp_path):
    plan = _plan()
    path = save_plan(plan, tmp_path / "plan.json")
    data = json.loads(path.read_text())
    assert data["format"] == FORMAT == "rung.plan/1"
    assert data["stances"][0]["holds"]["left_foot"] == {"ground": True}
    assert data["stances"][0]["holds"]["right_hand"] == {"rung": 3, "along": 0.05}
    assert data["stances"][1]["holds"]["left_foot"] == {"rung": 1, "along": 0.0}
    assert data["segments"][0]["waypoints"][1]["contacts"][0]["effector"] == "left_foot"
    loaded = load_plan(path)
    assert loaded.to_dict() == plan.to_dict()
    assert loaded.duration == 0.5
    expected = "left_hand=3,right_hand=3@0.05,left_foot=1,right_foot=ground"
    assert loaded.stances[1].to_text() == expected
    np.testing.assert_array_equal(loaded.segments[0].waypoints[1].q,
                                  plan.segments[0].waypoints[1].q)


def _broken(tmp_path, edit) -> str:
    data = copy.deepcopy(_plan().to_dict())
    edit(data)
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))
    with pytest.raises(PlanFileError) as info:
        load_plan(path)
    assert str(path) in str(info.value)
    return info.value


@pytest.mark.parametrize(
    ("edit", "field", "words"),
    [
        (lambda d: d.update(format="rung.plan/0"), "format", "rung.plan/1"),
        (lambda d: d.pop("mass"), "mass", "missing"),
        (lambda d: d.update(mass=-1), "mass", "> 0"),
        (lambda d: d["segments"][0]["waypoints"][1]["q"].pop(), "segments[0].waypoints[1].q",
         "9 numbers"),
        (lambda d: d["segments"][0]["waypoints"][0]["q"].__setitem__(3, 0.5),
         "segments[0].waypoints[0].q[3:7]", "unit quaternion"),
        (lambda d: d["segments"][0].update(kind="jump"), "segments[0].kind", "shift, lift"),
        (lambda d: d["segments"][0]["waypoints"][0]["contacts"][0].update(mu=-0.1),
         "segments[0].waypoints[0].contacts[0].mu", ">= 0"),
        (lambda d: d["stances"][1]["holds"].update(left_knee={"ground": True}),
         "stances[1].holds.left_knee", "valid limbs"),
        (lambda d: d["stances"][0]["holds"].update(left_foot={"rung": 0}),
         "stances[0].holds.left_foot.rung", ">= 1"),
        (lambda d: d["segments"][0]["waypoints"][1].update(t=-1.0),
         "segments[0].waypoints[1].t", ">= 0"),
        (lambda d: d["segments"][0]["waypoints"][1].update(t=0.0) or
         d["segments"][0]["waypoints"][0].update(t=0.2),
         "segments[0].waypoints[1].t", "previous"),
        (lambda d: d["segments"][0].update(stance=5), "segments[0].stance", "0..1"),
        (lambda d: d.update(extra=1), "extra", "no such field"),
    ],
)
def test_errors_name_the_field(tmp_path, edit, field, words):
    error = _broken(tmp_path, edit)
    assert error.field == field
    assert words in str(error)


def test_unreadable_and_not_json(tmp_path):
    missing = tmp_path / "missing.json"
    with pytest.raises(UnreadablePlanFileError,
                       match=f"^{missing}: cannot read the plan file: No such file"):
        load_plan(missing)
    with pytest.raises(UnreadablePlanFileError, match="it is a directory"):
        load_plan(tmp_path)
    bad = tmp_path / "bad.json"
    for text, words in (("{not json", "line 1 column 2"),
                        ("[" * 100_000 + "]" * 100_000, "nests arrays or objects too deeply"),
                        ('{"format": NaN}', "holds NaN, which JSON does not allow"),
                        ('{"format": 1e400}', "overflows a double")):
        bad.write_text(text)
        with pytest.raises(UnreadablePlanFileError, match=words) as caught:
            load_plan(bad)
        # a bad input (exit 2 on the command line), about the whole file, not a field
        assert isinstance(caught.value, PlanFileError) and caught.value.field is None
        assert " = None" not in str(caught.value)
        copied = pickle.loads(pickle.dumps(caught.value))  # across process pools
        assert type(copied) is UnreadablePlanFileError and str(copied) == str(caught.value)


def test_a_plan_file_with_nan_in_a_field_is_refused_by_name(tmp_path):
    data = _plan().to_dict()
    data["segments"][0]["waypoints"][0]["q"][7] = float("nan")
    path = tmp_path / "nan.json"
    path.write_text(json.dumps(data))  # json.dumps writes NaN, which JSON does not allow
    with pytest.raises(UnreadablePlanFileError, match="NaN"):
        load_plan(path)


def test_save_plan_into_a_missing_folder_names_the_path(tmp_path):
    target = tmp_path / "no" / "such" / "plan.json"
    with pytest.raises(PlanFileError, match=r"^path = '.*plan\.json': expected a writable "
                                            r"file path \(No such file or directory\)"):
        save_plan(_plan(), target)


def test_plan_file_imports_without_ompl():
    code = ("import sys, planner, planner.plan_file; "
            "print([m for m in ('ompl', 'pinocchio', 'placo', 'pybullet') if m in sys.modules])")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    assert result.stdout.strip() == "[]"
