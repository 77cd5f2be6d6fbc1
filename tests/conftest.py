"""Session fixtures: scenes are expensive to build (about 1 s each), so tests share them.

Tests marked ``@pytest.mark.slow`` (physics, planning, a real browser) are skipped unless
``--slow`` is given or ``RUNG_SLOW=1`` is set; CI sets it and runs them all.
"""

from __future__ import annotations

import os

import pytest

from scenes import Robot, Scene


def pytest_addoption(parser):
    parser.addoption("--slow", action="store_true", default=False,
                     help="also run tests marked slow (physics, planning, browser)")


def _run_slow(config) -> bool:
    return config.getoption("--slow") or os.environ.get("RUNG_SLOW", "") not in ("", "0")


def pytest_collection_modifyitems(config, items):
    if _run_slow(config):
        return
    skip = pytest.mark.skip(reason="slow: run with --slow or RUNG_SLOW=1")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def humanoid() -> Robot:
    return Robot.load("humanoid")


@pytest.fixture(scope="session")
def caged_scene() -> Scene:
    return Scene.load("ladder_caged")


@pytest.fixture(scope="session")
def open_scene() -> Scene:
    return Scene.load("ladder_open")


@pytest.fixture(scope="session")
def flat_scene() -> Scene:
    return Scene.load("flat_ground")


@pytest.fixture(scope="session")
def stand_on_rung():
    """A function (scene, rung index) -> q: the zero pose with both soles on that rung, the
    rung under the forefoot (0.10 m ahead of the sole centre)."""

    def make(scene: Scene, index: int):
        rung = scene.rung(index)
        q = scene.standing_configuration()
        sole = scene.frame_pose(q, "left_sole")
        q[0] += rung.centre[0] - 0.10 - sole[0, 3]
        q[2] += rung.centre[2] + rung.radius - sole[2, 3]
        return q

    return make


# -- the viewer's tests (test_web_app, test_web_browser) -------------------------------------


@pytest.fixture(scope="module")
def solver(caged_scene):
    """A StanceSolver of the caged scene, one per module (modules may define their own)."""
    from ik import StanceSolver

    return StanceSolver(caged_scene)


@pytest.fixture(scope="module")
def plan_file(caged_scene, solver, tmp_path_factory):
    """The hand-built test plan (tests/web_plan_fixture.py) saved as a rung.plan/1 file."""
    from planner import save_plan
    from tests.web_plan_fixture import fixture_plan

    path = tmp_path_factory.mktemp("plan") / "fixture_plan.json"
    save_plan(fixture_plan(caged_scene, solver), path)
    return path


@pytest.fixture()
def server():
    """A viser server on a free loopback port, stopped after the test."""
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()
