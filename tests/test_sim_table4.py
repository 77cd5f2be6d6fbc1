"""table4's thresholds against independent computations."""

import math

import numpy as np
import pytest

from ik import StanceSolver
from scenes import FINGERS_SUFFIX, GRAVITY
from sim.hold import external_wrench, hold_pose
from sim.predict import strength_ratio
from sim.settings import SimSettings
from sim.table4 import Table4Config, least_predicted_grip, ratio_row, study_pose_load
from tests.force_lp import least_scale

CONFIG = Table4Config()


@pytest.fixture(scope="module")
def pose(caged_scene):
    stance = caged_scene.parse_stance(CONFIG.stance)
    solution = StanceSolver(caged_scene).candidates(stance, 1)[0]
    assert solution.success, solution.reason
    return solution


@pytest.mark.parametrize("load", [(0.0, 0.0, 0.0), (-0.4, 0.0, 0.5), (-0.8, 0.0, 0.9)])
def test_lp_threshold_matches_an_independent_lp(caged_scene, pose, load):
    """The bisected least finger scale brackets the one an independent LP finds by minimising
    the finger scale directly (every other cap fixed)."""
    mass = pose.mass
    force = np.asarray(load) * caged_scene.robot.mass * GRAVITY
    com = np.asarray(pose.com)
    wrench = external_wrench(force, pose.q[:3], com)
    contacts = caged_scene.contacts(pose.q, pose.stance)
    limits = caged_scene.effector_limits(pose.stance)
    gravity = (0.0, 0.0, -GRAVITY)
    # the strength ratio itself first: stability's lp against the independent LP
    assert strength_ratio(contacts, limits, com, mass, "lp", wrench) == pytest.approx(
        least_scale(contacts, limits, com, mass, gravity, wrench), rel=1e-4, abs=1e-7
    )
    exact = least_scale(
        contacts,
        limits,
        com,
        mass,
        gravity,
        wrench,
        scaled=lambda effector: effector.endswith(FINGERS_SUFFIX),
    )
    bracket = least_predicted_grip(contacts, caged_scene.force_limits, com, mass, "lp", wrench,
                                   CONFIG)
    if exact < 1e-9:
        assert bracket == {"low": None, "high": 0.0}
    elif math.isinf(exact):
        assert bracket["high"] is None
    else:
        assert bracket["low"] * (1 - 1e-4) <= exact <= bracket["high"] * (1 + 1e-4)
        assert bracket["high"] / bracket["low"] - 1 <= CONFIG.prediction_tolerance + 1e-9


def test_some_load_needs_the_fingers(caged_scene, pose):
    """The sweep's question is not empty: a strong enough lift needs finger force in lp."""
    force = np.asarray((-0.8, 0.0, 0.9)) * caged_scene.robot.mass * GRAVITY
    com = np.asarray(pose.com)
    bracket = least_predicted_grip(
        caged_scene.contacts(pose.q, pose.stance),
        caged_scene.force_limits,
        com,
        pose.mass,
        "lp",
        external_wrench(force, pose.q[:3], com),
        CONFIG,
    )
    assert bracket["high"] is None or bracket["high"] > 0.0


def test_ratio_row_divides_the_brackets():
    row = {
        "physical": {"low": 0.2, "high": 0.25},
        "predicted": {
            "lp": {"low": 0.4, "high": 0.5},
            "hull": {"low": None, "high": 0.0},
            "cone": {"low": 1.0, "high": None},
            "minkowski": {"low": math.nan, "high": math.nan},
        },
    }
    out = ratio_row(row)
    assert out["lp"]["value"] == pytest.approx(math.sqrt(0.4 * 0.5) / math.sqrt(0.2 * 0.25))
    assert out["lp"]["low"] == pytest.approx(0.4 / 0.25)
    assert out["lp"]["high"] == pytest.approx(0.5 / 0.2)
    for method in ("hull", "cone", "minkowski"):
        assert out[method]["value"] is None


def test_config_rejects_bad_constants():
    from sim.errors import SimInputError

    with pytest.raises(SimInputError, match="torque_grid"):
        Table4Config(torque_grid=(0.0, 1.0, 0.5))
    with pytest.raises(SimInputError, match="torque_grid"):
        Table4Config(torque_grid=(0.1, 1.0))
    with pytest.raises(SimInputError, match="loads"):
        Table4Config(loads=((0.0, 0.0),))
    assert any(load == (0.0, 0.0, 0.0) for load in CONFIG.loads)  # gravity only included


@pytest.mark.slow
def test_physical_bracket_checked_by_fresh_holds(caged_scene, pose):
    """Independent of the bisection's own trials: a fresh hold 10 % above the bracket holds,
    one 10 % below it (when above 0) does not."""
    config = Table4Config(
        candidates=1,
        loads=((-0.4, 0.0, 0.5),),
        torque_grid=(0.0, 0.03, 0.3, 1.0),
        tolerance=0.3,
        hold_time=1.0,
    )
    settings = SimSettings(hold_time=config.hold_time)
    result = study_pose_load(
        caged_scene.config,
        pose.q,
        config.stance,
        pose.com,
        pose.mass,
        config.loads[0],
        config,
        settings,
    )
    physical = result["physical"]
    nominal = caged_scene.robot.limbs["left_hand"].finger_torque
    force = np.asarray(config.loads[0]) * caged_scene.robot.mass * GRAVITY
    assert physical["high"] is not None

    def holds(grip):
        return hold_pose(
            caged_scene,
            pose.q,
            pose.stance,
            settings=settings,
            finger_torque=grip * nominal,
            evaluate_online=False,
            external_force=force,
        ).held

    # a fresh hold just above the bracket holds; just below it (when above 0) does not
    assert holds(physical["high"] * 1.05 if physical["high"] else 0.0)
    if physical["low"]:
        assert not holds(physical["low"] / 1.05)
    assert set(result["predicted"]) >= {"lp", "hull", "cone", "minkowski", "lp (engine contacts)"}
