import numpy as np
import pytest

from stability import Contact, StabilityInputError


def test_normal_is_normalised_and_arrays_are_read_only():
    contact = Contact([0, 0, 0], [0, 0, 2.0], 0.5, 100.0, "left_foot")
    np.testing.assert_allclose(contact.normal, [0, 0, 1])
    with pytest.raises(ValueError):
        contact.position[0] = 1.0


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("position", [0, 0], r"Contact.position = \[0, 0\]: expected an array of shape \(3,\)"),
        ("position", [0, float("nan"), 0],
         r"Contact.position = \[0.0, nan, 0.0\]: expected finite numbers"),
        ("position", "here", r"Contact.position = 'here': expected an array of shape \(3,\)"),
        ("normal", [0, 0, 0], r"Contact.normal = \[0.0, 0.0, 0.0\]: expected a non-zero vector"),
        ("normal", [[0, 0, 1]],
         r"Contact.normal = \[\[0, 0, 1\]\]: expected an array of shape \(3,\)"),
        ("mu", -0.1, "Contact.mu = -0.1: expected a number >= 0"),
        ("mu", float("nan"), "Contact.mu = nan: expected a finite number"),
        ("mu", "0.4", "Contact.mu = '0.4': expected a number"),
        ("max_force", 0.0, "Contact.max_force = 0.0: expected a number > 0"),
        ("max_force", -5, "Contact.max_force = -5.0: expected a number > 0"),
        ("max_force", float("inf"), "Contact.max_force = inf: expected a finite number"),
        ("effector", "", "Contact.effector = '': expected a non-empty string"),
        ("effector", 3, "Contact.effector = 3: expected a non-empty string"),
    ],
)
def test_invalid_fields_are_named(field, value, message):
    fields = {
        "position": [0, 0, 0],
        "normal": [0, 0, 1],
        "mu": 0.4,
        "max_force": 100.0,
        "effector": "left_foot",
    }
    fields[field] = value
    with pytest.raises(StabilityInputError, match=message):
        Contact(**fields)


def test_to_dict_round_trips():
    contact = Contact([1, 2, 3], [0, 1, 0], 0.3, 50.0, "left_hand")
    again = Contact(**contact.to_dict())
    np.testing.assert_array_equal(again.position, contact.position)
    np.testing.assert_array_equal(again.normal, contact.normal)
    assert (again.mu, again.max_force, again.effector) == (0.3, 50.0, "left_hand")
