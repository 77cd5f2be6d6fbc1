"""One wording for bad input in every layer: a sample of bad inputs to stability, scenes and
ik each raises a :class:`stability.InputError` that carries ``.field``, ``.value`` and
``.expected`` and reads ``[<source>: ]<field> = <value>: expected <expected>``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ik import CandidateSpec, IKOptions, StanceSolver, default_candidates
from ik.candidates import ScoreTerms
from ik.solution import LimbError
from scenes import Effector, OnRung, Shape, Stance
from scenes.holds import Rung
from scenes.humanoid import HumanoidParameters
from stability import Contact, ConvexPolygon, InputError, Verdict, com_region, evaluate
from stability.errors import field_message, shown
from stability.examples import ladder_stance
from stability.stance_file import parse_stance

FOOT = {"position": [0, 0, 0], "normal": [0, 0, 1], "mu": 0.5, "max_force": 500.0,
        "effector": "left_foot"}


def _contact(**change):
    return Contact(**{**FOOT, **change})


def _stance_data(**change):
    return {"mass": 40.0, "com": [0, 0, 1], "contacts": [dict(FOOT)], **change}


# (label, call(fixtures) -> raises, field, value, expected prefix, source)
CASES = [
    # stability
    ("Contact.normal", lambda f: _contact(normal=[0, 0, 0]),
     "Contact.normal", [0.0, 0.0, 0.0], "a non-zero vector", None),
    ("Contact.effector", lambda f: _contact(effector=""),
     "Contact.effector", "", "a non-empty string", None),
    ("Contact.mu", lambda f: _contact(mu=-1),
     "Contact.mu", -1.0, "a number >= 0", None),
    ("Verdict.stable", lambda f: Verdict(stable=True, strength_ratio=2.0, method="lp"),
     "Verdict.stable", True, "False for strength_ratio = 2.0", None),
    ("Verdict.strength_ratio", lambda f: Verdict(stable=False, strength_ratio=-1.0,
                                                 method="lp"),
     "Verdict.strength_ratio", -1.0, "a number >= 0 or inf", None),
    ("ConvexPolygon.vertices", lambda f: ConvexPolygon(np.zeros((0, 2))),
     "ConvexPolygon.vertices", [], "at least one vertex", None),
    ("com_region gravity", lambda f: com_region(ladder_stance(1), 40.0, gravity=[0, 0, 0]),
     "gravity", [0.0, 0.0, 0.0], "a non-zero vector", None),
    ("evaluate mass", lambda f: evaluate([_contact()], [0, 0, 1], -2.0),
     "mass", -2.0, "a number > 0", None),
    ("stance file contact", lambda f: parse_stance(
        _stance_data(contacts=[{**FOOT, "mu": "high"}]), source="s.json"),
     "contacts[0].mu", "high", "a number", "s.json"),
    ("stance file top level", lambda f: parse_stance([1], source="s.json"),
     "top level", [1], "a JSON object", "s.json"),
    # scenes
    ("Shape.size", lambda f: Shape.box(0.1, 0.0, 0.1),
     "Shape.size", (0.1, 0.0, 0.1), "3 finite lengths > 0 [m]", None),
    ("Shape.kind", lambda f: Shape("cone"),
     "Shape.kind", "cone", "one of box, cylinder, capsule, sphere", None),
    ("OnRung.index", lambda f: OnRung(0), "OnRung.index", 0, "an integer >= 1", None),
    ("OnRung.along", lambda f: OnRung(2, math.nan), "OnRung.along", math.nan,
     "a finite number", None),
    ("Stance.left_hand", lambda f: Stance(left_hand=3),
     "Stance.left_hand", 3, "an OnRung, an OnGround or None", None),
    ("Stance.hold_of", lambda f: Stance().hold_of("tail"),
     "limb", "tail", "one of left_hand, right_hand, left_foot, right_foot", None),
    ("Effector.parse", lambda f: Effector.parse("left_foot_fingers"),
     "effector", "left_foot_fingers", "a limb (left_hand", None),
    ("Rung.mu", lambda f: Rung(1, "rung_1", [0, 0, 0], [0, 1, 0], 0.02, 0.2, -0.1),
     "rung_1.mu", -0.1, "a number >= 0", None),
    ("HumanoidParameters.pad_mass", lambda f: HumanoidParameters(pad_mass=5.0),
     "HumanoidParameters.pad_mass", 5.0, "a mass below foot_mass and hand_mass", None),
    ("configuration", lambda f: f("humanoid").check_configuration(np.zeros(3)),
     "configuration", [0.0, 0.0, 0.0], "an array of shape", None),
    ("force limit scale", lambda f: f("caged_scene").force_limits.scaled(finger=0),
     "finger scale", 0, "a number > 0 [-]", None),
    ("rung shift", lambda f: f("caged_scene").parse_stance("left_hand=6@0.7"),
     "rung 6 along", 0.7, "a shift along the rung within", None),
    ("Scene.rung", lambda f: f("caged_scene").rung(13),
     "rung", 13, "a rung number in 1..12", None),
    ("Scene.hold", lambda f: f("flat_scene").hold(OnRung(1)),
     "rung", 1, "no rung (this scene has no ladder)", None),
    ("collision margin", lambda f: f("caged_scene").prepared_checker().is_collision_free(
        f("caged_scene").standing_configuration(), margin=-0.1),
     "collision margin", -0.1, "a finite number >= 0 [m]", None),
    # ik
    ("CandidateSpec.grasp_height", lambda f: CandidateSpec(0, 0.3, math.inf, 0.5, 0.0),
     "CandidateSpec.grasp_height", math.inf, "a finite number", None),
    ("ScoreTerms.clearance", lambda f: ScoreTerms(0.5, math.nan, 0.1, True),
     "ScoreTerms.clearance", math.nan, "a finite number", None),
    ("IKOptions.reach", lambda f: IKOptions(reach=3),
     "IKOptions.reach", 3, "an ik.ReachOptions", None),
    ("LimbError.position", lambda f: LimbError("left_hand", "6", -1.0, 0.0),
     "LimbError.position (left_hand)", -1.0, "a distance >= 0 [m]", None),
    ("candidate count", lambda f: default_candidates(0, IKOptions()),
     "candidate count", 0, "an integer >= 1", None),
    ("solver options", lambda f: StanceSolver(f("caged_scene"), options="fast"),
     "options", "fast", "an ik.IKOptions or None", None),
]


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


@pytest.mark.parametrize(("label", "call", "field", "value", "expected", "source"), CASES,
                         ids=[case[0] for case in CASES])
def test_bad_input_names_field_value_and_expectation(request, label, call, field, value,
                                                     expected, source):
    with pytest.raises(InputError) as info:
        call(request.getfixturevalue)
    error = info.value
    assert error.field == field
    assert _same(error.value, value), (error.value, value)
    assert error.expected.startswith(expected), error.expected
    assert error.source == source
    # the one wording, built independently of field_message here
    prefix = f"{source}: " if source else ""
    assert str(error) == f"{prefix}{field} = {shown(error.value)}: expected {error.expected}"
    assert str(error) == field_message(error.field, error.value, error.expected, error.source)
