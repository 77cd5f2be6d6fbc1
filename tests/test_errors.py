"""Errors: each layer's base error lives in that layer, bad input of every layer is a
stability.InputError, and the command line maps them to exit codes 2 and 3."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

from stability.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("stability", "scenes", "ik", "planner", "sim", "web")

# (module, class name, is bad input)
CLASSES = [
    ("stability.errors", "StabilityError", False),
    ("stability.errors", "StabilityInputError", True),
    ("stability.errors", "UnknownMethodError", True),
    ("stability.errors", "TooManyVerticesError", False),
    ("stability.errors", "NotApplicableError", False),
    ("stability.stance_file", "StanceFileError", True),
    ("scenes.errors", "ScenesError", False),
    ("scenes.errors", "SceneConfigError", True),
    ("scenes.errors", "RobotFileError", True),
    ("scenes.errors", "UnknownFrameError", True),
    ("scenes.errors", "StanceError", True),
    ("scenes.errors", "ConfigurationError", True),
    ("scenes.errors", "ContactExtractionError", False),
    ("scenes.validation", "FieldError", True),
    ("ik.errors", "IKError", False),
    ("ik.errors", "IKInputError", True),
    ("ik.errors", "IKSolverError", False),
    ("sim.errors", "SimError", False),
    ("sim.errors", "SimInputError", True),
    ("sim.errors", "PoseFileError", True),
    ("planner.errors", "PlannerError", False),
    ("planner.errors", "PlannerInputError", True),
    ("web.errors", "WebError", False),
    ("web.errors", "ViewerInputError", True),
]


@pytest.mark.parametrize(("module", "name", "bad_input"), CLASSES)
def test_input_errors_share_one_marker(module, name, bad_input):
    cls = getattr(importlib.import_module(module), name)
    assert issubclass(cls, InputError) is bad_input
    layer = module.split(".")[0]
    assert all(base.__module__.split(".")[0] in (layer, "stability", "builtins")
               for base in cls.__mro__), "a layer's error derives only from its layer or below"


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


@pytest.mark.parametrize("layer", LAYERS)
def test_no_layer_below_the_cli_imports_rung(layer):
    offenders = []
    for path in sorted((ROOT / layer).rglob("*.py")):
        if any(name == "rung" or name.startswith("rung.") for name in _imports(path)):
            offenders.append(str(path.relative_to(ROOT)))
    assert offenders == []


def _run_with(monkeypatch, error: BaseException, verbose: bool = False):
    import rung.cli.check as check
    from rung.cli import main

    def failing(args):
        raise error

    monkeypatch.setattr(check, "run", failing)
    return main((["-v"] if verbose else []) + ["check", "whatever.json"])


def test_cli_exits_2_for_bad_input_of_any_layer(monkeypatch, capsys):
    from scenes.errors import StanceError

    assert _run_with(monkeypatch, StanceError("unknown limb 'left_paw'")) == 2
    assert capsys.readouterr().err == "rung check: error: unknown limb 'left_paw'\n"


def test_cli_exits_3_for_an_internal_failure(monkeypatch, capsys):
    from ik.errors import IKSolverError

    assert _run_with(monkeypatch, IKSolverError("placo: infeasible QP at step 12")) == 3
    assert capsys.readouterr().err == (
        "rung check: failed: placo: infeasible QP at step 12\n"
        "(run with -v for the traceback)\n"
    )


def test_cli_exits_3_without_a_traceback_for_a_foreign_error(monkeypatch, capsys):
    assert _run_with(monkeypatch, ZeroDivisionError("float division by zero")) == 3
    err = capsys.readouterr().err
    assert err.startswith("rung check: internal error (ZeroDivisionError): float division")
    assert "Traceback" not in err
    assert _run_with(monkeypatch, ZeroDivisionError("float division by zero"), True) == 3
    assert "Traceback" in capsys.readouterr().err
