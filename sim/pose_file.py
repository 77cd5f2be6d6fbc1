"""Pose files: a configuration and the stance it holds, as JSON.

``rung pose --json`` writes candidates in this form; ``rung hold --pose`` reads it::

    {
      "stance": "left_hand=6,right_hand=6,left_foot=2,right_foot=2",
      "base": [x, y, z, qx, qy, qz, qw],          # floating base [m], quaternion x y z w
      "joints": {"left_knee": 0.3, ...}            # joint name -> value [rad]
    }

or, equivalently, ``"q"`` as the full configuration (shape (nq,), pinocchio order) with
``"joint_names"`` naming the joints of ``q[7:]`` in order. Other keys are ignored.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rung.errors import RungError
from rung.json_file import read_json
from scenes import Scene, Stance
from sim.errors import SimInputError


@dataclass(frozen=True, eq=False)
class PoseFile:
    """A pose read from JSON: configuration ``q`` (shape (nq,)) and its stance."""

    path: str
    q: np.ndarray
    stance: Stance


def load_pose(scene: Scene, path: str | Path, *, stance: str | None = None) -> PoseFile:
    """Read a pose file for ``scene``'s robot; ``stance`` overrides the file's."""
    data = read_json(path, SimInputError, "pose file")
    return parse_pose(scene, data, source=str(path), stance=stance)


def parse_pose(scene: Scene, data, *, source: str = "<pose>", stance: str | None = None):
    """Validate decoded JSON as a pose for ``scene``."""
    if not isinstance(data, dict):
        raise SimInputError(f"{source}: the top level must be an object")
    text = stance if stance is not None else data.get("stance")
    if not isinstance(text, str):
        raise SimInputError(
            f"{source}: 'stance' must be a stance string such as "
            f"'left_hand=6,right_hand=6,left_foot=2,right_foot=2' (or pass --stance)"
        )
    try:
        parsed = scene.parse_stance(text)
        q = _configuration(scene, data, source)
        q = scene.robot.check_configuration(q)
    except RungError as error:
        raise SimInputError(f"{source}: {error}") from error
    return PoseFile(source, q, parsed)


def _configuration(scene: Scene, data: dict, source: str) -> np.ndarray:
    robot = scene.robot
    if "joints" in data:
        joints = data["joints"]
        base = data.get("base", [0, 0, 0, 0, 0, 0, 1])
        if not isinstance(joints, dict):
            raise SimInputError(f"{source}: 'joints' must map joint names to values [rad]")
        if not isinstance(base, list) or len(base) != 7:
            raise SimInputError(f"{source}: 'base' must be [x, y, z, qx, qy, qz, qw]")
        return robot.configuration(joints, base_position=base[:3], base_quaternion_xyzw=base[3:])
    if "q" in data:
        q = np.asarray(data["q"], dtype=float)
        names = data.get("joint_names")
        if names is None:
            return q
        if not isinstance(names, list) or len(names) != len(q) - 7:
            raise SimInputError(
                f"{source}: 'joint_names' must name the {len(q) - 7} joints of q[7:], "
                f"got {len(names) if isinstance(names, list) else names!r}"
            )
        return robot.configuration(
            dict(zip(names, q[7:], strict=True)), base_position=q[:3], base_quaternion_xyzw=q[3:7]
        )
    raise SimInputError(f"{source}: a pose needs 'joints' (with 'base') or 'q'")
