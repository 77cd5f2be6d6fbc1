"""Robot models, ladder scenes, collision queries and contact extraction.

The single source of geometry for rung: pinocchio, coal, PyBullet and viser all see the shapes
and link poses built here. Start with :meth:`Scene.load`::

    from scenes import Scene, Stance
    scene = Scene.load("ladder_caged", overrides=["ladder.rung_spacing=0.33"])
    stance = scene.parse_stance("left_hand=6,right_hand=6,left_foot=2,right_foot=2")
    scene.is_collision_free(q, stance=stance)
    contacts = scene.contacts(q, stance)
    limits = scene.effector_limits(stance)            # plain names -> caps [N], for stability
    checker = scene.prepared_checker(stance)          # keep it: one prepared whitelist
    checker.is_collision_free(q, margin=0.005)
"""

from scenes.collision import Collision, CollisionChecker, PreparedChecker
from scenes.config import (
    CageConfig,
    ContactsConfig,
    FrictionConfig,
    GroundConfig,
    LadderConfig,
    LimitsConfig,
    RobotConfig,
    SceneConfig,
    WallConfig,
    load_scene_config,
    parse_override,
    preset_names,
)
from scenes.contacts import ContactExtractor
from scenes.errors import (
    ConfigurationError,
    ContactExtractionError,
    RobotFileError,
    SceneConfigError,
    ScenesError,
    StanceError,
    UnknownFrameError,
)
from scenes.force_limits import (
    BODY_PREFIX,
    FEET,
    HANDS,
    Effector,
    EffectorError,
    ForceLimits,
    GripLimits,
    Part,
)
from scenes.holds import Ground, Rung
from scenes.humanoid import HumanoidParameters, humanoid_urdf
from scenes.robot import Limb, Robot, cylinders_to_capsules
from scenes.robot_file import LIMBS, RobotDescription, load_robot_description
from scenes.scene import FINGERS_SUFFIX, GRAVITY, Scene, finger_effector
from scenes.shapes import Shape
from scenes.stance import OnGround, OnRung, Stance
from scenes.world import World, WorldObject, build_world

__all__ = [
    "BODY_PREFIX",
    "FEET",
    "FINGERS_SUFFIX",
    "GRAVITY",
    "HANDS",
    "LIMBS",
    "CageConfig",
    "Collision",
    "CollisionChecker",
    "ConfigurationError",
    "ContactExtractionError",
    "ContactExtractor",
    "ContactsConfig",
    "Effector",
    "EffectorError",
    "ForceLimits",
    "FrictionConfig",
    "GripLimits",
    "Ground",
    "GroundConfig",
    "HumanoidParameters",
    "LadderConfig",
    "Limb",
    "LimitsConfig",
    "OnGround",
    "OnRung",
    "Part",
    "PreparedChecker",
    "Robot",
    "RobotConfig",
    "RobotDescription",
    "RobotFileError",
    "Rung",
    "Scene",
    "SceneConfig",
    "SceneConfigError",
    "ScenesError",
    "Shape",
    "Stance",
    "StanceError",
    "UnknownFrameError",
    "WallConfig",
    "World",
    "WorldObject",
    "build_world",
    "cylinders_to_capsules",
    "finger_effector",
    "humanoid_urdf",
    "load_robot_description",
    "load_scene_config",
    "parse_override",
    "preset_names",
]
