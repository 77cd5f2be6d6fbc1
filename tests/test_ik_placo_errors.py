"""placo's errors: classified from real placo failures, raised as IKSolverError from the
original, and one candidate's failure does not take the others with it."""

from __future__ import annotations

import json

import numpy as np
import placo
import pytest

import ik.phases
from ik import (
    IKSolverError,
    PlacoFailureKind,
    PlacoSolveError,
    SolverFailed,
    StanceSolver,
    classify,
    default_candidates,
)
from ik.placo_errors import call_placo
from ik.placo_robot import PlacoRobot

FOUR_POINT = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"


@pytest.fixture(scope="module")
def placo_robot(flat_scene):
    return PlacoRobot(flat_scene).robot


def _solver(robot) -> placo.KinematicsSolver:
    robot.state.q = np.array(robot.state.q)
    robot.update_kinematics()
    solver = placo.KinematicsSolver(robot)
    solver.dt = 0.05
    solver.mask_fbase(True)
    solver.enable_joint_limits(True)
    return solver


def _raised(function) -> RuntimeError:
    with pytest.raises(RuntimeError) as info:
        function()
    return info.value


def test_real_placo_failures_are_classified(placo_robot):
    # two hard tasks that contradict each other: rank-deficient equalities
    solver = _solver(placo_robot)
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.0]
    task = solver.add_frame_task("left_palm", far)
    task.configure("far", "hard", 1.0, 1.0)
    failure = classify(_raised(lambda: solver.solve(True)))
    assert failure.qp and failure.kind is PlacoFailureKind.DEGENERATE
    assert not failure.recoverable
    # a hard joint target beyond the joint's limit: infeasible against the limits
    solver = _solver(placo_robot)
    joints = solver.add_joints_task()
    joints.set_joints({"left_knee": 10.0})
    joints.configure("knee", "hard", 1.0)
    failure = classify(_raised(lambda: solver.solve(True)))
    assert failure.qp and failure.kind is PlacoFailureKind.INFEASIBLE and failure.recoverable
    # not the QP: a frame that does not exist
    failure = classify(_raised(lambda: _solver(placo_robot).add_frame_task("no_frame",
                                                                           np.eye(4))))
    assert not failure.qp and failure.kind is PlacoFailureKind.OTHER
    assert "no_frame" in failure.message


def test_call_placo_raises_from_the_original():
    def boom():
        raise RuntimeError("QPError: Problem: NaN in the QP solution")

    with pytest.raises(PlacoSolveError) as info:
        call_placo(boom, stance="left_hand=6", phase="reach", step=7)
    error = info.value
    assert isinstance(error, IKSolverError)
    assert isinstance(error.__cause__, RuntimeError)
    assert error.failure.kind is PlacoFailureKind.NUMERICAL
    assert (error.phase, error.step) == ("reach", 7)
    assert str(error) == ("placo failed on stance left_hand=6 in the reach phase at step 7: "
                          "numerical (Problem: NaN in the QP solution)")
    with pytest.raises(ValueError):  # not placo's: passes unchanged
        call_placo(lambda: int("x"), stance="s", phase="reach", step=1)


def test_a_failing_candidate_does_not_sink_the_others(caged_scene, monkeypatch):
    solver = StanceSolver(caged_scene)
    specs = default_candidates(3, solver.options)
    doomed = specs[1].torso_distance
    original = ik.phases.PlacoProblem.solve_step

    def solve_step(self, phase, iteration):
        if self.torso_distance == doomed and iteration == 5:
            call_placo(lambda: (_ for _ in ()).throw(
                RuntimeError("QPError: Problem: NaN in the QP solution")),
                stance=str(self.stance), phase=phase.value, step=iteration)
        return original(self, phase, iteration)

    monkeypatch.setattr(ik.phases.PlacoProblem, "solve_step", solve_step)
    solutions = solver.candidates(caged_scene.parse_stance(FOUR_POINT), specs=specs)
    assert len(solutions) == 3
    failed = [s for s in solutions if not s.success]
    assert [s.candidate.index for s in failed] == [1]
    assert solutions[-1] is failed[0]  # ranked last
    bad = failed[0]
    assert bad.failure == "solver"
    assert bad.diagnosis == SolverFailed("reach", 5, "numerical", "Problem: NaN in the QP solution")
    assert bad.reason == ("placo failed in the reach phase at step 5: numerical QP (Problem: "
                          "NaN in the QP solution)")
    assert bad.iterations == 4  # it stopped at the last configuration placo accepted
    assert all(s.success for s in solutions[:2])


def test_the_diagnosis_is_in_the_json(caged_scene):
    solution = StanceSolver(caged_scene).solve(
        caged_scene.parse_stance("left_hand=10,right_hand=10,left_foot=2,right_foot=2"))
    data = json.loads(json.dumps(solution.to_dict(), allow_nan=False))
    diagnosis = data["diagnosis"]
    assert diagnosis["kind"] == "unreachable" == data["failure"]
    worst = max(solution.limb_errors, key=lambda e: e.position)
    assert diagnosis["misses"][0]["limb"] == worst.limb
    assert diagnosis["misses"][0]["position"] == pytest.approx(worst.position)
    assert sum(data["phases"].values()) == data["iterations"]
