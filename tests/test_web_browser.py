"""The viewer in a real browser (headless Chromium, WebGL on SwiftShader): the 3D scene renders,
GUI interactions change what the page and the server show, and ``rung view`` binds loopback,
refuses a busy port and shows a bad plan's error in the page.

Slow (a software-rendered page takes seconds per frame): run with ``--slow`` or RUNG_SLOW=1.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from planner import load_plan
from tests.web_browser import browser_page, chromium_binary

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(chromium_binary() is None, reason="needs Debian's chromium package"),
]

ROOT = Path(__file__).resolve().parents[1]
#: Longest wait for the page or a change in it [ms] (software rendering is slow).
TIMEOUT = 60_000


def _url(server) -> str:
    return f"http://127.0.0.1:{server.get_port()}"


def _screenshot(page, path: Path) -> np.ndarray:
    """A screenshot of the 3D canvas as an (h, w, 3) uint8 array."""
    from PIL import Image

    page.locator("canvas").first.screenshot(path=str(path))
    return np.asarray(Image.open(path).convert("RGB"))


def _color_mask(image: np.ndarray, kind: str) -> np.ndarray:
    r, g, b = (image[..., i].astype(int) for i in range(3))
    if kind == "robot":  # the robot's blue (90, 140, 220), lit
        return (b > r + 50) & (b > g + 20)
    if kind == "ladder":  # rungs and rails, gold (210, 160, 40) and (180, 130, 30), lit
        return (r > b + 90) & (g > b + 40) & (r > g)
    raise ValueError(kind)


def _wait_rendered(page, path: Path, kind: str, minimum: int) -> np.ndarray:
    """Screenshots until ``minimum`` pixels of ``kind`` show (the first frame may be slow)."""
    deadline = time.time() + TIMEOUT / 1000
    while True:
        image = _screenshot(page, path)
        if _color_mask(image, kind).sum() >= minimum or time.time() > deadline:
            return image
        time.sleep(1.0)


def _verdict_text(page, method: str) -> str:
    return page.locator(f"#rung-verdict tr[data-method='{method}'] td").nth(1).inner_text()


def _number_box(page, label: str):
    """The number box next to the slider labelled ``label`` (viser's slider + number)."""
    slider_id = page.locator(f"label:text-is('{label}')").get_attribute("for")
    return page.locator(f"[id='{slider_id}']").locator("xpath=..").locator(
        "input:not([type=hidden])")


def _wait_for(predicate, timeout: float = TIMEOUT / 1000):
    deadline = time.time() + timeout
    while not predicate():
        if time.time() > deadline:
            raise AssertionError("timed out waiting for the page")
        time.sleep(0.05)


def test_page_renders_the_robot_and_the_ladder(caged_scene, solver, server, tmp_path):
    from web.server import ViewerApp

    app = ViewerApp(server, caged_scene, solver=solver)
    try:
        with browser_page(_url(server)) as page:
            page.locator("#rung-verdict").wait_for(timeout=TIMEOUT)
            shown = _wait_rendered(page, tmp_path / "shown.png", "robot", 2000)
            app.robot_view.set_visible(False)
            time.sleep(2.0)
            hidden = _screenshot(page, tmp_path / "hidden.png")
            app.robot_view.set_visible(True)
    finally:
        app.close()
    robot_shown = _color_mask(shown, "robot").sum()
    robot_hidden = _color_mask(hidden, "robot").sum()
    ladder = _color_mask(shown, "ladder").sum()
    print(f"pixels: robot {robot_shown} shown / {robot_hidden} hidden, ladder {ladder} "
          f"of {shown.shape[0] * shown.shape[1]}")
    assert shown.std() > 10, "blank canvas"
    assert ladder > 2000, "no ladder in the picture"
    assert robot_shown > 2000 and robot_hidden < 0.05 * robot_shown, "no robot in the picture"
    # hiding the robot changes pixels where it stood, nowhere near everywhere
    changed = np.abs(shown.astype(int) - hidden.astype(int)).sum(axis=2) > 30
    assert 2000 < changed.sum() < 0.5 * changed.size


def test_candidate_stepper_and_stance_dropdowns_change_the_page_and_the_server(
        caged_scene, solver, server):
    from web.server import ViewerApp

    app = ViewerApp(server, caged_scene, solver=solver, candidates=4)
    try:
        with browser_page(_url(server)) as page:
            heading = page.get_by_text("candidate 1 of 4")
            heading.first.wait_for(timeout=TIMEOUT)
            assert _verdict_text(page, "lp") == app.state().verdicts["lp"]
            page.get_by_role("button", name="next").click()
            page.get_by_text("candidate 2 of 4").first.wait_for(timeout=TIMEOUT)
            state = app.state()
            assert state.candidate_index == 1
            np.testing.assert_allclose(state.q, app.candidates[1].q)
            _wait_for(lambda: _verdict_text(page, "lp") == app.state().verdicts["lp"])

            # a three-point stance chosen in the page: left foot free, then Solve
            four_point = app.state().verdicts["lp"]
            select_id = page.locator("label:text-is('left foot')").get_attribute("for")
            page.locator(f"[id='{select_id}']").click()
            page.get_by_role("option", name="free", exact=True).click()
            page.get_by_role("button", name="Solve").click()
            stance = "left_hand=6,right_hand=6,right_foot=2"
            page.get_by_text(f"candidate 1 of 4: {stance}").first.wait_for(timeout=TIMEOUT)
            state = app.state()
            assert state.stance == stance and state.candidate_index == 0
            assert state.verdicts["lp"] != four_point
            _wait_for(lambda: _verdict_text(page, "lp") == app.state().verdicts["lp"])
    finally:
        app.close()


def _project(camera, point, width: int, height: int) -> np.ndarray:
    """Pixel coordinates of a world point [m] in a perspective view of ``camera`` (a viser
    client camera: position, look_at, up_direction, vertical fov [rad])."""
    position = np.asarray(camera.position)
    forward = np.asarray(camera.look_at) - position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.asarray(camera.up_direction))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    offset = np.asarray(point) - position
    depth = offset @ forward
    half = np.tan(camera.fov / 2.0)
    x = offset @ right / (depth * half * width / height)
    y = offset @ up / (depth * half)
    return np.array([(x + 1.0) / 2.0 * width, (1.0 - y) / 2.0 * height])


def _drag(page, start: np.ndarray, end: np.ndarray, steps: int = 12) -> None:
    page.mouse.move(*start)
    page.mouse.down()
    for s in np.linspace(0.0, 1.0, steps):
        page.mouse.move(*(start + s * (end - start)))
        time.sleep(0.1)
    page.mouse.up()


def test_dragging_the_com_gizmo_updates_the_verdict(caged_scene, solver, server):
    from web.robot_view import HANDLE_SCALE
    from web.server import ViewerApp

    app = ViewerApp(server, caged_scene, solver=solver, candidates=1)
    try:
        with browser_page(_url(server)) as page:
            page.locator("#rung-verdict").wait_for(timeout=TIMEOUT)
            _wait_for(lambda: len(server.get_clients()) == 1)
            time.sleep(3.0)  # the first software-rendered frames
            camera = next(iter(server.get_clients().values())).camera
            width, height = page.viewport_size["width"], page.viewport_size["height"]
            pose = app.state()

            # up the gizmo's z arrow: the CoM rises; the feasible CoMs are a vertical prism,
            # so lp's ratio stays what it was (an independent check of the drag's verdict)
            axis = np.array([0.0, 0.0, 1.0])
            start = _project(camera, pose.com + 0.75 * HANDLE_SCALE * axis, width, height)
            end = _project(camera, pose.com + 1.1 * HANDLE_SCALE * axis, width, height)
            _drag(page, start, end)
            _wait_for(lambda: app.state().com_dragged)
            lifted = app.state()
            assert lifted.com[2] > pose.com[2] + 0.02
            np.testing.assert_allclose(lifted.com[:2], pose.com[:2], atol=1e-6)
            assert lifted.lp_ratio == pytest.approx(pose.lp_ratio, rel=1e-6)

            # back along the x arrow, away from the ladder: the hands cannot hold that
            axis = np.array([1.0, 0.0, 0.0])
            base = lifted.com
            start = _project(camera, base + 0.75 * HANDLE_SCALE * axis, width, height)
            step = _project(camera, base + 0.95 * HANDLE_SCALE * axis, width, height) - start
            # the gizmo follows the mouse's projection on the axis: 8 steps of 8 cm
            _drag(page, start, start - 8.0 * step, steps=16)
            _wait_for(lambda: app.state().com[0] < base[0] - 0.5)
            state = app.state()
            assert state.verdicts["lp"].startswith("unstable") and not state.com_in_region
            _wait_for(lambda: _verdict_text(page, "lp") == app.state().verdicts["lp"])
            page.get_by_text("(CoM dragged)").first.wait_for(timeout=TIMEOUT)
    finally:
        app.close()


def test_timeline_step_changes_the_verdict_and_joint_edits_are_live(
        caged_scene, solver, server, plan_file):
    from web.playback import Timeline
    from web.server import ViewerApp

    timeline = Timeline(load_plan(plan_file))
    app = ViewerApp(server, caged_scene, timeline=timeline, solver=solver)
    try:
        with browser_page(_url(server)) as page:
            page.get_by_text("waypoint 1 of 9").first.wait_for(timeout=TIMEOUT)
            before = _verdict_text(page, "lp")
            assert before == app.state().verdicts["lp"]
            box = _number_box(page, "waypoint")
            box.fill("5")
            box.press("Enter")
            page.get_by_text("waypoint 5 of 9").first.wait_for(timeout=TIMEOUT)
            state = app.state()
            assert state.waypoint_index == 4
            assert state.verdicts["lp"] != before  # four-point support -> three-point
            _wait_for(lambda: _verdict_text(page, "lp") == state.verdicts["lp"])
            assert state.lp_ratio == pytest.approx(timeline.waypoint(4).strength_ratio,
                                                   rel=1e-5)

            # the free left knee, chosen in the joint dropdown (a Mantine Select) and set
            # through the slider's number box: the server re-evaluates, the page follows
            select_id = page.locator("label:text-is('joint')").get_attribute("for")
            page.locator(f"[id='{select_id}']").click()
            page.get_by_role("option", name="left_knee", exact=True).click()
            _wait_for(lambda: str(app.pose_panel.joint.value) == "left_knee")
            index = caged_scene.robot.joint_q_index("left_knee")
            box = _number_box(page, "angle [rad]")
            round_trips = []
            start_q = app.state().q[index]
            for step in range(1, 6):
                value = round(start_q + 0.06 * step, 3)
                count = len(app.timings)
                start = time.perf_counter()
                box.fill(f"{value:.3f}")
                box.press("Enter")
                _wait_for(lambda c=count: len(app.timings) > c
                          and app.state().source == "edited")
                text = app.state().verdicts["lp"]
                _wait_for(lambda t=text: _verdict_text(page, "lp") == t)
                round_trips.append(time.perf_counter() - start)
                assert app.state().q[index] == pytest.approx(value, abs=1e-6)
            page.get_by_text("(edited)").first.wait_for(timeout=TIMEOUT)
            joints = [t.total for t in app.timings if t.kind == "joint"]
            print(f"joint updates: server median {np.median(joints) * 1e3:.1f} ms, max "
                  f"{max(joints) * 1e3:.1f} ms; browser edit -> verdict shown in the page "
                  f"median {np.median(round_trips) * 1e3:.1f} ms, max "
                  f"{max(round_trips) * 1e3:.1f} ms")
    finally:
        app.close()


def _start_view(args: list[str]) -> tuple[subprocess.Popen, str]:
    process = subprocess.Popen(
        [sys.executable, "-m", "rung", "view", "--port", "0", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    deadline = time.time() + 120
    for line in process.stdout:
        if "serving scene" in line:
            return process, line
        if time.time() > deadline:
            break
    process.kill()
    raise AssertionError(f"rung view did not start: {process.stderr.read()}")


def _non_loopback_address() -> str | None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect(("10.255.255.255", 1))  # no packet is sent for UDP connect
            address = probe.getsockname()[0]
        except OSError:
            return None
    return None if address.startswith("127.") else address


def test_rung_view_binds_loopback_and_shows_a_bad_plan_in_the_page(plan_file, tmp_path):
    data = json.loads(plan_file.read_text())
    data["segments"][0]["waypoints"][1]["strength_ratio"] = -2
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps(data))
    process, line = _start_view([str(broken)])
    try:
        url = line.split(" at ")[1].split()[0]
        port = int(url.rsplit(":", 1)[1])
        assert "bound to 127.0.0.1" in line
        socket.create_connection(("127.0.0.1", port), timeout=5).close()
        other = _non_loopback_address()
        if other is not None:
            with pytest.raises(OSError):
                socket.create_connection((other, port), timeout=5).close()
        with browser_page(url) as page:
            page.get_by_text("The plan could not be read").first.wait_for(timeout=TIMEOUT)
            text = page.locator("body").inner_text()
            assert "segments[0].waypoints[1].strength_ratio" in text
    finally:
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
    assert "segments[0].waypoints[1].strength_ratio = -2" in stderr
    assert process.returncode == 2  # it served, but the input was bad
