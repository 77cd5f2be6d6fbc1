"""A placo RobotWrapper for a scene: the robot's URDF, its capsules, and the world's shapes
on the universe joint, with collision pairs culled to those near each other.

placo computes a distance for every collision pair of its model at every step (about 4 ms for
the ~2400 pairs of a caged ladder), so :meth:`PlacoRobot.cull_pairs` keeps only the checked
pairs whose world-aligned bounding boxes, inflated by a reach, overlap in the current
configuration (typically a hundred).
"""

from __future__ import annotations

import contextlib
import logging
import os
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import placo

from ik.errors import IKSolverError
from ik.placo_errors import classify
from scenes import Scene, Stance, cylinders_to_capsules
from scenes.collision import boxes_overlap, local_half_extents

logger = logging.getLogger(__name__)


@contextlib.contextmanager
def _captured_stderr():
    """Send file descriptor 2 to a temporary file (placo's C++ warnings bypass Python) and
    log what was written at debug level."""
    with tempfile.TemporaryFile(mode="w+b") as sink:
        saved = os.dup(2)
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode(errors="replace").strip()
            if text:
                logger.debug("placo: %s", text)


class PlacoRobot:
    """placo's view of a scene.

    Attributes:
        scene: The scene.
        robot: placo RobotWrapper (its collision model holds robot and world shapes, in the
            scene's geometry order).
        joint_names: Actuated joints, the order of q[7:] (the scene's order).
    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        with tempfile.TemporaryDirectory(prefix="rung_ik_") as directory:
            path = scene.robot.write_urdf(Path(directory) / "robot.urdf")
            try:
                with _captured_stderr():
                    self.robot = placo.RobotWrapper(str(path), 0, "")
            except RuntimeError as error:
                failure = classify(error)
                raise IKSolverError(
                    f"placo cannot load the robot {path.name}: {failure.message}") from error
        names = tuple(self.robot.model.names[2:])
        if names != scene.robot.joint_names:
            raise IKSolverError(
                "placo's joint order differs from the scene's: "
                f"{names[:4]}... vs {scene.robot.joint_names[:4]}..."
            )
        self.joint_names = names
        model = self.robot.collision_model
        cylinders_to_capsules(model)
        scene_geometry = scene.geometry_model
        robot_count = scene.collision.robot_geometry_count
        if model.ngeoms != robot_count:
            raise IKSolverError(
                f"placo loaded {model.ngeoms} robot geometries, the scene {robot_count}"
            )
        for k in range(robot_count, scene_geometry.ngeoms):
            item = scene_geometry.geometryObjects[k]
            model.addGeometryObject(
                pin.GeometryObject(item.name, 0, 0, item.placement, item.geometry)
            )
        self._half = np.array([local_half_extents(g.geometry) for g in model.geometryObjects])
        self._geometry_model = model
        self._data = scene.model.createData()
        self._gdata = pin.GeometryData(scene_geometry)
        self._owner = scene.collision.owner
        self._pairs_cache: dict = {}
        self.active_pairs = 0

    def checked_geometry_pairs(self, stance: Stance) -> np.ndarray:
        """Geometry index pairs (i, j) the scene checks for ``stance``, shape (n, 2)."""
        if stance in self._pairs_cache:
            return self._pairs_cache[stance]
        allowed = self.scene.allowed_pairs(stance)
        owner = self._owner
        pairs = [
            (i, j)
            for i, j in self.scene.collision.self_pairs + self.scene.collision.world_pairs
            if (owner[i], owner[j]) not in allowed
        ]
        result = np.array(pairs, dtype=int).reshape(-1, 2)
        self._pairs_cache[stance] = result
        return result

    def cull_pairs(self, q: np.ndarray, stance: Stance, reach: float) -> int:
        """Keep in placo's model the checked pairs whose bounding boxes, inflated by
        ``reach`` [m], overlap at ``q``; returns their count."""
        pairs = self.checked_geometry_pairs(stance)
        scene_geometry = self.scene.geometry_model
        pin.updateGeometryPlacements(self.scene.model, self._data, scene_geometry, self._gdata, q)
        near = boxes_overlap(self._gdata, self._half, pairs[:, 0], pairs[:, 1], reach)
        model = self._geometry_model
        model.removeAllCollisionPairs()
        for i, j in pairs[near]:
            model.addCollisionPair(pin.CollisionPair(int(i), int(j)))
        self.active_pairs = int(np.count_nonzero(near))
        return self.active_pairs
