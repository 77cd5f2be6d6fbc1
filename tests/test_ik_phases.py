"""The reach loop's phases and step hook, the warm start and the ``balance`` region, each
checked independently: pinocchio FK and CoM for the steps, exact equality for the warm start,
and an LP on the contact forces of the limbs that stay for the balance region."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ik import IKInputError, IKOptions, IKStep, Phase, ReachOptions, StanceSolver, TaskWeights
from ik.phases import step_toward
from ik.seed import warm_start
from scenes import Effector
from stability import CoMRegion, ConvexPolygon, com_region
from stability.polygon import PlaneFrame
from tests.ik_checks import GRAVITY, check_accepted, force_lp_feasible

FOUR_POINT = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"
THREE_POINT = "left_hand=6,right_hand=6,right_foot=2"  # the left foot swings
LEFT_FOOT_UP = "left_hand=6,right_hand=6,left_foot=3,right_foot=2"


@pytest.fixture(scope="module")
def solver(caged_scene) -> StanceSolver:
    return StanceSolver(caged_scene)


@pytest.fixture(scope="module")
def traced(caged_scene, solver):
    steps: list[IKStep] = []
    solution = solver.solve(caged_scene.parse_stance(FOUR_POINT), on_step=steps.append)
    return solution, steps


@pytest.fixture(scope="module")
def stay_region(caged_scene, traced):
    """The three-point region of the support that stays while the left foot swings, with
    the contacts and limits it was built from."""
    solution, _ = traced
    contacts = [c for c in solution.contacts if Effector.parse(c.effector).limb != "left_foot"]
    limits = {k: v for k, v in solution.effector_limits.items()
              if Effector.parse(k).limb != "left_foot"}
    region = com_region(contacts, solution.mass, effector_limits=limits,
                        gravity=(0.0, 0.0, -GRAVITY), tolerance=1e-3)
    return region, contacts, limits


def test_step_hook_follows_every_step(caged_scene, traced):
    solution, steps = traced
    assert solution.success, solution.reason
    assert [s.iteration for s in steps] == list(range(1, solution.iterations + 1))
    order = list(Phase)
    ranks = [order.index(s.phase) for s in steps]
    assert ranks == sorted(ranks)  # phases run in order
    assert {s.phase for s in steps} >= {Phase.REACH, Phase.BALANCE}
    assert sum(r.steps for r in solution.phases) == solution.iterations
    assert [r.phase for r in solution.phases] == sorted({s.phase for s in steps}, key=order.index)
    # each step carries its own read-only copy
    assert not steps[0].q.flags.writeable
    assert not np.shares_memory(steps[0].q, steps[1].q)
    assert np.max(np.abs(steps[0].q - steps[-1].q)) > 0.1
    np.testing.assert_allclose(steps[-1].q[7:], solution.q[7:], atol=1e-12)
    # pad errors and CoM from pinocchio, independently of placo, at a few steps
    targets = {e.limb: caged_scene.frame_pose(solution.q, caged_scene.robot.limbs[e.limb]
                                              .pad_frame) for e in solution.limb_errors}
    final = {e.limb: e.position for e in solution.limb_errors}
    for step in (steps[0], steps[len(steps) // 2], steps[-1]):
        q = step.q.copy()
        q[3:7] /= np.linalg.norm(q[3:7])
        np.testing.assert_allclose(step.com, caged_scene.center_of_mass(q), atol=1e-9)
        for error in step.pad_errors:
            pad = caged_scene.frame_pose(q, caged_scene.robot.limbs[error.limb].pad_frame)
            # distance to the final target = distance to the solved pad +- the final error
            distance = float(np.linalg.norm(pad[:3, 3] - targets[error.limb][:3, 3]))
            assert error.position == pytest.approx(distance, abs=final[error.limb] + 1e-9)
    assert steps[0].worst_position > 0.05 and steps[-1].worst_position < 1e-3


def test_step_toward_limits_distance_and_angle():
    rng = np.random.default_rng(7)
    for _ in range(20):
        current, target = np.eye(4), np.eye(4)
        current[:3, :3] = Rotation.random(random_state=rng).as_matrix()
        target[:3, :3] = Rotation.random(random_state=rng).as_matrix()
        current[:3, 3], target[:3, 3] = rng.normal(size=3), rng.normal(size=3)
        moved = step_toward(current, target, 0.03, 0.06)
        distance = np.linalg.norm(moved[:3, 3] - current[:3, 3])
        angle = (Rotation.from_matrix(current[:3, :3]).inv()
                 * Rotation.from_matrix(moved[:3, :3])).magnitude()
        assert distance <= 0.03 + 1e-12 and angle <= 0.06 + 1e-9
        assert max(distance / 0.03, angle / 0.06) == pytest.approx(1.0)
        # on the straight line and the geodesic toward the target
        full = np.linalg.norm(target[:3, 3] - current[:3, 3])
        fraction = distance / full
        np.testing.assert_allclose(moved[:3, 3], current[:3, 3] + fraction * (
            target[:3, 3] - current[:3, 3]), atol=1e-12)
        total = (Rotation.from_matrix(current[:3, :3]).inv()
                 * Rotation.from_matrix(target[:3, :3])).magnitude()
        assert angle == pytest.approx(fraction * total, abs=1e-9)
    near = np.eye(4)
    near[0, 3] = 0.01
    assert step_toward(np.eye(4), near, 0.03, 0.06) is near


def test_warm_start_is_exact(caged_scene, solver, traced):
    """From a four-point pose, the three-point stance starts at exactly that q, keeps the
    staying pads where they are and leaves every finger as it was."""
    solution, _ = traced
    stance = caged_scene.parse_stance(THREE_POINT)
    targets = solver.targets(stance, solution.candidate, solution.q)
    assert set(targets.kept) == {"left_hand", "right_hand", "right_foot"}
    assert targets.fingers == {}
    start = warm_start(caged_scene, solution.q, targets.fingers)
    np.testing.assert_array_equal(start, solution.q)
    for limb in targets.kept:
        np.testing.assert_array_equal(
            targets.pads[limb],
            caged_scene.frame_pose(solution.q, caged_scene.robot.limbs[limb].pad_frame))
    steps: list[IKStep] = []
    warm = solver.solve(stance, seed_q=solution.q, on_step=steps.append)
    assert warm.success, warm.reason
    assert warm.kept_holds == targets.kept
    fingers = [caged_scene.robot.joint_q_index(j) for limb in caged_scene.robot.limbs.values()
               for finger in limb.fingers for j in finger]
    np.testing.assert_array_equal(warm.q[fingers], solution.q[fingers])
    for limb in targets.kept:
        before = caged_scene.frame_pose(solution.q, caged_scene.robot.limbs[limb].pad_frame)
        after = caged_scene.frame_pose(warm.q, caged_scene.robot.limbs[limb].pad_frame)
        assert np.linalg.norm(after[:3, 3] - before[:3, 3]) < 1e-3
    # the first step moved from the seed by at most one velocity-limited step
    velocity = caged_scene.model.velocityLimit[6:]
    first = steps[0].q
    assert np.all(np.abs(first[7:] - solution.q[7:]) <= velocity * solver.options.dt + 1e-9)


def test_warm_start_closes_a_hand_on_a_new_rung(caged_scene, solver, traced):
    solution, _ = traced
    stance = caged_scene.parse_stance("left_hand=7,right_hand=6,left_foot=2,right_foot=2")
    targets = solver.targets(stance, solution.candidate, solution.q)
    assert "left_hand" not in targets.kept and "right_hand" in targets.kept
    closed = solver.closers["left_hand"].close(
        targets.pads["left_hand"] @ solver.T_pad_hand["left_hand"], caged_scene.rung(7),
        solver.options.finger_gap)
    assert targets.fingers == closed
    start = warm_start(caged_scene, solution.q, targets.fingers)
    changed = np.flatnonzero(start != solution.q)
    assert set(changed) <= {caged_scene.robot.joint_q_index(j) for j in closed}
    with pytest.raises(IKInputError, match=r"seed_q\[3:7\].*unit quaternion"):
        bad = solution.q.copy()
        bad[3:7] *= 2.0
        solver.solve(stance, seed_q=bad)


def test_balance_aims_at_the_next_support(caged_scene, solver, traced, stay_region):
    """The left foot moves up a rung with the CoM aimed inside the three-point region of the
    limbs that stay: accepted, and that support alone holds the CoM (independent LP)."""
    solution, _ = traced
    region, contacts, limits = stay_region
    stance = caged_scene.parse_stance(LEFT_FOOT_UP)
    moved = solver.solve(stance, seed_q=solution.q, balance=region)
    check_accepted(caged_scene, moved)
    assert moved.balance_distance is not None and moved.balance_distance < 0.0
    assert region.contains(moved.com)[0]
    assert force_lp_feasible(contacts, moved.com, caged_scene.robot.mass, limits)
    assert moved.kept_holds == ("left_hand", "right_hand", "right_foot")
    np.testing.assert_allclose(moved.com_target[:2], _chebyshev_reference(region), atol=1e-6)


def _chebyshev_reference(region: CoMRegion) -> np.ndarray:
    """The aim's horizontal position, by lifting the region's own Chebyshev centre."""
    from ik import chebyshev_centre

    return region.frame.lift(chebyshev_centre(region.polygon).point[None, :])[0][:2]


def test_balance_outside_reach_is_reported_with_its_distance(caged_scene, solver, traced):
    """A region 1.5-1.7 m behind the ladder: the CoM cannot get there; the failure says how
    far outside it stayed, and that distance is the CoM's distance to the square."""
    solution, _ = traced
    frame = PlaneFrame(np.zeros(3), np.array([0.0, 0.0, 1.0]), np.array([[1.0, 0.0, 0.0],
                                                                         [0.0, 1.0, 0.0]]))
    square = ConvexPolygon(np.array([[-1.7, -0.1], [-1.5, -0.1], [-1.5, 0.1], [-1.7, 0.1]]))
    region = CoMRegion(frame, square, 1e-3, 0, 0.0)
    result = solver.solve(caged_scene.parse_stance(FOUR_POINT), seed_q=solution.q,
                          balance=region)
    assert not result.success and result.failure == "unbalanced"
    x, y = result.com[:2]
    dx = max(-1.7 - x, 0.0, x - (-1.5))
    dy = max(-0.1 - y, 0.0, y - 0.1)
    assert result.balance_distance == pytest.approx(np.hypot(dx, dy), abs=0.05)
    assert result.balance_distance > 1.0
    assert f"{result.balance_distance * 1e3:.1f} mm outside the balance region" in result.reason
    empty = CoMRegion(frame, None, 1e-3, 0, 0.0)
    result = solver.solve(caged_scene.parse_stance(FOUR_POINT), seed_q=solution.q,
                          balance=empty)
    assert result.failure == "unbalanced" and "balance region is empty" in result.reason
    with pytest.raises(IKInputError, match=r"balance = .*expected a stability\.CoMRegion"):
        solver.solve(caged_scene.parse_stance(FOUR_POINT), balance="three-point")


def test_phase_constants_come_from_the_options(caged_scene):
    """A balance phase capped at 3 steps by IKOptions takes exactly 3 steps."""
    solver = StanceSolver(caged_scene, IKOptions(reach=ReachOptions(balance_iterations=3,
                                                                    still_steps=100)))
    steps: list[IKStep] = []
    solution = solver.solve(caged_scene.parse_stance(FOUR_POINT), on_step=steps.append)
    assert sum(s.phase is Phase.BALANCE for s in steps) == 3
    assert dict((r.phase, r.steps) for r in solution.phases)[Phase.BALANCE] == 3
    with pytest.raises(IKInputError, match=r"ReachOptions\.stall_steps = 0: expected an "
                                           r"integer >= 1"):
        ReachOptions(stall_steps=0)
    with pytest.raises(IKInputError, match=r"TaskWeights\.hand = -1"):
        TaskWeights(hand=-1)


def test_bad_hook_and_spec_are_named(caged_scene, solver):
    stance = caged_scene.parse_stance(FOUR_POINT)
    with pytest.raises(IKInputError, match=r"on_step = 3: expected a callable taking an IKStep"):
        solver.solve(stance, on_step=3)
    with pytest.raises(IKInputError, match=r"spec = 'first': expected an ik\.CandidateSpec"):
        solver.solve(stance, spec="first")


def test_a_hook_that_raises_stops_the_solve(caged_scene, solver):
    """The caller's exception is the caller's: it propagates unchanged."""
    class Enough(Exception):
        pass

    def stop(step: IKStep) -> None:
        if step.iteration == 3:
            raise Enough

    with pytest.raises(Enough):
        solver.solve(caged_scene.parse_stance(FOUR_POINT), on_step=stop)
