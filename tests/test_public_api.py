"""Every package lists its public API in __all__, and every listed name resolves."""

import importlib

import pytest

PACKAGES = ["stability", "scenes", "ik", "planner", "sim", "web", "rung"]


@pytest.mark.parametrize("package", PACKAGES)
def test_all_names_resolve(package):
    module = importlib.import_module(package)
    assert isinstance(module.__all__, list | tuple)
    for name in module.__all__:
        assert hasattr(module, name), f"{package}.{name} is in __all__ but missing"


def test_stability_imports_no_robotics_stack():
    """stability/ must stay importable alone: no simulator, robot model or viewer."""
    import subprocess
    import sys

    code = (
        "import sys, stability; "
        "bad = [m for m in ('pinocchio', 'pybullet', 'viser', 'placo', 'ompl', 'coal', "
        "'scenes') if m in sys.modules]; print(bad)"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "[]"


@pytest.mark.parametrize("package, name", [
    ("stability", "StabilityError"), ("scenes", "ScenesError"), ("ik", "IKError"),
    ("planner", "PlannerError"), ("sim", "SimError"), ("web", "WebError"),
])
def test_each_layer_exports_its_base_error(package, name):
    """The README's Layout section names each layer's base error; each is exported by its
    package."""
    error = getattr(importlib.import_module(package), name)
    assert issubclass(error, Exception)
    assert name in importlib.import_module(package).__all__


def test_sim_exports_its_physics_settings():
    """The README refers to the physics settings as ``sim.SimSettings``."""
    import sim
    from sim.settings import SimSettings

    assert sim.SimSettings is SimSettings
