"""Acceptance as pure functions: judge() on hand-made measurements, the reason text rendered
from the failure data, and the ranking score."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ik import (
    FAILURES,
    Blocked,
    IKInputError,
    IKOptions,
    LimbError,
    Measurements,
    NoContact,
    OutsideJointLimits,
    OutsidePosture,
    PairClearance,
    Posture,
    ScoreTerms,
    ScoreWeights,
    Unbalanced,
    Unreachable,
    Unstable,
    judge,
    reason,
    score,
)
from stability import Verdict

OPTIONS = IKOptions()


def _verdict(ratio: float) -> Verdict:
    return Verdict(stable=ratio <= 1.0, strength_ratio=ratio, method="lp")


def _good() -> Measurements:
    """A pose that passes every check."""
    return Measurements(
        q=np.zeros(9),
        limb_errors=(LimbError("left_hand", "6", 2e-4, 1e-3),
                     LimbError("left_foot", "2", 1e-4, 1e-3)),
        joint_names=("a", "b"),
        joint_margins=np.array([0.3, 0.1]),
        lower=np.array([-1.0, -1.0]),
        upper=np.array([1.0, 1.0]),
        body_margin=0.1,
        close_pairs=(PairClearance("shin", "rung_3", 0.03),),
        clearance=0.03,
        com=np.zeros(3),
        contacts=(),
        effector_limits={},
        verdict=_verdict(0.4),
        contact_problem="",
        posture=Posture(0.4, {"left_hand": 0.095}, None, {"left_hand": 88.0}),
    )


def test_a_good_pose_passes():
    assert judge(_good(), OPTIONS) is None
    assert reason(None) == ""


def test_each_check_in_order():
    good = _good()
    missed = dataclasses.replace(good, limb_errors=(
        LimbError("left_hand", "10", 0.598, 0.165), LimbError("left_foot", "2", 0.002, 0.0)),
        close_pairs=(PairClearance("shin", "rung_3", 0.005),))
    failure = judge(missed, OPTIONS)
    assert isinstance(failure, Unreachable)
    assert [m.limb for m in failure.misses] == ["left_hand", "left_foot"]  # worst first
    assert reason(failure) == ("left_hand could not reach rung 10: 598.0 mm short, 0.165 rad "
                               "off; left_foot could not reach rung 2: 2.0 mm short, 0.000 "
                               "rad off (closest collision: shin / rung_3 at 5.0 mm)")
    blocked = dataclasses.replace(good, close_pairs=(PairClearance("shin", "rung_3", 0.0072),))
    failure = judge(blocked, OPTIONS)
    assert failure == Blocked((PairClearance("shin", "rung_3", 0.0072),), 0.01)
    assert reason(failure) == "shin / rung_3 at 7.20 mm clearance (need 10 mm)"
    outside = dataclasses.replace(good, joint_margins=np.array([0.3, -0.01]),
                                  q=np.r_[np.zeros(7), 0.0, 1.01])
    failure = judge(outside, OPTIONS)
    assert failure == OutsideJointLimits("b", 1.01, -1.0, 1.0)
    assert reason(failure) == "joint b = 1.0100 rad is outside [-1.000, 1.000]"
    low = dataclasses.replace(good, posture=Posture(0.2, {"left_hand": 0.08}, None,
                                                    {"left_hand": 50.0}))
    failure = judge(low, OPTIONS)
    assert isinstance(failure, OutsidePosture)
    assert [v.measure for v in failure.violations] == ["torso_distance", "grasp_height",
                                                       "palm_yaw"]
    assert reason(failure) == (
        "outside the Table III bounds: torso 0.200 m from the ladder plane, expected "
        "0.25-0.65 m; left_hand grasp point 0.080 m above its rung, expected 0.09-0.11 m; "
        "left_hand palm yaw 50.0 deg from the rung axis, expected >= 60.0 deg")
    none = dataclasses.replace(good, verdict=None, contact_problem="left_hand has no point")
    assert judge(none, OPTIONS) == NoContact("left_hand has no point")
    weak = dataclasses.replace(good, verdict=_verdict(1.338), region_outside=0.058,
                               close_pairs=(PairClearance("shin", "rung_3", 0.015),))
    failure = judge(weak, OPTIONS)
    assert failure == Unstable(1.338, 0.058, PairClearance("shin", "rung_3", 0.015))
    assert reason(failure) == (
        "reachable but unstable: lp strength ratio 1.338 > 1 (every force limit would have to "
        "grow by that factor); the CoM is 58 mm outside the feasible CoM region; the "
        "collision constraint holds shin / rung_3 at 15 mm")
    hopeless = dataclasses.replace(good, verdict=_verdict(math.inf), region_outside=None)
    assert "lp strength ratio inf > 1" in reason(judge(hopeless, OPTIONS))
    assert "region is empty" in reason(judge(hopeless, OPTIONS))
    off = dataclasses.replace(good, balance_inside=False, balance_outside=0.0123)
    assert judge(off, OPTIONS) is None  # only when a balance region was asked for
    failure = judge(off, OPTIONS, balance_required=True)
    assert failure == Unbalanced(0.0123)
    assert reason(failure) == "stable, but the CoM is 12.3 mm outside the balance region"
    for kind in (Unreachable, Blocked, OutsideJointLimits, OutsidePosture, NoContact,
                 Unstable, Unbalanced):
        assert kind.kind in FAILURES


def test_slack_decides_at_the_bound():
    good = _good()
    edge = dataclasses.replace(good, posture=Posture(0.25 - 5e-7, {}, None, {}))
    assert judge(edge, OPTIONS) is None
    assert isinstance(judge(edge, IKOptions(bound_slack=0.0)), OutsidePosture)


def test_score():
    weights = ScoreWeights()
    terms = ScoreTerms(0.3, 0.02, 0.1, True)
    assert score(terms) == pytest.approx((1 - 0.3) + 2 * 0.02 + 0.5 * 0.1)
    capped = ScoreTerms(50.0, 1.0, 5.0, True)
    assert score(capped, weights) == pytest.approx((1 - 10.0) + 2 * 0.05 + 0.5 * 0.2)
    assert score(dataclasses.replace(terms, success=False)) == pytest.approx(score(terms) - 10)
    assert score(ScoreTerms(math.inf, 0.0, 0.0, False)) == pytest.approx(1 - 10 - 10)
    with pytest.raises(IKInputError, match="ScoreTerms"):
        ScoreTerms(math.nan, 0.0, 0.0, True)


def test_option_errors_carry_the_field():
    with pytest.raises(IKInputError) as info:
        IKOptions(grasp_min_tilt=2.0)
    error = info.value
    assert (error.field, error.value) == ("IKOptions.grasp_min_tilt", 2.0)
    assert error.expected == "an angle in [0, pi/2) [rad]"
    assert str(error) == "IKOptions.grasp_min_tilt = 2.0: expected an angle in [0, pi/2) [rad]"
