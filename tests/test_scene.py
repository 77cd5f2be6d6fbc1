"""The Scene as a composition root: prepared collision checkers per whitelist, and contacts
unchanged by moving their extraction to scenes.contacts."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

import scenes
from scenes import CollisionChecker, OnGround, OnRung, PreparedChecker, Scene, Stance
from scenes.collision import PREPARED_CACHE_SIZE
from scenes.validation import FieldError
from tests.test_contacts import _hook_grasp

STANCES = [
    None,
    Stance(left_foot=OnGround(), right_foot=OnGround()),
    Stance(left_foot=OnRung(3), right_foot=OnRung(3)),
    Stance(OnRung(8), OnRung(8), OnRung(4), OnRung(4)),
    Stance(left_hand=OnRung(7), left_foot=OnRung(3), right_foot=OnRung(3)),
]


def test_one_prepared_checker_per_whitelist(caged_scene):
    stance = STANCES[2]
    prepared = caged_scene.prepared_checker(stance)
    assert isinstance(prepared, PreparedChecker)
    assert caged_scene.prepared_checker(stance) is prepared
    # the same whitelist from another stance object, or straight from its pairs, is the same
    assert caged_scene.prepared_checker(Stance(left_foot=OnRung(3),
                                               right_foot=OnRung(3))) is prepared
    assert caged_scene.collision.for_pairs(set(prepared.allowed)) is prepared
    assert prepared.allowed == caged_scene.allowed_pairs(stance)
    assert prepared.checked_pairs() == caged_scene.checked_pairs(stance)
    other = caged_scene.prepared_checker(stance, allow=[("torso", "wall")])
    assert other is not prepared and other.allowed == prepared.allowed | {("torso", "wall")}


def test_an_evicted_prepared_checker_still_answers(stand_on_rung):
    scene = Scene.load("ladder_caged")
    q = stand_on_rung(scene, 3)
    q[2] -= 0.001  # the soles pressed into rung 3
    prepared = scene.prepared_checker(STANCES[2])
    assert prepared.is_collision_free(q)
    links = [link for link in scene.robot.link_names if link in scene.collision.owner]
    for k in range(PREPARED_CACHE_SIZE + 1):
        scene.collision.for_pairs({(links[k % len(links)], f"rung_{1 + k // len(links)}")})
    assert scene.collision.prepared_count == PREPARED_CACHE_SIZE
    assert scene.collision.for_pairs(prepared.allowed) is not prepared  # it was dropped
    assert prepared.is_collision_free(q)
    assert not scene.prepared_checker(None).is_collision_free(q)


def _coal_collisions(scene, q, allowed, margin):
    """Every pair closer than ``margin``, by coal on every collision pair in a plain loop."""
    checker = scene.collision
    geometry_model = checker.geometry_model
    data = scene.model.createData()
    geometry_data = pin.GeometryData(geometry_model)
    pin.updateGeometryPlacements(scene.model, data, geometry_model, geometry_data, q)
    found = set()
    for pair in geometry_model.collisionPairs:
        i, j = pair.first, pair.second
        names = (checker.owner[i], checker.owner[j])
        if names in allowed:
            continue
        a, b = geometry_model.geometryObjects[i], geometry_model.geometryObjects[j]
        request, result = coal.CollisionRequest(), coal.CollisionResult()
        request.security_margin = margin
        pose_a, pose_b = geometry_data.oMg[i], geometry_data.oMg[j]
        if coal.collide(a.geometry, coal.Transform3s(pose_a.rotation, pose_a.translation),
                        b.geometry, coal.Transform3s(pose_b.rotation, pose_b.translation),
                        request, result):
            found.add(names)
    return found


def test_switching_prepared_checkers_gives_a_fresh_checkers_answers(caged_scene):
    """Queries that switch whitelist (and margin) on every call agree with a fresh checker
    that never switches, and with coal on every pair."""
    rng = np.random.default_rng(5)
    fresh = CollisionChecker(caged_scene.robot, caged_scene.world)
    prepared = [caged_scene.prepared_checker(stance) for stance in STANCES]
    outcomes = []
    for _ in range(40):
        base = (rng.uniform(-0.3, 0.4), rng.uniform(-0.2, 0.2), rng.uniform(0.5, 3.0))
        q = caged_scene.robot.random_configuration(rng, base_position=base)
        k = int(rng.integers(len(STANCES)))
        margin = float(rng.choice([0.0, 0.005, 0.02]))
        checker = prepared[k]
        free = checker.is_collision_free(q, margin=margin)
        reported = {(c.first, c.second) for c in checker.collisions(q, margin=margin)}
        # a fresh checker with only this whitelist
        assert fresh.is_collision_free(q, allowed=checker.allowed, margin=margin) == free
        assert {(c.first, c.second)
                for c in fresh.collisions(q, allowed=checker.allowed, margin=margin)} == reported
        assert caged_scene.is_collision_free(q, stance=STANCES[k], margin=margin) == free
        assert free == (not reported)
        if k in (0, 2):  # the slow, independent loop on a few stances
            assert reported == _coal_collisions(caged_scene, q, checker.allowed, margin)
        outcomes.append(free)
    assert True in outcomes and False in outcomes


def test_prepared_checkers_check_their_input(caged_scene):
    prepared = caged_scene.prepared_checker()
    nq = caged_scene.model.nq
    wrong = rf"configuration = \[0\.0, 0\.0, 0\.0\]: expected an array of shape \({nq},\) "
    with pytest.raises(scenes.ConfigurationError, match=wrong):
        prepared.is_collision_free(np.zeros(3))
    with pytest.raises(FieldError,
                       match=r"collision margin = -0\.1: expected a finite number >= 0 \[m\]"):
        prepared.is_collision_free(caged_scene.standing_configuration(), margin=-0.1)


# Contacts of the hook grasp of tests/test_contacts.py computed by the committed Scene.contacts
# before contact extraction moved to scenes.contacts (commit 99e5f45): position, normal, cap
# [N], effector. Caps: the palm 0.5 m g, a phalanx tau_f / L_f = 1.5 / 0.03824.
HOOK_BEFORE = [
    ((0.43, 0.135, 1.8), (-1.0, 0.0, 0.0), 260.072358, "left_hand"),
    ((0.43, 0.065, 1.8), (-1.0, 0.0, 0.0), 260.072358, "left_hand"),
    ((0.44275284491, 0.127, 1.818640781719), (-0.362357754477, 0.0, 0.932039085967),
     39.225941423, "left_hand_fingers"),
    ((0.456872220035, 0.127, 1.818782241394), (0.343611001764, 0.0, 0.939112069705),
     39.225941423, "left_hand_fingers"),
    ((0.44275284491, 0.1, 1.818640781719), (-0.362357754477, 0.0, 0.932039085967),
     39.225941423, "left_hand_fingers"),
    ((0.456872220035, 0.1, 1.818782241394), (0.343611001764, 0.0, 0.939112069705),
     39.225941423, "left_hand_fingers"),
    ((0.44275284491, 0.073, 1.818640781719), (-0.362357754477, 0.0, 0.932039085967),
     39.225941423, "left_hand_fingers"),
    ((0.456872220035, 0.073, 1.818782241394), (0.343611001764, 0.0, 0.939112069705),
     39.225941423, "left_hand_fingers"),
]


def test_contacts_are_unchanged_by_the_move(open_scene):
    q = _hook_grasp(open_scene, 6)
    contacts = open_scene.contacts(q, Stance(left_hand=OnRung(6, 0.1)))
    assert len(contacts) == len(HOOK_BEFORE)
    for contact, (position, normal, cap, effector) in zip(contacts, HOOK_BEFORE, strict=True):
        np.testing.assert_allclose(contact.position, position, atol=1e-9)
        np.testing.assert_allclose(contact.normal, normal, atol=1e-9)
        assert contact.max_force == pytest.approx(cap, rel=1e-9)
        assert contact.effector == effector
    # and independently of the snapshot: the caps are the scene's typed limits
    limits = open_scene.force_limits
    for contact in contacts:
        assert contact.max_force == limits.point_cap(contact.effector)


def test_gravity_is_the_standard_one():
    assert scenes.GRAVITY == 9.80665
    try:
        from stability import STANDARD_GRAVITY
    except ImportError:
        pytest.skip("stability.STANDARD_GRAVITY not there yet")
    assert scenes.GRAVITY is STANDARD_GRAVITY


def test_contact_limits_cap_only_the_touching_effectors(open_scene):
    q = _hook_grasp(open_scene, 6)
    stance = Stance(left_hand=OnRung(6, 0.1))
    contacts = open_scene.contacts(q, stance)
    palm_off = [c for c in contacts if c.effector == "left_hand_fingers"]
    assert open_scene.contact_limits(contacts) == open_scene.effector_limits(stance)
    assert open_scene.contact_limits(palm_off) == {
        "left_hand_fingers": open_scene.effector_limits(stance)["left_hand_fingers"]}
