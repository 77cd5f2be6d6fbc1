"""PyBullet and viser see the same shapes and link poses as pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pybullet
import pytest

from scenes import Shape
from scenes.pybullet_loader import link_poses, load_pybullet, set_configuration


@pytest.fixture(scope="module")
def bullet(caged_scene):
    client = pybullet.connect(pybullet.DIRECT)
    loaded = load_pybullet(caged_scene, client=client)
    yield loaded
    pybullet.disconnect(physicsClientId=client)


def test_pybullet_link_poses_match_pinocchio(caged_scene, bullet):
    rng = np.random.default_rng(2024)
    assert set(bullet.links) == set(caged_scene.robot.link_names)
    for _ in range(5):
        q = caged_scene.robot.random_configuration(rng, base_position=rng.uniform(-1, 1, 3))
        set_configuration(bullet, caged_scene, q)
        expected = caged_scene.link_poses(q)
        actual = link_poses(bullet)
        for link, T in expected.items():
            np.testing.assert_allclose(actual[link][:3, 3], T[:3, 3], atol=1e-6, err_msg=link)
            np.testing.assert_allclose(actual[link][:3, :3], T[:3, :3], atol=1e-6,
                                       err_msg=link)


def test_pybullet_masses_and_inertias_come_from_the_urdf(caged_scene, bullet):
    import xml.etree.ElementTree as ET

    root = ET.fromstring(caged_scene.robot.description.urdf_text)
    total = 0.0
    for link in root.iter("link"):
        info = pybullet.getDynamicsInfo(bullet.robot, bullet.links[link.get("name")],
                                        physicsClientId=bullet.client)
        inertia = link.find("inertial/inertia")
        assert info[0] == pytest.approx(float(link.find("inertial/mass").get("value")))
        np.testing.assert_allclose(
            info[2], [float(inertia.get(k)) for k in ("ixx", "iyy", "izz")], rtol=1e-6)
        total += info[0]
    assert total == pytest.approx(caged_scene.robot.mass)


def test_pybullet_shapes_are_the_coal_shapes(caged_scene, bullet):
    kinds = {pybullet.GEOM_BOX: "box", pybullet.GEOM_CAPSULE: "capsule",
             pybullet.GEOM_SPHERE: "sphere", pybullet.GEOM_CYLINDER: "cylinder"}
    robot = caged_scene.robot
    for index, geometry in enumerate(robot.collision_model.geometryObjects):
        shape = Shape.from_coal(geometry.geometry)
        link = bullet.links[robot.geometry_link(index)]
        data = pybullet.getCollisionShapeData(bullet.robot, link, physicsClientId=bullet.client)
        assert len(data) == 1
        kind, dimensions = kinds[data[0][2]], data[0][3]
        assert kind == shape.kind, geometry.name
        if kind == "box":
            np.testing.assert_allclose(dimensions, shape.size)
        elif kind == "sphere":
            assert dimensions[0] == pytest.approx(shape.radius)
        else:
            assert dimensions[:2] == pytest.approx((shape.length, shape.radius))
    assert set(bullet.world) == {item.name for item in caged_scene.world.objects}
    for item in caged_scene.world.objects:
        data = pybullet.getCollisionShapeData(bullet.world[item.name], -1,
                                              physicsClientId=bullet.client)
        assert kinds[data[0][2]] == item.shape.kind
        position, orientation = pybullet.getBasePositionAndOrientation(
            bullet.world[item.name], physicsClientId=bullet.client)
        np.testing.assert_allclose(position, item.T_world_object[:3, 3], atol=1e-9)
        rotation = np.array(pybullet.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        np.testing.assert_allclose(rotation, item.T_world_object[:3, :3], atol=1e-9)


def test_pybullet_sees_the_standing_robot_on_the_ground(caged_scene, bullet):
    set_configuration(bullet, caged_scene, caged_scene.standing_configuration())
    touching = pybullet.getClosestPoints(bullet.robot, bullet.world["ground"], 1e-4,
                                         physicsClientId=bullet.client)
    names = {link for link, index in bullet.links.items()
             if index in {point[3] for point in touching}}
    assert names == {"left_sole", "right_sole"}


def test_loader_connects_its_own_direct_client(flat_scene):
    loaded = load_pybullet(flat_scene)
    try:
        assert loaded.owns_client
        info = pybullet.getConnectionInfo(physicsClientId=loaded.client)
        assert info["isConnected"] == 1 and info["connectionMethod"] == pybullet.DIRECT
    finally:
        loaded.disconnect()
    assert not pybullet.isConnected(physicsClientId=loaded.client)


def test_viser_nodes_are_named_by_link_and_follow_the_configuration(caged_scene):
    import viser

    from scenes.viser_loader import load_viser
    from scenes.viser_loader import set_configuration as show

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        drawn = load_viser(caged_scene, server)
        assert set(drawn.links) == set(caged_scene.robot.link_names)
        for link, handle in drawn.links.items():
            assert handle.name == f"/scene/robot/{link}"
        world = {name.rsplit("/", 1)[1] for name in drawn.shapes if "/world/" in name}
        assert world == {item.name for item in caged_scene.world.objects}
        q = caged_scene.robot.random_configuration(np.random.default_rng(5))
        show(drawn, caged_scene, q)
        expected = caged_scene.link_poses(q)
        for link, handle in drawn.links.items():
            np.testing.assert_allclose(handle.position, expected[link][:3, 3], atol=1e-6)
            w, x, y, z = handle.wxyz
            rotation = pin.Quaternion(np.array([x, y, z, w])).matrix()
            np.testing.assert_allclose(rotation, expected[link][:3, :3], atol=1e-6)
    finally:
        server.stop()
