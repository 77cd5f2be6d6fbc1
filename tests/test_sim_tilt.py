"""The forward-tilt reproduction (quick) and the flat-ground physics it rests on."""

import math

import numpy as np
import pytest

from sim.hold import hold_pose
from sim.poses import tilt_pose
from sim.settings import SimSettings
from sim.tilt import METHODS, run_tilt


@pytest.fixture(scope="module")
def tilt_report(flat_scene):
    return run_tilt(flat_scene, quick=True)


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


def test_estimators_agree_on_flat_ground(tilt_report):
    """ZMP equivalence: with strong feet every estimator predicts the same limit, where the
    CoM reaches the toe edge."""
    limits = [0.5 * sum(tilt_report.data["predictions"][m]) for m in METHODS]
    assert max(limits) - min(limits) < 1e-3
    toe = tilt_report.data["toe_x"]
    for method in METHODS:
        assert tilt_report.data["com_x_at_limit"][method] == pytest.approx(toe, abs=1e-4)


def test_physics_bracket_is_consistent(tilt_report):
    low, high = tilt_report.data["physics_bracket"]
    assert low is not None and high is not None and low < high
    assert high - low <= 0.04 + 1e-9
    trials = tilt_report.data["trials"]
    held = [t["theta"] for t in trials if t["held"]]
    fell = [t["theta"] for t in trials if not t["held"]]
    assert max(held) == low and min(fell) == high  # the bisection's own trials bracket it
    # The fall happens within a few millimetres of CoM travel of the static limit.
    assert abs(tilt_report.data["com_x_at_fall"] - tilt_report.data["toe_x"]) < 0.005


def test_report_files(tilt_report, tmp_path):
    written = tilt_report.write(tmp_path)
    names = sorted(p.name for p in written)
    assert names == ["report.md", "tilt.json", "tilt.png"]
    assert "PyBullet fall" in (tmp_path / "report.md").read_text()
    assert (tmp_path / "tilt.png").stat().st_size > 10_000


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
