"""The web viewer (viser) for candidate poses and plans.

The caller creates and owns the viser server; :class:`ViewerApp` draws a scene in it, solves
and steps through IK candidates, plays a ``rung.plan/1`` plan, and re-evaluates every
estimator live when the CoM is dragged or a joint moved::

    import viser
    from scenes import Scene
    from web import ViewerApp

    server = viser.ViserServer(host="127.0.0.1", port=8080)
    app = ViewerApp(server, Scene.load("ladder_caged"))
    app.select_candidate(1); app.state().verdicts["lp"]    # "stable 0.206"

The computations (:class:`SupportModel`, :class:`Timeline`) take plain data and need no
server; ``rung view`` is the command line.
"""

from web.errors import PortInUseError, ViewerInputError, WebError
from web.evaluation import (
    LIVE_METHODS,
    MINKOWSKI_BUDGET,
    STATUSES,
    MethodVerdict,
    PoseEvaluation,
    SupportModel,
)
from web.playback import (
    MoveSummary,
    Replay,
    ReplaySegment,
    Timeline,
    TimelineEntry,
    configuration_map,
    load_replay,
)
from web.scene_view import SceneView, configure_cheap_lighting
from web.server import UpdateTiming, ViewerApp, ViewState

__all__ = [
    "LIVE_METHODS",
    "MINKOWSKI_BUDGET",
    "STATUSES",
    "MethodVerdict",
    "MoveSummary",
    "PortInUseError",
    "PoseEvaluation",
    "Replay",
    "ReplaySegment",
    "SceneView",
    "SupportModel",
    "Timeline",
    "TimelineEntry",
    "UpdateTiming",
    "ViewState",
    "ViewerApp",
    "ViewerInputError",
    "WebError",
    "configuration_map",
    "configure_cheap_lighting",
    "load_replay",
]
