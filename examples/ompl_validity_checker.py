"""Plug rung's force-limited validity checker into your own OMPL problem.

Your planner, your state space: here a plain 7-D RealVectorStateSpace over the right arm's
joints, planned with OMPL's RRTConnect, while the robot stands on the ladder with both feet and
its left hand (a three-point support) and the right hand lets go of its rung. rung supplies
only the state-validity checker: joint limits, the three holds, force-limited static
stability of the three-point support and collisions (the right hand may touch the rung it
leaves). Run it::

    .venv/bin/python examples/ompl_validity_checker.py

It prints the path's length and the validity of every state on it, re-checked densely at margin
0 (a plan with a state that fails the re-check is planned again, up to three times).
"""

from __future__ import annotations

from ompl import base as ob
from ompl import geometric as og

from ik import StanceSolver
from planner.layout import StateLayout
from planner.validity import ValidityChecker, ompl_validity_checker
from scenes import Scene

#: Plans tried before giving up on one whose dense path passes the margin-0 re-check.
ATTEMPTS = 3
ARM = ("right_shoulder_pitch", "right_shoulder_roll", "right_shoulder_yaw", "right_elbow",
       "right_wrist_yaw", "right_wrist_pitch", "right_wrist_roll")


def main(time_limit: float = 5.0) -> dict:
    scene = Scene.load("ladder_caged")
    four = scene.parse_stance("left_hand=6,right_hand=6,left_foot=2,right_foot=2")
    start_q = StanceSolver(scene).solve(four).q
    support = four.with_hold("right_hand", None)  # the right hand lets go ...
    touching = scene.parse_stance("right_hand=6")  # ... and may still touch its rung
    checker = ValidityChecker(scene, support, reference=start_q, margin=0.005,
                              whitelist=touching)

    # Your OMPL problem: the right arm's joints, within their limits.
    layout = StateLayout(scene, start_q, ARM, base=False)
    space = ob.RealVectorStateSpace(layout.dimension)
    bounds = ob.RealVectorBounds(layout.dimension)
    for i in range(layout.dimension):
        bounds.setLow(i, float(layout.joint_lower[i]))
        bounds.setHigh(i, float(layout.joint_upper[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    # The one line that plugs rung in: an OMPL state -> q -> checker.is_valid(q).
    setup.setStateValidityChecker(ompl_validity_checker(checker, layout.to_configuration))

    start_x = layout.from_configuration(start_q)
    goal_x = start_x.copy()
    goal_x[ARM.index("right_shoulder_pitch")] += 0.6  # lower the arm ...
    goal_x[ARM.index("right_shoulder_roll")] -= 0.3   # ... out to the side ...
    goal_x[ARM.index("right_elbow")] -= 0.4           # ... and bend it
    goal_q = layout.to_configuration(goal_x)
    if not checker.is_valid(goal_q):
        raise SystemExit(f"goal invalid: {checker.explain(goal_q).describe()}")
    start, goal = space.allocState(), space.allocState()
    layout.write(start_x, start)
    layout.write(goal_x, goal)
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    # The independent re-check at margin 0 of every state on the dense path. OMPL checks a
    # motion only at points 1 % of the space's extent apart (here about 0.1 rad, over which
    # the fingers sweep centimetres), so the checker's margin makes a collision between them
    # unlikely, not impossible: a path with a state that fails the re-check is planned again.
    strict = ValidityChecker(scene, support, reference=start_q, whitelist=touching)
    rejected = 0
    for _ in range(ATTEMPTS):
        setup.clear()
        solved = setup.solve(time_limit)
        if not setup.haveExactSolutionPath():
            raise SystemExit(f"no path: {solved.asString()}")
        setup.simplifySolution(1.0)
        path = setup.getSolutionPath()
        path.interpolate(200)
        states = [layout.to_configuration(path.getState(i))
                  for i in range(path.getStateCount())]
        invalid = [i for i, q in enumerate(states) if strict.explain(q) is not None]
        if not invalid:
            break
        rejected += 1
    result = {"states": len(states), "length": float(path.length()), "invalid": invalid,
              "rejected": rejected, "min_clearance": min(strict.clearance(q) for q in states)}
    return result


if __name__ == "__main__":
    summary = main()
    print(f"{summary['states']} states, path length {summary['length']:.3f} rad, "
          f"{len(summary['invalid'])} invalid, clearance >= "
          f"{1000 * summary['min_clearance']:.1f} mm ({summary['rejected']} earlier plans "
          "rejected by the re-check)")
