"""stability/ is a library of its own: its declared core dependencies are all it loads."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
CORE = {"numpy", "scipy", "daqp"}
STACK = {"placo", "pinocchio", "coal", "hppfcl", "ompl", "pybullet", "viser", "yourdfpy"}

LOADED = """
import json, sys
before = set(sys.modules)
import stability
print(json.dumps(sorted({m.split('.')[0] for m in set(sys.modules) - before})))
"""


def _requirement_name(text: str) -> str:
    for stop in "<>=!~;[ ":
        text = text.split(stop)[0]
    return text.strip().lower()


def test_core_dependencies_are_the_estimators():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert {_requirement_name(r) for r in project["dependencies"]} == CORE
    extras = project["optional-dependencies"]
    assert {"robot", "plan", "sim", "web", "all", "dev"} <= set(extras)


def test_stability_loads_only_its_core_dependencies():
    result = subprocess.run([sys.executable, "-c", LOADED], capture_output=True, text=True,
                            check=True, cwd=ROOT)
    loaded = set(json.loads(result.stdout))
    assert not (loaded & STACK), f"stability loaded {sorted(loaded & STACK)}"
    upper = {"rung", "scenes", "ik", "planner", "sim", "web"}
    assert not (loaded & upper), f"stability imports the layers above it: {sorted(loaded & upper)}"
    assert CORE - {"scipy"} <= loaded  # numpy and daqp at import; scipy when an LP falls back


def test_constraints_pin_every_declared_dependency():
    pinned = {}
    for line in (ROOT / "constraints.txt").read_text(encoding="utf-8").splitlines():
        if line and not line.startswith("#"):
            name, _, version = line.partition("==")
            pinned[name.strip().lower().replace("_", "-")] = version
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    declared = [*project["dependencies"],
                *(r for extra in project["optional-dependencies"].values() for r in extra)]
    for requirement in declared:
        name = _requirement_name(requirement).replace("_", "-")
        if name == "rung" or "python_version < '3.11'" in requirement:
            continue
        assert name in pinned, f"{name} is declared in pyproject.toml but not in constraints.txt"
