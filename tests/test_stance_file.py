import json
from pathlib import Path

import pytest

from stability import Contact
from stability.stance_file import StanceFileError, load_stance_file, parse_stance
from tests.test_lp import reference_ratio

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ladder_four_point.json"


def example_data():
    return json.loads(EXAMPLE.read_text())


def test_example_matches_an_independent_lp():
    """The example (the paper's Eq 5 grip model in 3D): the file's lp ratio equals an LP
    written independently over the JSON data, and the hull rejects what lp accepts."""
    stance = load_stance_file(EXAMPLE)
    data = example_data()
    contacts = [Contact(**entry) for entry in data["contacts"]]
    expected = reference_ratio(contacts, data["com"], data["mass"], data["effector_limits"])
    verdict = stance.evaluate("lp")
    assert verdict.strength_ratio == pytest.approx(expected, rel=1e-6)
    assert verdict.stable and 0.5 < expected < 0.65
    assert not stance.evaluate("hull").stable


def test_misspelt_effector_limit_is_an_error_with_a_suggestion():
    data = mutate(lambda d: d.update(effector_limits={"left_hnd": 117.72, "right_hand": 117.72}))
    expected = r"stance.json: .*'left_hnd'.*did you mean 'left_hand'"
    with pytest.raises(StanceFileError, match=expected):
        parse_stance(data, source="stance.json")
    unrelated = mutate(lambda d: d.update(effector_limits={"tail": 10.0}))
    with pytest.raises(StanceFileError, match="'tail'") as info:
        parse_stance(unrelated, source="stance.json")
    assert "did you mean" not in str(info.value)


def mutate(change):
    data = example_data()
    change(data)
    return data


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.pop("mass"), "missing required field 'mass'"),
        (lambda d: d.update(mass="heavy"), "mass = 'heavy': expected a number"),
        (lambda d: d.update(com=[0, 0]), r"com = \[0, 0\]: expected an array of shape \(3,\)"),
        (lambda d: d.update(contacts=[]), r"contacts = \[\]: expected a non-empty list"),
        (
            lambda d: d["contacts"][2].update(normal=[0, 0, 0]),
            r"stance.json: contacts\[2\].normal = \[0.0, 0.0, 0.0\]: expected a non-zero vector",
        ),
        (lambda d: d["contacts"][1].pop("mu"), r"contacts\[1\] is missing mu"),
        (lambda d: d["contacts"][0].update(force=3), r"contacts\[0\] has unknown field"),
        (lambda d: d.update(efector_limits={}), "did you mean 'effector_limits'"),
        (lambda d: d.update(effector_limits=[1]), r"effector_limits = \[1\]: expected an object"),
        (
            lambda d: d.update(effector_limits={"left_hand": 0}),
            r"effector_limits\['left_hand'\] = 0.0: expected a number > 0",
        ),
        (lambda d: d.update(edges=2), "edges"),
    ],
)
def test_malformed_fields_are_named(change, message):
    with pytest.raises(StanceFileError, match=message):
        parse_stance(mutate(change), source="stance.json")


def test_extra_fields_of_a_pose_candidate_are_ignored():
    data = mutate(lambda d: d.update(q=[0.0] * 5, joint_names=["a"] * 5, rank=1))
    assert len(parse_stance(data).contacts) == len(data["contacts"])


def test_unreadable_files(tmp_path):
    with pytest.raises(StanceFileError, match="cannot read the file"):
        load_stance_file(tmp_path / "missing.json")
    broken = tmp_path / "broken.json"
    broken.write_text('{"mass": 48,\n "com": [0, 0, }')
    with pytest.raises(StanceFileError, match="not valid JSON at line 2"):
        load_stance_file(broken)
    listed = tmp_path / "list.json"
    listed.write_text("[1, 2]")
    top = r"list.json: top level = \[1, 2\]: expected a JSON object"
    with pytest.raises(StanceFileError, match=top):
        load_stance_file(listed)


@pytest.mark.parametrize(
    ("change", "field", "value", "expected"),
    [
        (lambda d: d.update(mass=-1), "mass", -1.0, "a number > 0"),
        (lambda d: d["contacts"][1].update(mu=-0.2), "contacts[1].mu", -0.2, "a number >= 0"),
        (lambda d: d["contacts"][0].update(effector=""), "contacts[0].effector", "",
         "a non-empty string"),
        (lambda d: d.update(effector_limits={"left_hand": 0}), "effector_limits['left_hand']",
         0.0, "a number > 0"),
        (lambda d: d.update(contacts={}), "contacts", {}, "a non-empty list of contact objects"),
    ],
)
def test_wrapped_errors_keep_their_field(change, field, value, expected):
    """A field error from inside the stance keeps its field (as its path in the file), value
    and expectation when the reader names the file."""
    with pytest.raises(StanceFileError) as info:
        parse_stance(mutate(change), source="stance.json")
    error = info.value
    assert (error.field, error.value, error.expected, error.source) == (
        field, value, expected, "stance.json")
    assert str(error) == f"stance.json: {field} = {value!r}: expected {expected}"


def test_a_misspelt_limit_keeps_its_field_and_suggestion():
    data = mutate(lambda d: d.update(effector_limits={"left_hnd": 117.72}))
    with pytest.raises(StanceFileError, match="did you mean 'left_hand'") as info:
        parse_stance(data, source="stance.json")
    assert info.value.field == "effector_limits['left_hnd']"
    assert info.value.value == "left_hnd"
    assert "left_hand" in info.value.expected
