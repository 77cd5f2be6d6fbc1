"""``rung bench replay``'s completion part: its tables from climb rows, the CLI's options, the
fresh processes its climbs run in, and one real climb row."""

from __future__ import annotations

import math
import os

import pytest
from rich.console import Console

from rung.bench.replay import NEED_BINS, climb_in_physics, completion_tables
from rung.cli import main
from sim.pool import run_tasks


def _move(index: int, status: str, need: float, failure: str | None = None,
          slid: tuple | None = None) -> dict:
    return {"index": index, "limb": "left_hand", "status": status, "friction_need": need,
            "predicted_ratio": 0.5 + index / 100, "measured_ratio": 0.7,
            "friction_used": 0.95, "failure": failure,
            "slid_move": None if slid is None else slid[0],
            "slid_distance": None if slid is None else slid[1]}


def _row(label: str, seed: int, moves: list[dict] | None, completed: bool = False,
         start: int = 0) -> dict:
    if moves is None:
        return {"label": label, "seed": seed, "start": start, "planned": False,
                "planning": 12.0, "reason": "move 3 (left_hand): no path"}
    return {"label": label, "seed": seed, "start": start, "planned": True, "planning": 40.0,
            "completed": completed, "reason": "completed" if completed else "slid",
            "plan_duration": 90.0, "wall": 300.0, "real_time_factor": 0.3, "moves": moves}


ROWS = [
    _row("default", 1, [_move(0, "completed", 0.4), _move(1, "completed", 0.7)], True),
    _row("default", 2, [_move(0, "completed", 0.79),
                        _move(1, "failed", 0.91, "hand slid 2 cm", (0, 0.0164)),
                        _move(2, "not_run", 0.3)]),
    _row("v1", 1, None),
    _row("v1", 2, [_move(0, "completed", 0.85), _move(1, "completed", 0.5)], True),
]


def _text(renderable) -> str:
    console = Console(width=200, record=True)
    console.print(renderable)
    return console.export_text()


def test_completion_tables_count_climbs_moves_and_failures():
    tables, summary = completion_tables(ROWS, 2, range(1, 3))
    climbs, failures, per_variant, by_need = map(_text, tables)
    assert "plan seeds 1-2" in " ".join(climbs.split())
    assert summary == ("force control: completion in physics: 2/3 planned climbs (67 %; "
                       "target 90 %); 3/4 climbs planned")
    # The failed move, with its predicted ratio and friction need.
    assert "hand slid 2 cm" in failures and "0.510" in failures and "0.910" in failures
    assert failures.count("left_hand") == 1
    assert "move 1 (16.4 mm)" in failures  # where the pad slid, not where it passed 2 cm
    assert "default" in per_variant and "1/2" in per_variant  # default: 1 of its 2 plans
    assert "1/1" in per_variant and "1/2" in per_variant  # v1: 1 of 1 planned, 1 of 2 tried
    # Moves that ran, binned by need, counted independently of the function.
    ran = [m for row in ROWS if row["planned"] for m in row["moves"] if m["status"] != "not_run"]
    expected = []
    for low, high in zip((-1.0, *NEED_BINS[:-1]), NEED_BINS, strict=True):
        inside = [m for m in ran if low < m["friction_need"] <= high]
        expected.append(f"{sum(m['status'] == 'completed' for m in inside)}/{len(inside)}")
    assert expected == ["2/2", "2/2", "1/2"]
    assert " │ ".join(expected) in " ".join(by_need.split())
    assert "not planned" not in climbs and "move 3 (left_hand): no path" in climbs


def test_replays_from_several_starts_are_counted_per_plan():
    """Each plan replayed from its own start and a draw: the per-plan table says which plans
    held from every start, and the summary counts replays and plans (independently recounted
    here from the rows)."""
    done = [_move(0, "completed", 0.4), _move(1, "completed", 0.7)]
    slid = [_move(0, "completed", 0.4), _move(1, "failed", 0.7, "foot slid 2 cm", (1, 0.012))]
    rows = [_row("default", 1, done, True, start=0), _row("default", 1, done, True, start=1),
            _row("v1", 1, done, True, start=0), _row("v1", 1, slid, start=1),
            _row("v2", 1, slid, start=0), _row("v2", 1, slid, start=1)]
    tables, summary = completion_tables(rows, 3, range(1, 2))
    assert len(tables) == 5
    climbs, failures, plans = _text(tables[0]), _text(tables[1]), _text(tables[4])
    assert "start draw 1" in climbs and "plan's start" in climbs
    assert failures.count("start draw 1") == 2 and failures.count("plan's start") == 1
    by_plan = {line.split("│")[1].strip(): line for line in plans.splitlines()
               if line.count("│") >= 4 and line.split("│")[1].strip() in ("default", "v1", "v2")}
    assert "2/2" in by_plan["default"] and "completed from every start" in by_plan["default"]
    assert "1/2" in by_plan["v1"] and "depends on the start" in by_plan["v1"]
    assert "0/2" in by_plan["v2"] and "failed from every start" in by_plan["v2"]
    completed = sum(row["completed"] for row in rows)
    assert summary == (f"force control: completion in physics: {completed}/6 replays of planned "
                       "climbs (50 %; target 90 %); of 3 plans, 1 completed from every start, "
                       "1 from none; 6/6 climbs planned")
    # one start per plan: no start column, no per-plan table
    single, _ = completion_tables([r for r in rows if r["start"] == 0], 3, range(1, 2))
    assert len(single) == 4 and "start" not in _text(single[0]).split("outcome")[0]


def test_a_climb_row_replays_from_the_start_it_is_given(monkeypatch):
    """climb_in_physics hands start k > 0 to the replay as a draw of START_OFFSET seeded k,
    start 0 as the plan's own start (the planner and the replay replaced by fakes)."""
    import importlib

    import planner
    import rung.bench.replay as bench

    replay_module = importlib.import_module("sim.replay")  # sim.replay is also the function
    seen = []
    climb = type("Climb", (), {"success": True})()
    plan = type("Plan", (), {"duration": 9.0})()
    outcome = type("Outcome", (), {"completed": True, "reason": "completed", "wall_time": 1.0,
                                   "real_time_factor": 0.5, "moves": ()})()
    monkeypatch.setattr(bench, "_plan_variant", lambda overrides, goal: ("scene", climb, None,
                                                                         0.1))
    monkeypatch.setattr(planner, "seed_ompl", lambda seed: None)
    monkeypatch.setattr(planner, "build_plan", lambda *args, **kwargs: plan)
    monkeypatch.setattr(replay_module, "replay",
                        lambda scene, given, settings: seen.append(settings) or outcome)
    rows = [climb_in_physics((), "default", 1, start=start) for start in (0, 2)]
    assert [row["start"] for row in rows] == [0, 2]
    assert (seen[0].start_offset, seen[1].start_offset) == (0.0, bench.START_OFFSET)
    assert seen[1].start_offset_seed == 2 and seen[0].control == seen[1].control == "force"


def test_several_starts_become_tasks_of_their_own(monkeypatch):
    import rung.bench.replay as bench

    sent = []

    def fake_run_tasks(function, tasks, **options):
        sent.extend(tasks)
        return [{"label": task[1], "seed": task[2], "start": task[5], "planned": False,
                 "planning": 0.0, "reason": "not planned"} for task in tasks]

    monkeypatch.setattr("sim.pool.run_tasks", fake_run_tasks)
    console = Console(width=200, record=True)
    bench._completion(console, console, [()], seeds=range(1, 3), starts=2, workers=1,
                      plans=None)
    assert [(task[2], task[5]) for task in sent] == [(1, 0), (1, 1), (2, 0), (2, 1)]


def test_fresh_processes_run_each_task_in_a_process_of_its_own():
    pids = run_tasks(os.getpid, [(), (), ()], workers=1, fresh_processes=True)
    assert len(set(pids)) == 3 and os.getpid() not in pids
    assert run_tasks(os.getpid, [(), ()], workers=1) == [os.getpid()] * 2


@pytest.mark.parametrize("option", [["--seeds", "2"], ["--first-seed", "3"], ["--workers", "1"],
                                    ["--diagnose"], ["--plans", "out"], ["--starts", "2"]])
def test_replay_options_are_refused_for_other_benchmarks(option, capsys):
    assert main(["bench", "stability", *option]) == 2
    assert (f"{option[0]} applies to the replay benchmark only, not to 'stability'"
            in capsys.readouterr().err)


@pytest.mark.parametrize(
    ("option", "value"),
    [("--seeds", "0"), ("--seeds", "21"), ("--seeds", "two"),
     ("--first-seed", "0"), ("--first-seed", "-1"), ("--first-seed", "1000001"),
     ("--first-seed", "three"), ("--starts", "0"), ("--starts", "11"), ("--starts", "two")],
)
def test_replay_counts_out_of_range_are_refused(option, value, capsys):
    with pytest.raises(SystemExit) as info:
        main(["bench", "replay", option, value])
    assert info.value.code == 2
    assert option in capsys.readouterr().err


def test_the_first_seed_moves_every_climb_to_its_seeds(monkeypatch):
    """--first-seed S --seeds K plans every variant with seeds S .. S + K - 1 (the tasks the
    pool gets, read back), and the tables name them."""
    import rung.bench.replay as bench

    sent = []

    def fake_run_tasks(function, tasks, **options):
        sent.extend(tasks)
        return [{"label": task[1], "seed": task[2], "planned": False, "planning": 0.0,
                 "reason": "not planned"} for task in tasks]

    monkeypatch.setattr("sim.pool.run_tasks", fake_run_tasks)
    console = Console(width=200, record=True)
    bench._completion(console, console, [(), ("ladder.rung_spacing=0.3",)],
                      seeds=range(3, 5), workers=1, plans=None)
    assert [(task[1], task[2]) for task in sent] == [("default", 3), ("default", 4),
                                                      ("v1", 3), ("v1", 4)]
    assert "plan seeds 3-4" in " ".join(console.export_text().split())


def test_the_command_line_passes_the_first_seed_to_the_bench(monkeypatch):
    import rung.bench.replay as bench

    received = {}
    monkeypatch.setattr(bench, "run", lambda **options: received.update(options))
    assert main(["bench", "replay", "--repeats", "2", "--seeds", "3", "--first-seed", "5"]) == 0
    assert received == {"repeats": 2, "seeds": 3, "first_seed": 5}
    received.clear()
    assert main(["bench", "replay", "--starts", "3"]) == 0
    assert received == {"repeats": 200, "starts": 3}


def test_a_plans_folder_that_is_a_file_is_refused(tmp_path, capsys):
    blocker = tmp_path / "plans"
    blocker.write_text("")
    assert main(["bench", "replay", "--plans", str(blocker)]) == 2
    assert "--plans" in capsys.readouterr().err


@pytest.mark.slow
def test_a_climb_row_is_planned_and_replayed(tmp_path):
    from planner import load_plan

    row = climb_in_physics((), "default", 1, goal=1, plans=str(tmp_path))
    assert row["plan_file"] == str(tmp_path / "default_seed1.json")
    plan = load_plan(row["plan_file"])
    assert len(plan.moves) == len(row["moves"])
    assert math.isclose(plan.duration, row["plan_duration"])
    assert row["planned"] and row["completed"], row["reason"]
    assert [m["status"] for m in row["moves"]] == ["completed"] * len(row["moves"])
    assert len(row["moves"]) == 2  # a foot to rung 1, then the other
    assert all(0.0 < m["friction_need"] <= 1.0 for m in row["moves"])
    assert row["real_time_factor"] > 0.0 and row["plan_duration"] > 0.0


def test_the_cli_names_the_bench_start_offset():
    """The CLI's copy of the draws' start offset (kept out of the parser's imports) is the
    bench's."""
    from rung.bench.replay import START_OFFSET
    from rung.cli import bench as cli_bench

    assert cli_bench.START_OFFSET == START_OFFSET
