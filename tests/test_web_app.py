"""The viewer's state and computations without a browser: verdicts, forces, CoM region, the
candidate stepper, plan playback, live edits, and the command line's port and input checks."""

from __future__ import annotations

import json
import re
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from planner import load_plan
from scenes import GRAVITY
from stability import evaluate
from web.contact_view import force_segments, pyramid_segments
from web.errors import PortInUseError, UnreadableReplayFileError, ViewerInputError
from web.evaluation import MethodVerdict, SupportModel
from web.playback import Timeline, configuration_map, load_replay

GRAVITY_VECTOR = np.array([0.0, 0.0, -GRAVITY])
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def candidates(caged_scene, solver):
    stance = caged_scene.parse_stance("left_hand=6,right_hand=6,left_foot=2,right_foot=2")
    return solver.candidates(stance, 3)


# -- evaluation ------------------------------------------------------------------------------


def test_lp_forces_balance_gravity_and_region_agrees_with_lp(candidates):
    best = candidates[0]
    model = SupportModel(best.contacts, best.mass, best.effector_limits, gravity=GRAVITY_VECTOR)
    positions = np.array([c.position for c in best.contacts])
    rng = np.random.default_rng(3)
    agree = 0
    for offset in rng.uniform([-0.4, -0.3, -0.2], [0.4, 0.3, 0.2], size=(25, 3)):
        com = best.com + offset
        result = model.evaluate(com)
        lp = result.lp
        # independent check 1: lp's forces are a static equilibrium with gravity at the CoM
        if lp.status == "stable":
            forces = result.forces
            weight = best.mass * GRAVITY_VECTOR
            np.testing.assert_allclose(forces.sum(axis=0), -weight, atol=1e-4 * best.mass)
            moment = np.cross(positions - com, forces).sum(axis=0)
            np.testing.assert_allclose(moment, 0.0, atol=1e-3 * best.mass)
        # independent check 2: the CoM region (iterative projection) agrees with lp,
        # except within its tolerance of the boundary
        distance_ok = lp.strength_ratio is not None and abs(lp.strength_ratio - 1.0) > 0.02
        if distance_ok:
            assert result.com_in_region == (lp.status == "stable")
            agree += 1
        # the drawn polygon is the region's section at the CoM's height
        np.testing.assert_allclose(result.region_polygon[:, 2], com[2], atol=1e-9)
        # every live method matches a one-shot stability.evaluate
        for method in ("lp", "hull", "cone"):
            direct = evaluate(best.contacts, com, best.mass, method=method,
                              effector_limits=best.effector_limits, gravity=GRAVITY_VECTOR)
            assert result.verdicts[method].strength_ratio == pytest.approx(
                direct.strength_ratio, rel=1e-6, abs=1e-9)
    assert agree >= 20


def test_minkowski_is_refused_over_budget_and_computed_within(candidates):
    best = candidates[0]
    model = SupportModel(best.contacts, best.mass, best.effector_limits,
                         gravity=GRAVITY_VECTOR, minkowski_budget=200)
    assert model.evaluate(best.com).verdicts["minkowski"].status == "pending"
    model.build_minkowski()
    verdict = model.evaluate(best.com).verdicts["minkowski"]
    assert verdict.status == "refused" and "max_vertices=200" in verdict.detail
    # feet only, one contact pair each: small enough to build; it agrees with evaluate
    feet = [c for c in best.contacts if c.effector.endswith("foot")]
    small = SupportModel(feet, best.mass, best.effector_limits, gravity=GRAVITY_VECTOR)
    small.build_minkowski()
    com = np.mean([c.position for c in feet], axis=0) + [0.0, 0.0, 0.9]
    ours = small.evaluate(com).verdicts["minkowski"]
    limits = {name: cap for name, cap in best.effector_limits.items() if name.endswith("foot")}
    direct = evaluate(feet, com, best.mass, method="minkowski", effector_limits=limits,
                      gravity=GRAVITY_VECTOR)
    assert ours.strength_ratio == pytest.approx(direct.strength_ratio, rel=1e-6)


def test_method_verdict_rejects_contradictions():
    with pytest.raises(ValueError, match="contradicts"):
        MethodVerdict("lp", "stable", 1.5)
    with pytest.raises(ValueError, match="expected one of"):
        MethodVerdict("lp", "fine", 0.5)
    assert MethodVerdict("lp", "unstable", float("inf")).text == "unstable inf"


def test_pyramid_and_force_geometry():
    positions = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]])
    normals = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    mu = np.array([0.4, 0.5])
    segments = pyramid_segments(positions, normals, mu, edges=4, length=0.1)
    assert segments.shape == (2 * 8, 2, 3)
    for contact in range(2):
        spokes = segments[contact * 8: contact * 8 + 4]
        np.testing.assert_allclose(spokes[:, 0], np.tile(positions[contact], (4, 1)))
        vectors = spokes[:, 1] - spokes[:, 0]
        np.testing.assert_allclose(np.linalg.norm(vectors, axis=1), 0.1)
        # each edge leans atan(mu) from the normal (the pyramid inscribed in the cone)
        angles = np.arccos(vectors @ normals[contact] / 0.1)
        np.testing.assert_allclose(angles, np.arctan(mu[contact]), atol=1e-12)
    forces = np.array([[0.0, 0.0, 300.0], [0.5, 0.0, 0.0]])
    arrows = force_segments(positions, forces, scale=0.001, minimum=1.0)
    assert arrows.shape == (1, 2, 3)  # the 0.5 N force is not drawn
    np.testing.assert_allclose(arrows[0, 1] - arrows[0, 0], [0.0, 0.0, 0.3])


# -- the app ---------------------------------------------------------------------------------


def test_app_steps_candidates_drags_the_com_and_moves_joints(caged_scene, solver, server):
    from web.server import ViewerApp

    app = ViewerApp(server, caged_scene, solver=solver, candidates=3)
    try:
        state = app.state()
        first = app.candidates[0]
        assert state.source == "candidate" and state.candidate_index == 0
        assert state.label.startswith("candidate 1 of 3")
        # the viewer's lp, from the candidate's contacts, equals the IK's own verdict
        assert state.lp_ratio == pytest.approx(first.strength_ratio, rel=1e-6)
        np.testing.assert_allclose(state.com, first.com, atol=1e-9)
        assert app.candidate_panel.table.content.count("\n") == 1 + 3

        app.select_candidate(2)
        state = app.state()
        assert state.candidate_index == 2 and state.label.startswith("candidate 3 of 3")
        np.testing.assert_allclose(state.q, app.candidates[2].q)
        assert int(app.candidate_panel.index.value) == 3

        # far behind the ladder the hands cannot hold the robot
        evaluation = app.drag_com(state.com + [-0.6, 0.0, 0.0])
        state = app.state()
        assert state.com_dragged and not state.com_in_region
        assert state.verdicts["lp"].startswith("unstable")
        assert evaluation.lp.strength_ratio > 1.0
        assert "CoM dragged" in app.verdict_panel.source.content
        app.reset_com()
        assert not app.state().com_dragged
        assert app.state().verdicts["lp"].startswith("stable")

        # a knee bent far lifts its foot off the rung: no verdict, and the page says why
        knee = caged_scene.robot.joint_q_index("right_knee")
        app.set_joint("right_knee", app.state().q[knee] + 0.8)
        state = app.state()
        assert state.verdicts == {} and state.lp_ratio is None
        assert "right_foot" in app.verdict_panel.table.content
        assert "rung_2" in app.verdict_panel.table.content
        app.select_candidate(2)

        assert "update:" in app.verdict_panel.latency.content
    finally:
        app.close()


def test_offsets_along_a_rung_reach_the_stance(caged_scene, solver, server):
    from web.candidate_panel import stance_text
    from web.server import ViewerApp

    assert stance_text({"left_hand": "6", "right_hand": "free", "left_foot": "ground"},
                       {"left_hand": 0.1, "left_foot": 0.2}) == "left_hand=6@0.1,left_foot=ground"
    stance = caged_scene.parse_stance(
        "left_hand=6@0.1,right_hand=6,left_foot=2@-0.05,right_foot=2")
    app = ViewerApp(server, caged_scene, solver=solver, candidates=1)
    try:
        panel = app.candidate_panel
        panel.show_stance(stance)
        assert panel.along["left_hand"].value == pytest.approx(0.1)
        assert panel.along["right_hand"].value == 0.0
        choices = {limb: str(dropdown.value) for limb, dropdown in panel.holds.items()}
        along = {limb: float(number.value) for limb, number in panel.along.items()}
        assert caged_scene.parse_stance(stance_text(choices, along)) == stance
    finally:
        app.close()


def test_app_plays_a_plan(caged_scene, solver, server, plan_file):
    from web.server import ViewerApp

    timeline = Timeline(load_plan(plan_file))
    app = ViewerApp(server, caged_scene, timeline=timeline, solver=solver)
    try:
        state = app.state()
        assert state.source == "waypoint" and state.waypoint_index == 0
        assert len(timeline) == 9 and len(timeline.moves) == 1
        for index in (0, 3, len(timeline) - 1):
            app.select_waypoint(index)
            state = app.state()
            waypoint = timeline.waypoint(index)
            # recomputed from the plan's contacts, lp gives the ratio the plan stores
            assert state.lp_ratio == pytest.approx(waypoint.strength_ratio, rel=1e-5)
            np.testing.assert_allclose(state.q, waypoint.q, atol=1e-12)  # same joint order
            assert int(app.plan_panel.slider.value) == index + 1
        assert timeline.index_at(0.0) == 0 and timeline.index_at(-1.0) == 0
        assert timeline.index_at(timeline.duration + 5.0) == len(timeline) - 1
        assert timeline.moves[0].worst_ratio == max(
            timeline.waypoint(i).strength_ratio for i in range(len(timeline)))
        # the swing's left leg is free: bending its knee moves the CoM, not the contacts
        app.select_waypoint(4)
        index = caged_scene.robot.joint_q_index("left_knee")
        before = app.state()
        app.set_joint("left_knee", before.q[index] + 0.3)
        state = app.state()
        assert state.source == "edited" and "(edited)" in state.label
        assert state.q[index] == pytest.approx(before.q[index] + 0.3)
        np.testing.assert_allclose(state.com, caged_scene.center_of_mass(state.q), atol=1e-12)
        assert np.linalg.norm(state.com - before.com) > 1e-3
        # the edited pose's lp equals a direct evaluation of the scene's contacts at the new q
        stance = caged_scene.parse_stance(state.stance)
        contacts = caged_scene.contacts(state.q, stance)
        limits = caged_scene.effector_limits(stance)
        direct = evaluate(contacts, state.com, caged_scene.robot.mass,
                          effector_limits={k: v for k, v in limits.items()
                                           if k in {c.effector for c in contacts}},
                          gravity=GRAVITY_VECTOR)
        assert state.lp_ratio == pytest.approx(direct.strength_ratio, rel=1e-6)
        assert state.lp_ratio != pytest.approx(before.lp_ratio, rel=1e-4)
        assert state.last_update.kind == "joint" and state.last_update.total > 0

        app.select_waypoint(0)
        app.plan_panel.speed.value = 10.0
        app.play(True)
        deadline = time.time() + 20.0
        while app.state().playing and time.time() < deadline:
            time.sleep(0.05)
        assert not app.state().playing
        assert app.state().waypoint_index == len(timeline) - 1
        assert app.plan_panel.play.label == "play"
    finally:
        app.close()


def test_plan_errors_are_shown_and_name_the_field(caged_scene, solver, server, plan_file,
                                                  tmp_path):
    from web.server import ViewerApp

    data = json.loads(plan_file.read_text())
    data["segments"][1]["waypoints"][2]["q"] = data["segments"][1]["waypoints"][2]["q"][:5]
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"segments\[1\]\.waypoints\[2\]\.q") as caught:
        load_plan(broken)
    app = ViewerApp(server, caged_scene, plan_error=str(caught.value), solver=solver,
                    solve_on_start=False)
    try:
        assert app.state().plan_error == str(caught.value)
        assert "segments[1].waypoints[2].q" in app.plan_panel.error.content
        assert "plan error" in app.verdict_panel.source.content
    finally:
        app.close()


def test_configuration_map_and_replay_files(tmp_path):
    to_scene = configuration_map(["b", "a"], ["a", "b"])
    np.testing.assert_allclose(to_scene(np.arange(9.0)), [0, 1, 2, 3, 4, 5, 6, 8, 7])
    with pytest.raises(ViewerInputError, match="lacks"):
        configuration_map(["a"], ["a", "b"])
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"completed": True, "reason": "ok",
                               "segments": [{"index": 5}]}))
    with pytest.raises(ViewerInputError, match=r"segments\[0\]\.index = 5"):
        load_replay(bad, 2)
    bad.write_text(json.dumps({"completed": True, "reason": "ok",
                               "segments": [{"index": 0, "measured_ratio": -1}]}))
    with pytest.raises(ViewerInputError, match="measured_ratio = -1"):
        load_replay(bad, 2)
    for field, value, words in (("force_gap", "inf", "a force >= 0"),
                                 ("force_gap_median", -3, "a force >= 0"),
                                 ("force_gap_limb", 7, "a limb name")):
        bad.write_text(json.dumps({"completed": True, "reason": "ok",
                                   "segments": [{"index": 0, field: value}]}))
        with pytest.raises(ViewerInputError, match=rf"{field} = .*{words}"):
            load_replay(bad, 2)
    bad.write_text(json.dumps({"segments": []}))
    with pytest.raises(ViewerInputError, match="completed = None"):
        load_replay(bad, 2)
    for text, words in (("{not json", "not valid JSON at line 1 column 2"),
                        ("[" * 100_000 + "]" * 100_000, "nests arrays or objects too deeply"),
                        ('{"completed": NaN}', "holds NaN")):
        bad.write_text(text)
        with pytest.raises(UnreadableReplayFileError, match=words) as caught:
            load_replay(bad, 2)
        assert isinstance(caught.value, ViewerInputError) and caught.value.field is None
    with pytest.raises(UnreadableReplayFileError,
                       match="cannot read the replay file: No such file"):
        load_replay(tmp_path / "missing.json", 2)


# -- the command line --------------------------------------------------------------------------


def test_check_port_refuses_a_busy_port_and_a_bad_host():
    from rung.cli.view import check_port

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(PortInUseError, match=f"{port} is already in use") as caught:
            check_port("127.0.0.1", port)
        assert caught.value.value == port
    check_port("127.0.0.1", port)  # free again
    with pytest.raises(ViewerInputError, match="--port = 70000"):
        check_port("127.0.0.1", 70000)
    with pytest.raises(ViewerInputError, match=re.escape("--host = 'no.such.host.invalid'")):
        check_port("no.such.host.invalid", 0)


def test_rung_view_refuses_a_busy_port_with_exit_2():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        result = subprocess.run(
            [sys.executable, "-m", "rung", "view", "--port", str(port)],
            capture_output=True, text=True, timeout=120, cwd=ROOT,
        )
    assert result.returncode == 2, result.stderr
    assert f"--port = {port}" in result.stderr and "already in use" in result.stderr


def test_view_defaults_to_loopback():
    from rung.cli import build_parser

    args = build_parser().parse_args(["view"])
    assert args.host == "127.0.0.1" and args.port == 8080 and args.plan is None


def _replay_result(tmp_path: Path) -> Path:
    """A replay result of the fixture plan with made-up measurements (no physics runs here),
    with the keys ``rung replay --json`` prints that the viewer reads."""
    reason = "right_foot lost rung_2 for 0.1 s"
    segments = [
        {"index": 0, "kind": "shift", "moving_limb": None, "status": "completed",
         "failure": None, "predicted_ratio": 0.206, "predicted_ratio_at_torque": 0.206,
         "measured_ratio": 0.31, "measured_ratio_median": 0.25, "friction_need": 0.42,
         "friction_used": 0.97, "force_gap_median": 27.4, "force_gap": 238.5,
         "force_gap_limb": "right_foot"},
        {"index": 1, "kind": "swing", "moving_limb": "left_foot", "status": "failed",
         "failure": {"kind": "lost_hold", "limb": "right_foot", "reason": reason},
         "predicted_ratio": 0.344, "predicted_ratio_at_torque": 0.35,
         "measured_ratio": "inf", "measured_ratio_median": 0.9},
    ]
    path = tmp_path / "fixture_plan.replay.json"
    path.write_text(json.dumps({"completed": False, "reason": reason, "finger_torque": 1.5,
                                "segments": segments, "samples": []}))
    return path


def test_replay_ratios_are_listed_next_to_the_plan(caged_scene, solver, server, plan_file,
                                                   tmp_path):
    from web.server import ViewerApp

    timeline = Timeline(load_plan(plan_file))
    replay = load_replay(_replay_result(tmp_path), len(timeline.plan.segments))
    assert not replay.completed and replay.finger_torque == 1.5
    assert replay.segments[1].measured == float("inf")
    assert replay.segments[1].reason == "right_foot lost rung_2 for 0.1 s"
    app = ViewerApp(server, caged_scene, timeline=timeline, replay=replay, solver=solver,
                    plan_name="fixture.json")
    try:
        table = app.plan_panel.replay_table.content
        assert "did not complete: right_foot lost rung_2" in table
        assert ("| 1 | shift | - | 0.206 | 0.206 | 0.310 | 0.250 | 0.420 | 0.970 | "
                "27 / 238 right_foot | completed |") in table
        # a replay file without the friction and force columns shows "-" for them
        assert ("| 2 | swing | left_foot | 0.344 | 0.350 | inf | 0.900 | - | - | - | failed: "
                "right_foot lost rung_2 for 0.1 s |") in table
    finally:
        app.close()


def test_rung_view_finds_the_replay_beside_the_plan(tmp_path):
    from rung.cli.view import replay_file_of

    assert replay_file_of(str(tmp_path / "climb.json")) == tmp_path / "climb.replay.json"


@pytest.mark.slow
def test_app_plays_a_plan_from_the_planner(caged_scene, solver, server, tmp_path):
    """A real plan (``rung plan --to-rung 1``: both feet from the ground onto rung 1) and its
    replay (``rung replay --json``): at every tenth waypoint the viewer's lp, recomputed from
    the plan's contacts, is the ratio the planner stored, and the robot is drawn at the
    waypoint's q; the replay's table lists every segment."""
    from web.server import ViewerApp

    path = tmp_path / "climb.json"
    result = subprocess.run([sys.executable, "-m", "rung", "plan", "--to-rung", "1", "--out",
                             str(path)], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    timeline = Timeline(load_plan(path))
    assert [move.limb for move in timeline.moves] == ["left_foot", "right_foot"]
    # its replay in physics, where rung view looks for it: beside the plan
    from rung.cli.view import replay_file_of

    replayed = subprocess.run([sys.executable, "-m", "rung", "replay", str(path), "--json"],
                              capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert replayed.returncode in (0, 1), replayed.stderr  # completed or not: both are results
    replay_file_of(str(path)).write_text(replayed.stdout)
    replay = load_replay(replay_file_of(str(path)), len(timeline.plan.segments))
    for item in replay.segments:  # the replay's prediction is the plan's worst waypoint
        worst = max(w.strength_ratio for w in timeline.plan.segments[item.segment].waypoints)
        assert item.predicted == pytest.approx(worst, rel=1e-9)
    app = ViewerApp(server, caged_scene, timeline=timeline, solver=solver, replay=replay)
    try:
        for index in range(0, len(timeline), 10):
            app.select_waypoint(index)
            state = app.state()
            waypoint = timeline.waypoint(index)
            assert state.lp_ratio == pytest.approx(waypoint.strength_ratio, rel=1e-4,
                                                   abs=1e-6), index
            np.testing.assert_allclose(state.q, waypoint.q, atol=1e-12)
            link = "left_foot" if "left_foot" in app.scene_view.drawn.links else next(
                iter(app.scene_view.drawn.links))
            drawn = app.scene_view.drawn.links[link].position
            np.testing.assert_allclose(drawn, caged_scene.link_poses(waypoint.q)[link][:3, 3],
                                       atol=1e-6)
        table = app.plan_panel.replay_table.content
        assert table.count("\n| ") == len(replay.segments) + 1  # header and one row each
    finally:
        app.close()
