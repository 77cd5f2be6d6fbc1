"""Command-line options are checked before the long work starts: output paths, number
bounds, the display for --gui; and building the parser imports nothing heavy."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import pytest

from rung.cli import main
from rung.cli.common import CommandLineError, output_file, output_folder, plot_formats

FOUR_POINT = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"


# -- output paths ------------------------------------------------------------------------------

def test_missing_folders_of_an_output_file_are_created(tmp_path):
    path = output_file(tmp_path / "a" / "b" / "best.json", option="--out", suffixes=(".json",))
    assert path.parent.is_dir() and not path.exists()


@pytest.mark.parametrize(
    ("given", "message"),
    [
        ("{tmp}", "--out {tmp}: is a folder; give a file name inside it"),
        ("{tmp}/new/", "--out {tmp}/new/: is a folder; give a file name inside it"),
        ("{tmp}/file.txt/best.json", "--out {tmp}/file.txt/best.json: {tmp}/file.txt is a file, "
         "not a folder"),
        ("{tmp}/file.txt/deeper/best.json", "--out {tmp}/file.txt/deeper/best.json: "
         "{tmp}/file.txt is a file, not a folder"),
        ("{tmp}/best.yaml", "--out {tmp}/best.yaml: unknown file type (.yaml); use one of .json"),
        ("{tmp}/best", "--out {tmp}/best: unknown file type (no suffix); use one of .json"),
    ],
)
def test_bad_output_files_are_refused_by_name(tmp_path, given, message):
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(CommandLineError) as info:
        output_file(given.format(tmp=tmp_path), option="--out", suffixes=(".json",))
    assert str(info.value) == message.format(tmp=tmp_path)
    assert not (tmp_path / "new").exists()


def test_output_folders(tmp_path):
    assert output_folder(tmp_path / "x" / "y", option="--out").is_dir()
    (tmp_path / "report").write_text("x")
    with pytest.raises(CommandLineError) as info:
        output_folder(tmp_path / "report", option="--out")
    assert str(info.value) == f"--out {tmp_path / 'report'}: is a file, not a folder"
    with pytest.raises(CommandLineError) as info:
        output_folder(tmp_path / "report" / "tilt", option="--out")
    assert str(info.value) == (
        f"--out {tmp_path / 'report' / 'tilt'}: {tmp_path / 'report'} is a file, not a folder"
    )


def test_plot_formats_are_matplotlibs():
    formats = plot_formats()
    assert {".png", ".pdf", ".svg"} <= set(formats) and ".xyz" not in formats


def test_pose_checks_out_before_loading_the_scene(tmp_path, capsys):
    start = time.perf_counter()
    # the stance is bad too, but --out is checked first, before the scene and the IK
    assert main(["pose", "--stance", "left_paw=6", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err == (
        f"rung pose: error: --out {tmp_path}: is a folder; give a file name inside it\n"
    )
    assert time.perf_counter() - start < 5.0


def test_hold_checks_plot_before_reading_the_pose(tmp_path, capsys):
    missing = tmp_path / "no_pose.json"
    assert main(["hold", "--pose", str(missing), "--plot", str(tmp_path / "p.xyz")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"rung hold: error: --plot {tmp_path / 'p.xyz'}: unknown file type "
                          "(.xyz); use one of ")
    assert ".png" in err
    plot = tmp_path / "new" / "hold.png"
    assert main(["hold", "--pose", str(missing), "--plot", str(plot)]) == 2
    assert "cannot read the pose file: No such file or directory" in capsys.readouterr().err
    assert plot.parent.is_dir()  # created before the work, as promised


def test_reproduce_refuses_a_file_as_its_folder(tmp_path, capsys):
    target = tmp_path / "out"
    target.write_text("x")
    assert main(["reproduce", "table5", "--quick", "--out", str(target)]) == 2
    assert capsys.readouterr().err == f"rung reproduce: error: --out {target}: is a file, not a " \
                                      "folder\n"


@pytest.mark.parametrize("command", ["replay", "validate"])
@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("[" * 100_000 + "]" * 100_000, "the plan file nests arrays or objects too deeply"),
        ('{"format": NaN}', "the plan file holds NaN"),
        (None, "cannot read the plan file: No such file or directory"),
    ],
)
def test_a_plan_file_that_is_not_json_exits_2_naming_the_file(tmp_path, capsys, command,
                                                                text, words):
    path = tmp_path / "plan.json"
    if text is not None:
        path.write_text(text)
    assert main([command, str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {words}" in err
    assert "internal error" not in err and "= None" not in err


def test_reproduce_unknown_experiment_is_bad_input(capsys):
    assert main(["reproduce", "nothing"]) == 2
    assert "unknown experiment 'nothing'" in capsys.readouterr().err


# -- bounded numbers ---------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["hold", "--pose", "p.json", "--seconds", "inf"],
         "argument --seconds: inf: expected a number in (0, 60] s (simulated time runs slower "
         "than real time)"),
        (["hold", "--pose", "p.json", "--seconds", "1e9"],
         "argument --seconds: 1e9: expected a number in (0, 60] s"),
        (["hold", "--pose", "p.json", "--seconds", "0"],
         "argument --seconds: 0: expected a number in (0, 60] s"),
        (["hold", "--pose", "p.json", "--seconds", "two"],
         "argument --seconds: 'two': expected a number in (0, 60] s"),
        (["hold", "--pose", "p.json", "--finger-torque", "-1"],
         "argument --finger-torque: -1: expected a number in (0, 150] N m"),
        (["hold", "--pose", "p.json", "--finger-torque", "nan"],
         "argument --finger-torque: nan: expected a number in (0, 150] N m"),
        (["hold", "--pose", "p.json", "--finger-torque", "inf"],
         "argument --finger-torque: inf: expected a number in (0, 150] N m"),
        (["pose", "--stance", FOUR_POINT, "--candidates", "0"],
         "argument --candidates: 0: expected an integer in [1, 64] (each is one IK solve)"),
        (["pose", "--stance", FOUR_POINT, "--candidates", "100000"],
         "argument --candidates: 100000: expected an integer in [1, 64]"),
        (["bench", "ik", "--repeats", "0"],
         "argument --repeats: 0: expected an integer in [1, 1000000]"),
        (["reproduce", "tilt", "--workers", "0"],
         "argument --workers: 0: expected an integer in [1, 1024]"),
        (["replay", "plan.json", "--start-offset", "1e-3"],
         "argument --start-offset: 1e-3: expected a number in [0, 1e-06] m"),
        (["replay", "plan.json", "--start-offset=-1e-9"],
         "argument --start-offset: -1e-9: expected a number in [0, 1e-06] m"),
        (["replay", "plan.json", "--start-offset-seed", "-1"],
         "argument --start-offset-seed: -1: expected an integer in [0, 2147483647]"),
    ],
)
def test_numbers_out_of_bounds_exit_2_while_parsing(argv, message, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert message in capsys.readouterr().err


def test_gui_without_a_display_says_a_display_is_needed(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    assert main(["hold", "--pose", "p.json", "--gui"]) == 2
    assert capsys.readouterr().err == (
        "rung hold: error: --gui needs a display, but DISPLAY is not set (run on a desktop "
        "session, or under xvfb-run)\n"
    )
    monkeypatch.setenv("DISPLAY", ":987")
    assert main(["hold", "--pose", "p.json", "--gui"]) == 2
    assert capsys.readouterr().err == (
        "rung hold: error: --gui needs a display, but DISPLAY=:987 has no X server "
        "(/tmp/.X11-unix/X987 does not exist; run on a desktop session, or under xvfb-run)\n"
    )


# -- a fast parser -----------------------------------------------------------------------------

HEAVY = ("numpy", "scipy", "pybullet", "pinocchio", "placo", "ompl", "viser", "matplotlib",
         "rich", "coal", "stability", "scenes", "ik", "planner", "sim", "web")


def test_building_the_parser_imports_nothing_heavy():
    code = (
        "import sys; from rung.cli import build_parser; build_parser(); "
        f"print([m for m in {HEAVY!r} if m in sys.modules])"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    assert result.stdout.strip() == "[]"


def test_help_is_fast():
    times = []
    for _ in range(3):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "rung", "--help"], capture_output=True, check=True)
        times.append(time.perf_counter() - start)
    assert min(times) < 0.5, times


def test_subcommand_help_lists_registry_entries():
    result = subprocess.run([sys.executable, "-m", "rung", "reproduce", "--help"],
                            capture_output=True, text=True, check=True)
    assert "table5:" in result.stdout and "tilt:" in result.stdout
    result = subprocess.run([sys.executable, "-m", "rung", "check", "--help"],
                            capture_output=True, text=True, check=True)
    assert "0 stable, 1 unstable or no verdict" in " ".join(result.stdout.split())


# -- tables keep their units -------------------------------------------------------------------

def test_table_headers_keep_their_units(capsys):
    from rich.console import Console

    from rung.cli.common import add_row, table

    shown = table("t [s]", ("time [ms]", "force [N]", "reason"))
    add_row(shown, "1.0", "2.0", "outside [-0.1, 0.1] m")
    Console(width=120).print(shown)
    out = capsys.readouterr().out
    for text in ("t [s]", "time [ms]", "force [N]", "outside [-0.1, 0.1] m"):
        assert text in out


# -- exit status by the answer -----------------------------------------------------------------

@pytest.mark.slow
def test_hold_exits_1_when_the_pose_fell(tmp_path, flat_scene, capsys):
    q = flat_scene.standing_configuration()
    lean = math.radians(25)
    pose = {
        "stance": "left_foot=ground,right_foot=ground",
        "base": [*q[:3].tolist(), 0.0, math.sin(lean / 2), 0.0, math.cos(lean / 2)],
        "joints": flat_scene.robot.joint_values(q),
    }
    path = tmp_path / "leaning.json"
    path.write_text(json.dumps(pose))
    assert main(["hold", "--scene", "flat_ground", "--pose", str(path), "--seconds", "1",
                 "--json"]) == 1
    result = json.loads(capsys.readouterr().out)
    assert result["held"] is False and result["final_drift"] > 0.05
    pose["base"][3:] = [0.0, 0.0, 0.0, 1.0]
    path.write_text(json.dumps(pose))
    assert main(["hold", "--scene", "flat_ground", "--pose", str(path), "--seconds", "0.5"]) == 0
    assert capsys.readouterr().out.startswith("held: ")
