"""Poses for the experiments, built from named joint values."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from scenes import Scene


def with_left_sole_at(scene: Scene, q: np.ndarray, T_world_sole: np.ndarray) -> np.ndarray:
    """``q`` with its floating base moved so the left sole frame sits at ``T_world_sole``."""
    q = scene.robot.check_configuration(q).copy()
    T_world_base = np.eye(4)
    T_world_base[:3, :3] = pin.Quaternion(q[3:7]).matrix()
    T_world_base[:3, 3] = q[:3]
    T_sole_base = np.linalg.inv(scene.frame_pose(q, "left_sole")) @ T_world_base
    T_new = T_world_sole @ T_sole_base
    q[:3] = T_new[:3, 3]
    q[3:7] = pin.Quaternion(T_new[:3, :3]).coeffs()
    return q


def tilt_pose(scene: Scene, lean: float, shoulder: float) -> np.ndarray:
    """The forward-tilt pose of the paper's section IV (Table II) on flat ground.

    Hips and ankles pitch by ``lean`` in opposite senses, so the legs lean forward while the
    torso stays upright and the soles stay flat where the standing pose puts them; both
    shoulders pitch the arms forward by ``shoulder``.

    Args:
        scene: A scene with ground (the robot's standing pose defines where the soles are).
        lean: Forward lean of the legs [rad] (the paper: 9.1 deg).
        shoulder: Forward pitch of both arms [rad] (the paper swept 11.5 to 32.1 deg).
    """
    # This humanoid's pitch axes: +hip / -ankle leans the legs forward; -shoulder raises
    # the arms forward (DRC Hubo's hip sign is the opposite, its shoulder sign the same).
    values = {}
    for side in ("left", "right"):
        values[f"{side}_hip_pitch"] = lean
        values[f"{side}_ankle_pitch"] = -lean
        values[f"{side}_shoulder_pitch"] = -shoulder
    standing = scene.standing_configuration()
    q = scene.robot.configuration(values, base_quaternion_xyzw=standing[3:7])
    return with_left_sole_at(scene, q, scene.frame_pose(standing, "left_sole"))
