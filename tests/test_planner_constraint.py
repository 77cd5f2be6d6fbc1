"""The hold constraint: analytic Jacobian against finite differences, the holding chains'
kinematics against the full model's, least-norm steps against numpy's pseudo-inverse, and a
projection that lands on the holds within the joint limits."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ik import StanceSolver
from planner import constraint
from planner.constraint import PROJECTION_TOLERANCE, HoldKinematics, hold_constraint
from planner.layout import StateLayout

FOUR = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"
HOLDING = ("left_hand", "right_hand", "right_foot")
#: The free left foot's joints (they move no holding pad).
FREE_FOOT = ("left_hip_yaw", "left_hip_roll", "left_hip_pitch", "left_knee",
             "left_ankle_pitch", "left_ankle_roll")


def full_residual(kinematics: HoldKinematics, x: np.ndarray) -> np.ndarray:
    """The hold rows at ``x`` from the scene's full model (every joint, all frames),
    independently of the holding chains' reduced model."""
    model = kinematics.scene.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, kinematics.layout.to_configuration(x))
    return np.concatenate([pin.log6(target.inverse() * data.oMf[frame]).vector
                           for frame, target in zip(kinematics.frames, kinematics.targets,
                                                    strict=True)])


def _central_differences(function, x: np.ndarray, step: float = 1e-7) -> np.ndarray:
    """The Jacobian of ``function`` at ``x`` by central differences, shape (rows, len(x))."""
    columns = []
    for i in range(len(x)):
        plus, minus = x.copy(), x.copy()
        plus[i] += step
        minus[i] -= step
        columns.append((function(plus) - function(minus)) / (2 * step))
    return np.column_stack(columns)


@pytest.fixture(scope="module")
def pose(caged_scene):
    solution = StanceSolver(caged_scene).solve(caged_scene.parse_stance(FOUR))
    assert solution.success, solution.reason
    return solution.q


@pytest.fixture(scope="module")
def kinematics(caged_scene, pose):
    return HoldKinematics(caged_scene, StateLayout(caged_scene, pose), HOLDING, pose)


def test_layout_round_trip(caged_scene, pose):
    layout = StateLayout(caged_scene, pose)
    assert layout.dimension == 6 + 27  # base and body joints; fingers fixed
    x = layout.from_configuration(pose)
    np.testing.assert_allclose(x[3:6], 0.0, atol=1e-12)
    q = layout.to_configuration(x)
    np.testing.assert_allclose(q[:3], pose[:3])
    assert abs(abs(float(q[3:7] @ pose[3:7])) - 1.0) < 1e-12
    np.testing.assert_allclose(q[7:], pose[7:])


def test_residual_is_zero_on_the_holds(kinematics, caged_scene, pose):
    x = kinematics.layout.from_configuration(pose)
    assert np.max(np.abs(kinematics.residual(x))) < 1e-12
    assert kinematics.rows == 18


def test_jacobian_matches_finite_differences(kinematics):
    rng = np.random.default_rng(3)
    x0 = kinematics.layout.from_configuration(kinematics.layout.reference)
    for _ in range(3):
        x = x0 + rng.normal(scale=0.05, size=len(x0))
        _, jacobian = kinematics.evaluate(x)
        jacobian = jacobian.copy()
        numeric = _central_differences(lambda y: kinematics.residual(y).copy(), x)
        np.testing.assert_allclose(jacobian, numeric, atol=1e-7)


def test_residual_matches_the_pad_poses(kinematics, caged_scene, pose):
    """The residual rows, recomputed from the scene's own frame poses."""
    rng = np.random.default_rng(4)
    layout = kinematics.layout
    x = layout.from_configuration(pose) + rng.normal(scale=0.02, size=layout.dimension)
    residual = kinematics.residual(x).copy()
    q = layout.to_configuration(x)
    for k, limb in enumerate(HOLDING):
        frame = caged_scene.robot.limbs[limb].pad_frame
        T_ref, T = caged_scene.frame_pose(pose, frame), caged_scene.frame_pose(q, frame)
        relative = np.linalg.inv(T_ref) @ T  # the pad in the hold's frame, by numpy
        rows = residual[6 * k: 6 * k + 6]
        # the rotation rows are the rotation vector of the orientation error ...
        np.testing.assert_allclose(rows[3:], pin.log3(relative[:3, :3]), atol=1e-10)
        # ... and the linear rows map back to the relative translation through exp6
        np.testing.assert_allclose(pin.exp6(pin.Motion(rows)).homogeneous, relative,
                                   atol=1e-10)


def test_projection_lands_on_the_holds_within_limits(kinematics, caged_scene, pose):
    rng = np.random.default_rng(5)
    layout = kinematics.layout
    x0 = layout.from_configuration(pose)
    converged = 0
    for _ in range(20):
        x = x0 + rng.normal(scale=0.03, size=layout.dimension)
        if kinematics.project(x):
            converged += 1
            assert np.max(np.abs(full_residual(kinematics, x))) <= PROJECTION_TOLERANCE
            joints = x[layout.offset:]
            assert np.all(joints >= layout.joint_lower) and np.all(joints <= layout.joint_upper)
    assert converged >= 18


def test_projection_clamps_a_joint_pushed_past_its_limit(kinematics, caged_scene, pose):
    layout = kinematics.layout
    x = layout.from_configuration(pose)
    k = layout.joints.index("right_knee")
    x[layout.offset + k] = layout.joint_upper[k] + 0.05  # past the limit
    assert kinematics.project(x)
    assert x[layout.offset + k] <= layout.joint_upper[k]


def test_ompl_constraint_wraps_the_kinematics(kinematics, pose):
    constraint = hold_constraint(kinematics)
    assert constraint.getAmbientDimension() == kinematics.layout.dimension
    assert constraint.getCoDimension() == 18
    x = kinematics.layout.from_configuration(pose) + 0.01
    assert constraint.project(x)
    assert constraint.isSatisfied(x)
    del constraint


def test_holding_chains_match_the_full_model(kinematics):
    """The reduced model's residual is the full model's, at states that also move the free
    limb; its Jacobian is the full model's by finite differences, with zero
    columns for the joints that move no holding pad."""
    rng = np.random.default_rng(6)
    layout = kinematics.layout
    x0 = layout.from_configuration(layout.reference)
    free_foot = [layout.offset + layout.joints.index(name) for name in FREE_FOOT]
    for _ in range(3):
        x = x0 + rng.normal(scale=0.05, size=len(x0))
        np.testing.assert_allclose(kinematics.residual(x), full_residual(kinematics, x),
                                   atol=1e-12)
        _, jacobian = kinematics.evaluate(x)
        numeric = _central_differences(lambda y: full_residual(kinematics, y), x)
        np.testing.assert_allclose(jacobian, numeric, atol=1e-7)
        assert not jacobian[:, free_foot].any()


def test_projection_leaves_the_free_limb_alone(kinematics):
    """The free foot's joints move no holding pad: the least-norm steps leave them as they
    were (within the joint limits)."""
    rng = np.random.default_rng(7)
    layout = kinematics.layout
    free_foot = [layout.offset + layout.joints.index(name) for name in FREE_FOOT]
    x = layout.from_configuration(layout.reference)
    x += rng.normal(scale=0.01, size=len(x))
    x = np.clip(x, np.r_[np.full(6, -np.inf), layout.joint_lower],
                np.r_[np.full(6, np.inf), layout.joint_upper])
    before = x[free_foot].copy()
    assert kinematics.project(x)
    np.testing.assert_array_equal(x[free_foot], before)


@pytest.mark.parametrize("frozen", [None, (0, 7, 20)])
def test_step_solver_is_the_least_norm_step(frozen, monkeypatch):
    """A step is numpy's pseudo-inverse solution over the free columns (zero elsewhere), by
    the Cholesky factor and, when that fails, by the damped Gram matrix's inverse."""
    rng = np.random.default_rng(8)
    jacobian = rng.normal(size=(18, 33))
    residual = rng.normal(size=18)
    free = None
    expected = np.zeros(33)
    if frozen is None:
        expected[:] = -np.linalg.pinv(jacobian) @ residual
    else:
        free = np.ones(33, dtype=bool)
        free[list(frozen)] = False
        expected[free] = -np.linalg.pinv(jacobian[:, free]) @ residual
    solver = constraint._StepSolver(jacobian, free)
    assert solver.factor is not None
    np.testing.assert_allclose(solver.step(residual), expected, atol=1e-9)
    # the same step where the Cholesky factorization reports failure
    monkeypatch.setattr(constraint.lapack, "dpotrf", lambda gram, **_: (gram, 1))
    solver = constraint._StepSolver(jacobian, free)
    assert solver.factor is None
    np.testing.assert_allclose(solver.step(residual), expected, atol=1e-9)


def test_retargeted_projection_lands_on_the_new_hold(caged_scene, pose):
    """After ``retarget``, the residual is measured from the new hold pose."""
    layout = StateLayout(caged_scene, pose)
    kinematics = HoldKinematics(caged_scene, layout, HOLDING, pose)
    moved = kinematics.targets[2].copy()
    moved.translation = moved.translation + np.array([0.0, 0.0, 0.01])  # 10 mm up
    kinematics.retarget(2, moved)
    x = layout.from_configuration(pose)
    np.testing.assert_allclose(kinematics.residual(x), full_residual(kinematics, x),
                               atol=1e-12)
    # the sole's rows: a pure 10 mm offset (log6 of a translation is that translation)
    assert abs(np.linalg.norm(kinematics.residual(x)[12:15]) - 0.01) < 1e-12
    assert kinematics.project(x)
    assert np.max(np.abs(full_residual(kinematics, x))) <= PROJECTION_TOLERANCE


def test_a_projection_near_the_last_jacobian_reuses_it_and_still_lands_on_the_holds(
        caged_scene, pose, monkeypatch):
    """Within CHORD_REACH of the last Jacobian's state a projection makes no Jacobian pass of
    its own; it lands on the holds (checked on the full model), as a fresh one does; a state
    beyond the reach, and any state after ``retarget``, starts with a Jacobian pass."""
    layout = StateLayout(caged_scene, pose)
    kinematics = HoldKinematics(caged_scene, layout, HOLDING, pose)
    passes = []
    original = kinematics._pass
    monkeypatch.setattr(kinematics, "_pass", lambda x, *, jacobian: (
        passes.append(jacobian), original(x, jacobian=jacobian))[1])
    rng = np.random.default_rng(11)
    x0 = layout.from_configuration(pose)
    first = x0 + rng.normal(scale=0.005, size=layout.dimension)
    assert kinematics.project(first)
    assert passes[0] is True  # no chord yet
    for _ in range(10):
        passes.clear()
        offset = rng.normal(size=layout.dimension)
        x = first + 0.5 * constraint.CHORD_REACH * offset / np.linalg.norm(offset)
        start, fresh = x.copy(), x.copy()
        assert kinematics.project(x)
        assert passes[0] is False  # started on the chord: a residual pass
        assert np.max(np.abs(full_residual(kinematics, x))) <= PROJECTION_TOLERANCE
        joints = x[layout.offset:]
        assert np.all(joints >= layout.joint_lower) and np.all(joints <= layout.joint_upper)
        # it moves the state about as little as a projection with a Jacobian of its own
        other = HoldKinematics(caged_scene, layout, HOLDING, pose)
        assert other.project(fresh)
        moved, least = np.linalg.norm(x - start), np.linalg.norm(fresh - start)
        assert moved <= 1.05 * least + 1e-3
    passes.clear()
    far = x0 + 3.0 * constraint.CHORD_REACH * np.eye(layout.dimension)[layout.offset]
    kinematics.project(far)
    assert passes[0] is True
    passes.clear()
    kinematics.retarget(0, kinematics.targets[0])
    kinematics.project(first.copy())
    assert passes[0] is True
