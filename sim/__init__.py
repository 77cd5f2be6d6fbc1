"""PyBullet: holding a pose (physics.py, hold.py), engine contacts as stability contacts
(engine_contacts.py), and the paper's experiments (tilt.py, table4.py, table5.py,
accuracy.py), each declaring its constants and printing them with the physics settings
(settings.py) in its report (report.py). Import the modules directly; importing the package
loads no simulator. Replaying a plan (replay.py), the physics settings and the layer's base
error are exported here::

    from sim import replay
    result = replay(None, planner.load_plan("plan.json"))   # the plan's own scene
"""

from sim.errors import SimError
from sim.replay import (
    FAILURE_KINDS,
    MoveVerdict,
    ReplayFailure,
    ReplayInputError,
    ReplayResult,
    ReplaySample,
    ReplaySettings,
    SegmentVerdict,
    check_plan_scene,
    move_plan,
    predicted_ratios,
    replay,
    scene_of_plan,
)
from sim.settings import SimSettings

__all__: list[str] = [
    "FAILURE_KINDS",
    "MoveVerdict",
    "ReplayFailure",
    "ReplayInputError",
    "ReplayResult",
    "ReplaySample",
    "ReplaySettings",
    "SegmentVerdict",
    "SimError",
    "SimSettings",
    "check_plan_scene",
    "move_plan",
    "predicted_ratios",
    "replay",
    "scene_of_plan",
]
