"""Write the README's two viewer screenshots into docs/ (needs Debian's chromium and playwright).

    .venv/bin/rung plan --to-rung 3 --out out/climb.json
    .venv/bin/python docs/make_screenshots.py out/climb.json [FRACTION]

1. ``viewer_candidate.png``: the best IK candidate of the default four-point stance.
2. ``viewer_plan.png``: the plan given, at FRACTION of its duration (default 0.6). Without a
   plan, the viewer tests' FIXTURE plan (tests/web_plan_fixture.py: two IK solutions
   interpolated, not a planned climb), whose file name in the page says so.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import viser  # noqa: E402

from ik import StanceSolver  # noqa: E402
from planner import load_plan, save_plan  # noqa: E402
from scenes import Scene  # noqa: E402
from tests.web_browser import browser_page  # noqa: E402
from tests.web_plan_fixture import fixture_plan  # noqa: E402
from web.playback import Timeline  # noqa: E402
from web.server import ViewerApp  # noqa: E402

#: Seconds given to the software renderer to draw the final frame.
SETTLE = 8.0
VIEWPORT = {"width": 1440, "height": 900}


def _shoot(server, path: Path, camera: tuple[tuple, tuple]) -> None:
    with browser_page(f"http://127.0.0.1:{server.get_port()}") as page:
        page.set_viewport_size(VIEWPORT)
        page.locator("#rung-verdict").wait_for(timeout=60_000)
        for client in server.get_clients().values():
            client.camera.position, client.camera.look_at = camera
        close = page.locator(".mantine-Notification-closeButton")
        if close.count():
            close.first.click()
        time.sleep(SETTLE)
        page.screenshot(path=str(path))
    print(f"wrote {path}")


def main() -> None:
    scene = Scene.load("ladder_caged")
    solver = StanceSolver(scene)
    out = ROOT / "docs"
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = ViewerApp(server, scene, solver=solver)
    try:
        _shoot(server, out / "viewer_candidate.png", ((-1.1, -1.5, 2.1), (0.25, 0.0, 1.45)))
    finally:
        app.close()
        server.stop()

    if len(sys.argv) > 1:
        path = Path(sys.argv[1])
        timeline = Timeline(load_plan(path))
    else:
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "test-fixture-plan-not-planned.json"
            save_plan(fixture_plan(scene, solver), path)
            timeline = Timeline(load_plan(path))
    fraction = float(sys.argv[2]) if len(sys.argv) > 2 else 0.6
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = ViewerApp(server, scene, timeline=timeline, solver=solver, plan_name=path.name)
    try:
        app.select_waypoint(timeline.index_at(fraction * timeline.duration))
        com = app.state().com
        camera = (tuple(com + (-1.35, -1.6, 0.45)), tuple(com + (0.25, 0.0, 0.0)))
        _shoot(server, out / "viewer_plan.png", camera)
    finally:
        app.close()
        server.stop()


if __name__ == "__main__":
    main()
