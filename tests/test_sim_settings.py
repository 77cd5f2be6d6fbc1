"""The one declared settings object: validated, fully printed, and used by the verdict."""

import dataclasses

import pytest

from sim.errors import SimInputError
from sim.hold import _reason
from sim.report import physics_section
from sim.settings import SimSettings


def test_every_setting_is_described_with_a_reason():
    settings = SimSettings()
    described = [name for name, _, _ in settings.describe()]
    assert described == [field.name for field in dataclasses.fields(SimSettings)]
    assert all(reason for _, _, reason in settings.describe())


def test_report_section_prints_every_setting_and_the_engine_friction():
    text = physics_section(SimSettings(slip_distance=0.03), {"ground": 0.4, "rungs": 0.55})
    for field in dataclasses.fields(SimSettings):
        assert f"| {field.name} |" in text
    assert "| slip_distance | 3 cm |" in text
    assert "| friction (rungs) | 0.55 |" in text and "| friction (ground) | 0.4 |" in text


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("time_step", 0.0),
        ("slip_distance", -0.01),
        ("lost_after", float("nan")),
        ("solver_iterations", 0),
        ("finger_squeeze", -1.0),
        ("drift_limit", True),
    ],
)
def test_bad_settings_name_the_field(field, value):
    with pytest.raises(SimInputError, match=f"SimSettings.{field}"):
        SimSettings(**{field: value})


def test_fall_limit_below_drift_limit_is_refused():
    with pytest.raises(SimInputError, match="fall_limit"):
        SimSettings(drift_limit=0.1, fall_limit=0.05)


def test_a_slipped_pad_is_reported_not_held():
    settings = SimSettings()
    text = _reason(False, 0.01, None, {}, {"left_hand": 0.031}, settings)
    assert text.startswith("slipped:") and "left_hand 3.1 cm" in text and "2 cm" in text
    assert _reason(False, 0.2, 0.5, {"left_hand": 0.4}, {}, settings).startswith("fell:")
    assert _reason(True, 0.004, None, {}, {}, settings).startswith("held:")
