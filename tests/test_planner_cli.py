"""rung plan and rung validate: bad arguments give clear errors (exit 2), and rung validate
catches a plan edited to hold a colliding and an unstable waypoint (exit 1)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from ik import StanceSolver
from planner import Plan, PlanMove, Segment, Waypoint, plan_stance, save_plan
from planner.constraint import HoldKinematics
from planner.layout import StateLayout
from planner.moves import _project_with_com
from planner.validity import ValidityChecker
from rung.cli import main
from scenes.validation import to_table
from stability import evaluate

FOUR = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["plan", "--to-rung", "4", "--planner", "Dijkstra", "--out", "p.json"],
         "expected one of RRTConnect"),
        (["plan", "--to-rung", "40", "--out", "p.json"], "--to-rung = 40: expected a rung 1..12"),
        (["plan", "--to", "left_hand=8,right_knee=3", "--out", "p.json"], "unknown limb"),
        (["plan", "--to-rung", "4", "--set", "ladder.rung_spacing", "--out", "p.json"],
         "ladder.rung_spacing"),
        (["plan", "--to-rung", "4", "--from", "left_hand=99", "--out", "p.json"], "rung 99"),
    ],
)
def test_bad_plan_arguments(tmp_path, monkeypatch, capsys, argv, words):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err
    assert "Traceback" not in err
    assert not (tmp_path / "p.json").exists()


def test_bad_time_limit(capsys):
    with pytest.raises(SystemExit) as info:
        main(["plan", "--to-rung", "4", "--time-limit", "-1", "--out", "p.json"])
    assert info.value.code == 2
    assert "--time-limit" in capsys.readouterr().err


@pytest.mark.parametrize("option", ["--friction-scale", "--friction-reserve"])
@pytest.mark.parametrize("value", ["0", "1.2", "nan", "much"])
def test_bad_friction_scale(capsys, option, value):
    with pytest.raises(SystemExit) as info:
        main(["plan", "--to-rung", "4", option, value, "--out", "p.json"])
    assert info.value.code == 2
    assert option in capsys.readouterr().err


@pytest.mark.parametrize("value", ["0", "10.5", "nan", "inf", "much"])
def test_bad_torque_share(capsys, value):
    with pytest.raises(SystemExit) as info:
        main(["plan", "--to-rung", "4", "--torque-share", value, "--out", "p.json"])
    assert info.value.code == 2
    assert "--torque-share" in capsys.readouterr().err


def test_torque_share_and_no_torque_check_exclude_each_other(capsys):
    with pytest.raises(SystemExit) as info:
        main(["plan", "--to-rung", "4", "--torque-share", "0.8", "--no-torque-check",
              "--out", "p.json"])
    assert info.value.code == 2
    assert "not allowed with" in capsys.readouterr().err


def test_motion_options_refuse_a_bad_friction_share():
    from planner import MotionOptions, PlannerInputError

    for value in (0.0, -0.5, 1.01, float("nan"), "0.8", True):
        with pytest.raises(PlannerInputError, match="friction_scale"):
            MotionOptions(friction_scale=value)
    assert MotionOptions(friction_scale=1.0).friction_scale == 1.0


def test_validate_refuses_a_malformed_plan(tmp_path, capsys):
    path = tmp_path / "plan.json"
    path.write_text(json.dumps({"format": "rung.plan/1", "scene": {"name": "ladder_caged"}}))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "plan.json: mass" in err and "missing" in err


def _waypoint(checker: ValidityChecker, q: np.ndarray, t: float) -> Waypoint:
    metrics = checker.metrics(q)
    return Waypoint(t=t, q=q, com=metrics.com, strength_ratio=metrics.strength_ratio,
                    clearance=metrics.clearance, contacts=metrics.contacts)


def test_validate_catches_a_colliding_and_an_unstable_waypoint(tmp_path, caged_scene, capsys):
    scene = caged_scene
    stance = scene.parse_stance(FOUR)
    q = StanceSolver(scene).solve(stance).q
    support = stance.with_hold("left_foot", None)
    whitelist = scene.parse_stance("left_foot=2")
    checker = ValidityChecker(scene, support, reference=q, whitelist=whitelist)
    assert checker.is_valid(q)
    # a colliding waypoint: the free shin into the rung above
    colliding = q.copy()
    colliding[scene.robot.joint_q_index("left_knee")] -= 0.3
    assert scene.collisions(colliding, stance=stance)
    # an unstable one: the CoM pulled 3 cm past the nearest edge of the three-point
    # support's region, the three holds fixed
    polygon, frame = checker.region.polygon, checker.region.frame
    com = scene.center_of_mass(q)
    slack = polygon.offsets - polygon.normals @ frame.project(com)[0]
    edge = int(np.argmin(slack))
    target = com[:2] + (slack[edge] + 0.03) * (polygon.normals[edge] @ frame.axes)[:2]
    layout = StateLayout(scene, q)
    kinematics = HoldKinematics(scene, layout, [limb for limb, _ in support.items()], q)
    x = layout.from_configuration(q)
    _project_with_com(kinematics, x, target, scene.model, scene.model.createData())
    unstable = layout.to_configuration(x)
    verdict = evaluate(scene.contacts(unstable, support), scene.center_of_mass(unstable),
                       scene.robot.mass, effector_limits=scene.effector_limits(support))
    assert not verdict.stable  # independent: the estimator itself
    waypoints = [_waypoint(checker, q, 0.0), _waypoint(checker, q, 0.1),
                 _waypoint(checker, q, 0.2), _waypoint(checker, q, 0.3)]
    segment = Segment(kind="lift", moving_limb="left_foot", stance=0,
                      support=plan_stance(support), whitelist=plan_stance(whitelist),
                      effector_limits=checker.effector_limits, waypoints=tuple(waypoints))
    plan = Plan(scene="ladder_caged", overrides=(), parameters=to_table(scene.config),
                mass=scene.robot.mass, joint_names=scene.robot.joint_names,
                stances=(plan_stance(stance),), segments=(segment,),
                moves=(PlanMove("left_foot", 0, None, (0, 0), 0.0),))
    good = save_plan(plan, tmp_path / "good.json")
    assert main(["validate", str(good)]) == 0
    assert "0 invalid" in capsys.readouterr().out
    data = json.loads(good.read_text())
    data["segments"][0]["waypoints"][1]["q"] = colliding.tolist()
    data["segments"][0]["waypoints"][2]["q"] = unstable.tolist()
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(data))
    assert main(["validate", str(edited)]) == 1
    out = capsys.readouterr().out
    assert "2 invalid" in out
    assert "left_lower_leg / rung_3" in out
    assert "lp strength ratio" in out


@pytest.mark.slow
def test_plan_is_deterministic_for_a_seed(tmp_path):
    """Two processes, one seed, one move: the same waypoints (OMPL stops on a count of
    state checks and simplifies to completion, not for a time)."""
    import subprocess
    import sys

    start = "left_hand=4,right_hand=4,left_foot=ground,right_foot=ground"
    goal = "left_hand=4,right_hand=4,left_foot=1,right_foot=ground"
    plans = []
    for name in ("a.json", "b.json"):
        out = tmp_path / name
        done = subprocess.run(
            [sys.executable, "-m", "rung", "plan", "--from", start, "--to", goal,
             "--seed", "3", "--time-limit", "120", "--out", str(out)],
            capture_output=True, text=True, timeout=600, check=False)
        assert done.returncode == 0, done.stderr[-2000:]
        plans.append(json.loads(out.read_text()))
    first, second = plans
    assert len(first["segments"]) == len(second["segments"])
    for a, b in zip(first["segments"], second["segments"], strict=True):
        assert [w["q"] for w in a["waypoints"]] == [w["q"] for w in b["waypoints"]]
        assert [w["t"] for w in a["waypoints"]] == [w["t"] for w in b["waypoints"]]


@pytest.mark.slow
def test_a_failed_move_writes_the_partial_plan_and_exits_1(tmp_path, capsys):
    out = tmp_path / "partial.json"
    # A budget of 1e-9 s is spent before any motion's first iteration (OMPL tests its
    # termination condition before each one), so the first move's first motion fails
    # whatever the machine's speed or the state of the process's random generator. (With
    # 1 ms, a swing through its via point can connect in its first iteration, and did when
    # other tests had drawn from OMPL's generator first.)
    code = main(["plan", "--to-rung", "1", "--time-limit", "1e-9", "--max-moves", "2",
                 "--out", str(out)])
    assert code == 1
    err = capsys.readouterr().err
    timed_out = re.compile(r"(shift|swing) failed \(timeout\)")
    assert "not planned" in err and timed_out.search(err), err
    data = json.loads(out.read_text())
    assert data["complete"] is False
    assert timed_out.search(data["failure"]), data["failure"]
    assert data["moves"][-1]["status"] == "failed"
    assert main(["validate", str(out)]) == 0  # what was planned is valid (here: nothing)


@pytest.mark.parametrize("value", ["0.6", "-0.51", "nan", "much"])
def test_bad_foot_pitch(capsys, value):
    with pytest.raises(SystemExit) as info:
        main(["plan", "--to-rung", "4", "--foot-pitch", value, "--out", "p.json"])
    assert info.value.code == 2
    assert "--foot-pitch" in capsys.readouterr().err


@pytest.mark.parametrize("given, expected", [(None, None), ("0", 0.0), ("-0.5", -0.5)])
def test_foot_pitch_reaches_the_planner(monkeypatch, tmp_path, given, expected):
    """The option's value (or the planner's default, which the help prints) is the one the
    climb is planned with."""
    import planner
    from ik.options import MAX_FOOT_PITCH
    from planner.moves import FOOT_PITCH
    from rung.cli.plan import FOOT_PITCH_BOUND, FOOT_PITCH_HELP

    assert FOOT_PITCH_HELP == FOOT_PITCH and FOOT_PITCH_BOUND == MAX_FOOT_PITCH
    seen = []

    class Recorder:
        def __init__(self, scene, options, progress=None):
            seen.append(options.move.foot_pitch)
            raise planner.PlannerInputError("recorder", 0, "nothing: the options were seen")

    monkeypatch.setattr(planner, "ClimbPlanner", Recorder)
    argv = ["plan", "--to-rung", "2", "--out", str(tmp_path / "p.json")]
    if given is not None:
        argv += ["--foot-pitch", given]
    assert main(argv) == 2
    assert seen == [FOOT_PITCH if expected is None else expected]
