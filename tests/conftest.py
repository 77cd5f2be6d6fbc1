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
