"""Scene files: presets, validation errors naming file/key/expectation, --set overrides, CLI."""

from __future__ import annotations

import argparse
import itertools
import json

import pytest

from rung.cli.scene_args import DEFAULT_SCENE, add_scene_arguments, load_scene_from_args
from rung.cli.scene_args import preset_names as cli_preset_names
from scenes import (
    Scene,
    SceneConfig,
    SceneConfigError,
    load_scene_config,
    parse_override,
    preset_names,
)
from scenes.config import DEFAULT_PRESET, PRESETS_DIR


def test_presets_ship_and_default_is_caged():
    assert {"ladder_caged", "ladder_open", "flat_ground"} <= set(preset_names())
    config, path = load_scene_config()
    assert path == PRESETS_DIR / "ladder_caged.toml"
    assert config.cage.enabled and config.ladder.enabled and config.wall.enabled
    assert config.ladder.rung_spacing == 0.30
    assert config.ladder.rung_diameter == 0.04
    assert config.friction.rungs == 0.4 and config.friction.ground == 0.4
    assert config.limits.foot_weight_factor == 2.0


def test_preset_files_match_the_code_defaults():
    """The caged preset writes out every default, so the two cannot drift apart."""
    config, _ = load_scene_config("ladder_caged")
    defaults = SceneConfig(name="ladder_caged", description=config.description)
    assert config == defaults


def test_caged_ladder_allows_six_rungs_of_climb_inside_the_cage(caged_scene):
    heights = [rung.centre[2] for rung in caged_scene.rungs]
    assert len(heights) >= 6
    inside = [h for h in heights if h >= caged_scene.config.cage.start_height]
    assert len(inside) >= 3
    spacing = [b - a for a, b in itertools.pairwise(heights)]
    assert spacing == pytest.approx([0.30] * len(spacing))
    assert caged_scene.rungs[0].radius == pytest.approx(0.02)
    kinds = {item.kind for item in caged_scene.world.objects}
    assert kinds == {"ground", "rung", "rail", "hoop", "bar", "wall"}


def test_open_and_flat_presets(open_scene, flat_scene):
    assert not any(item.kind in ("hoop", "bar") for item in open_scene.world.objects)
    assert len(open_scene.rungs) == 12
    assert [item.kind for item in flat_scene.world.objects] == ["ground"]
    assert flat_scene.rungs == ()


def _scene_file(tmp_path, text: str):
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[ladder]\nrung_spacng = 0.3\n",
         r"unknown key ladder\.rung_spacng; valid keys in \[ladder\]: enabled, distance"),
        ("[laddr]\n", r"unknown key laddr; valid keys: name, description, robot"),
        ('[ladder]\nrung_spacing = "wide"\n', r"ladder\.rung_spacing = 'wide': expected a number"),
        ("[ladder]\nrung_count = 6.5\n", r"ladder\.rung_count = 6\.5: expected an integer"),
        ("[cage]\nenabled = 1\n", r"cage\.enabled = 1: expected true or false"),
        ("[ladder]\nrung_spacing = -0.3\n",
         r"ladder\.rung_spacing = -0\.3: expected a number in \(0\.15, 0\.6\] \[m\]: "
         r"fixed-ladder rules space rungs 0\.225-0\.36 m apart$"),
        ("[ladder]\nrung_diameter = 0.08\n",
         r"ladder\.rail_depth = 0\.06: expected at least ladder\.rung_diameter \(0\.08 m\)"),
        ("[ladder]\nincline = 80.0\n", r"ladder\.incline = 80\.0: expected an angle in \[0, 75\)"),
        ("[cage]\nclearance = 0.35\n",
         r"cage\.clearance = 0\.35: expected more than half cage\.width.*behind the rungs"),
        ("[cage]\nstart_height = 4.6\n",
         r"cage\.start_height = 4\.6: expected below the top of the rails \(4\.500 m along"),
        ("[ladder]\nenabled = false\n", r"cage\.enabled = True: expected false when"),
        ("[robot]\nstart_xy = [0.0]\n", r"robot\.start_xy = \[0\.0\]: expected a list of 2"),
        ("[friction]\nrungs = -0.1\n", r"friction\.rungs = -0\.1: expected a number in \[0, 10\]"),
        ("[limits]\nhand_max_force = 0.0\n", r"limits\.hand_max_force = 0\.0: expected"),
        ("ladder = 3\n", r"ladder = 3: expected a table"),
    ],
)
def test_each_bad_field_names_file_key_and_expectation(tmp_path, text, message):
    path = _scene_file(tmp_path, text)
    with pytest.raises(SceneConfigError, match=message) as info:
        load_scene_config(path)
    assert str(path) in str(info.value)


def test_cage_that_cuts_a_rung_is_caught_on_the_built_shapes(tmp_path):
    # passes the field checks, but the hoop at 2.1 m meets rung 7 where its straps reach
    # the rails, which only the coal check on the built geometry sees
    path = _scene_file(tmp_path, "[cage]\nstart_height = 2.1\nwidth = 0.3\nclearance = 0.5\n"
                       "[ladder]\nrail_depth = 0.04\n")
    load_scene_config(path)  # the fields are valid one by one
    with pytest.raises(SceneConfigError, match=r"cage = .*intersects rung_7") as info:
        Scene.load(path)
    assert str(path) in str(info.value)


def test_not_toml_and_missing_file(tmp_path):
    path = _scene_file(tmp_path, "[ladder\n")
    with pytest.raises(SceneConfigError, match="not valid TOML"):
        load_scene_config(path)
    with pytest.raises(SceneConfigError, match=r"neither a file nor a preset.*ladder_caged"):
        load_scene_config("no_such_scene")


def test_unknown_robot_file(tmp_path):
    path = _scene_file(tmp_path, '[robot]\nfile = "nobody.toml"\n')
    with pytest.raises(SceneConfigError, match=r"robot.file = 'nobody.toml'"):
        Scene.load(path)


def test_overrides_apply(tmp_path):
    config, _ = load_scene_config("ladder_caged", ["ladder.rung_spacing=0.33",
                                                   "cage.enabled=false", "robot.file=humanoid",
                                                   "robot.start_xy=[0.1, -0.2]"])
    assert config.ladder.rung_spacing == 0.33
    assert config.cage.enabled is False
    assert config.robot.start_xy == (0.1, -0.2)
    scene = Scene.load("ladder_open", ["ladder.rung_spacing=0.33", "ladder.first_rung_height=0.4"])
    for rung in scene.rungs:
        assert rung.centre[2] == pytest.approx(0.4 + (rung.index - 1) * 0.33)


def test_inclined_ladder_rungs_follow_the_rails():
    config, _ = load_scene_config("ladder_open", ["ladder.incline=15", "wall.enabled=false"])
    from scenes import build_world

    world = build_world(config)
    import math

    for rung in world.rungs:
        along = 0.3 + (rung.index - 1) * 0.3
        assert rung.centre[0] == pytest.approx(0.45 + along * math.sin(math.radians(15)))
        assert rung.centre[2] == pytest.approx(along * math.cos(math.radians(15)))


def test_bad_overrides_name_the_set_option():
    with pytest.raises(SceneConfigError, match=r"--set .*ladder\.rung_spacing = -1"):
        load_scene_config("ladder_caged", ["ladder.rung_spacing=-1"])
    with pytest.raises(SceneConfigError, match=r"unknown key ladder\.spacing"):
        load_scene_config("ladder_caged", ["ladder.spacing=0.3"])
    with pytest.raises(SceneConfigError, match=r"expected KEY.PATH=VALUE"):
        parse_override("ladder.rung_spacing")
    with pytest.raises(SceneConfigError, match="is a value, not a table"):
        load_scene_config("ladder_caged", ["description.x=1"])
    assert parse_override("a.b=0.33") == ("a.b", 0.33)
    assert parse_override("a.b=true") == ("a.b", True)
    assert parse_override("a.b=humanoid") == ("a.b", "humanoid")


def test_shared_scene_arguments():
    parser = argparse.ArgumentParser()
    add_scene_arguments(parser)
    args = parser.parse_args(["--scene", "ladder_open", "--set", "ladder.rung_count=8",
                              "--set", "ladder.rung_spacing=0.28"])
    scene = load_scene_from_args(args)
    assert len(scene.rungs) == 8
    assert scene.rungs[1].centre[2] - scene.rungs[0].centre[2] == pytest.approx(0.28)
    assert parser.parse_args([]).scene == "ladder_caged"


def test_cli_scene_arguments_list_the_presets_without_importing_scenes():
    assert cli_preset_names() == preset_names()
    assert DEFAULT_SCENE == DEFAULT_PRESET


def test_cli_scene_show_json(capsys):
    from rung.cli import main

    assert main(["scene", "show", "ladder_caged", "--set", "ladder.rung_count=9", "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown["robot"]["dof"] == 39
    assert 48 <= shown["robot"]["mass_kg"] <= 55
    assert len([h for h in shown["holds"] if h["kind"] == "rung"]) == 9
    assert shown["config"]["ladder"]["rung_count"] == 9
    assert main(["scene", "show", "flat_ground"]) == 0
    assert "flat_ground" in capsys.readouterr().out
    assert main(["scene", "show", "ladder_caged", "--set", "ladder.rung_spacing=-1"]) == 2
    assert "ladder.rung_spacing = -1" in capsys.readouterr().err


def test_bench_scene_prints_its_table(capsys):
    from rung.cli import main

    assert main(["bench", "scene", "--repeats", "3"]) == 0
    out = capsys.readouterr().out
    assert "rung bench scene" in out and "slowest full check" in out and "us target" in out


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("ladder.rung_spacing=100",
         "ladder.rung_spacing = 100.0: expected a number in (0.15, 0.6] [m]: fixed-ladder "
         "rules space rungs 0.225-0.36 m apart"),
        ("ladder.rung_count=100000",
         "ladder.rung_count = 100000: expected an integer in [1, 100]: a ladder at most 30 m "
         "long"),
        ("ladder.rung_count=99",
         "ladder.rung_count = 99: expected a ladder at most 30 m long along its rails (these "
         "rungs make it 30.60 m with ladder.first_rung_height and ladder.rail_extension)"),
        ("cage.hoop_spacing=0.0001",
         "cage.hoop_spacing = 0.0001: expected a number in (0.2, 1.5] [m]: fixed-ladder rules "
         "space hoops at most 1.22 m apart"),
        ("cage.hoop_segments=100000",
         "cage.hoop_segments = 100000: expected an integer in [2, 64]: 12 straight segments "
         "already follow the half circle within 10 mm"),
        ("cage.bar_count=1000",
         "cage.bar_count = 1000: expected an integer in [2, 32]: fixed-ladder rules space bars "
         "at most 0.24 m apart, 5-7 on a cage"),
        ("ladder.rung_diameter=0.001",
         "ladder.rung_diameter = 0.001: expected a number in (0.01, 0.1] [m]: fixed-ladder "
         "rules ask >= 19 mm; hands grasp rungs of 19-50 mm"),
        ("friction.rungs=1e308",
         "friction.rungs = 1e+308: expected a number in [0, 10] [-]: dry friction "
         "coefficients stay below about 2"),
        ("ground.size=1e9",
         "ground.size = 1000000000.0: expected a number in (0, 100] [m]: a slab for a robot "
         "and a ladder"),
        ("limits.hand_max_force=1e300",
         "limits.hand_max_force = 1e+300: expected a number in (0, 1e+09] [N]: 1e9 N is "
         "unlimited for any robot"),
        ("ladder.rung_spacing=99999999999999999999999999999",
         "ladder.rung_spacing = 1e+29: expected a number in (0.15, 0.6] [m]: fixed-ladder "
         "rules space rungs 0.225-0.36 m apart"),
    ],
)
def test_sizes_are_bounded_by_what_a_ladder_can_be(override, message):
    with pytest.raises(SceneConfigError) as info:
        load_scene_config("ladder_caged", [override])
    text = str(info.value)
    assert text.endswith(message), text
    assert text.startswith(str(PRESETS_DIR / "ladder_caged.toml") + " (with --set ")
    assert info.value.field == override.split("=")[0]


def test_the_number_of_ladder_parts_is_bounded():
    with pytest.raises(SceneConfigError) as info:
        load_scene_config("ladder_caged", ["ladder.rung_count=97", "cage.hoop_spacing=0.21",
                                           "cage.hoop_segments=64", "cage.bar_count=32"])
    assert str(info.value).endswith(
        "cage.hoop_spacing = 0.21: expected a ladder and cage of at most 1000 parts (these sizes "
        "make 8909: fewer rungs, fewer hoop segments or hoops farther apart)"
    )


@pytest.mark.slow
def test_a_scene_near_the_part_bound_loads_in_seconds():
    """97 rungs and a cage of hoops 0.45 m apart: 974 parts, the count the bound allows."""
    import time

    start = time.perf_counter()
    scene = Scene.load("ladder_caged", ["ladder.rung_count=97", "cage.hoop_spacing=0.45"])
    elapsed = time.perf_counter() - start
    parts = [o for o in scene.world.objects if o.kind in ("rung", "rail", "hoop", "bar")]
    assert 900 <= len(parts) <= 1000
    assert elapsed < 30.0, f"{elapsed:.1f} s"


def test_deeply_nested_toml_is_a_named_error(tmp_path):
    path = _scene_file(tmp_path, "[ladder]\nrung_spacing = " + "[" * 100_000 + "]" * 100_000)
    with pytest.raises(SceneConfigError) as info:
        load_scene_config(path)
    assert str(info.value) == f"{path}: arrays or tables nest too deeply to read"
    with pytest.raises(SceneConfigError) as info:
        parse_override("ladder.rung_spacing=" + "[" * 100_000 + "]" * 100_000)
    assert str(info.value) == (
        "--set ladder.rung_spacing: the value nests arrays or tables too deeply to read"
    )


def test_toml_infinity_and_overflow_are_refused():
    for text in ("inf", "nan", "1e400"):
        with pytest.raises(SceneConfigError, match=r"ladder\.rung_spacing = (inf|nan): expected "
                                                    r"a number in \(0\.15, 0\.6\]"):
            load_scene_config("ladder_caged", [f"ladder.rung_spacing={text}"])


@pytest.mark.parametrize(
    "overrides",
    [[], ["ladder.rung_count=30", "cage.hoop_spacing=0.5"], ["cage.enabled=false"],
     ["ladder.rung_count=7", "cage.hoop_segments=5", "cage.bar_count=3"]],
)
def test_the_part_count_bound_counts_what_the_world_builds(overrides):
    config, _ = load_scene_config("ladder_caged", overrides)
    from scenes import build_world

    built = [o for o in build_world(config).objects if o.kind in ("rung", "rail", "hoop", "bar")]
    assert config.ladder_parts == len(built)
