"""World collision objects (ground, rungs, rails, cage, wall) and holds built from a config."""

from __future__ import annotations

import math
from dataclasses import dataclass

import coal
import numpy as np

from scenes.config import SceneConfig
from scenes.errors import SceneConfigError
from scenes.holds import Ground, Rung
from scenes.shapes import Shape


@dataclass(frozen=True, eq=False)
class WorldObject:
    """A fixed primitive in the world.

    Attributes:
        name: Unique name (``rung_3``, ``rail_left``, ``hoop_1_arc_4``, ``bar_2``, ``wall``...).
        kind: ``ground``, ``rung``, ``rail``, ``hoop``, ``bar`` or ``wall``.
        shape: The primitive, centred on its frame.
        T_world_object: Pose of the shape's frame, shape (4, 4).
    """

    name: str
    kind: str
    shape: Shape
    T_world_object: np.ndarray

    def __post_init__(self) -> None:
        pose = np.array(self.T_world_object, dtype=float)
        pose.setflags(write=False)
        object.__setattr__(self, "T_world_object", pose)


@dataclass(frozen=True, eq=False)
class World:
    """Everything fixed in a scene. Rungs are ordered by index (``rungs[0]`` is rung 1)."""

    objects: tuple[WorldObject, ...]
    rungs: tuple[Rung, ...]
    ground: Ground | None


def _pose(rotation: np.ndarray, translation) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = translation
    return pose


def _rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


#: A cylinder's z axis turned onto y (rungs).
R_Z_TO_Y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def _segment_box(name: str, kind: str, start, end, size: float, T_world_ladder) -> WorldObject:
    """A square-section bar from ``start`` to ``end`` (ladder-frame xy at height z), as a box."""
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    direction = end - start
    length = float(np.linalg.norm(direction))
    yaw = math.atan2(direction[1], direction[0])
    local = _pose(_rot_z(yaw), 0.5 * (start + end))
    return WorldObject(name, kind, Shape.box(length, size, size), T_world_ladder @ local)


def build_world(config: SceneConfig, *, source: str = "<scene>") -> World:
    """World objects and holds for a scene config.

    Raises:
        SceneConfigError: if the cage intersects a rung (checked with coal on the built shapes).
    """
    objects: list[WorldObject] = []
    rungs: list[Rung] = []
    ground = None
    if config.ground.enabled:
        g = config.ground
        objects.append(
            WorldObject("ground", "ground", Shape.box(g.size, g.size, g.thickness),
                        _pose(np.eye(3), (0.0, 0.0, -0.5 * g.thickness)))
        )
        ground = Ground(height=0.0, mu=config.friction.ground)
    if config.ladder.enabled:
        ladder = config.ladder
        T_world_ladder = _pose(_rot_y(math.radians(ladder.incline)), (ladder.distance, 0.0, 0.0))
        radius = 0.5 * ladder.rung_diameter
        rung_length = ladder.width + 2.0 * ladder.rail_width  # ends buried in the rails
        for i in range(ladder.rung_count):
            height = ladder.first_rung_height + i * ladder.rung_spacing
            T_world_rung = T_world_ladder @ _pose(R_Z_TO_Y, (0.0, 0.0, height))
            name = f"rung_{i + 1}"
            objects.append(WorldObject(name, "rung", Shape.cylinder(radius, rung_length),
                                       T_world_rung))
            rungs.append(Rung(index=i + 1, name=name, centre=T_world_rung[:3, 3],
                              axis=T_world_rung[:3, 2], radius=radius,
                              half_length=0.5 * ladder.width, mu=config.friction.rungs))
        rail_y = 0.5 * (ladder.width + ladder.rail_width)
        for side, sign in (("left", 1.0), ("right", -1.0)):
            objects.append(WorldObject(
                f"rail_{side}", "rail",
                Shape.box(ladder.rail_depth, ladder.rail_width, ladder.rail_length),
                T_world_ladder @ _pose(np.eye(3), (0.0, sign * rail_y, 0.5 * ladder.rail_length)),
            ))
        if config.cage.enabled:
            objects.extend(_cage(config, T_world_ladder, rail_y))
        if config.wall.enabled:
            wall = config.wall
            top = T_world_ladder @ np.array([0.0, 0.0, ladder.rail_length, 1.0])
            face_x = max(ladder.distance, top[0]) + wall.clearance
            height = top[2]
            objects.append(WorldObject(
                "wall", "wall", Shape.box(wall.thickness, wall.width, height),
                _pose(np.eye(3), (face_x + 0.5 * wall.thickness, 0.0, 0.5 * height)),
            ))
    _check_cage_clear_of_rungs(objects, config, source)
    return World(objects=tuple(objects), rungs=tuple(rungs), ground=ground)


def _cage(config: SceneConfig, T_world_ladder: np.ndarray, rail_y: float) -> list[WorldObject]:
    cage, ladder = config.cage, config.ladder
    radius = 0.5 * cage.width
    centre_x = -cage.clearance + radius  # ladder frame: rung axes at x = 0
    angles = np.linspace(0.5 * math.pi, 1.5 * math.pi, cage.hoop_segments + 1)
    arc = np.stack([centre_x + radius * np.cos(angles), radius * np.sin(angles)], axis=1)
    objects = []
    heights = np.arange(cage.start_height, ladder.rail_length + 1e-9, cage.hoop_spacing)
    strap_x = -0.5 * ladder.rail_depth
    for h_index, height in enumerate(heights):
        hoop = f"hoop_{h_index + 1}"
        for s_index in range(cage.hoop_segments):
            objects.append(_segment_box(
                f"{hoop}_arc_{s_index + 1}", "hoop", (*arc[s_index], height),
                (*arc[s_index + 1], height), cage.bar_size, T_world_ladder,
            ))
        for side, sign in (("left", 1.0), ("right", -1.0)):
            start = (centre_x, sign * radius, height)
            end = (strap_x, sign * rail_y, height)
            if np.hypot(end[0] - start[0], end[1] - start[1]) > 1e-6:
                objects.append(_segment_box(f"{hoop}_strap_{side}", "hoop", start, end,
                                            cage.bar_size, T_world_ladder))
    length = ladder.rail_length - cage.start_height
    bar_angles = np.linspace(0.5 * math.pi, 1.5 * math.pi, cage.bar_count)
    for b_index, angle in enumerate(bar_angles):
        # bars sit just outside the hoops
        x = centre_x + (radius + cage.bar_size) * math.cos(angle)
        y = (radius + cage.bar_size) * math.sin(angle)
        objects.append(WorldObject(
            f"bar_{b_index + 1}", "bar", Shape.box(cage.bar_size, cage.bar_size, length),
            T_world_ladder @ _pose(_rot_z(angle), (x, y, cage.start_height + 0.5 * length)),
        ))
    return objects


def coal_transform(T: np.ndarray) -> coal.Transform3s:
    return coal.Transform3s(np.asarray(T[:3, :3]), np.asarray(T[:3, 3]))


def _check_cage_clear_of_rungs(objects: list[WorldObject], config: SceneConfig, source: str):
    rungs = [o for o in objects if o.kind == "rung"]
    cage = [o for o in objects if o.kind in ("hoop", "bar")]
    for rung in rungs:
        rung_geometry = rung.shape.to_coal()
        for part in cage:
            request, result = coal.CollisionRequest(), coal.CollisionResult()
            hit = coal.collide(rung_geometry, coal_transform(rung.T_world_object),
                               part.shape.to_coal(), coal_transform(part.T_world_object),
                               request, result)
            if hit:
                raise SceneConfigError.for_field(
                    "cage", {"clearance": config.cage.clearance, "width": config.cage.width},
                    f"a cage clear of the rungs, but {part.name} intersects {rung.name}",
                    source=source,
                )
