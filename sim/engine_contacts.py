"""PyBullet's contact points as ``stability.Contact`` (the paper's section III.B).

Each engine point between a robot link and a world object becomes one point contact: its
position on the world object, the normal from the object towards the robot, the scene's
friction for that object, and the scene's per-point force limit for that link. A limb's
contact links count for that limb (phalanges for its hand's FINGERS effector, as in
``Scene.contacts``); any other link touching the world (a knee on a rung) becomes a BODY
effector of its own (``scenes.ForceLimits.link_effector``), each of its points capped like a
foot point and its total uncapped (a strong, unplanned contact). The caps of the effectors
among the contacts are ``scene.contact_limits(contacts)``.
"""

from __future__ import annotations

from collections.abc import Iterable

from scenes import Scene
from sim.physics import EngineContact
from stability import Contact

#: Engine points deeper apart than this are not touching [m].
TOUCH_DISTANCE = 1e-3


def owners(scene: Scene) -> dict[str, tuple[str, str]]:
    """Robot link -> (limb, effector name) for every limb contact link: a phalanx belongs to
    its hand's FINGERS effector, any other link to its limb's PALM or SOLE."""
    return {link: (e.limb, e.name) for link, e in scene.force_limits.owners.items()}


def to_contacts(scene: Scene, points: Iterable[EngineContact]) -> list[Contact]:
    """Convert engine contact points to stability contacts with the scene's limits."""
    limits = scene.force_limits
    friction = scene.config.friction
    contacts = []
    for point in points:
        if point.distance > TOUCH_DISTANCE:
            continue
        mu = friction.ground if point.world_object == "ground" else friction.rungs
        effector = limits.link_effector(point.link)
        contacts.append(
            Contact(point.position, point.normal, mu, limits.point_cap(effector), effector.name)
        )
    return contacts
