"""The forward-tilt reproduction (quick) and the flat-ground physics it rests on."""

import math

import numpy as np
import pybullet
import pytest

from scenes.pybullet_loader import load_pybullet
from sim.hold import hold_pose
from sim.poses import tilt_pose
from sim.settings import SimSettings
from sim.tilt import METHODS, TiltConfig, run_tilt


@pytest.fixture(scope="module")
def tilt_report(flat_scene):
    return run_tilt(flat_scene, quick=True, workers=1)


@pytest.fixture(scope="module")
def study(tilt_report):
    """The reproduction's lean (the quick run has no sensitivity rows)."""
    (only,) = tilt_report.data["studies"]
    assert only["role"] == "reproduction"
    return only


@pytest.mark.slow
def test_reproduction_uses_the_papers_lean(study, tilt_report):
    assert math.degrees(study["lean"]) == pytest.approx(9.1)
    assert "9.1 deg (reproduction)" in tilt_report.markdown
    assert TiltConfig().sensitivity_leans == (math.radians(11.5),)


def test_tilt_pose_keeps_soles_flat_and_torso_upright(flat_scene):
    q = tilt_pose(flat_scene, math.radians(11.5), 0.4)
    for sole in ("left_sole", "right_sole"):
        T = flat_scene.frame_pose(q, sole)
        assert T[2, 3] == pytest.approx(0.0, abs=1e-9)
        np.testing.assert_allclose(T[:3, 2], [0, 0, 1], atol=1e-9)
    torso = flat_scene.frame_pose(q, "torso")
    np.testing.assert_allclose(torso[:3, 2], [0, 0, 1], atol=1e-9)
    # Raising the arms forward moves the CoM forward.
    ahead = tilt_pose(flat_scene, math.radians(11.5), 0.8)
    assert flat_scene.center_of_mass(ahead)[0] > flat_scene.center_of_mass(q)[0]


@pytest.mark.slow
def test_estimators_agree_on_flat_ground(study, flat_scene):
    """ZMP equivalence: with strong feet every estimator predicts the same limit, where the
    CoM reaches the toe edge; the toe edge is checked against the sole's box independently."""
    limits = [0.5 * sum(study["predictions"][m]) for m in METHODS]
    assert max(limits) - min(limits) < 1e-3
    toe = study["toe_x"]
    q = tilt_pose(flat_scene, study["lean"], 0.0)
    loaded = load_pybullet(flat_scene, q=q)
    try:  # the sole's box as PyBullet has it, centred on the sole frame
        box = pybullet.getCollisionShapeData(
            loaded.robot, loaded.links["left_sole"], physicsClientId=loaded.client
        )[0]
    finally:
        loaded.disconnect()
    assert box[5] == (0.0, 0.0, 0.0)
    sole = flat_scene.frame_pose(q, "left_sole")
    np.testing.assert_allclose(sole[:3, 0], [1, 0, 0], atol=1e-9)
    assert toe == pytest.approx(sole[0, 3] + box[3][0] / 2, abs=1e-6)
    for method in METHODS:
        assert study["com_x_at_limit"][method] == pytest.approx(toe, abs=1e-4)


@pytest.mark.slow
def test_physics_bracket_is_checked_by_fresh_holds(study, flat_scene):
    """Independent of the bisection's bookkeeping: hold the poses just inside and just past
    PyBullet's bracket again, and the CoM at the fall lies within a few mm of the toe edge."""
    low, high = study["physics_bracket"]
    assert low is not None and high is not None and 0 < high - low <= 0.04 + 1e-9
    stance = flat_scene.parse_stance("left_foot=ground,right_foot=ground")
    settings = SimSettings(hold_time=1.5)
    below = hold_pose(flat_scene, tilt_pose(flat_scene, study["lean"], low - 0.02), stance,
                      settings=settings, evaluate_online=False)
    above = hold_pose(flat_scene, tilt_pose(flat_scene, study["lean"], high + 0.02), stance,
                      settings=settings, evaluate_online=False)
    assert below.held and not above.held
    assert abs(study["com_x_at_fall"] - study["toe_x"]) < 0.005


@pytest.mark.slow
def test_report_files(tilt_report, tmp_path):
    written = tilt_report.write(tmp_path)
    names = sorted(p.name for p in written)
    assert names == ["report.md", "tilt.json", "tilt.png"]
    assert "PyBullet fall" in (tmp_path / "report.md").read_text()
    assert (tmp_path / "tilt.png").stat().st_size > 10_000


@pytest.mark.slow
def test_standing_pose_holds_and_a_leaning_one_falls(flat_scene):
    settings = SimSettings(hold_time=1.0)
    stance = flat_scene.parse_stance("left_foot=ground,right_foot=ground")
    upright = hold_pose(flat_scene, tilt_pose(flat_scene, 0.0, 0.0), stance, settings=settings)
    assert upright.held and upright.final_drift < 0.01
    assert all(s.strength_ratio < 1.0 for s in upright.samples[-5:])
    leaning = hold_pose(
        flat_scene, tilt_pose(flat_scene, math.radians(11.5), 1.2), stance, settings=settings
    )
    assert not leaning.held and leaning.fell_at is not None
    assert "fell" in leaning.reason
