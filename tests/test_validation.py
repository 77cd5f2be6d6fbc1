"""The one validation helper (stability.validation): wording, attributes, bounds."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from ik.errors import IKInputError
from scenes.errors import SceneConfigError
from scenes.validation import FieldError as SceneFieldError
from scenes.validation import require as scene_require
from sim.errors import PoseFileError
from stability import Contact, StabilityInputError, evaluate
from stability.errors import FieldError, InputError, field_message
from stability.validation import (
    friction_coefficient,
    point,
    positive,
    real,
    relocated,
    require,
    robot_mass,
    vector,
    whole,
)


def test_one_wording_with_the_field_value_and_expectation():
    assert field_message("ladder.rung_spacing", 100.0, "a number in (0.15, 0.6] [m]") == (
        "ladder.rung_spacing = 100.0: expected a number in (0.15, 0.6] [m]"
    )
    assert field_message("mass", "heavy", "a number", source="stance.json") == (
        "stance.json: mass = 'heavy': expected a number"
    )


def test_long_values_are_shortened_in_messages():
    text = field_message("q", list(range(10_000)), "a list of 46 numbers")
    assert text == "q = [0, 1, 2, 3, 4, 5, 6, 7, ...]: expected a list of 46 numbers"


@pytest.mark.parametrize(
    ("call", "message", "field", "value"),
    [
        (lambda: positive("mass", 0.0), "mass = 0.0: expected a number > 0", "mass", 0.0),
        (lambda: positive("mass", float("nan")), "mass = nan: expected a finite number", "mass",
         None),  # nan != nan: the value is not compared
        (lambda: real("mu", "0.4"), "mu = '0.4': expected a number", "mu", "0.4"),
        (lambda: whole("edges", 2.5, minimum=3), "edges = 2.5: expected an integer", "edges", 2.5),
        (lambda: whole("edges", 2, minimum=3), "edges = 2: expected an integer >= 3", "edges", 2),
        (lambda: whole("n", 65, minimum=3, maximum=64), "n = 65: expected an integer <= 64", "n",
         65),
        (lambda: vector("com", [0, 0]), "com = [0, 0]: expected an array of shape (3,)", "com",
         [0, 0]),
        (lambda: vector("com", [0, float("inf"), 0]),
         "com = [0.0, inf, 0.0]: expected finite numbers", "com", [0.0, float("inf"), 0.0]),
        (lambda: vector("n", [1e308, 1e308, 0]),
         "n = [1e+308, 1e+308, 0.0]: expected numbers within +-1e+09", "n", [1e308, 1e308, 0.0]),
        (lambda: point("com", [2e4, 0, 0]),
         "com = [20000.0, 0.0, 0.0]: expected numbers within +-10000 m", "com", [2e4, 0.0, 0.0]),
        (lambda: robot_mass("mass", 1e308),
         "mass = 1e+308: expected a mass of at most 1e+05 kg (100 t, heavier than any legged "
         "machine)", "mass", 1e308),
        (lambda: friction_coefficient("mu", 1e308),
         "mu = 1e+308: expected a coefficient of at most 10 (dry friction stays below about 2)",
         "mu", 1e308),
    ],
)
def test_helpers_raise_field_errors_that_carry_their_diagnostics(call, message, field, value):
    with pytest.raises(StabilityInputError) as info:
        call()
    error = info.value
    if message is not None:
        assert str(error) == message
    assert isinstance(error, InputError) and isinstance(error, ValueError)
    assert error.field == field and error.key == field
    if value is not None:
        assert error.value == value
    assert error.expected and str(error).endswith(f": expected {error.expected}")


def test_an_int_too_large_for_a_double_is_refused_not_an_overflow():
    with pytest.raises(StabilityInputError) as info:
        real("f", 10**400)
    assert str(info.value).startswith("f = ") and "expected a finite number" in str(info.value)


def test_each_layer_passes_its_own_error_class():
    with pytest.raises(IKInputError) as info:
        require(False, "IKOptions.dt", 0, "a number > 0 [s]", error=IKInputError)
    assert str(info.value) == "IKOptions.dt = 0: expected a number > 0 [s]"
    with pytest.raises(PoseFileError) as info:
        vector("base", [0] * 6, size=7, error=PoseFileError)
    assert info.value.field == "base"
    with pytest.raises(SceneFieldError) as info:
        scene_require(False, "rung_count", 0, "an integer >= 1")
    assert info.value.key == "rung_count" and info.value.expected == "an integer >= 1"


def test_relocated_names_the_source_and_keeps_the_field():
    error = StabilityInputError.for_field("mass", -1, "a number > 0")
    moved = relocated(error, SceneConfigError, "scene.toml")
    assert isinstance(moved, SceneConfigError)
    assert str(moved) == "scene.toml: mass = -1: expected a number > 0"
    assert (moved.field, moved.value, moved.expected, moved.source) == (
        "mass", -1, "a number > 0", "scene.toml")
    plain = relocated(StabilityInputError("no limb holds anything"), PoseFileError, "p.json")
    assert str(plain) == "p.json: no limb holds anything" and plain.field is None


def test_field_errors_survive_a_process_pool():
    for error in (
        FieldError("a.b", 3, "a number > 5", source="f.toml"),
        SceneFieldError("rung_count", 0, "an integer >= 1"),
        StabilityInputError.for_field("mass", 0.0, "a number > 0"),
    ):
        copy = pickle.loads(pickle.dumps(error))
        assert type(copy) is type(error) and str(copy) == str(error)
        assert (copy.field, copy.value, copy.expected) == (error.field, error.value,
                                                           error.expected)


def test_bounds_reach_the_public_api():
    """1e308 masses, positions and friction, and overflowing normals, are refused by
    stability's public entry points instead of giving NaN ratios or zero normals."""
    fields = {"position": [0, 0, 0], "normal": [0, 0, 1], "mu": 0.4, "max_force": 100.0,
              "effector": "left_foot"}
    for key, value, message in [
        ("normal", [1e308, 1e308, 0.0],
         "Contact.normal = [1e+308, 1e+308, 0.0]: expected numbers within +-1e+09"),
        ("position", [1e308, 0.0, 0.0],
         "Contact.position = [1e+308, 0.0, 0.0]: expected numbers within +-10000 m"),
        ("mu", 1e308, "Contact.mu = 1e+308: expected a coefficient of at most 10 (dry friction "
         "stays below about 2)"),
    ]:
        with pytest.raises(StabilityInputError) as info:
            Contact(**{**fields, key: value})
        assert str(info.value) == message
    contacts = [Contact(**{**fields, "position": [x, y, 0.0], "max_force": 1000.0})
                for x in (-0.1, 0.1) for y in (-0.1, 0.1)]
    with pytest.raises(StabilityInputError, match=r"^mass = 1e\+308: expected a mass of at most"):
        evaluate(contacts, [0, 0, 1], 1e308)
    with pytest.raises(StabilityInputError, match=r"^com = \[1e\+308, 0.0, 0.0\]: expected"):
        evaluate(contacts, [1e308, 0, 0], 50.0)
    verdict = evaluate(contacts, [0, 0, 1], 50.0)  # the bounds leave ordinary stances alone
    assert verdict.stable and np.isfinite(verdict.strength_ratio)


def test_pyramid_edges_are_bounded():
    """10,000,000 edges allocated 8.7 GB; now any count above 64 is refused at once."""
    from stability.pyramid import check_edges

    assert check_edges(64) == 64
    with pytest.raises(StabilityInputError) as info:
        check_edges(10_000_000)
    assert str(info.value) == (
        "edges = 10000000: expected an integer in [3, 64] (sides of the friction pyramid; 64 "
        "follow the cone within 0.2 %)"
    )
    assert info.value.field == "edges"
