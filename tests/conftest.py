"""Session fixtures: scenes are expensive to build (about 1 s each), so tests share them."""

from __future__ import annotations

import pytest

from scenes import Robot, Scene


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
