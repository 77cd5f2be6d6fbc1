"""The accuracy study: its draws, its verdict counting and its predictions, each checked
against something computed independently of the code under test."""

import math

import numpy as np
import pytest

from scenes import GRAVITY
from sim.accuracy import (
    AccuracyConfig,
    confusion,
    draw_trials,
    predict,
    run_accuracy,
    with_friction,
    without_cage,
    wrong_verdicts,
)
from sim.errors import SimInputError
from tests.force_lp import least_scale


def _trial(index, kind, held, ratio, ladder=None):
    return {
        "index": index,
        "kind": kind,
        "ladder": ladder,
        "stance": None,
        "held": held,
        "ratios": {m: ratio for m in ("lp", "minkowski", "hull", "cone")},
        "reason": "",
        "grip": 1.0,
        "mu": 0.4,
        "load": None,
        "released_ratio": math.nan,
        "torque_usage": {},
        "max_friction_ratio": None,
    }


def test_confusion_of_hand_counted_trials():
    """Eight trials whose verdicts were counted by hand."""
    trials = [
        _trial(0, "flat", True, 0.5),  # tp
        _trial(1, "flat", False, 0.5),  # fp
        _trial(2, "flat", False, 3.0),  # tn
        _trial(3, "ladder", True, math.inf, "caged"),  # fn
        _trial(4, "ladder", False, 1.0, "caged"),  # fp (1.0 is stable)
        _trial(5, "ladder", True, 1.0 + 1e-9, "open"),  # fn
        _trial(6, "ladder", True, math.nan, "open"),  # refused
        _trial(7, "ladder", False, math.inf, "open"),  # tn
    ]
    table = confusion(trials)["lp"]
    assert table["all"] == {
        "trials": 8,
        "tp": 1,
        "fp": 2,
        "tn": 2,
        "fn": 2,
        "refused": 1,
        "accuracy": 3 / 7,
    }
    assert table["flat"] == {
        "trials": 3,
        "tp": 1,
        "fp": 1,
        "tn": 1,
        "fn": 0,
        "refused": 0,
        "accuracy": 2 / 3,
    }
    assert table["caged"] == {
        "trials": 2,
        "tp": 0,
        "fp": 1,
        "tn": 0,
        "fn": 1,
        "refused": 0,
        "accuracy": 0.0,
    }
    assert table["open"]["refused"] == 1 and table["open"]["tn"] == 1
    wrong = wrong_verdicts(trials)["lp"]
    assert [w["index"] for w in wrong] == [1, 3, 4, 5]
    margins = {w["index"]: w["margin"] for w in wrong}
    assert margins[1] == pytest.approx(-0.5) and margins[3] == "inf"
    assert margins[4] == 0.0 and margins[5] == pytest.approx(1e-9)


def test_draws_follow_the_declared_distributions():
    """200 ladder draws: every value within its declared range, both ladders, three- and
    four-point stances, and the same draws for the same seed."""
    config = AccuracyConfig(flat_trials=10, ladder_trials=200)

    class FakeScene:
        class robot:
            mass = 50.0

    poses = [
        {"ladder": ladder, "stance": stance, "candidate": 0, "q": np.zeros(3)}
        for ladder in config.ladders
        for stance in config.ladder_stances
    ]
    drawn = draw_trials(FakeScene, config, poses)
    ladder = [t for t in drawn if t["kind"] == "ladder"]
    flat = [t for t in drawn if t["kind"] == "flat"]
    assert len(ladder) == 200 and len(flat) == 10
    for t in ladder:
        assert config.grip_range[0] <= t["grip"] <= config.grip_range[1]
        assert config.friction_range[0] <= t["mu"] <= config.friction_range[1]
        x, y, z = t["load"]
        assert -config.load_backward[1] <= x <= -config.load_backward[0]
        assert config.load_lateral[0] <= y <= config.load_lateral[1]
        assert config.load_vertical[0] <= z <= config.load_vertical[1]
        np.testing.assert_allclose(t["force"], np.asarray(t["load"]) * 50.0 * GRAVITY)
    for t in flat:
        assert config.lean_range[0] <= t["lean"] <= config.lean_range[1]
        assert config.arms_range[0] <= t["arms"] <= config.arms_range[1]
    assert {t["ladder"] for t in ladder} == {"caged", "open"}
    sizes = {len(t["stance"].split(",")) for t in ladder}
    assert sizes == {3, 4}
    again = draw_trials(FakeScene, config, poses)
    assert [t["grip"] for t in again] == [t["grip"] for t in drawn]
    mus = np.array([t["mu"] for t in ladder])
    assert mus.min() < 0.35 and mus.max() > 0.55  # the range is covered, not one value


def test_config_errors_name_the_field():
    with pytest.raises(SimInputError, match="friction_range"):
        AccuracyConfig(friction_range=(0.6, 0.3))
    with pytest.raises(SimInputError, match="ladders"):
        AccuracyConfig(ladders=("indoor",))
    assert AccuracyConfig().ladder_trials >= 200


def test_scene_variants(caged_scene):
    config = with_friction(caged_scene.config, 0.55)
    assert config.friction.rungs == 0.55 and config.friction.ground == 0.55
    assert caged_scene.config.cage.enabled and not without_cage(caged_scene.config).cage.enabled


def test_prediction_matches_an_independent_lp(caged_scene):
    """predict() with a grip scale and a pelvis force, against the independent LP."""
    from ik import StanceSolver

    stance = caged_scene.parse_stance("left_hand=6,right_hand=6,left_foot=2")
    solution = StanceSolver(caged_scene).candidates(stance, 1)[0]
    assert solution.success, solution.reason
    q = solution.q
    force = np.array([-0.3, 0.1, 0.2]) * caged_scene.robot.mass * GRAVITY
    ratios = predict(caged_scene, q, stance, 0.4, force)
    com = caged_scene.center_of_mass(q)
    wrench = np.r_[force, np.cross(q[:3] - com, force)]
    contacts = caged_scene.contacts(q, stance)
    scaled = [
        type(c)(
            c.position,
            c.normal,
            c.mu,
            c.max_force * (0.4 if c.effector.endswith("_fingers") else 1.0),
            c.effector,
        )
        for c in contacts
    ]
    limits = {
        e: v * (0.4 if e.endswith("_fingers") else 1.0)
        for e, v in caged_scene.effector_limits(stance).items()
    }
    expected = least_scale(scaled, limits, com, caged_scene.robot.mass, (0, 0, -GRAVITY), wrench)
    assert ratios["lp"] == pytest.approx(expected, rel=1e-4, abs=1e-7)
    assert ratios["hull"] >= ratios["lp"] * (1 - 1e-6)  # nested sets


@pytest.mark.slow
def test_quick_run_is_the_same_for_any_worker_count(caged_scene, flat_scene):
    config = AccuracyConfig(
        flat_trials=1,
        ladder_trials=2,
        candidates=1,
        hold_time=0.5,
        ladder_stances=AccuracyConfig().ladder_stances[:1],
    )
    one = run_accuracy(caged_scene, flat_scene, config=config, workers=1)
    two = run_accuracy(caged_scene, flat_scene, config=config, workers=2)
    for a, b in zip(one.data["trials"], two.data["trials"], strict=True):
        assert a["held"] == b["held"] and a["reason"] == b["reason"]
        # the physics is bit-identical; an LP solve in another process may differ in the
        # last bits
        for method, ratio in a["ratios"].items():
            other = b["ratios"][method]
            if isinstance(ratio, float):
                assert other == pytest.approx(ratio, rel=1e-9, abs=1e-12)
            else:
                assert other == ratio
        assert a["final_drift"] == b["final_drift"]
    assert "accuracy.png" in one.figures
    assert "## Settings" in one.markdown and "friction (rungs)" in one.markdown
