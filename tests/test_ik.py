"""Stance IK: solved poses re-checked with pinocchio FK, the scene's collision checker and an
independent force LP (scipy), plus the failure reports and input errors.

Each stance is solved once per module; the tests assert many things about the same results.
"""

from __future__ import annotations

import json

import coal
import numpy as np
import pinocchio as pin
import pytest

from ik import (
    IKInputError,
    IKOptions,
    StanceBounds,
    StanceSolver,
    chebyshev_centre,
    default_candidates,
    grasp_angle,
    hand_pad_pose,
    solve_stance,
)
from ik.targets import GraspShape
from scenes import HANDS, ConfigurationError, Effector, Part, Scene, StanceError
from sim.pose_file import load_pose
from stability import ConvexPolygon
from stability.stance_file import load_stance_file
from tests.ik_checks import check_accepted, check_table_iii, force_lp_feasible

FOUR_POINT = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"
THREE_POINT = "left_hand=6,right_hand=6,right_foot=2"
GROUND = "left_hand=3,right_hand=3,left_foot=ground,right_foot=ground"
UNREACHABLE = "left_hand=10,right_hand=10,left_foot=2,right_foot=2"
GRAVITY = 9.80665


@pytest.fixture(scope="module")
def solver(caged_scene) -> StanceSolver:
    return StanceSolver(caged_scene)


@pytest.fixture(scope="module")
def four_point(caged_scene, solver):
    stance = caged_scene.parse_stance(FOUR_POINT)
    return solver.candidates(stance, 2)


@pytest.fixture(scope="module")
def three_point(caged_scene, solver):
    stance = caged_scene.parse_stance(THREE_POINT)
    return solver.candidates(stance, 1)


@pytest.fixture(scope="module")
def from_ground(caged_scene, solver):
    return solver.solve(caged_scene.parse_stance(GROUND))


@pytest.fixture(scope="module")
def unreachable(caged_scene, solver):
    stance = caged_scene.parse_stance(UNREACHABLE)
    return solver.solve(stance)


@pytest.fixture(scope="module")
def weak_hands():
    """grips capped at 5 N and palms at 0.01 m g: the pose is reachable but cannot be held."""
    scene = Scene.load("ladder_caged", overrides=["limits.hand_max_force=5",
                                                  "limits.palm_weight_factor=0.01"])
    return scene, solve_stance(scene, FOUR_POINT)


# -- accepted stances ------------------------------------------------------------------------


def test_four_point_stance_is_accepted(caged_scene, four_point):
    best = four_point[0]
    check_accepted(caged_scene, best)
    check_table_iii(caged_scene, best)
    # each hand touches with its palm and its closed fingers
    for hand in ("left_hand", "right_hand"):
        assert sum(c.effector == hand for c in best.contacts) >= 1  # the palm
        assert sum(c.effector == Effector.fingers(hand).name for c in best.contacts) >= 3


def test_candidates_are_ranked_by_score(four_point):
    assert len(four_point) == 2
    assert four_point[0].score >= four_point[1].score
    assert {s.candidate.index for s in four_point} == {0, 1}


def test_three_point_stance_is_accepted(caged_scene, three_point):
    best = three_point[0]
    check_accepted(caged_scene, best)
    check_table_iii(caged_scene, best)
    assert "left_foot" not in {c.effector for c in best.contacts}


def test_stance_from_the_ground_is_accepted(caged_scene, from_ground):
    check_accepted(caged_scene, from_ground)
    check_table_iii(caged_scene, from_ground)
    feet = [c for c in from_ground.contacts if Effector.parse(c.effector).part is Part.SOLE]
    assert len(feet) == 8  # the sole corners
    assert all(c.position[2] == 0.0 for c in feet)


def test_fingers_stop_just_short_of_the_rung(caged_scene, four_point):
    """coal distances (not the closer's segment-line formula) between phalanges and rung."""
    best = four_point[0]
    for hand in ("left_hand", "right_hand"):
        rung = f"rung_{best.stance.hold_of(hand).index}"
        limb = caged_scene.robot.limbs[hand]
        gaps = [caged_scene.distance(best.q, link, rung)
                for finger in limb.finger_links for link in finger]
        assert min(gaps) >= -1e-6
        assert max(gaps) <= caged_scene.config.contacts.tolerance
        assert min(gaps) <= 2e-3


def test_com_aims_inside_the_feasible_region(four_point):
    best = four_point[0]
    assert best.com_target is not None and best.com_region_radius > 0.05


def test_candidate_json_is_a_stance_file_and_a_pose_file(tmp_path, caged_scene, four_point):
    best = four_point[0]
    path = tmp_path / "candidate.json"
    path.write_text(json.dumps(best.to_dict()))
    stance = load_stance_file(path)
    verdict = stance.evaluate("lp")
    assert verdict.stable
    assert verdict.strength_ratio == pytest.approx(best.verdict.strength_ratio, rel=1e-6)
    data = json.loads(path.read_text())
    pose = load_pose(caged_scene, path)  # what ``rung hold --pose`` reads
    np.testing.assert_allclose(pose.q, best.q, atol=1e-12)
    assert pose.stance == best.stance
    assert data["joint_names"] == list(best.joint_names)
    assert data["joints"]["left_knee"] == pytest.approx(best.q[7 + best.joint_names.index(
        "left_knee")])
    assert data["mass"] == pytest.approx(best.mass)


# -- failures --------------------------------------------------------------------------------


def test_unreachable_stance_names_the_limb(unreachable):
    assert not unreachable.success
    assert unreachable.failure == "unreachable"
    first = unreachable.reason.split(";")[0]
    assert first.startswith(("left_hand could not reach rung 10", "right_hand could not reach"))
    worst = max(unreachable.limb_errors, key=lambda e: e.position)
    assert worst.limb in HANDS and worst.position > 0.3
    assert f"{worst.position * 1e3:.1f} mm short" in unreachable.reason
    data = json.loads(json.dumps(unreachable.to_dict(), allow_nan=False))  # strict JSON
    assert data["failure"] == "unreachable" and data["success"] is False
    assert unreachable.score < -8.0  # failures rank below every accepted candidate


def test_reachable_but_unstable_stance_is_reported(weak_hands):
    scene, solution = weak_hands
    assert not solution.success
    assert solution.failure == "unstable"
    assert solution.reason.startswith("reachable but unstable: lp strength ratio")
    for error in solution.limb_errors:
        assert error.position <= 1e-3 and error.orientation <= 0.01
    contacts = scene.contacts(solution.q, solution.stance)
    limits = scene.effector_limits(solution.stance)
    assert limits[Effector.fingers("left_hand").name] == 5.0
    assert not force_lp_feasible(contacts, scene.center_of_mass(solution.q),
                                  scene.robot.mass, limits)
    assert f"{solution.strength_ratio:.3f}" in solution.reason
    assert "feasible CoM region" in solution.reason


@pytest.mark.parametrize(
    "text, message",
    [
        ("left_hnd=6,right_hand=6", "unknown limb 'left_hnd'"),
        ("left_hand=99,right_hand=6", "rung 99 out of range; valid rungs: 1..12"),
        ("left_hand=six", "expected a rung number"),
        ("", "is empty"),
    ],
)
def test_bad_stance_strings(caged_scene, solver, text, message):
    with pytest.raises(StanceError, match=message):
        solve_stance(caged_scene, text, solver=solver)


def test_hand_on_ground_and_outside_rails(caged_scene, solver):
    with pytest.raises(IKInputError, match="hands can only hold rungs"):
        solver.solve(caged_scene.parse_stance("left_hand=ground,left_foot=2"))
    with pytest.raises(IKInputError, match="outside the rails"):
        solver.solve(caged_scene.parse_stance("left_hand=6@0.15,left_foot=2,right_foot=2"))


def test_bad_options_name_the_field():
    with pytest.raises(IKInputError, match=r"StanceBounds.torso_distance = \(0.5, 0.2\)"):
        StanceBounds(torso_distance=(0.5, 0.2))
    with pytest.raises(IKInputError, match=r"IKOptions\.dt = 0"):
        IKOptions(dt=0)
    with pytest.raises(IKInputError, match="candidate count = 0"):
        default_candidates(0, IKOptions())


# -- pieces ----------------------------------------------------------------------------------


def test_chebyshev_centre_of_square_and_triangle():
    square = ConvexPolygon(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]))
    centre = chebyshev_centre(square)
    assert centre.radius == pytest.approx(0.5)
    # of the segment of centres x in [0.5, 1.5], the one nearest the area centroid (1, 0.5)
    assert centre.point == pytest.approx([1.0, 0.5], abs=1e-6)
    a, b, c = np.array([0.0, 0.0]), np.array([4.0, 0.0]), np.array([0.0, 3.0])
    triangle = ConvexPolygon(np.array([a, b, c]))
    # incircle: centre = (|BC| A + |CA| B + |AB| C) / perimeter, radius = area / semiperimeter
    la, lb, lc = np.linalg.norm(b - c), np.linalg.norm(c - a), np.linalg.norm(a - b)
    incentre = (la * a + lb * b + lc * c) / (la + lb + lc)
    centre = chebyshev_centre(triangle)
    np.testing.assert_allclose(centre.point, incentre, atol=1e-7)
    assert centre.radius == pytest.approx(6.0 / 6.0)
    segment = chebyshev_centre(ConvexPolygon(np.array([[0.0, 0.0], [1.0, 0.0]])))
    assert segment.radius == 0.0 and segment.point == pytest.approx([0.5, 0.0])


def test_grasp_angle_reaches_the_height(caged_scene, solver):
    rung = caged_scene.rung(6)
    T_pad_hand = solver.T_pad_hand["left_hand"]
    for height in (0.09, 0.095):
        angle = grasp_angle(rung, solver.frame, T_pad_hand, 0.035, height)
        pad = hand_pad_pose(rung.centre, rung, solver.frame, GraspShape(angle, 0.035))
        hand = pad @ T_pad_hand
        assert hand[2, 3] - rung.centre[2] == pytest.approx(height, abs=1e-9)
        # the pad is tangent to the rung, its normal perpendicular to the axis
        assert float(np.dot(pad[:3, 3] - rung.centre, pad[:3, 2])) == pytest.approx(rung.radius)
    with pytest.raises(IKInputError, match=r"choose StanceBounds\.grasp_height inside"):
        grasp_angle(rung, solver.frame, T_pad_hand, 0.035, 0.11)


def test_capsule_distance_matches_coal():
    """The closer's segment-to-line distance against coal on a capsule and a long cylinder."""
    from ik.fingers import _segment_line_distance

    rng = np.random.default_rng(3)
    for _ in range(20):
        a, b = rng.normal(size=3) * 0.1, rng.normal(size=3) * 0.1
        centre = rng.normal(size=3) * 0.05
        length = float(np.linalg.norm(b - a))
        axis = (b - a) / length
        z = np.array([0.0, 0.0, 1.0])
        rotation = pin.Quaternion.FromTwoVectors(z, axis).matrix()
        capsule = coal.Capsule(0.01, length)
        cylinder = coal.Cylinder(0.02, 100.0)  # the line along y through ``centre``
        line_rotation = pin.Quaternion.FromTwoVectors(z, np.array([0.0, 1.0, 0.0])).matrix()
        expected = coal.distance(
            capsule, coal.Transform3s(rotation, 0.5 * (a + b)),
            cylinder, coal.Transform3s(line_rotation, centre),
            coal.DistanceRequest(), coal.DistanceResult(),
        )
        value = _segment_line_distance(a, b, centre, np.array([0.0, 1.0, 0.0])) - 0.03
        if expected > 0:
            assert value == pytest.approx(expected, abs=1e-6)


def test_seeded_from_a_solution_it_stays_there(caged_scene, solver, four_point):
    best = four_point[0]
    again = solver.solve(best.stance, seed_q=best.q, spec=best.candidate)
    check_accepted(caged_scene, again)
    assert again.iterations < best.iterations
    # It may creep on towards a CoM target that geometry kept it from (the pose's CoM is not
    # at its target), but it stays near: CoM within 3 cm, every joint within 0.2 rad.
    assert np.linalg.norm(again.com - best.com) < 0.03
    assert np.max(np.abs(again.q[7:] - best.q[7:])) < 0.2
    short = r"configuration = .*: expected an array of shape \(46,\)"
    with pytest.raises(ConfigurationError, match=short):
        solver.solve(best.stance, seed_q=best.q[:10])


def test_a_solutions_limits_are_the_scenes_contact_limits(caged_scene, four_point):
    """The IK caps the effectors that touch with ``Scene.contact_limits``; it gives what the
    force limits give for the same contacts, and from a hand's fingers alone only their cap
    (no palm cap without a palm contact)."""
    solution = four_point[0]
    contacts = solution.contacts
    expected = caged_scene.force_limits.contact_limits(contacts)
    assert solution.effector_limits == expected == caged_scene.contact_limits(contacts)
    touching = {contact.effector for contact in contacts}
    assert set(expected) == touching
    fingers = [c for c in contacts if Effector.parse(c.effector).part is Part.FINGERS]
    assert fingers, "the four-point stance hooks its fingers on the rungs"
    only = caged_scene.contact_limits(fingers)
    assert set(only) == {c.effector for c in fingers}
    assert only == {name: expected[name] for name in only}
