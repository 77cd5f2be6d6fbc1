"""Draw a Scene in a viser server the caller created: one frame node per robot link, named
``/<root>/robot/<link>``, holding that link's shapes, and the world under ``/<root>/world``."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import trimesh

from scenes.scene import Scene
from scenes.shapes import Shape

logger = logging.getLogger(__name__)

ROBOT_COLOR = (90, 140, 220)
PAD_COLOR = (40, 40, 40)
WORLD_COLORS = {
    "ground": (200, 200, 200),
    "rung": (210, 160, 40),
    "rail": (180, 130, 30),
    "hoop": (120, 120, 120),
    "bar": (120, 120, 120),
    "wall": (225, 220, 210),
}


@dataclass(frozen=True, eq=False)
class ViserScene:
    """Handles of a scene drawn in a viser server.

    Attributes:
        server: The caller's viser server.
        root: Name prefix of every node (``/<root>/...``).
        links: Link name -> frame handle (moved by :func:`set_configuration`).
        shapes: Node name -> handle of each drawn shape (robot and world).
    """

    server: object
    root: str
    links: dict
    shapes: dict


def _wxyz(rotation: np.ndarray) -> tuple[float, float, float, float]:
    x, y, z, w = pin.Quaternion(np.asarray(rotation, dtype=float)).coeffs()
    return (float(w), float(x), float(y), float(z))


def _add_shape(server, name: str, shape: Shape, T_parent_shape: np.ndarray, color):
    """One primitive as a viser node; capsules and cylinders as meshes along z."""
    pose = {"wxyz": _wxyz(T_parent_shape[:3, :3]), "position": tuple(T_parent_shape[:3, 3])}
    if shape.kind == "box":
        return server.scene.add_box(name, color=color, dimensions=shape.size, **pose)
    if shape.kind == "sphere":
        return server.scene.add_icosphere(name, radius=shape.radius, color=color, **pose)
    if shape.kind == "capsule":
        mesh = trimesh.creation.capsule(height=shape.length, radius=shape.radius, count=[16, 16])
    else:
        mesh = trimesh.creation.cylinder(radius=shape.radius, height=shape.length, sections=24)
    return server.scene.add_mesh_simple(
        name, np.asarray(mesh.vertices, dtype=np.float32), np.asarray(mesh.faces, dtype=np.uint32),
        color=color, **pose,
    )


def load_viser(scene: Scene, server, *, root: str = "scene", q=None) -> ViserScene:
    """Add the scene's world and robot to ``server`` (a ``viser.ViserServer``).

    Args:
        scene: The scene.
        server: A viser server created and owned by the caller.
        root: Node name prefix.
        q: Configuration to show, shape (nq,); default the standing configuration.
    """
    shapes = {}
    for item in scene.world.objects:
        name = f"/{root}/world/{item.name}"
        shapes[name] = _add_shape(server, name, item.shape, item.T_world_object,
                                  WORLD_COLORS.get(item.kind, (150, 150, 150)))
    model = scene.model
    links = {}
    for link in scene.robot.link_names:
        links[link] = server.scene.add_frame(f"/{root}/robot/{link}", show_axes=False)
    pads = {limb.pad_frame for limb in scene.robot.limbs.values()}
    for index, geometry in enumerate(scene.robot.collision_model.geometryObjects):
        link = scene.robot.geometry_link(index)
        T_joint_link = model.frames[geometry.parentFrame].placement
        T_link_geometry = (T_joint_link.inverse() * geometry.placement).homogeneous
        name = f"/{root}/robot/{link}/{geometry.name}"
        color = PAD_COLOR if link in pads else ROBOT_COLOR
        shapes[name] = _add_shape(server, name, Shape.from_coal(geometry.geometry),
                                  T_link_geometry, color)
    drawn = ViserScene(server=server, root=root, links=links, shapes=shapes)
    set_configuration(drawn, scene, scene.standing_configuration() if q is None else q)
    logger.info("drew scene %s in viser under /%s", scene.name, root)
    return drawn


def set_configuration(drawn: ViserScene, scene: Scene, q) -> None:
    """Move every link node to its pose in configuration ``q`` (shape (nq,))."""
    poses = scene.link_poses(q)
    with drawn.server.atomic():
        for link, handle in drawn.links.items():
            T = poses[link]
            handle.wxyz = _wxyz(T[:3, :3])
            handle.position = tuple(T[:3, 3])
