"""Time the viewer's live updates on this machine and print a table (no browser needed).

    .venv/bin/python docs/measure_viewer_latency.py

Each update is what one GUI event costs the server: kinematics, contacts, every live estimator
(lp, hull, cone, zmp), the CoM region, drawing and queuing the messages. Wall time depends on
the machine's load; the updating thread's CPU time does not (much), so both are printed. The
plan is the viewer tests' FIXTURE plan (tests/web_plan_fixture.py), not a planned climb.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import viser  # noqa: E402

from ik import StanceSolver  # noqa: E402
from planner import load_plan, save_plan  # noqa: E402
from scenes import Scene  # noqa: E402
from tests.web_plan_fixture import fixture_plan  # noqa: E402
from web.playback import Timeline  # noqa: E402
from web.server import ViewerApp  # noqa: E402

#: Updates timed per kind.
REPEATS = 30
STANCE = "left_hand=6,right_hand=6,left_foot=2,right_foot=2"


def main() -> None:
    scene = Scene.load("ladder_caged")
    solver = StanceSolver(scene)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fixture.json"
        save_plan(fixture_plan(scene, solver), path)
        timeline = Timeline(load_plan(path))
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = ViewerApp(server, scene, timeline=timeline, solver=solver)
    try:
        app.solve(STANCE, 4)
        app.select_waypoint(4)  # mid-swing: the left leg is free
        knee = scene.robot.joint_q_index("left_knee")
        start_knee = app.state().q[knee]
        start_com = app.state().com
        actions = {
            "drag the CoM (same contacts)":
                lambda k: app.drag_com(start_com + [0.01 * (k % 10), 0.0, 0.0]),
            "move one joint (new contacts)":
                lambda k: app.set_joint("left_knee", start_knee + 0.01 * (k % 10)),
            "step the plan timeline": lambda k: app.select_waypoint(k % len(timeline)),
            "step the candidates": lambda k: app.select_candidate(k % 4),
        }
        print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; "
              f"{REPEATS} updates each\n")
        print("| update | wall median [ms] | wall max [ms] | CPU median [ms] | "
              "estimators median [ms] |")
        print("|---|---|---|---|---|")
        for label, action in actions.items():
            if label == "step the candidates":
                app.select_candidate(0)
            elif label != "step the plan timeline":
                app.select_waypoint(4)
            timings = []
            for k in range(REPEATS):
                action(k)
                timings.append(next(t for t in reversed(app.timings) if t.kind != "minkowski"))
                time.sleep(0.01)
            wall = np.array([t.total for t in timings]) * 1e3
            cpu = np.array([t.cpu for t in timings]) * 1e3
            estimators = np.array([t.evaluation for t in timings]) * 1e3
            print(f"| {label} | {np.median(wall):.1f} | {wall.max():.1f} | "
                  f"{np.median(cpu):.1f} | {np.median(estimators):.1f} |")
    finally:
        app.close()
        server.stop()


if __name__ == "__main__":
    main()
