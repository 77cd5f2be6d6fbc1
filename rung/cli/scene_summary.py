"""Plain data about a scene for ``rung scene show``: robot, ladder, cage, holds, limits."""

from __future__ import annotations

import numpy as np

from scenes import LIMBS, OnGround, Scene, Stance
from scenes.validation import to_table

#: Link-length rows: label -> (from link, to link), per side.
SEGMENTS = {
    "upper_leg": ("upper_leg", "lower_leg"),
    "lower_leg": ("lower_leg", "foot"),
    "upper_arm": ("upper_arm", "lower_arm"),
    "lower_arm": ("lower_arm", "hand"),
}


def scene_summary(scene: Scene) -> dict:
    """The scene as JSON-ready data (what ``rung scene show --json`` prints)."""
    robot = scene.robot
    q = scene.standing_configuration()
    poses = scene.link_poses(q)
    lengths = {}
    for side in ("left", "right"):
        for label, (a, b) in SEGMENTS.items():
            first, second = f"{side}_{a}", f"{side}_{b}"
            if first in poses and second in poses:
                gap = poses[first][:3, 3] - poses[second][:3, 3]
                lengths[f"{side}_{label}"] = float(np.linalg.norm(gap))
    world_kinds: dict[str, int] = {}
    for item in scene.world.objects:
        world_kinds[item.kind] = world_kinds.get(item.kind, 0) + 1
    limits = {}
    if scene.ground is not None:
        limits = scene.effector_limits(Stance(**{limb: OnGround() for limb in LIMBS}))
    return {
        "scene": scene.name,
        "source": str(scene.source) if scene.source else None,
        "robot": {
            "name": robot.description.name,
            "file": str(robot.description.source),
            "mass_kg": robot.mass,
            "dof": len(robot.joint_names),
            "nq": robot.model.nq,
            "links": len(robot.link_names),
            "collision_geometries": robot.collision_model.ngeoms,
            "standing_base_height_m": float(q[2]),
            "link_lengths_m": lengths,
            "limbs": {
                name: {
                    "pad_frame": limb.pad_frame,
                    "pad_size_m": limb.pad_size.tolist(),
                    "fingers": len(limb.fingers),
                    "finger_torque_Nm": limb.finger_torque,
                    "pull_capacity_N": limb.pull_capacity,
                }
                for name, limb in robot.limbs.items()
            },
        },
        "config": to_table(scene.config),
        "world_objects": world_kinds,
        "self_collision_pairs": len(scene.collision.self_pairs),
        "world_collision_pairs": len(scene.collision.world_pairs),
        "effector_limits_N": limits,
        "holds": [hold.to_dict() for hold in scene.holds().values()],
    }
