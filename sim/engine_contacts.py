"""PyBullet's contact points as ``stability.Contact`` (the paper's section III.B).

Each engine point between a robot link and a world object becomes one point contact: its
position on the world object, the normal from the object towards the robot, the scene's
friction for that object, and the scene's per-point force limit for that link. A limb's
contact links count for that limb (phalanges for its hand's finger effector, as in
``Scene.contacts``); any other link touching the world (a knee on a rung) becomes an effector
of its own, ``body:<link>``, each of its points capped like a foot point and its total
uncapped (a strong, unplanned contact).
"""

from __future__ import annotations

from collections.abc import Iterable

from scenes import Scene, finger_effector
from sim.physics import EngineContact
from stability import Contact

#: Engine points deeper apart than this are not touching [m].
TOUCH_DISTANCE = 1e-3


def owners(scene: Scene) -> dict[str, tuple[str, str]]:
    """Robot link -> (limb, effector) for every limb contact link: a phalanx belongs to its
    hand's finger effector, any other link to its limb."""
    table = {}
    for limb in scene.robot.limbs.values():
        phalanges = {link for finger in limb.finger_links for link in finger}
        for link in limb.contact_links:
            effector = finger_effector(limb.name) if link in phalanges else limb.name
            table[link] = (limb.name, effector)
    return table


def to_contacts(scene: Scene, points: Iterable[EngineContact]) -> list[Contact]:
    """Convert engine contact points to stability contacts with the scene's limits."""
    table = owners(scene)
    friction = scene.config.friction
    contacts = []
    for point in points:
        if point.distance > TOUCH_DISTANCE:
            continue
        mu = friction.ground if point.world_object == "ground" else friction.rungs
        if point.link in table:
            limb, effector = table[point.link]
            cap = scene.point_force_limit(limb, point.link)
        else:
            effector = f"body:{point.link}"
            cap = scene.effector_force_limit("left_foot")
        contacts.append(Contact(point.position, point.normal, mu, cap, effector))
    return contacts


def effector_limits(scene: Scene, contacts: Iterable[Contact]) -> dict[str, float]:
    """Caps [N] of the effectors among ``contacts`` (body contacts are uncapped)."""
    effectors = {c.effector for c in contacts if not c.effector.startswith("body:")}
    return {effector: scene.effector_force_limit(effector) for effector in effectors}
