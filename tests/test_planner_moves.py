"""One limb move on the default ladder, end to end, re-validated independently at every
waypoint: collisions and lp stability recomputed from q, holds within 1 mm, waypoints at
most 0.02 rad and 1 cm apart. Planning is slow: these tests are marked slow."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pinocchio as pin
import pytest

from planner import (
    ClimbPlanner,
    MoveOptions,
    MovePlanner,
    PlannerInputError,
    build_plan,
    load_plan,
    save_plan,
    seed_ompl,
    validate_plan,
)
from scenes import OnRung
from stability import evaluate

START = "left_hand=4,right_hand=4,left_foot=ground,right_foot=ground"


@pytest.fixture(scope="module")
def foot_move(caged_scene):
    seed_ompl(7)
    planner = MovePlanner(caged_scene, MoveOptions())
    stance = caged_scene.parse_stance(START)
    q = planner.solver.solve(stance).q
    result = planner.plan(q, stance, "left_foot", OnRung(1))
    assert result.success, result.failure and result.failure.describe()
    return q, stance, result


@pytest.mark.slow
def test_foot_move_segments(foot_move):
    q, _, result = foot_move
    kinds = [segment.kind for segment in result.segments]
    assert kinds[-3:] == ["lift", "swing", "place"]
    np.testing.assert_allclose(result.segments[0].path[0], q, atol=1e-9)
    for first, second in itertools.pairwise(result.segments):
        np.testing.assert_allclose(first.path[-1], second.path[0], atol=1e-9)
    assert str(result.target) == "left_hand=4,right_hand=4,left_foot=1,right_foot=ground"


@pytest.mark.slow
def test_every_waypoint_is_valid_by_an_independent_check(caged_scene, foot_move):
    scene = caged_scene
    _, _, result = foot_move
    robot = scene.robot
    for segment in result.segments:
        support = segment.support
        allowed = scene.allowed_pairs(support) | (
            scene.allowed_pairs(segment.whitelist) if segment.whitelist else frozenset())
        holds = {limb: scene.frame_pose(segment.path[0], robot.limbs[limb].pad_frame)
                 for limb, _ in support.items()}
        previous = None
        for q in segment.path:
            # joint limits
            assert np.all(q[7:] >= scene.model.lowerPositionLimit[7:] - 1e-9)
            assert np.all(q[7:] <= scene.model.upperPositionLimit[7:] + 1e-9)
            # holds within 1 mm and 0.01 rad of where the segment started
            for limb, T0 in holds.items():
                T = scene.frame_pose(q, robot.limbs[limb].pad_frame)
                assert np.linalg.norm(T[:3, 3] - T0[:3, 3]) <= 1e-3
                assert np.linalg.norm(pin.log3(T0[:3, :3].T @ T[:3, :3])) <= 0.01
            # collisions recomputed at margin 0
            assert not [c for c in scene.collisions(q, allow=allowed) if c.distance < 0.0]
            # lp stability from contacts extracted again
            verdict = evaluate(scene.contacts(q, support), scene.center_of_mass(q), robot.mass,
                               effector_limits=scene.effector_limits(support))
            assert verdict.stable, verdict.strength_ratio
            # dense: <= 0.02 rad per joint, <= 1 cm of base travel
            if previous is not None:
                assert np.max(np.abs(q[7:] - previous[7:])) <= 0.02 + 1e-9
                assert np.linalg.norm(q[:3] - previous[:3]) <= 0.01 + 1e-9
            previous = q
    # the move's end holds the new stance: both feet and hands touch their holds
    contacts = scene.contacts(result.end_q, result.target)
    assert {c.effector for c in contacts} >= {"left_foot", "right_foot"}


@pytest.mark.slow
def test_one_move_plan_file_validates(caged_scene, tmp_path):
    seed_ompl(7)
    planner = ClimbPlanner(caged_scene)
    goal = caged_scene.parse_stance("left_hand=4,right_hand=4,left_foot=1,right_foot=ground")
    climb = planner.plan(goal, start=caged_scene.parse_stance(START))
    assert climb.success, climb.failure_text()
    assert len(climb.moves) == 1
    plan = build_plan(caged_scene, climb, scene_name="ladder_caged")
    path = save_plan(plan, tmp_path / "plan.json")
    loaded = load_plan(path)
    times = [w.t for _, _, w in loaded.waypoints()]
    assert times[0] == 0.0 and all(b >= a for a, b in itertools.pairwise(times))
    report = validate_plan(loaded, caged_scene)
    assert report.valid, report.violations[:3]
    assert report.max_hold_error <= 1e-3
    assert report.max_strength_ratio <= 1.0


def _worst_ratio(scene, result, scale: float, every: int = 1) -> float:
    """Largest lp ratio over every ``every``-th state of a planned move, from the scene's
    contacts extracted again at q with every mu times ``scale``."""
    from stability import Contact

    worst = 0.0
    for segment in result.segments:
        limits = scene.effector_limits(segment.support)
        for q in segment.path[::every]:
            contacts = [Contact(c.position, c.normal, c.mu * scale, c.max_force, c.effector)
                        for c in scene.contacts(q, segment.support)]
            worst = max(worst, evaluate(contacts, scene.center_of_mass(q), scene.robot.mass,
                                        effector_limits=limits).strength_ratio)
    return worst


@pytest.mark.slow
def test_a_friction_reserve_holds_at_every_waypoint(caged_scene):
    """Planned with friction_scale 0.2, every waypoint is stable with every mu times 0.2,
    recomputed from q with the scene's contacts scaled; the same move planned without the
    reserve is not (so the reserve is what makes it hold)."""
    from planner import MotionOptions

    scene = caged_scene
    scale = 0.2
    stance = scene.parse_stance(START)

    def worst_ratio(friction_scale: float) -> float:
        seed_ompl(7)
        options = MoveOptions(motion=MotionOptions(friction_scale=friction_scale))
        planner = MovePlanner(scene, options)
        q = planner.solver.solve(stance).q
        result = planner.plan(q, stance, "left_foot", OnRung(1))
        assert result.success, result.failure and result.failure.describe()
        return _worst_ratio(scene, result, scale)

    assert worst_ratio(scale) <= 1.0 + 1e-6
    assert worst_ratio(1.0) > 1.0


@pytest.mark.slow
def test_a_friction_reserve_is_tried_first_and_given_up_where_impossible(caged_scene):
    """MoveOptions.friction_reserve: a move that can be planned at 0.2 mu is (every waypoint
    stable at 0.2 mu, recomputed from q); when the reserve attempt fails, the move is planned
    at the full friction and its time and attempts count both."""
    from planner.moves import MoveFailure, MoveResult

    scene = caged_scene
    stance = scene.parse_stance(START)
    seed_ompl(7)
    planner = MovePlanner(scene, MoveOptions(friction_reserve=0.2))
    q = planner.solver.solve(stance).q
    kept = planner.plan(q, stance, "left_foot", OnRung(1))
    assert kept.success, kept.failure and kept.failure.describe()
    assert _worst_ratio(scene, kept, 0.2, every=5) <= 1.0 + 1e-6

    def no_reserve(q, stance, limb, hold):  # the reserve attempt, failing after 5 s
        failure = MoveFailure(limb, str(stance), "target", "swing", "timeout", "no path")
        return MoveResult(limb, stance, stance, (), None, failure, 5.0, 3)

    planner._reserved[0]._plan = no_reserve
    fallback = planner.plan(q, stance, "left_foot", OnRung(1))
    assert fallback.success
    assert fallback.planning_time >= 5.0 and fallback.attempts >= 3 + 1


def test_ray_aims_lie_inside_the_region_and_turn_off_the_centre(caged_scene):
    """The shift's extra CoM aims: each is shift_inside inside the three-point region, the
    nearest such point along its ray, and the rays leave the CoM at the declared turns."""
    from planner.moves import RAY_STEP, RAY_TURNS

    scene = caged_scene
    planner = MovePlanner(scene)
    stance = scene.parse_stance(START)
    q = planner.solver.solve(stance).q
    three = planner._checker(stance.with_hold("left_foot", None), q)
    region = three.region
    centre = region.frame.lift(region.polygon.vertices.mean(axis=0))[0]
    com = scene.center_of_mass(q)
    com[:2] = centre[:2]
    while three.com_distance(com) < 0.1:  # from the centre out of the region, away from the
        com += np.array([-0.02, 0.01, 0.0])  # ladder and to the left
    aims = planner._ray_aims(com, three)
    assert len(aims) >= 3
    heading = np.arctan2(*(centre - com)[1::-1])
    inside = planner.options.shift_inside
    turns = []
    for aim in aims:
        assert three.com_distance(aim) <= -inside + 1e-12
        offset = aim - com
        assert abs(offset[2]) < 1e-12
        length = np.linalg.norm(offset)
        # one step back along the ray is not yet that far inside
        assert three.com_distance(com + offset * (length - RAY_STEP) / length) > -inside
        turn = np.degrees(np.arctan2(offset[1], offset[0]) - heading)
        turns.append((turn + 180.0) % 360.0 - 180.0)
    assert all(min(abs(t - r) for r in RAY_TURNS) < 1e-6 for t in turns)
    lengths = [np.linalg.norm(a - com) for a in aims]
    assert lengths == sorted(lengths)


@pytest.mark.slow
def test_a_hand_move_keeps_a_friction_reserve_by_a_shift_off_the_centre(caged_scene):
    """The default climb's first hand move at 0.9 mu, from where its two foot moves leave
    the robot: the shift straight at the three-point region's centre puts the shins through
    the next rung up, so the planner walks the CoM along a turned ray (measured: without the
    rays no posture is found, the CoM 46.7 mm outside the region); the move is planned, and
    its friction need, recomputed by stability.least_friction_scale from every fifth state's
    contacts, is at most 0.9."""
    from planner import MotionOptions
    from stability import least_friction_scale

    scene = caged_scene
    seed_ompl(7)
    stance = scene.parse_stance("left_hand=4,right_hand=4,left_foot=1,right_foot=1")
    climb = ClimbPlanner(scene).plan(stance, start=scene.parse_stance(START))
    assert climb.success, climb.failure_text()
    q = climb.moves[-1].end_q  # where the climb's two foot moves leave the robot
    planner = MovePlanner(scene, MoveOptions(motion=MotionOptions(friction_scale=0.9)))
    result = planner.plan(q, stance, "left_hand", OnRung(5))
    assert result.success, result.failure and result.failure.describe()
    need = 0.0
    for segment in result.segments:
        limits = scene.effector_limits(segment.support)
        for state in segment.path[::5]:
            need = max(need, least_friction_scale(
                scene.contacts(state, segment.support), scene.center_of_mass(state),
                scene.robot.mass, effector_limits=limits))
    assert need <= 0.9 + 1e-3


@pytest.mark.parametrize("reserve", [0.0, 1.5, True, "0.8", (), (0.9, 0.8), (0.8, 0.8)])
def test_bad_friction_reserve_is_refused(reserve):
    with pytest.raises(PlannerInputError, match="friction_reserve"):
        MoveOptions(friction_reserve=reserve)


@pytest.mark.parametrize("share", [0.0, -1.0, math.nan, math.inf, True, "1"])
def test_bad_torque_share_is_refused(share):
    with pytest.raises(PlannerInputError, match="torque_share"):
        MoveOptions(torque_share=share)


@pytest.mark.slow
def test_every_three_point_waypoint_is_held_by_the_joints(caged_scene, foot_move):
    """The torque need of the lift, swing and place, every waypoint (the planner checks every
    TORQUE_STRIDE-th), from contacts extracted again at q: within the share where checked,
    and within 0.05 above it between (three times the largest excess measured there)."""
    from planner.moves import TORQUE_STRIDE
    from planner.torque import TorqueModel, torque_need

    scene = caged_scene
    _, _, result = foot_move
    model = TorqueModel(scene)
    for segment in result.segments:
        if segment.kind == "shift":
            continue
        limits = scene.effector_limits(segment.support)
        for index, q in enumerate(segment.path):
            need = torque_need(model, q, scene.contacts(q, segment.support), limits).share
            checked = index % TORQUE_STRIDE == 0 or index == len(segment.path) - 1
            assert need <= 1.0 + (1e-6 if checked else 0.05), (
                segment.kind, index, need)


@pytest.mark.slow
def test_a_move_beyond_the_joints_fails_and_names_the_joint(caged_scene, foot_move):
    """With the joints allowed far less than the planned move's goal needs, the move fails as
    a torque failure that names the joint and a need above the share."""
    import re

    from planner.torque import TorqueModel, torque_need

    scene = caged_scene
    q, stance, result = foot_move
    goal = result.end_q
    support = stance.with_hold("left_foot", None)
    need = torque_need(TorqueModel(scene), goal, scene.contacts(goal, support),
                       scene.effector_limits(support))
    seed_ompl(7)
    share = 0.2 * need.share
    planner = MovePlanner(scene, MoveOptions(torque_share=share))
    failed = planner.plan(q, stance, "left_foot", OnRung(1))
    assert not failed.success
    assert failed.failure.kind == "torque", failed.failure.describe()
    found = re.search(r"needs ([0-9.]+) of (\w+)'s torque limit", failed.failure.reason)
    assert found, failed.failure.reason
    assert float(found.group(1)) > share
    assert found.group(2) in TorqueModel(scene).joints
    stats = planner.torque_stats
    assert stats.exceeded >= 1 and stats.checks >= stats.exceeded and stats.seconds > 0.0
    # without the check the same move is planned, and no torque is computed
    unchecked = MovePlanner(scene, MoveOptions(torque_share=None))
    assert unchecked.plan(q, stance, "left_foot", OnRung(1)).success
    assert unchecked.torque_stats.checks == 0


@pytest.mark.slow
def test_a_down_climb_with_real_motions_validates(caged_scene):
    """One rung down (both hands, then both feet, with OMPL motions): the climb ends on the
    lower stance, every move goes down, and validate_plan re-checks every waypoint."""
    seed_ompl(7)
    scene = caged_scene
    start = scene.parse_stance("left_hand=8,right_hand=8,left_foot=4,right_foot=4")
    goal = scene.parse_stance("left_hand=7,right_hand=7,left_foot=3,right_foot=3")
    climb = ClimbPlanner(scene).plan(goal, start=start)
    assert climb.success, climb.failure_text()
    assert climb.stances[-1] == goal
    assert len(climb.moves) == 4
    for move in climb.moves:
        before, after = move.source.hold_of(move.limb), move.target.hold_of(move.limb)
        assert after.index == before.index - 1
    report = validate_plan(build_plan(scene, climb, scene_name="ladder_caged"), scene)
    assert report.valid, report.violations[:3]
    assert report.max_hold_error <= 1e-3
    assert report.max_strength_ratio <= 1.0


@pytest.mark.parametrize("pitch", [0.6, -0.6, math.nan, True, "0.1"])
def test_bad_foot_pitch_is_refused(pitch):
    with pytest.raises(PlannerInputError, match="foot_pitch"):
        MoveOptions(foot_pitch=pitch)


def test_the_planners_stances_stand_on_pitched_soles(caged_scene):
    """The planner's stance IK turns every sole on a rung by the options' pitch (heel down):
    the solved sole's normal, read from the kinematics, leans back by that angle."""
    from ik import LadderFrame
    from planner.moves import FOOT_PITCH, MovePlanner

    planner = MovePlanner(caged_scene)
    assert planner.solver.options.foot_pitch == FOOT_PITCH > 0.0
    solution = planner.solver.solve(caged_scene.parse_stance(
        "left_hand=6,right_hand=6,left_foot=2,right_foot=2"))
    assert solution.success, solution.reason
    forward = LadderFrame.of(caged_scene).forward
    tolerance = planner.solver.options.orientation_tolerance
    for foot in ("left_foot", "right_foot"):
        normal = caged_scene.frame_pose(solution.q, caged_scene.robot.limbs[foot].pad_frame)[:3, 2]
        lean = math.atan2(-float(normal @ forward), float(normal[2]))
        assert abs(lean - FOOT_PITCH) <= tolerance


@pytest.mark.parametrize("stance", ["left_hand=6,right_hand=6,left_foot=2,right_foot=2",
                                    "left_hand=5,right_hand=4,left_foot=1,right_foot=1"])
def test_pitched_soles_need_less_friction(caged_scene, stance):
    """Why the planner pitches its soles: the same stance solved with flat and with pitched
    soles, and its friction need (stability.least_friction_scale on the contacts extracted at
    the solved q) on four holds and on the three that stay when the right hand lets go
    (measured: 0.41 -> 0.00 and 0.70 -> 0.43 on rungs 6 and 2; 0.47 -> 0.01 and 0.61 -> 0.43 on
    5, 4 and 1)."""
    from ik import IKOptions, StanceSolver
    from planner.moves import FOOT_PITCH
    from stability import least_friction_scale

    scene = caged_scene
    four = scene.parse_stance(stance)
    three = four.with_hold("right_hand", None)
    needs = {}
    for pitch in (0.0, FOOT_PITCH):
        solution = StanceSolver(scene, IKOptions(foot_pitch=pitch)).solve(four)
        assert solution.success, solution.reason
        com = scene.center_of_mass(solution.q)
        needs[pitch] = [least_friction_scale(scene.contacts(solution.q, support), com,
                                             scene.robot.mass,
                                             effector_limits=scene.effector_limits(support))
                        for support in (four, three)]
    for flat, pitched in zip(needs[0.0], needs[FOOT_PITCH], strict=True):
        assert pitched <= flat - 0.15, needs
