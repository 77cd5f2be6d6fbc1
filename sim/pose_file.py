"""Pose files: a configuration and the stance it holds, as JSON.

``rung pose --json`` writes candidates in this form; ``rung hold --pose`` reads it::

    {
      "stance": "left_hand=6,right_hand=6,left_foot=2,right_foot=2",
      "base": [x, y, z, qx, qy, qz, qw],          # floating base [m], quaternion x y z w
      "joints": {"left_knee": 0.3, ...}            # joint name -> value [rad]
    }

or, equivalently, ``"q"`` as the full configuration (shape (nq,), pinocchio order) with
``"joint_names"`` naming the joints of ``q[7:]`` in order. Other keys are ignored. Every
value must be a finite number, the base within +-1e4 m of the origin with a non-zero
quaternion, and every joint within the robot's limits (to :data:`LIMIT_TOLERANCE`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenes import Scene, Stance
from sim.errors import PoseFileError
from stability.errors import InputError
from stability.json_file import read_json
from stability.validation import MAX_POSITION, real, relocated, vector

#: How far a joint value may lie outside its limits [rad or m]: JSON written by other tools
#: may round a value that sits exactly on a limit (IK answers often do).
LIMIT_TOLERANCE = 1e-6

_IDENTITY_BASE = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]


@dataclass(frozen=True, eq=False)
class PoseFile:
    """A pose read from JSON: configuration ``q`` (shape (nq,)) and its stance."""

    path: str
    q: np.ndarray
    stance: Stance


def load_pose(scene: Scene, path: str | Path, *, stance: str | None = None) -> PoseFile:
    """Read a pose file for ``scene``'s robot; ``stance`` overrides the file's.

    Raises:
        PoseFileError: the file is unreadable or malformed, names unknown joints, or holds a
            value outside the robot's joint limits; the message names the file and field.
    """
    data = read_json(path, PoseFileError, "pose file")
    return parse_pose(scene, data, source=str(path), stance=stance)


def parse_pose(scene: Scene, data, *, source: str = "<pose>", stance: str | None = None):
    """Validate decoded JSON as a pose for ``scene`` (see the module docstring)."""
    if not isinstance(data, dict):
        raise PoseFileError(f"{source}: a pose file holds one object, got {_kind(data)}")
    text = stance if stance is not None else data.get("stance")
    try:
        if not isinstance(text, str):
            raise PoseFileError.for_field(
                "stance",
                text,
                "a stance string such as 'left_hand=6,right_hand=6,left_foot=2,right_foot=2' "
                "(or pass --stance)",
            )
        parsed = scene.parse_stance(text)
        q = scene.robot.check_configuration(_configuration(scene, data))
        _check_limits(scene, q)
    except InputError as error:
        raise relocated(error, PoseFileError, source) from error
    return PoseFile(source, q, parsed)


def _configuration(scene: Scene, data: dict) -> np.ndarray:
    robot = scene.robot
    if "joints" in data:
        joints = data["joints"]
        if not isinstance(joints, dict):
            raise PoseFileError.for_field(
                "joints", joints, "an object of joint name -> value [rad]"
            )
        values = {
            name: _number(f"joints.{name}", value) for name, value in joints.items()
        }
        base = _base(data.get("base", _IDENTITY_BASE), "base")
        return robot.configuration(values, base_position=base[:3], base_quaternion_xyzw=base[3:])
    if "q" in data:
        raw = data["q"]
        if not isinstance(raw, list):
            raise PoseFileError.for_field(
                "q", raw, f"a list of {robot.model.nq} numbers"
            )
        q = np.array([_number(f"q[{i}]", value) for i, value in enumerate(raw)])
        names = data.get("joint_names")
        if names is None:
            if q.shape != (robot.model.nq,):
                raise PoseFileError.for_field(
                    "q", raw, f"a list of {robot.model.nq} numbers (the robot's nq)"
                )
            _base(q[:7].tolist(), "q[0:7]")
            return q
        if len(q) < 7:
            raise PoseFileError.for_field(
                "q", raw, "a list of 7 base values followed by the joints"
            )
        if (
            not isinstance(names, list)
            or len(names) != len(q) - 7
            or not all(isinstance(name, str) for name in names)
        ):
            raise PoseFileError.for_field(
                "joint_names", names, f"a list of the {len(q) - 7} joint names of q[7:]"
            )
        base = _base(q[:7].tolist(), "q[0:7]")
        return robot.configuration(
            dict(zip(names, q[7:], strict=True)),
            base_position=base[:3],
            base_quaternion_xyzw=base[3:],
        )
    raise PoseFileError("a pose needs 'joints' (with 'base') or 'q'")


def _number(field: str, value) -> float:
    return real(field, value, maximum=MAX_POSITION, error=PoseFileError)


def _base(value, field: str) -> np.ndarray:
    base = vector(field, value, size=7, bound=MAX_POSITION, unit="m", error=PoseFileError)
    if not np.linalg.norm(base[3:]) > 1e-9:
        raise PoseFileError.for_field(
            field, base.tolist(), "[x, y, z, qx, qy, qz, qw] with a non-zero quaternion"
        )
    return base


def _check_limits(scene: Scene, q: np.ndarray) -> None:
    robot = scene.robot
    lower = robot.model.lowerPositionLimit
    upper = robot.model.upperPositionLimit
    for name in robot.joint_names:
        index = robot.joint_q_index(name)
        low, high = float(lower[index]), float(upper[index])
        value = float(q[index])
        if not low - LIMIT_TOLERANCE <= value <= high + LIMIT_TOLERANCE:
            raise PoseFileError.for_field(
                f"joints.{name}", value, f"a value within the joint's limits [{low:g}, {high:g}]"
            )


def _kind(value) -> str:
    return {dict: "an object", list: "a list", str: "a string"}.get(type(value), repr(value))
