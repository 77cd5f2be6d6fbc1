"""Collision queries: known poses, whitelists from stances, margins and signed distances."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from scenes import OnGround, OnRung, Stance, UnknownFrameError

FEET_ON_GROUND = Stance(left_foot=OnGround(), right_foot=OnGround())


def test_standing_pose_touches_only_the_ground(caged_scene):
    q = caged_scene.standing_configuration()
    found = caged_scene.collisions(q)
    assert {(c.first, c.second) for c in found} == {("left_sole", "ground"),
                                                   ("right_sole", "ground")}
    assert all(abs(c.distance) < 1e-9 for c in found)
    assert not caged_scene.is_collision_free(q)
    assert caged_scene.is_collision_free(q, stance=FEET_ON_GROUND)
    assert caged_scene.is_collision_free(q, stance=FEET_ON_GROUND, margin=0.005)
    assert caged_scene.collisions(q, stance=FEET_ON_GROUND) == []


def test_a_foot_resting_on_its_rung_is_not_a_collision(caged_scene, stand_on_rung):
    q = stand_on_rung(caged_scene, 2)
    q[2] -= 0.001  # the pads pressed 1 mm into the rung, as a loaded rubber pad would be
    on_rung = Stance(left_foot=OnRung(2), right_foot=OnRung(2))
    assert caged_scene.is_collision_free(q, stance=on_rung)
    assert caged_scene.is_collision_free(q, stance=on_rung, margin=0.008)
    # the same pose without the whitelist (or with the wrong rung) touches rung 2
    found = caged_scene.collisions(q, stance=Stance(left_foot=OnRung(3), right_foot=OnRung(3)))
    assert {c.second for c in found} == {"rung_2"}
    assert {c.first for c in found} == {"left_sole", "right_sole"}
    assert all(c.distance == pytest.approx(-0.001, abs=1e-6) for c in found)
    assert caged_scene.distance(q, "left_sole", "rung_2") == pytest.approx(-0.001, abs=1e-6)
    # the foot body above its pad is within 8 mm of the rung, so allowed by the same stance
    assert caged_scene.distance(q, "left_foot", "rung_2") == pytest.approx(0.004, abs=1e-6)


def test_whitelist_from_a_stance(caged_scene):
    stance = caged_scene.parse_stance("left_hand=6,right_foot=2")
    pairs = caged_scene.allowed_pairs(stance)
    limb = caged_scene.robot.limbs["left_hand"]
    assert pairs == {(link, "rung_6") for link in limb.contact_links} | {
        ("right_foot", "rung_2"), ("right_sole", "rung_2")}
    extra = caged_scene.allowed_pairs(None, allow=[("torso", "wall")])
    assert extra == {("torso", "wall")}
    with pytest.raises(UnknownFrameError, match="no robot link with geometry or world object"):
        caged_scene.allowed_pairs(None, allow=[("torso", "wal")])


def _back_into_cage(scene, stand_on_rung, shift):
    """Standing on rung 8 (inside the cage), moved ``shift`` [m] toward the back of the cage."""
    q = stand_on_rung(scene, 8)
    q[0] -= shift
    return q


def test_known_cage_collision_and_clearance(caged_scene, stand_on_rung):
    stance = Stance(left_foot=OnRung(8), right_foot=OnRung(8))
    inside = _back_into_cage(caged_scene, stand_on_rung, 0.0)
    assert caged_scene.is_collision_free(inside, stance=stance)
    # independent: torso box back face vs the middle bar's front face, both along x
    config = caged_scene.config
    bar = next(o for o in caged_scene.world.objects if o.name == "bar_4")
    bar_front = bar.T_world_object[0, 3] + 0.5 * config.cage.bar_size
    torso_back = caged_scene.frame_pose(inside, "torso")[0, 3] - 0.5 * 0.20
    assert caged_scene.distance(inside, "torso", "bar_4") == pytest.approx(
        torso_back - bar_front, abs=1e-6)
    assert torso_back - bar_front > 0
    pushed = _back_into_cage(caged_scene, stand_on_rung, 0.55)
    assert not caged_scene.is_collision_free(pushed, stance=stance)
    found = caged_scene.collisions(pushed, stance=stance)
    torso_bar = [c for c in found if (c.first, c.second) == ("torso", "bar_4")]
    assert torso_bar and not torso_bar[0].is_self
    expected = torso_back - 0.55 - bar_front
    assert expected < 0
    assert torso_bar[0].distance == pytest.approx(expected, abs=1e-6)
    assert caged_scene.distance(pushed, "torso", "bar_4") == pytest.approx(expected, abs=1e-6)


def test_margin_and_distance_sign(caged_scene, stand_on_rung):
    stance = Stance(left_foot=OnRung(8), right_foot=OnRung(8))
    q = _back_into_cage(caged_scene, stand_on_rung, 0.4)
    everything = caged_scene.collisions(q, stance=stance, margin=1.0)
    nearest = everything[0]
    gap = nearest.distance
    assert 0 < gap < 0.2
    # independent: coal's distance on every geometry of that pair
    assert caged_scene.distance(q, nearest.first, nearest.second) == pytest.approx(gap, abs=1e-6)
    assert caged_scene.is_collision_free(q, stance=stance, margin=gap - 0.001)
    assert not caged_scene.is_collision_free(q, stance=stance, margin=gap + 0.001)
    within = caged_scene.collisions(q, stance=stance, margin=gap + 0.001)
    assert {(c.first, c.second) for c in within} == {
        (c.first, c.second) for c in everything if c.distance < gap + 0.001}
    assert all(c.distance >= gap for c in everything)
    assert caged_scene.collisions(q, stance=stance, margin=gap - 0.001) == []


def test_self_collision_crossed_legs(caged_scene):
    q = caged_scene.standing_configuration()
    q[2] += 0.3  # off the ground
    robot = caged_scene.robot
    q[robot.joint_q_index("left_hip_roll")] = -0.373
    q[robot.joint_q_index("right_hip_roll")] = 0.373
    found = caged_scene.collisions(q)
    legs = [c for c in found if {c.first, c.second} == {"left_upper_leg", "right_upper_leg"}]
    assert legs and legs[0].is_self and legs[0].distance < 0
    assert caged_scene.distance(q, "left_upper_leg", "right_upper_leg") == pytest.approx(
        legs[0].distance, abs=1e-6)
    q[robot.joint_q_index("left_hip_roll")] = 0.0
    q[robot.joint_q_index("right_hip_roll")] = 0.0
    assert caged_scene.is_collision_free(q)
    # parallel legs: hip width minus two shank radii
    assert caged_scene.distance(q, "left_lower_leg", "right_lower_leg") == pytest.approx(
        0.20 - 2 * 0.05, abs=1e-9)


def test_broadphase_agrees_with_checking_every_pair(caged_scene):
    """Independent check: coal on every active pair, in a plain loop, for random poses."""
    checker = caged_scene.collision
    rng = np.random.default_rng(11)
    geometry_model = checker.geometry_model
    data = caged_scene.model.createData()
    geometry_data = pin.GeometryData(geometry_model)
    outcomes = []
    for _ in range(25):
        base = (rng.uniform(-0.3, 0.4), rng.uniform(-0.2, 0.2), rng.uniform(0.9, 3.0))
        q = caged_scene.robot.random_configuration(rng, base_position=base)
        fast = caged_scene.is_collision_free(q, stance=FEET_ON_GROUND)
        pin.updateGeometryPlacements(caged_scene.model, data, geometry_model, geometry_data, q)
        allowed = caged_scene.allowed_pairs(FEET_ON_GROUND)
        slow = set()
        for pair in geometry_model.collisionPairs:
            i, j = pair.first, pair.second
            if (checker.owner[i], checker.owner[j]) in allowed:
                continue
            a, b = geometry_model.geometryObjects[i], geometry_model.geometryObjects[j]
            result = coal.CollisionResult()
            pose_a, pose_b = geometry_data.oMg[i], geometry_data.oMg[j]
            if coal.collide(a.geometry, coal.Transform3s(pose_a.rotation, pose_a.translation),
                            b.geometry, coal.Transform3s(pose_b.rotation, pose_b.translation),
                            coal.CollisionRequest(), result):
                slow.add((checker.owner[i], checker.owner[j]))
        assert fast == (not slow)
        reported = caged_scene.collisions(q, stance=FEET_ON_GROUND)
        assert {(c.first, c.second) for c in reported} == slow
        outcomes.append(fast)
    assert True in outcomes and False in outcomes  # both kinds were exercised


def test_unknown_names_in_distance(caged_scene):
    q = caged_scene.standing_configuration()
    with pytest.raises(UnknownFrameError, match="'rung_99'"):
        caged_scene.distance(q, "torso", "rung_99")


def test_checked_pairs_leave_out_the_stance_whitelist(caged_scene):
    stance = caged_scene.parse_stance("left_hand=6,left_foot=2")
    every = caged_scene.checked_pairs()
    kept = caged_scene.checked_pairs(stance)
    assert set(every) - set(kept) == set(caged_scene.allowed_pairs(stance))
    assert ("left_palm", "rung_6") in every and ("left_palm", "rung_6") not in kept
    assert ("left_palm", "rung_5") in kept
    assert len(every) == len(set(every))
    # neighbours are never checked against each other; far-apart links are
    assert ("torso", "left_upper_arm") not in every and ("left_upper_arm", "torso") not in every
    assert ("left_lower_leg", "right_lower_leg") in every
