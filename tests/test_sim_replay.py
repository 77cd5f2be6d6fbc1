"""Replaying plans in PyBullet (sim.replay, rung replay).

Fast tests check the plan-against-scene refusals, bad input and the replay's timeline (finger
pauses) on small synthetic plans. Slow tests replay the hand-built FIXTURE plan of
``tests.replay_fixture`` (one foot move from IK stances; not a planner's output) and, when the
climb planner runs, a one-move plan of ``planner``.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from planner import Plan, PlanHold, PlanMove, PlanStance, Segment, Waypoint, save_plan
from scenes import GRAVITY, Scene, Stance
from scenes.validation import to_table
from sim.limits import scale_limits
from sim.replay import (
    ReplayInputError,
    ReplaySettings,
    _Runner,
    check_plan_scene,
    move_plan,
    predicted_ratios,
    replay,
)
from sim.replay_timeline import FINAL_STANCE, Phase, Timeline
from sim.replay_verdicts import ReplaySample, largest_slide
from sim.settings import SimSettings
from stability import Contact, evaluate

FEET = PlanStance({"left_foot": PlanHold(), "right_foot": PlanHold()})


def _waypoint(scene: Scene, q: np.ndarray, t: float, stance: Stance) -> Waypoint:
    contacts = scene.contacts(q, stance) if stance.items() else []
    com = scene.center_of_mass(q)
    ratio = math.inf
    if contacts:
        ratio = evaluate(contacts, com, scene.robot.mass,
                         effector_limits=scene.effector_limits(stance),
                         gravity=(0.0, 0.0, -GRAVITY)).strength_ratio
    return Waypoint(t=t, q=q, com=com, strength_ratio=ratio, clearance=0.05,
                    contacts=tuple(contacts))


@pytest.fixture(scope="module")
def standing_plan(caged_scene) -> Plan:
    """A synthetic one-segment plan: a shift while standing on the ground (no physics)."""
    scene = caged_scene
    q = scene.standing_configuration()
    stance = scene.parse_stance("left_foot=ground,right_foot=ground")
    waypoints = (_waypoint(scene, q, 0.0, stance), _waypoint(scene, q, 0.5, stance))
    segment = Segment(kind="shift", moving_limb=None, stance=0, support=FEET,
                      whitelist=PlanStance({}), effector_limits=scene.effector_limits(stance),
                      waypoints=waypoints)
    return Plan(scene="ladder_caged", overrides=(), parameters=to_table(scene.config),
                mass=scene.robot.mass, joint_names=scene.robot.joint_names, stances=(FEET,),
                segments=(segment,))


@pytest.mark.parametrize("sample_every", [1, 20])
def test_the_guard_sees_every_phase_change(caged_scene, standing_plan, sample_every,
                                           monkeypatch):
    """Every phase change of the timeline reaches the guarded place's bookkeeping exactly
    once, in order, whatever the sampling: a sample must not advance the control loop's
    phase (it once did, and a change in a sample's step was missed: a foot placed just
    before a sample stayed frozen through the next segment and was dragged off its rung)."""
    scene = caged_scene
    first = standing_plan.segments[0]
    segments = tuple(
        dataclasses.replace(first, waypoints=tuple(dataclasses.replace(w, t=w.t + 0.5 * k)
                                                   for w in first.waypoints))
        for k in range(3))
    plan = dataclasses.replace(standing_plan, segments=segments)
    physics = SimSettings(sample_every=sample_every)
    settings = ReplaySettings(physics=physics, settle_time=0.1, final_hold=0.1,
                              control="position")
    seen = []
    guard = _Runner._guard

    def spy(self, t, previous, phase):
        if previous is not phase:
            seen.append(phase)
        return guard(self, t, previous, phase)

    monkeypatch.setattr(_Runner, "_guard", spy)
    result = replay(scene, plan, settings=settings)
    assert result.completed, result.reason
    phases = Timeline(scene, plan, settings).phases
    assert len(phases) == 5  # settle, three shifts, the final hold
    assert [(p.name, p.segment) for p in seen] == [(p.name, p.segment) for p in phases[1:]]


def _edited(plan: Plan, edit) -> Plan:
    data = copy.deepcopy(plan.to_dict())
    edit(data)
    return Plan.from_dict(data)


# -- the plan against the scene (fast) -------------------------------------------------------


def test_own_scene_is_accepted(caged_scene, standing_plan):
    check_plan_scene(caged_scene, standing_plan)


@pytest.mark.parametrize(
    ("edit", "field", "words"),
    [
        (lambda d: d["scene"]["parameters"]["ladder"].update(rung_spacing=0.33),
         "scene.parameters.ladder.rung_spacing", "the scene's 0.3"),
        (lambda d: d["scene"]["parameters"]["friction"].update(rungs=0.2),
         "scene.parameters.friction.rungs", "another world"),
        (lambda d: d.update(mass=60.0), "mass", "mass"),
        (lambda d: d["joint_names"].__setitem__(0, "left_hip_twist"), "joint_names",
         "left_hip_twist"),
        (lambda d: d["stances"][0]["holds"].update(left_hand={"rung": 40}),
         "stances[0].holds.left_hand.rung", "1..12"),
        (lambda d: d.update(segments=[]), "segments", "at least one segment"),
    ],
)
def test_another_world_is_refused(caged_scene, standing_plan, edit, field, words):
    plan = _edited(standing_plan, edit)
    with pytest.raises(ReplayInputError) as info:
        replay(caged_scene, plan)  # refused before PyBullet connects
    assert info.value.field == field
    assert words in str(info.value)


def test_a_plan_for_another_scene_is_refused_in_that_scene(open_scene, standing_plan):
    with pytest.raises(ReplayInputError, match=r"scene\.parameters"):
        check_plan_scene(open_scene, standing_plan)


@pytest.mark.parametrize("torque", [0.0, -1.0, math.nan, True, "1.5"])
def test_bad_finger_torque(caged_scene, standing_plan, torque):
    with pytest.raises(ReplayInputError, match="finger_torque"):
        replay(caged_scene, standing_plan, finger_torque=torque)


def test_bad_settings():
    with pytest.raises(ReplayInputError, match="finger_time"):
        ReplaySettings(finger_time=-0.1)
    with pytest.raises(ReplayInputError, match="joint_error_limit"):
        ReplaySettings(joint_error_limit=0.0)
    with pytest.raises(ReplayInputError, match="physics"):
        ReplaySettings(physics={"time_step": 0.001})
    for share in (-0.1, 1.0, float("nan"), True):
        with pytest.raises(ReplayInputError, match="loaded_limb"):
            ReplaySettings(loaded_limb=share)
    for share in (0.0, -0.5, 1.5, float("inf"), float("nan"), True, "0.2"):
        with pytest.raises(ReplayInputError, match="support_servo_share"):
            ReplaySettings(support_servo_share=share)
        with pytest.raises(ReplayInputError, match="foot_servo_share"):
            ReplaySettings(foot_servo_share=share)
    names = [row[0] for row in ReplaySettings().describe()]
    for name in ("joint_error_limit", "slip_distance", "lost_after", "drift_limit",
                 "finger_time", "time_step", "loaded_limb", "support_servo_share"):
        assert name in names
    shared = dict((row[0], row[1]) for row in
                  ReplaySettings(support_servo_share=0.25).describe())
    assert shared["support_servo_share"] == "0.25 of the limit"
    assert ReplaySettings(support_servo_share=0.25).to_dict()["support_servo_share"] == 0.25
    assert shared["foot_servo_share"] == "off"  # the default
    assert dict((row[0], row[1]) for row in ReplaySettings(
        foot_servo_share=0.01).describe())["foot_servo_share"] == "0.01 of the limit"
    assert ReplaySettings(foot_servo_share=0.01).to_dict()["foot_servo_share"] == 0.01
    assert ReplaySettings().to_dict()["foot_servo_share"] is None


def test_servo_shares_per_limb(caged_scene):
    """The feet take ``foot_servo_share``, the hands ``support_servo_share``; a foot falls
    back to ``support_servo_share`` when ``foot_servo_share`` is off."""
    from sim.replay import _servo_shares

    robot = caged_scene.robot
    feet = {"left_foot", "right_foot"}
    assert set(robot.limbs) == feet | {"left_hand", "right_hand"}
    assert _servo_shares(robot, ReplaySettings()) == {}  # the default: full servos
    assert _servo_shares(robot, ReplaySettings(foot_servo_share=0.01)) == dict.fromkeys(
        feet, 0.01)
    both = _servo_shares(robot, ReplaySettings(support_servo_share=0.3,
                                               foot_servo_share=0.02))
    assert both == {"left_foot": 0.02, "right_foot": 0.02, "left_hand": 0.3,
                    "right_hand": 0.3}
    assert _servo_shares(robot, ReplaySettings(support_servo_share=0.3,
                                               foot_servo_share=None)) == dict.fromkeys(
        robot.limbs, 0.3)


def test_light_joint_shares_follow_their_supporting_limbs():
    """A light joint keeps the smallest share of its named supporting limbs; one on no named
    supporting limb keeps its full servo (NaN)."""
    from sim.force_control import ContactForceControl

    control = ContactForceControl.__new__(ContactForceControl)  # only the shares' state
    control.servo_shares = {"left_foot": 0.01, "left_hand": 0.3, "right_hand": 0.2}
    control.light_limbs = (frozenset({"left_foot"}), frozenset({"right_foot"}),
                           frozenset({"left_hand", "right_hand"}), frozenset())
    shares = control.light_shares({"left_foot", "right_foot", "left_hand", "right_hand"})
    assert shares[0] == 0.01 and shares[2] == 0.2
    assert np.isnan(shares[1]) and np.isnan(shares[3])
    lifted = control.light_shares({"right_foot", "right_hand"})  # left foot, left hand moving
    assert np.isnan(lifted[0]) and lifted[2] == 0.2


def test_start_offset_settings():
    for offset in (-1e-9, 2e-6, float("nan"), True, "1e-9"):
        with pytest.raises(ReplayInputError, match="start_offset"):
            ReplaySettings(start_offset=offset)
    for seed in (-1, 1.5, True):
        with pytest.raises(ReplayInputError, match="start_offset_seed"):
            ReplaySettings(start_offset_seed=seed)
    assert not ReplaySettings().start_shift().any()
    shift = ReplaySettings(start_offset=1e-7, start_offset_seed=4).start_shift()
    assert shift.shape == (3,) and np.all(np.abs(shift) <= 1e-7) and np.all(shift != 0)
    np.testing.assert_array_equal(
        shift, ReplaySettings(start_offset=1e-7, start_offset_seed=4).start_shift())
    assert np.all(shift != ReplaySettings(start_offset=1e-7, start_offset_seed=5).start_shift())
    settings = ReplaySettings(start_offset=1e-9, start_offset_seed=2)
    assert settings.to_dict()["start_offset"] == 1e-9
    assert dict((row[0], row[1]) for row in settings.describe())["start_offset"] == (
        "1e-09 m, seed 2")


def test_the_cli_bounds_the_start_offset_as_the_settings_do():
    from rung.cli import replay as cli_replay
    from sim.replay_verdicts import MAX_START_OFFSET

    assert cli_replay.MAX_START_OFFSET == MAX_START_OFFSET


def test_a_start_offset_moves_only_the_base(caged_scene, standing_plan, monkeypatch):
    """The engine is handed the plan's first pose with the base moved by the settings' draw,
    every joint as planned (read where the simulation is built, before any physics)."""
    import sim.physics

    class Built(Exception):
        pass

    handed = []

    def record(self, scene, q, **kwargs):
        handed.append(np.array(q, dtype=float))
        raise Built

    monkeypatch.setattr(sim.physics.Simulation, "__init__", record)
    settings = ReplaySettings(start_offset=1e-7, start_offset_seed=3)
    for each in (ReplaySettings(), settings):
        with pytest.raises(Built):
            replay(caged_scene, standing_plan, settings=each)
    plain, moved = handed
    np.testing.assert_array_equal(plain[:3], standing_plan.segments[0].waypoints[0].q[:3])
    # (q + shift) - q is the shift to the base coordinates' rounding, about 1e-16 m
    np.testing.assert_allclose(moved[:3] - plain[:3], settings.start_shift(), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(moved[3:], plain[3:])


def test_predictions_recompute_the_plan_file(standing_plan):
    """The plan's own ratios, recomputed from its contacts at grip 1, and a grip cut that
    cannot matter to feet on the ground."""
    stored = [[w.strength_ratio for w in s.waypoints] for s in standing_plan.segments]
    np.testing.assert_allclose(predicted_ratios(standing_plan, 1.0), stored, rtol=1e-6)
    np.testing.assert_allclose(predicted_ratios(standing_plan, 0.01), stored, rtol=1e-6)


# -- the timeline: finger pauses (fast) ------------------------------------------------------


def _hand_move_plan(scene: Scene, *, then_foot: bool) -> Plan:
    """Synthetic left-hand move 4 -> 5 (one configuration everywhere: the timeline does not
    look at geometry), optionally followed by a right-foot lift that the hand supports."""
    q = scene.standing_configuration()
    start = PlanStance({"left_hand": PlanHold(4), "right_hand": PlanHold(4),
                        "left_foot": PlanHold(), "right_foot": PlanHold()})
    support = PlanStance({**start.holds, "left_hand": None})
    end = PlanStance({**start.holds, "left_hand": PlanHold(5)})
    limits = {"left_foot": 1000.0}
    segments, t = [], 0.0
    grasp = q.copy()
    grasp[scene.robot.joint_q_index("left_finger1_proximal_joint")] = 1.1
    for kind, hold in (("lift", 4), ("swing", None), ("place", 5)):
        points = (Waypoint(t=t, q=q, com=[0, 0, 1], strength_ratio=0.5, clearance=0.01),
                  Waypoint(t=t + 1.0, q=grasp if (kind == "place" and not then_foot) else q,
                           com=[0, 0, 1], strength_ratio=0.5, clearance=0.01))
        segments.append(Segment(kind=kind, moving_limb="left_hand", stance=0, support=support,
                                whitelist=PlanStance({"left_hand": None if hold is None
                                                      else PlanHold(hold)}),
                                effector_limits=limits, waypoints=points))
        t += 1.0
    stances = [start, end]
    if then_foot:
        foot_support = PlanStance({**end.holds, "right_foot": None})
        points = (Waypoint(t=t, q=grasp, com=[0, 0, 1], strength_ratio=0.5, clearance=0.01),
                  Waypoint(t=t + 1.0, q=q, com=[0, 0, 1], strength_ratio=0.5, clearance=0.01))
        segments.append(Segment(kind="lift", moving_limb="right_foot", stance=1,
                                support=foot_support,
                                whitelist=PlanStance({"right_foot": PlanHold()}),
                                effector_limits=limits, waypoints=points))
    moves = (PlanMove(limb="left_hand", from_stance=0, to_stance=1, segments=(0, 2),
                      planning_time=0.0),)
    if then_foot:
        moves += (PlanMove(limb="right_foot", from_stance=1, to_stance=None, segments=(3, 3),
                           planning_time=0.0),)
    return Plan(scene="ladder_caged", overrides=(), parameters=to_table(scene.config),
                mass=scene.robot.mass, joint_names=scene.robot.joint_names,
                stances=tuple(stances), segments=tuple(segments), moves=moves)


@pytest.mark.parametrize("then_foot", [False, True])
def test_fingers_open_before_a_hand_leaves_and_close_when_it_arrives(caged_scene, then_foot):
    scene = caged_scene
    plan = _hand_move_plan(scene, then_foot=then_foot)
    # position control: no load-transfer pauses (force control's are tested below)
    settings = ReplaySettings(settle_time=0.2, finger_time=0.3, final_hold=0.5,
                              control="position")
    timeline = Timeline(scene, plan, settings)
    names = [(p.name, p.segment) for p in timeline.phases]
    expected = [("settle", 0), ("open", 0), ("track", 0), ("track", 1), ("track", 2),
                ("close", 2)]
    expected += [("track", 3), ("final", 3)] if then_foot else [("final", 2)]
    assert names == expected
    phases = dict(((p.name, p.segment), p) for p in timeline.phases)
    assert phases[("settle", 0)].hands["left_hand"] == "hold"
    assert phases[("open", 0)].hands["left_hand"] == "open"
    assert phases[("track", 1)].hands["left_hand"] == "open"
    assert phases[("track", 1)].support == {"right_hand": "rung_4", "left_foot": "ground",
                                             "right_foot": "ground"}
    close = phases[("close", 2)]
    assert close.hands["left_hand"] == "hold"
    assert close.end - close.start == pytest.approx(0.3)
    # the plan's clock is shifted by the pauses before each moment: settle + open
    assert phases[("track", 0)].start == pytest.approx(0.5)
    assert phases[("track", 2)].end == pytest.approx(3.0 + 0.5)
    assert timeline.duration == pytest.approx(plan.duration + 0.2 + 0.3 + 0.3 + 0.5)
    # the hand closes around the plan's grasp: the first later waypoint it holds with
    index = scene.robot.joint_q_index("left_finger1_proximal_joint")
    assert timeline.grasp("left_hand", close.start)[index] == pytest.approx(1.1)
    assert timeline.grasp("left_hand", 0.0)[index] == pytest.approx(0.0)
    final = timeline.phases[-1]
    assert final.support["left_hand"] == "rung_5"
    # interpolation: half-way through the lift's clock, the plan time is half-way too
    _, _, plan_t = timeline.sample(phases[("track", 0)].start + 0.5)
    assert plan_t == pytest.approx(0.5)


def test_force_control_moves_the_load_between_supports_in_a_pause(caged_scene):
    """With force control, where the supporting limbs change (the hand placed, then a foot
    lifts) the commanded load moves from the old support's waypoint to the new one's over
    ``load_time``, while every limb of both holds; position control has no such pause."""
    scene = caged_scene
    plan = _hand_move_plan(scene, then_foot=True)
    position = Timeline(scene, plan, ReplaySettings(finger_time=0.3, final_hold=0.5,
                                                    control="position"))
    settings = ReplaySettings(finger_time=0.3, final_hold=0.5, control="force",
                              load_time=0.4)
    timeline = Timeline(scene, plan, settings)
    names = [(p.name, p.segment) for p in timeline.phases]
    assert names == [("settle", 0), ("open", 0), ("track", 0), ("track", 1), ("track", 2),
                     ("close", 2), ("unload", 3), ("track", 3), ("final", 3)]
    assert timeline.duration == pytest.approx(position.duration + 0.4)
    unload = timeline.phases[6]
    assert unload.end - unload.start == pytest.approx(0.4)
    assert unload.support == {"left_hand": "rung_5", "right_hand": "rung_4",
                              "left_foot": "ground", "right_foot": "ground"}
    assert unload.releasing == plan.segments[3].moving_limb == "right_foot"
    assert all(p.releasing is None for p in timeline.phases if p.name != "unload")
    place_end = (2, len(plan.segments[2].waypoints) - 1)
    first, second, weight = timeline.knot_weights(unload.start + 0.1)
    assert (first, second) == (place_end, (3, 0)) and weight == pytest.approx(0.25)
    # within a segment the knots are its waypoints
    track = timeline.phases[3]
    first, second, weight = timeline.knot_weights(0.5 * (track.start + track.end))
    assert first[0] == second[0] == 1 and 0.0 <= weight <= 1.0
    with pytest.raises(ReplayInputError, match="control"):
        ReplaySettings(control="torque")


def test_force_control_loads_the_final_stance_before_the_final_hold(caged_scene):
    """A plan that ends in a place: with force control the load moves onto the final stance
    (the placed hand included) over ``load_time`` before the final hold, and the final hold
    commands the final stance's loads; position control holds at once."""
    scene = caged_scene
    plan = _hand_move_plan(scene, then_foot=False)
    assert plan.segments[-1].kind == "place"
    settings = ReplaySettings(finger_time=0.3, final_hold=0.5, control="force",
                              load_time=0.4)
    timeline = Timeline(scene, plan, settings)
    names = [(p.name, p.segment) for p in timeline.phases]
    assert names[-3:] == [("close", 2), ("load", 2), ("final", 2)]
    load, final = timeline.phases[-2:]
    assert load.end - load.start == pytest.approx(0.4)
    assert final.end - final.start == pytest.approx(0.5)
    final_stance = {"left_hand": "rung_5", "right_hand": "rung_4", "left_foot": "ground",
                    "right_foot": "ground"}
    assert load.support == final.support == final_stance
    place_end = (2, len(plan.segments[2].waypoints) - 1)
    first, second, weight = timeline.knot_weights(load.start + 0.1)
    assert (first, second) == (place_end, FINAL_STANCE) and weight == pytest.approx(0.25)
    assert timeline.knot_weights(final.start + 0.2)[:2] == (FINAL_STANCE, FINAL_STANCE)
    position = Timeline(scene, plan, ReplaySettings(finger_time=0.3, final_hold=0.5,
                                                    control="position"))
    assert [p.name for p in position.phases][-2:] == ["close", "final"]
    assert timeline.duration == pytest.approx(position.duration + 0.4)


def _verdict(phase: Phase, touching: dict, away_since: dict, pad_errors: dict | None = None):
    """The replay's verdict rule (``_Runner._check``) on one synthetic sample at 1 s, every
    joint on the plan and every pad on its planned place unless ``pad_errors`` says [m]."""
    runner = SimpleNamespace(settings=ReplaySettings(), joints=("j",),
                             _move_of_segment=lambda: {}, _where=lambda phase: "here")
    errors = {**dict.fromkeys(phase.support, 0.0), **(pad_errors or {})}
    sample = ReplaySample(time=1.0, plan_time=1.0, segment=phase.segment, phase=phase.name,
                          base_error=0.0, base_angle_error=0.0, joint_errors=np.zeros(1),
                          strength_ratio=0.5, touching=touching, body_contacts=(),
                          pad_errors=errors)
    failure, _, _ = _Runner._check(runner, sample, phase, dict(away_since), None)
    return failure


def _forces_sample(pad_errors: dict, engine: dict, commanded: dict) -> ReplaySample:
    return ReplaySample(time=1.0, plan_time=1.0, segment=0, phase="track", base_error=0.0,
                        base_angle_error=0.0, joint_errors=np.zeros(1), strength_ratio=0.5,
                        touching={}, body_contacts=(), pad_errors=pad_errors,
                        engine_forces={k: np.array(v, float) for k, v in engine.items()},
                        commanded_forces={k: np.array(v, float) for k, v in commanded.items()})


def test_force_gaps_are_those_of_supporting_limbs_with_a_command():
    """A supporting limb's gap is |engine - commanded| (3-4-5: 50 N), one the engine does not
    touch counts its whole command (100 N), a limb outside the support counts not at all;
    under position control (no command) there is no gap."""
    from sim.replay import _gap_peaks, _largest_gap

    sample = _forces_sample({"left_foot": 0.0, "right_foot": 0.0, "left_hand": 0.0},
                            {"left_foot": [30.0, 0.0, 200.0], "right_hand": [0.0, 0.0, 90.0]},
                            {"left_foot": [0.0, 40.0, 200.0], "right_foot": [0.0, 0.0, 100.0],
                             "right_hand": [0.0, 0.0, 500.0]})
    assert sample.force_gaps() == {"left_foot": pytest.approx(50.0),
                                   "right_foot": pytest.approx(100.0)}
    quieter = _forces_sample({"left_foot": 0.0}, {"left_foot": [0.0, 0.0, 10.0]},
                             {"left_foot": [0.0, 0.0, 20.0]})
    # the peak and its limb; the median of each sample's largest gap (10, 100, 100 N)
    assert _largest_gap(_gap_peaks([quieter, sample, sample])) == (
        pytest.approx(100.0), "right_foot", pytest.approx(100.0))
    assert _largest_gap(_gap_peaks([quieter, quieter, sample]))[2] == pytest.approx(10.0)
    position = _forces_sample({"left_foot": 0.0}, {"left_foot": [0.0, 0.0, 10.0]}, {})
    assert _gap_peaks([position]) == []
    gap, limb, median = _largest_gap(_gap_peaks([position]))
    assert math.isnan(gap) and limb is None and math.isnan(median)
    assert sample.to_dict()["commanded_forces"]["left_foot"] == [0.0, 40.0, 200.0]


def test_an_unloaded_limb_may_float_clear_of_its_hold_only_while_it_is_released():
    """In an unload phase the limb being released may stop touching its hold (its load is
    off, and the lift after it is planned on the support without it); any other limb of the
    support, or that limb in any other phase, touching nothing for ``lost_after`` has lost
    its hold. The released limb must still stay where the plan has it."""
    support = {"left_hand": "rung_5", "right_hand": "rung_4", "left_foot": "ground",
               "right_foot": "ground"}
    touching = {"left_hand": ("rung_5",), "right_hand": ("rung_4",), "left_foot": (),
                "right_foot": ("ground",)}
    away = {"left_foot": 1.0 - 2.0 * ReplaySettings().physics.lost_after}

    def phase(name, releasing):
        return Phase(name, 3, 0.0, 2.0, support, {}, releasing)

    assert _verdict(phase("unload", "left_foot"), touching, away) is None
    for name, releasing in (("unload", None), ("unload", "right_foot"), ("load", None)):
        failure = _verdict(phase(name, releasing), touching, away)
        assert failure is not None and failure.kind == "lost_hold"
        assert failure.limb == "left_foot"
    failure = _verdict(phase("unload", "left_foot"), touching, away, {"left_foot": 0.03})
    assert failure is not None and failure.kind == "slipped" and failure.limb == "left_foot"


def _pad_sample(segment: int, errors: dict) -> ReplaySample:
    return ReplaySample(time=1.0, plan_time=1.0, segment=segment, phase="track",
                        base_error=0.0, base_angle_error=0.0, joint_errors=np.zeros(1),
                        strength_ratio=0.5, touching={}, body_contacts=(), pad_errors=errors)


def test_largest_slide_finds_the_segment_where_the_pad_moved():
    """The right foot creeps 1 mm in segment 0, slides 12 mm in segment 1, comes back 1 mm in
    segment 2 and passes 2 cm in segment 4; the left foot leaves the support in segment 3 and
    comes back 30 mm off a new hold (no slide: a new run starts there)."""
    right = {0: [0.0, 0.5, 1.0], 1: [4.0, 13.0], 2: [12.0], 3: [19.6], 4: [20.1]}
    left = {0: [0.0, 0.0, 0.0], 1: [0.0, 0.0], 2: [0.0], 4: [30.0]}
    samples = []
    for segment, values in right.items():
        for k, value in enumerate(values):
            errors = {"right_foot": value * 1e-3}
            if k < len(left.get(segment, ())):
                errors["left_foot"] = left[segment][k] * 1e-3
            samples.append(_pad_sample(segment, errors))
    segment, distance = largest_slide(samples, "right_foot")
    # by hand: segment 1 moves 1.0 -> 4.0 -> 13.0 mm (+12), segment 3 12.0 -> 19.6 (+7.6)
    assert segment == 1 and distance == pytest.approx(12e-3)
    assert largest_slide(samples, "left_foot") == (0, 0.0)
    assert largest_slide(samples, "left_hand") is None
    assert largest_slide(samples[:1], "right_foot") is None


def test_a_slip_names_the_segment_where_the_pad_slid():
    """A pad that slid in an earlier segment and passes the slip distance in a later one: the
    failure is the later segment's, and it names where the pad slid, with how far."""
    support = {"left_foot": "rung_2", "right_foot": "rung_2"}
    earlier = [_pad_sample(5, {"left_foot": 0.0, "right_foot": e}) for e in (0.001, 0.017)]
    now = _pad_sample(7, {"left_foot": 0.0, "right_foot": 0.0201})
    runner = SimpleNamespace(settings=ReplaySettings(), joints=("j",),
                             _move_of_segment=lambda: {5: 2, 7: 3},
                             _where=lambda phase: "here",
                             _where_segment=lambda index: f"segment {index + 1}")
    failure, _, _ = _Runner._check(runner, now, Phase("track", 7, 0.0, 2.0, support, {}, None),
                                   {}, None, [*earlier, now])
    assert failure.kind == "slipped" and failure.limb == "right_foot" and failure.segment == 7
    assert failure.slid_segment == 5 and failure.slid_move == 2
    assert failure.slid_distance == pytest.approx(0.016)
    assert "it slid furthest, 16.0 mm, in segment 6" in failure.reason
    assert failure.to_dict()["slid_segment"] == 5


def test_move_plan_keeps_one_move(caged_scene):
    plan = _hand_move_plan(caged_scene, then_foot=True)
    second = move_plan(plan, 1)
    assert [s.kind for s in second.segments] == ["lift"]
    assert second.segments[0].moving_limb == "right_foot"
    assert second.moves[0].segments == (0, 0)
    assert second.stances == plan.stances
    first = move_plan(plan, 0)
    assert [s.kind for s in first.segments] == ["lift", "swing", "place"]
    with pytest.raises(ReplayInputError, match=r"0\.\.1"):
        move_plan(plan, 2)


# -- the command line (fast: refused before any physics) --------------------------------------


def _cli(argv, capsys):
    from rung.cli import main

    status = main(argv)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_cli_refuses_a_plan_edited_to_be_invalid(tmp_path, standing_plan, capsys):
    data = standing_plan.to_dict()
    data["segments"][0]["waypoints"][1]["q"] = data["segments"][0]["waypoints"][1]["q"][:-1]
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))
    status, _, err = _cli(["replay", str(path)], capsys)
    assert status == 2
    assert "segments[0].waypoints[1].q" in err
    assert "Traceback" not in err


def test_cli_refuses_a_plan_from_another_world(tmp_path, standing_plan, capsys):
    path = save_plan(standing_plan, tmp_path / "plan.json")
    status, _, err = _cli(["replay", str(path), "--scene", "ladder_caged",
                           "--set", "ladder.rung_spacing=0.33"], capsys)
    assert status == 2
    assert "scene.parameters.ladder.rung_spacing" in err


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--video", "out.gif"], "--video"),
        (["--set", "ladder.rung_spacing=0.33"], "--set needs --scene"),
        (["--move", "3"], "move = 3"),
    ],
)
def test_cli_bad_options(tmp_path, standing_plan, capsys, extra, words):
    path = save_plan(standing_plan, tmp_path / "plan.json")
    status, _, err = _cli(["replay", str(path), *extra], capsys)
    assert status == 2
    assert words in err


@pytest.mark.parametrize(("option", "value"), [("--control", "torque"),
                                               ("--support-servo-share", "1.5"),
                                               ("--support-servo-share", "0"),
                                               ("--foot-servo-share", "0"),
                                               ("--foot-servo-share", "none"),
                                               ("--control-saturation", "0"),
                                               ("--control-saturation", "nan")])
def test_cli_unknown_control_or_bad_share(tmp_path, standing_plan, capsys, option, value):
    from rung.cli import main

    path = save_plan(standing_plan, tmp_path / "plan.json")
    with pytest.raises(SystemExit) as info:
        main(["replay", str(path), option, value])
    assert info.value.code == 2
    assert option in capsys.readouterr().err


@pytest.mark.parametrize(("extra", "expected"), [
    ([], {"foot_servo_share": None, "control_saturation": 0.05}),
    (["--foot-servo-share", "off"], {"foot_servo_share": None}),
    (["--foot-servo-share", "0.02"], {"foot_servo_share": 0.02}),
    (["--control-saturation", "0.2"], {"control_saturation": 0.2}),
])
def test_cli_passes_the_foot_servo_share_on(tmp_path, standing_plan, monkeypatch, extra,
                                            expected):
    """``--foot-servo-share`` and ``--control-saturation`` reach the replay's settings:
    omitted, the settings' defaults; ``off``, None; a number, that value."""
    import importlib

    from rung.cli import main

    module = importlib.import_module("sim.replay")  # (the package exports replay() by name)

    class Handed(Exception):
        pass

    handed = []

    def record(scene, plan, *, settings, **kwargs):
        handed.append(settings)
        raise Handed

    monkeypatch.setattr(module, "replay", record)
    path = save_plan(standing_plan, tmp_path / "plan.json")
    main(["replay", str(path), *extra])  # (the CLI reports the exception as internal)
    for name, value in expected.items():
        assert getattr(handed[0], name) == value


def test_cli_missing_plan(tmp_path, capsys):
    status, _, err = _cli(["replay", str(tmp_path / "none.json")], capsys)
    assert status == 2
    assert "none.json" in err


# -- physics (slow) ----------------------------------------------------------------------------

#: The fixture's finger torque cut: a tenth of the robot file's 1.5 N m.
CUT_TORQUE = 0.15


@pytest.fixture(scope="module")
def foot_move():
    """FIXTURE plan (hand-built, not planned): left foot rung 1 -> 2, hands on rung 5."""
    from tests.replay_fixture import foot_move_plan

    return foot_move_plan()


@pytest.fixture(scope="module")
def wet_foot_move():
    """The same FIXTURE move on wet rungs (friction.rungs = 0.25), where the grip matters."""
    from tests.replay_fixture import foot_move_plan

    return foot_move_plan(overrides=("friction.rungs=0.25",))


def _independent_move_ratio(plan: Plan, move: int, grip: float) -> float:
    """Largest lp ratio of a move's waypoints, from the plan's contacts with the finger
    effectors' caps scaled by ``grip``, by stability.evaluate directly."""
    first, last = plan.moves[move].segments
    worst = 0.0
    for segment in plan.segments[first:last + 1]:
        for waypoint in segment.waypoints:
            contacts, limits = scale_limits(waypoint.contacts, segment.effector_limits,
                                            finger=grip)
            worst = max(worst, evaluate(contacts, waypoint.com, plan.mass, method="lp",
                                        effector_limits=limits,
                                        gravity=(0.0, 0.0, -GRAVITY)).strength_ratio)
    return worst


def _check_friction_columns(result: dict, plan: Plan) -> None:
    """friction need: the plan's worst waypoint holds with every mu times it and not with
    2e-3 less (stability.evaluate on the plan's own contacts); friction used: the largest
    |friction| / (mu normal) of a loaded supporting limb, recomputed from the samples, and
    never above 1 beyond the engine's tolerance (Coulomb's law in the engine)."""
    mu = 0.4
    weight = plan.mass * GRAVITY
    for segment, stored in zip(result["segments"], plan.segments, strict=True):
        need = segment["friction_need"]
        assert 0.0 <= need <= 1.0

        def worst(scale: float, stored=stored) -> float:
            ratios = []
            for waypoint in stored.waypoints:
                contacts = [Contact(c.position, c.normal, c.mu * scale, c.max_force,
                                    c.effector) for c in waypoint.contacts]
                ratios.append(evaluate(contacts, waypoint.com, plan.mass, method="lp",
                                       effector_limits=dict(stored.effector_limits),
                                       gravity=(0.0, 0.0, -GRAVITY),
                                       allow_unused_limits=True).strength_ratio)
            return max(ratios)

        assert worst(need) <= 1.0 + 1e-9
        if need > 2e-3:
            assert worst(need - 2e-3) > 1.0
        own = [s for s in result["samples"] if s["segment"] == segment["index"]]
        uses = [force[1] / (mu * force[0]) for s in own for limb, force in s["forces"].items()
                if limb in s["pad_errors"] and force[0] >= 0.05 * weight]
        assert segment["friction_used"] == pytest.approx(max(uses))
        assert segment["friction_used"] <= 1.05


def _check_force_gaps(result: dict, plan: Plan) -> None:
    """Engine and commanded contact forces against Newton: with nothing else touching, the
    engine's forces on the limbs sum to the weight, within 1 % at the median sample and 2 %
    at rest in the final hold (the base barely accelerates); the commanded ones sum to it
    exactly (each is a balanced static distribution, or a blend of two). The force gaps are
    the largest |engine - commanded| of a supporting limb, recomputed from the samples."""
    weight = np.array([0.0, 0.0, plan.mass * GRAVITY])
    samples = result["samples"]

    def off(forces: dict) -> float:
        total = sum((np.asarray(f) for f in forces.values()), np.zeros(3))
        return float(np.linalg.norm(total - weight) / weight[2])

    alone = [s for s in samples if not s["body_contacts"]]
    assert len(alone) == len(samples)
    assert np.median([off(s["engine_forces"]) for s in alone]) <= 0.01
    assert max(off(s["engine_forces"]) for s in alone if s["phase"] == "final") <= 0.02
    assert all(off(s["commanded_forces"]) <= 1e-9 for s in samples)
    for segment in result["segments"]:
        gaps = [(float(np.linalg.norm(np.subtract(s["engine_forces"].get(limb, [0, 0, 0]),
                                                  commanded))), limb)
                for s in samples if s["segment"] == segment["index"]
                for limb, commanded in s["commanded_forces"].items() if limb in s["pad_errors"]]
        gap, limb = max(gaps)
        assert segment["force_gap"] == pytest.approx(gap) and segment["force_gap_limb"] == limb
        assert 0.0 < gap < weight[2]
        peaks: dict[float, float] = {}  # sample time -> its largest gap [N]
        for s in samples:
            for limb, commanded in s["commanded_forces"].items():
                if s["segment"] == segment["index"] and limb in s["pad_errors"]:
                    engine = s["engine_forces"].get(limb, [0, 0, 0])
                    peaks[s["time"]] = max(peaks.get(s["time"], 0.0),
                                           float(np.linalg.norm(np.subtract(engine, commanded))))
        assert segment["force_gap_median"] == pytest.approx(np.median(list(peaks.values())))
    gap = max(s["force_gap"] for s in result["segments"])
    assert result["moves"][0]["force_gap"] == pytest.approx(gap)


@pytest.mark.slow
def test_fixture_move_replays_to_completion(tmp_path, foot_move, capsys):
    import imageio.v2 as imageio

    path = save_plan(foot_move, tmp_path / "plan.json")
    plot, video = tmp_path / "out" / "replay.png", tmp_path / "out" / "replay.mp4"
    status, out, _ = _cli(["replay", str(path), "--json", "--plot", str(plot),
                           "--video", str(video)], capsys)
    result = json.loads(out)
    assert status == 0, result["reason"]
    assert result["completed"] and result["failure"] is None
    assert [s["status"] for s in result["segments"]] == ["completed"] * 3
    assert result["moves"][0]["status"] == "completed"
    # the engine runs at the scene's friction (the product of both bodies' coefficients)
    assert result["friction"] == {"ground": 0.4, "rungs": 0.4}
    # force control reports the least share of its PD gains it used
    assert 0.0 < result["gain_share"] <= 1.0
    for segment, stored in zip(result["segments"], foot_move.segments, strict=True):
        planned = max(w.strength_ratio for w in stored.waypoints)
        assert segment["predicted_ratio"] == pytest.approx(planned)
        assert segment["predicted_ratio_at_torque"] == pytest.approx(planned, rel=1e-6)
        assert 0 < segment["measured_ratio"] < 1
        assert segment["max_base_error"] < 0.05
    samples = result["samples"]
    assert samples[-1]["time"] >= foot_move.duration
    assert samples[-1]["touching"]["left_foot"] == ["rung_2"]
    # in the final hold the placed foot carries its share of the final stance's load
    weight = foot_move.mass * GRAVITY
    assert samples[-1]["forces"]["left_foot"][0] >= 0.05 * weight
    _check_friction_columns(result, foot_move)
    _check_force_gaps(result, foot_move)
    assert plot.stat().st_size > 0
    frames = sum(1 for _ in imageio.get_reader(str(video)))
    assert frames >= 25 * foot_move.duration


_REPLAY_DIGEST = """
import hashlib, sys
import numpy as np
from planner import load_plan
from sim.replay import replay
result = replay(None, load_plan(sys.argv[1]))
digest = hashlib.sha256()
for s in result.samples:
    row = [s.time, s.base_error, *s.joint_errors, *(s.pad_errors[k] for k in sorted(s.pad_errors))]
    digest.update(np.array(row, dtype=float).tobytes())
print(digest.hexdigest())
"""


@pytest.mark.slow
def test_a_replay_does_not_depend_on_the_string_hash_seed(tmp_path, foot_move):
    """The same plan replayed in processes with different string hash seeds gives the same
    samples, bit for bit (force control once summed the limbs' wrenches in a set's order,
    which the hash seed changes; a whole climb's outcome then changed with the process)."""
    import os
    import subprocess
    import sys

    path = save_plan(foot_move, tmp_path / "plan.json")
    runs = []
    for seed in ("1", "3", "5"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        runs.append(subprocess.Popen([sys.executable, "-c", _REPLAY_DIGEST, str(path)],
                                     env=env, stdout=subprocess.PIPE, text=True))
    digests = {run.communicate(timeout=600)[0].strip() for run in runs}
    assert all(run.returncode == 0 for run in runs)
    assert len(digests) == 1, digests


@pytest.mark.slow
def test_cut_grip_that_lp_does_not_need_still_completes(foot_move):
    """On the default ladder (mu 0.4) the palms and feet hold this move without the
    fingers: lp at a tenth of the finger torque stays below 1, and so does physics."""
    grip = CUT_TORQUE / 1.5
    assert _independent_move_ratio(foot_move, 0, grip) < 1.0
    result = replay(None, foot_move, finger_torque=CUT_TORQUE)
    assert result.completed, result.reason
    assert result.grip == pytest.approx(grip)


@pytest.mark.slow
def test_cut_grip_fails_where_lp_says_it_must(wet_foot_move):
    """On wet rungs the same move needs its grip: at a tenth of the finger torque lp gives
    the move a ratio above 1, and the replay fails inside that move, naming the limb; at the
    nominal torque it completes (measured: right foot slipped at 1.46 s with lp 4.12 at the
    cut torque; completed with lp 0.50 at 1.5 N m)."""
    plan = wet_foot_move
    grip = CUT_TORQUE / 1.5
    assert _independent_move_ratio(plan, 0, 1.0) < 1.0
    assert _independent_move_ratio(plan, 0, grip) > 1.0
    cut = replay(None, plan, finger_torque=CUT_TORQUE)
    assert not cut.completed
    failure = cut.failure
    assert failure.move == 0
    assert failure.kind in ("slipped", "lost_hold", "fell")
    supporting = {"left_hand", "right_hand", "right_foot"}
    assert failure.limb in supporting or failure.kind == "fell"
    assert cut.moves[0].status == "failed"
    assert cut.moves[0].predicted_ratio_at_torque > 1.0
    assert cut.moves[0].predicted_ratio_at_torque == pytest.approx(
        _independent_move_ratio(plan, 0, grip), rel=1e-6)
    assert f"move {failure.move + 1}" in cut.reason
    nominal = replay(None, plan)
    assert nominal.completed, nominal.reason


@pytest.fixture(scope="module")
def planned_move():
    """The planner's first move of the default climb (feet on the ground, hands on the rung
    it chooses), as a plan file would hold it; skipped when the planner cannot run here."""
    try:
        from planner import ClimbPlanner
        from planner.assemble import build_plan
    except ImportError as error:
        pytest.skip(f"the planner is not available: {error}")
    scene = Scene.load("ladder_caged")
    planner = ClimbPlanner(scene)
    start, _ = planner.start()

    def one_move(stance: Stance) -> bool:
        return stance != start

    climb = planner.plan(one_move)
    assert climb.success, climb.failure_text()
    return build_plan(scene, climb, scene_name="ladder_caged")


@pytest.mark.slow
def test_planned_move_replays_to_completion(planned_move):
    plan = planned_move
    assert len(plan.moves) == 1
    result = replay(None, plan)
    assert result.completed, result.reason
    limb = plan.moves[0].limb
    target = plan.stances[plan.moves[0].to_stance].holds[limb]
    name = "ground" if target.ground else f"rung_{target.rung}"
    final = [s for s in result.samples if s.phase == "final"]
    assert final and all(name in s.touching[limb] for s in final[-10:])
    stored = [max(w.strength_ratio for w in s.waypoints) for s in plan.segments]
    assert [v.predicted_ratio for v in result.segments] == pytest.approx(stored)
    assert [v.predicted_ratio_at_torque for v in result.segments] == pytest.approx(stored,
                                                                                   rel=1e-6)


def test_simulation_track_moves_the_servo_targets(caged_scene):
    """Simulation.track, the replay's control input, read back from the engine: a pinned
    robot's elbow follows a new target, and a wrong shape is refused."""
    from sim.physics import SimError, Simulation

    q = caged_scene.standing_configuration()
    with Simulation(caged_scene, q) as simulation:
        names = simulation.servo_joints
        assert set(names) == set(caged_scene.robot.joint_names)
        targets = simulation.joint_positions().copy()
        elbow = names.index("left_elbow")
        targets[elbow] -= 0.3
        simulation.track(targets)
        simulation.step(400)
        measured = simulation.joint_positions()
        assert measured[elbow] == pytest.approx(targets[elbow], abs=0.01)
        with pytest.raises(SimError, match="shape"):
            simulation.track(targets[:-1])
