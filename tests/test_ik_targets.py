"""Grasp targets that follow the rung (19-50 mm rungs, ladders inclined 0-15 deg), the
seeded-pad test, and the IK over that range re-checked independently (tests.ik_checks).

The grasp window is checked against the closed-form reach of the hand frame: it turns about
the rung axis at sqrt((r + z)^2 + (palm_line - x)^2) from it, with (x, z) the hand frame's
position in the pad frame, r the rung radius; the window's top is that reach times the cosine
of the least tilt from straight above the axis.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ik import (
    IKInputError,
    IKOptions,
    StanceBounds,
    StanceSolver,
    TargetBuilder,
    grasp_window,
    pad_on_hold,
)
from scenes import OnRung, Scene
from tests.ik_checks import check_accepted, check_table_iii

FOUR_POINT = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"
DIAMETERS = (0.019, 0.025, 0.032, 0.04, 0.05)  # [m] fixed-ladder rungs: 19 mm and up
INCLINES = (0.0, 5.0, 10.0, 15.0)  # [deg]
#: Two cases run by default (the thinnest vertical, the thickest most inclined); the rest slow.
FAST = {(0.019, 0.0), (0.05, 15.0)}


def _scene(diameter: float, incline: float) -> Scene:
    return Scene.load("ladder_caged", overrides=[f"ladder.rung_diameter={diameter}",
                                                 f"ladder.incline={incline}"])


def _reach(T_pad_hand: np.ndarray, radius: float, palm_line: float) -> float:
    x, _, z = T_pad_hand[:3, 3]
    return math.hypot(radius + z, palm_line - x)


@pytest.fixture(scope="module")
def solver(caged_scene) -> StanceSolver:
    return StanceSolver(caged_scene)


@pytest.mark.parametrize("diameter", DIAMETERS)
@pytest.mark.parametrize("incline", (0.0, 15.0))
def test_grasp_targets_follow_the_rung(diameter, incline):
    """For every candidate height, the target pad is tangent to the rung and its hand frame
    sits at the clipped height, inside the closed-form reach and the Table III bounds."""
    scene = _scene(diameter, incline)
    options = IKOptions()
    builder = TargetBuilder(scene, options)
    rung = scene.rung(6)
    T_pad_hand = builder.T_pad_hand["left_hand"]
    reach = _reach(T_pad_hand, rung.radius, options.palm_line)
    low, high = grasp_window(rung, builder.frame, T_pad_hand, options.palm_line,
                             options.bounds, options.grasp_margin, options.grasp_min_tilt)
    assert high == pytest.approx(min(options.bounds.grasp_height[1] - options.grasp_margin,
                                     reach * math.cos(options.grasp_min_tilt)), abs=1e-9)
    if diameter == 0.04:  # the paper's rung: every default candidate height is unclipped
        assert high > 0.097
    assert low == pytest.approx(options.bounds.grasp_height[0] + options.grasp_margin)
    for height in (0.085, 0.092, 0.095, 0.097, 0.105):
        pad, reached = builder.hand_target("left_hand", OnRung(6), 0.0, height)
        assert reached == pytest.approx(float(np.clip(height, low, high)), abs=1e-12)
        hand = pad @ T_pad_hand
        assert hand[2, 3] - rung.centre[2] == pytest.approx(reached, abs=1e-9)
        # tangent: the pad normal is perpendicular to the axis, the face one radius from it
        assert abs(float(np.dot(pad[:3, 2], rung.axis))) < 1e-9
        assert float(np.dot(pad[:3, 3] - rung.centre, pad[:3, 2])) == pytest.approx(rung.radius)


def test_grasp_window_names_the_rung_when_empty(caged_scene, solver):
    rung = caged_scene.rung(6)
    with pytest.raises(IKInputError, match=r"StanceBounds\.grasp_height = \(0\.12, 0\.13\): "
                                           r"expected a range .* above the axis of rung_6 "
                                           r"\(40\.0 mm diameter\), where this hand's frame "
                                           r"reaches") as info:
        grasp_window(rung, solver.frame, solver.T_pad_hand["left_hand"], 0.035,
                     StanceBounds(grasp_height=(0.12, 0.13)), 0.002)
    assert info.value.field == "StanceBounds.grasp_height"
    assert info.value.value == (0.12, 0.13)


def test_pad_on_hold_accepts_a_solved_pose_and_rejects_moved_pads(caged_scene, solver):
    solution = solver.solve(caged_scene.parse_stance(FOUR_POINT))
    assert solution.success, solution.reason
    options = solver.options
    for limb, hold in solution.stance.items():
        T = caged_scene.frame_pose(solution.q, caged_scene.robot.limbs[limb].pad_frame)
        assert pad_on_hold(caged_scene, limb, hold, T, solver.frame, options)
        lifted = T.copy()
        lifted[:3, 3] += 3 * options.position_tolerance * T[:3, 2]  # off the rung's surface
        assert not pad_on_hold(caged_scene, limb, hold, lifted, solver.frame, options)
        slid = T.copy()
        slid[:3, 3] += 2 * options.seed_along_tolerance * caged_scene.rung(hold.index).axis
        assert not pad_on_hold(caged_scene, limb, hold, slid, solver.frame, options)
        other = OnRung(hold.index + 1)
        assert not pad_on_hold(caged_scene, limb, other, T, solver.frame, options)


def test_thin_rung_of_the_issue_solves(solver):
    """The 32 mm rung that was refused ("grasp height 0.097 m: this hand's frame reaches
    -0.0969 to 0.0969 m") now gives four accepted candidates."""
    scene = _scene(0.032, 0.0)
    solutions = StanceSolver(scene).candidates(scene.parse_stance(FOUR_POINT), 4)
    assert [s.success for s in solutions] == [True] * 4, [s.reason for s in solutions]
    for solution in solutions:
        check_accepted(scene, solution)


def _matrix_case(diameter, incline):
    marks = () if (diameter, incline) in FAST else (pytest.mark.slow,)
    return pytest.param(diameter, incline, marks=marks, id=f"{diameter * 1e3:.0f}mm-{incline:g}deg")


@pytest.mark.parametrize("diameter, incline",
                         [_matrix_case(d, i) for d in DIAMETERS for i in INCLINES])
def test_rung_diameter_and_incline_matrix(diameter, incline):
    """Every one of the four default candidates, four- and three-point stances, accepted and
    re-checked."""
    scene = _scene(diameter, incline)
    solver = StanceSolver(scene)
    for text in (FOUR_POINT, "left_hand=6,right_hand=6,right_foot=2"):
        solutions = solver.candidates(scene.parse_stance(text), 4)
        assert [s.success for s in solutions] == [True] * 4, [s.reason for s in solutions]
        for solution in solutions:
            check_accepted(scene, solution)
            check_table_iii(scene, solution)


@pytest.mark.parametrize("pitch", (0.0, 0.15, -0.1))
def test_a_pitched_sole_is_tangent_to_its_rung(caged_scene, pitch):
    """The sole's target at ``foot_pitch``: checked against the rung's geometry and against
    the contact model (the rung's line where it meets the pad), two independent ways."""
    from ik import LadderFrame
    from ik.targets import foot_target
    from scenes.contacts import pad_rung_contacts

    options = IKOptions(foot_pitch=pitch)
    frame = LadderFrame.of(caged_scene)
    hold = OnRung(2)
    rung = caged_scene.rung(hold.index)
    T = foot_target(caged_scene, "left_foot", hold, frame, options)
    normal, origin = T[:3, 2], T[:3, 3]
    # The normal leans back (against forward) by the pitch, about the rung's axis.
    assert math.isclose(float(normal @ frame.forward), -math.sin(pitch), abs_tol=1e-12)
    assert math.isclose(float(normal[2]), math.cos(pitch), abs_tol=1e-12)
    assert abs(float(normal @ rung.axis)) < 1e-12
    # The sole's plane lies one radius from the rung's axis: tangent to the rung.
    assert math.isclose(float((origin - rung.centre) @ normal), rung.radius, abs_tol=1e-12)
    # The rung's axis passes foot_rung_offset ahead of the sole's centre, along the sole.
    ahead = (rung.centre - origin) - float((rung.centre - origin) @ rung.axis) * rung.axis
    assert np.allclose(ahead, options.foot_rung_offset * T[:3, 0] - rung.radius * normal,
                       atol=1e-12)
    contacts = pad_rung_contacts(T, caged_scene.robot.limbs["left_foot"].pad_size, rung,
                                 tolerance=1e-4, max_force=100.0, effector="left_foot")
    assert len(contacts) == 2
    for contact in contacts:
        assert np.allclose(contact.normal, normal, atol=1e-12)
        assert math.isclose(rung.surface_distance(contact.position), 0.0, abs_tol=1e-12)
    assert pad_on_hold(caged_scene, "left_foot", hold, T, frame, options)
    flat = foot_target(caged_scene, "left_foot", hold, frame, IKOptions())
    assert pad_on_hold(caged_scene, "left_foot", hold, flat, frame, options) == (
        abs(pitch) <= options.orientation_tolerance)


@pytest.mark.parametrize("pitch", (0.6, -0.6, math.nan, "0.1"))
def test_foot_pitch_out_of_range_is_refused(pitch):
    with pytest.raises(IKInputError) as info:
        IKOptions(foot_pitch=pitch)
    assert info.value.field == "IKOptions.foot_pitch"
